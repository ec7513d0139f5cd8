from __future__ import annotations

import pytest

from core.language import make_behaviour, sequence_text, unheld_use, user_first
from memory import Behaviour, BehaviourError, catalogue, categories_of, parse_behaviour, parse_sequence


def test_triples_equal_plain_tuples() -> None:
    b = parse_behaviour("milk carton grasp milk carton")
    assert b == ("milk carton", "grasp", "milk carton")
    assert str(b) == "milk carton grasp milk carton"


def test_one_object_verbs_may_omit_the_object() -> None:
    assert parse_behaviour("button push") == ("button", "push", "button")


def test_sequence_text_round_trips_with_multiword_names() -> None:
    seq = [("frosted flakes cereal", "grasp", "frosted flakes cereal"),
           ("frosted flakes cereal", "move", "green bowl"),
           ("frosted flakes cereal", "pour", "green bowl"),
           ("strawberry milk", "grasp", "strawberry milk")]
    text = sequence_text(seq)
    assert parse_sequence(text, ["frosted flakes cereal", "green bowl", "strawberry milk"]) == seq


def test_sequence_with_table_and_button() -> None:
    text = "cup grasp cup cup move table cup locate table button push button"
    assert parse_sequence(text, ["cup"])[1:] == [("cup", "move", "table"), ("cup", "locate", "table"),
                                                  ("button", "push", "button")]


@pytest.mark.parametrize("text", ["milk fly bowl", "milk grasp pour bowl", ""])
def test_bad_behaviour_text_is_rejected(text: str) -> None:
    with pytest.raises(BehaviourError):
        parse_behaviour(text)


def test_one_object_verb_with_two_objects_is_rejected() -> None:
    with pytest.raises(BehaviourError, match="takes one object"):
        make_behaviour("milk", "grasp", "bowl")


def test_catalogue_matches_the_contract() -> None:
    cat = catalogue()
    assert len(cat["toy"]) == 12 and "red arc toy" in cat["toy"]
    assert cat["toy box"] == ["toy box a", "toy box b", "toy box c"]
    assert "big flowerpot" in cat["pot"] and "pot" in cat["pot"]
    assert "sauce container" in cat["container"] and "purple sauce container" in cat["container"]
    assert set(categories_of("blue bowl")) == {"bowl", "container"}
    cat["toy"].clear()
    assert catalogue()["toy"], "catalogue() must return a copy"


def test_behaviour_is_a_namedtuple() -> None:
    assert Behaviour("a", "grasp", "a").names == ("a",)


def test_user_first_puts_what_the_user_handled_first_and_keeps_repeats() -> None:
    objects = ["red arc toy", "toy box a", "bowl", "cereal box", "red arc toy", "milk carton"]
    user = parse_sequence("cereal box grasp cereal box cereal box move bowl cereal box pour bowl", objects)
    assert user_first(objects, [user]) == ("cereal box", "bowl", "red arc toy", "toy box a", "red arc toy",
                                           "milk carton")
    # the table is not listed; a repeated name moves once
    cup = parse_sequence("red arc toy grasp red arc toy red arc toy move table", [*objects, "table"])
    assert user_first(objects, [cup]) == ("red arc toy", "toy box a", "bowl", "cereal box", "red arc toy",
                                          "milk carton")


def test_a_use_needs_the_object_in_a_hand() -> None:
    """A person's behaviours start with empty hands: pouring what was never
    grasped, or after letting it go, is no observation."""
    seq = parse_sequence("cereal box grasp cereal box, cereal box pour bowl, cereal box release cereal box, "
                         "cereal box pour bowl", ["cereal box", "bowl"])
    assert unheld_use(seq[:3]) is None
    found = unheld_use(seq)
    assert found is not None and found[0] == 3 and "let go by 'cereal box release cereal box'" in found[1]
    toast = parse_sequence("bread grasp bread, bread locate toaster, bread put toaster, button push button, "
                           "toaster wait toaster, bread grasp bread", ["bread", "toaster"])
    assert unheld_use(toast) is None  # the button and the appliance are not held
    found = unheld_use(parse_sequence("red arc toy throw toy box a", ["red arc toy", "toy box a"]))
    assert found is not None and found[0] == 0 and "no behaviour before it grasped" in found[1]
