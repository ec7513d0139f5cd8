"""Objects named outside the catalogue are asked about under catalogue names
(core/aliases.py); the plan comes back in the world's names."""

from __future__ import annotations

from collections.abc import Sequence

from core.aliases import CatalogueAliases, choose_aliases
from core.catalogue import categories_of
from core.language import Behaviour
from core.ports import BatchMemoryPort, MemoryPort


class Recording:
    """A memory that answers `grasp` of every listed object and records what it was asked."""

    def __init__(self) -> None:
        self.asked: list[tuple[str, list[str]]] = []
        self.user: list[tuple[list[Behaviour], list[str]]] = []

    def from_command(self, command: str, objects: Sequence[str]) -> list[Behaviour]:
        self.asked.append((command, list(objects)))
        return [Behaviour(o, "grasp", o) for o in objects]

    def from_user_behaviors(self, behaviours: Sequence[Behaviour | tuple[str, str, str]],
                            objects: Sequence[str]) -> list[Behaviour]:
        self.user.append(([Behaviour(*b) for b in behaviours], list(objects)))
        return [Behaviour(objects[-1], "grasp", objects[-1])]


def test_catalogue_names_are_asked_as_they_are() -> None:
    mem = Recording()
    aliased = CatalogueAliases(mem, {"corn flakes": "cereal"})
    plan = aliased.from_command("Make me a cereal!", ["cereal box", "milk carton", "bowl"])
    assert mem.asked == [("Make me a cereal!", ["cereal box", "milk carton", "bowl"])]
    assert plan == [("cereal box", "grasp", "cereal box"), ("milk carton", "grasp", "milk carton"),
                    ("bowl", "grasp", "bowl")]


def test_an_unknown_name_is_asked_as_its_category_and_answered_in_its_own() -> None:
    mem = Recording()
    aliased = CatalogueAliases(mem, {"corn flakes": "cereal", "bowl": "bowl"})
    plan = aliased.from_command("a bowl of Corn Flakes, please", ["corn flakes", "milk", "bowl"])
    (command, objects), = mem.asked
    alias = objects[0]
    assert categories_of(alias) == ("cereal",) and alias not in ("milk", "bowl")
    assert command == f"a bowl of {alias} please"
    assert objects[1:] == ["milk", "bowl"]
    assert plan[0] == ("corn flakes", "grasp", "corn flakes")
    assert all(alias not in b for b in plan)


def test_aliases_keep_the_first_word_the_rules_read() -> None:
    # a toy's colour picks its box, a pot's colour or size whether a command names it
    aliases = choose_aliases(["red ball", "blue teddy", "toy box a"], {"red ball": "toy", "blue teddy": "toy"})
    assert aliases["red ball"].startswith("red ") and aliases["blue teddy"].startswith("blue ")
    assert "toy box a" not in aliases


def test_unknown_pots_get_first_words_of_their_own() -> None:
    """"water the fern" must not read as "water the pot" (every pot)."""
    cats = {"fern": "pot", "cactus": "pot", "yellow pot": "pot"}
    aliases = choose_aliases(["fern", "cactus", "yellow pot"], cats, "water the fern")
    firsts = {a.split()[0] for a in aliases.values()}
    assert set(aliases) == {"fern", "cactus"}  # a catalogue name keeps its own
    assert len(firsts) == 2 and "yellow" not in firsts
    assert all(len(a.split()) == 2 for a in aliases.values())


def test_an_alias_is_of_that_category_alone_and_not_in_the_command() -> None:
    # a mug is a container: a cup, never a bowl (a bowl is also a cereal's bowl) nor a bottle (a drink's source)
    aliases = choose_aliases(["red mug", "lemonade"], {"red mug": "container", "lemonade": "drink"},
                             "I'd like some coffee in the red cup")
    assert categories_of(aliases["red mug"]) == ("container",)
    assert aliases["red mug"] != "red cup"
    assert choose_aliases(["red mug"], {"red mug": "container"}) == {"red mug": "red cup"}
    assert categories_of(aliases["lemonade"]) == ("drink",) and aliases["lemonade"] != "coffee"


def test_no_alias_when_the_category_has_no_free_name() -> None:
    objects = ["a", "b", "c", "d"]
    aliases = choose_aliases([*objects, "toy box a", "toy box b", "toy box c"],
                             {n: "toy box" for n in objects})
    assert len(aliases) == 0
    aliases = choose_aliases(objects, {n: "toy box" for n in objects})
    assert sorted(aliases.values()) == ["toy box a", "toy box b", "toy box c"]  # one name, one object


def test_user_behaviours_are_asked_under_the_aliases() -> None:
    mem = Recording()
    aliased = CatalogueAliases(mem, {"corn flakes": "cereal", "oat milk": "milk"})
    plan = aliased.from_user_behaviors([("corn flakes", "grasp", "corn flakes")], ["corn flakes", "bowl", "oat milk"])
    (prefix, objects), = mem.user
    assert prefix[0][0] == objects[0] != "corn flakes"
    assert plan == [("oat milk", "grasp", "oat milk")]


def test_it_is_a_memory_that_reads_many_at_once() -> None:
    mem = Recording()
    aliased = CatalogueAliases(mem, {"granola": "cereal"})
    assert isinstance(aliased, MemoryPort) and isinstance(aliased, BatchMemoryPort)
    plans = aliased.from_commands([("granola please", ["granola"]), ("cereal", ["cereal box"])])
    assert plans == [[("granola", "grasp", "granola")], [("cereal box", "grasp", "cereal box")]]
    assert mem.asked[1] == ("cereal", ["cereal box"])


def test_a_plural_of_the_name_is_the_plural_of_its_alias() -> None:
    mem = Recording()
    CatalogueAliases(mem, {"fern": "pot", "cactus": "pot"}).from_command("water the ferns", ["fern", "cactus"])
    (command, objects), = mem.asked
    assert command == f"water the {objects[0]}s"


def test_a_name_in_another_script_is_listed_under_its_alias() -> None:
    mem = Recording()
    plan = CatalogueAliases(mem, {"花盆": "pot"}).from_command("water the pots", ["花盆", "sprinkler"])
    (command, objects), = mem.asked
    assert command == "water the pots" and categories_of(objects[0]) == ("pot",)
    assert plan[0] == ("花盆", "grasp", "花盆")
