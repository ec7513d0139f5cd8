"""The dataset generator and the contract's plan rules."""

from __future__ import annotations

from pathlib import Path

import pytest

from core.language import parse_sequence, split_parts
from memory.dataset import HELD_OUT_PAIRS, another_drink, generate, read_pairs, write_splits
from memory.phrases import HELD_OUT_PHRASES, HELD_OUT_WRAPPERS, PHRASES, WRAPPERS
from memory.rules import FAMILIES, Intent, plan_for


def words(plan: list[tuple[str, str, str]]) -> str:
    return " ".join(" ".join(b) for b in plan)


def test_table_one_examples() -> None:
    assert words(plan_for("drinks", ["wine sauce", "cup"], Intent(named=("wine sauce",)))) == (
        "wine sauce grasp wine sauce wine sauce pour cup wine sauce locate wine sauce wine sauce release wine sauce")
    assert words(plan_for("watering", ["green pot", "yellow pot", "big pot", "red sprinkler"], Intent(word="yellow"))) == (
        "red sprinkler grasp red sprinkler red sprinkler pour yellow pot red sprinkler locate red sprinkler")
    plan = plan_for("cereal", ["green bowl", "frosted flakes cereal", "strawberry milk"], Intent())
    assert [len(p) for p in split_parts(plan)] == [5, 5] and plan[0] == ("frosted flakes cereal", "grasp",
                                                                         "frosted flakes cereal")


def test_rules_follow_the_contract() -> None:
    toys = plan_for("toys", ["blue arc toy", "red square toy", "green arc toy", "red arc toy", "toy box a",
                             "toy box b", "toy box c"], Intent())
    assert [b.subject for b in toys[::2]] == ["red square toy", "red arc toy", "green arc toy", "blue arc toy"]
    assert toys[1].object == "toy box a" and toys[-1].object == "toy box c"
    assert plan_for("watering", ["pot", "big flowerpot", "sprinkler"], Intent())[1:3] == [
        ("sprinkler", "pour", "pot"), ("sprinkler", "pour", "big flowerpot")]
    toast = plan_for("toast", ["bread", "bagel", "toaster", "plate"], Intent(named=("bread",)))
    assert toast[0] == ("bread", "grasp", "bread"), "the generic word 'bread' names none: the first bread"
    assert plan_for("toast", ["bread", "bagel", "toaster", "plate"], Intent(named=("bagel",)))[0].subject == "bagel"
    assert plan_for("cereal", ["bowl"], Intent()) == []
    assert len(plan_for("cereal", ["bowl", "milk"], Intent())) == 5
    assert plan_for("drinks", ["salt", "cup"], Intent())[1] == ("salt", "sprinkle", "cup")
    assert plan_for("drinks", ["ketchup"], Intent()) == []
    tidy = plan_for("tidy", ["cereal box", "pepper", "milk carton", "tray"], Intent(place="tray"))
    assert [b.subject for b in tidy[::4]] == ["cereal box", "milk carton"]
    drink = plan_for("drink on request", ["blue bottle", "cup"], Intent(named=("blue bottle",)))
    assert drink[1] == ("cup", "move", "table") and drink[5] == ("blue bottle", "pour", "cup")


def test_every_family_has_forty_templates() -> None:
    for family in FAMILIES:
        assert len(PHRASES[family]) * len(WRAPPERS) >= 40, family


def test_generation_is_deterministic_and_labels_are_the_rules() -> None:
    a = [p.line() for p in generate(300, seed=7)]
    assert a == [p.line() for p in generate(300, seed=7)]
    assert a != [p.line() for p in generate(300, seed=8)]
    for p in generate(300, seed=7):
        names = set(p.objects) | {"table", "button"}
        assert all(b.subject in names and b.object in names for b in p.plan), p


def test_splits(tmp_path: Path) -> None:
    counts = write_splits(tmp_path, seed=3, size=1400, held_out_size=140)
    assert counts == {"train": 1260, "test": 140, "phrasing": 140, "combination": 140,
                      "crowded20": 70, "crowded40": 70, "crowded60": 70}
    for n in (20, 40, 60):  # crowded to the size, and still the rules' plan
        for _, objects, plan, _family in read_pairs(tmp_path / f"crowded{n}.tsv"):
            assert len(objects) == n and parse_sequence(plan, objects) is not None
    train = read_pairs(tmp_path / "train.tsv")
    for _command, objects, plan, family in train[:50]:
        assert parse_sequence(plan, objects) is not None and family in FAMILIES
    pairs = {f: HELD_OUT_PAIRS[f] for f in FAMILIES}
    for _, objects, _, family in train:
        assert not any(a in objects and b in objects for a, b in pairs[family])
    for _, objects, _, family in read_pairs(tmp_path / "combination.tsv"):
        assert any(a in objects and b in objects for a, b in pairs[family])
    held = [p.format(x="", p="").split()[:3] for f in FAMILIES for p in HELD_OUT_PHRASES[f]]
    assert held and HELD_OUT_WRAPPERS.isdisjoint(WRAPPERS)


@pytest.mark.parametrize("family", FAMILIES)
def test_each_family_appears(family: str) -> None:
    assert any(p.family == family for p in generate(70, seed=1))


def test_what_the_user_did_settles_the_rest_or_leaves_a_choice() -> None:
    from memory.rules import continuations

    cereal = ["bowl", "cereal box", "milk carton"]
    user = parse_sequence("cereal box grasp cereal box cereal box move bowl cereal box pour bowl "
                          "cereal box locate cereal box cereal box release cereal box", cereal)
    (rest,) = continuations("cereal", cereal, user)
    assert rest[0] == ("milk carton", "grasp", "milk carton") and len(rest) == 5
    tidy = ["tray", "salt", "fanta", "cereal box"]
    user = parse_sequence("salt grasp salt salt move tray salt locate tray salt release salt", tidy)
    rests = continuations("tidy", tidy, user)
    assert len(rests) == 3  # nothing more, the fanta, or the cereal box: only words could tell


def test_user_phase_pairs_add_clutter_that_cannot_change_the_plan() -> None:
    from core.catalogue import categories_of
    from memory.dataset import user_mode_pairs

    pairs = user_mode_pairs(200, seed=3)
    assert any(any("shaker" in categories_of(o) for o in p.objects) for p in pairs)
    assert any(sum("toy" in categories_of(o) for o in p.objects) >= 3 for p in pairs if p.family == "cereal")
    for p in pairs:
        if p.family == "cereal":  # Experiment 1's toys beside the breakfast
            intent = Intent()
        elif p.family == "drink on request":
            intent = Intent(named=(p.plan[4].subject,))
        else:  # tidy: what the plan moves, where it moves it
            intent = Intent(named=tuple(b.subject for b in p.plan if b.verb == "grasp"),
                            place=next((b.object for b in p.plan if b.verb == "move"), None))
        assert not p.plan or list(p.plan) == plan_for(p.family, p.objects, intent)
        if p.plan:  # listed as the executive asks: what the user's part handles first
            assert p.objects[0] == p.plan[0].subject
        if p.family == "drink on request":  # one drink beside the cup, as in Experiment 3: the objects tell it
            assert not any(another_drink(o, p.plan) for o in p.objects)
    assert any(p.family == "drink on request" and any("shaker" in categories_of(o) for o in p.objects)
               for p in pairs)


def test_another_drink_is_what_a_command_could_have_named_instead() -> None:
    plan = parse_sequence("cup grasp cup cup move table cup locate table cup release cup blue bottle grasp blue bottle "
                          "blue bottle pour cup blue bottle locate blue bottle blue bottle release blue bottle",
                          ("cup", "blue bottle"))
    assert another_drink("coke", plan) and another_drink("red bottle", plan) and another_drink("soy sauce", plan)
    assert not another_drink("blue bottle", plan)  # the plan's own drink
    assert not another_drink("pepper", plan) and not another_drink("bowl", plan) and not another_drink("cup", plan)


def test_the_generator_covers_the_whole_contract() -> None:
    from core.catalogue import kind_of

    pairs = list(generate(3000, seed=5))
    drinks = [p for p in pairs if p.family == "drinks" and p.plan]
    # every container kind receives a drink, a bowl and a sprinkler included
    assert {kind_of(p.plan[1].object) for p in drinks} >= {"cup", "bottle", "bowl", "sprinkler", "sauce container"}
    # modifiers on plurals water every pot whose first word is named
    mods = ("big", "small", "red", "green", "blue", "yellow", "brown")
    plural = [p for p in pairs if p.family == "watering" and any(f"{m} pots" in p.command.lower() for m in mods)]
    assert sum(len(p.plan) > 3 for p in plural) > 10
    assert all(len({b.object.split()[0] for b in p.plan[1:-1]}) <= 1 for p in plural)
    assert sum(len(p.objects) >= 20 for p in pairs) > 300  # crowded tables in training
    assert any(p.command.lower().startswith(("oh, and", "also")) for p in pairs)  # follow-ups
    tidied = {b.subject for p in pairs if p.family == "tidy" for b in p.plan}
    assert any(kind_of(t) in ("bowl", "cup") for t in tidied)  # a tidy names anything on the table


@pytest.mark.parametrize(("family", "receiver"), [("toast", "toaster"), ("cereal", "bowl"), ("drink on request", "cup")])
def test_some_tables_lack_the_familys_receiver_and_get_no_plan(family: str, receiver: str) -> None:
    from core.catalogue import kind_of
    from memory.rules import is_a

    pairs = [p for p in generate(4000, seed=6) if p.family == family]
    def has(o: str) -> bool:
        return kind_of(o) == "cup" if receiver == "cup" else is_a(o, receiver)

    without = [p for p in pairs if not any(has(o) for o in p.objects)]
    # the share a user meets: "make me cereal" beside no bowl asks for nothing the robot can do
    assert 0.03 * len(pairs) < len(without) < 0.2 * len(pairs)
    assert all(p.plan == () for p in without)
    assert all(p.objects for p in without)


def test_a_statement_gets_no_order_wrapper() -> None:
    from memory.phrases import STATEMENT_WRAPPERS, is_order

    assert not is_order("the plants look thirsty") and is_order("water the plants")
    for p in generate(2000, seed=9):
        text = p.command.lower()
        assert not any(text.startswith(f"{w} the plants look") for w in ("could you", "please", "can you")), text
    assert "could you {}" not in STATEMENT_WRAPPERS
