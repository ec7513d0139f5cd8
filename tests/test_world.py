from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from core.errors import WorldError
from core.world import World
from tests.conftest import WORLDS, example, world


@pytest.mark.parametrize("path", sorted(WORLDS.glob("*.yaml")), ids=lambda p: p.stem)
def test_example_worlds_load_and_round_trip(path: Path) -> None:
    w = World.from_yaml(path, extra_keys=("behaviour",))
    assert World.from_dict(yaml.safe_load(w.to_yaml())) == w


def test_queries_follow_the_on_chain() -> None:
    w = world([{"name": "tray", "category": "place", "on": "side table"},
               {"name": "cup", "category": "container", "on": "tray"},
               {"name": "pepper", "category": "shaker", "hand": "left"}], tables=("table", "side table"))
    assert w.table_of("cup") == "side table"
    assert w.table_of("pepper") is None
    assert w.free_hands() == ("right",)
    assert w.held_by("left") == "pepper"


def test_yaml_on_key_is_not_a_boolean(tmp_path: Path) -> None:
    f = tmp_path / "w.yaml"
    f.write_text("tables: [table]\nrobot: {at: table}\nobjects:\n  - {name: cup, category: container, on: table}\n")
    assert World.from_yaml(f).get("cup").on == "table"  # type: ignore[union-attr]


def test_worlds_are_immutable() -> None:
    w, _ = example("obstruction")
    with pytest.raises(ValueError):
        w.robot = w.robot  # type: ignore[misc]
    assert w.with_obstruction("bowl", "tray").blockers_of("tray") == ("bowl",)
    assert w.blockers_of("tray") == ()


BAD = {
    "unknown category": ([{"name": "spoon", "category": "cutlery", "on": "table"}],
                         "objects[0].category", "unknown category 'cutlery'"),
    "two places": ([{"name": "milk", "category": "milk", "on": "table", "in": "bowl"},
                    {"name": "bowl", "category": "bowl", "on": "table"}], "objects[0]", "in two places"),
    "hand holds two": ([{"name": "milk", "category": "milk", "hand": "left"},
                        {"name": "salt", "category": "shaker", "hand": "left"}], "objects[1].hand",
                       "already holds 'milk'"),
    "nowhere": ([{"name": "milk", "category": "milk"}], "objects[0]", "nowhere"),
    "unknown support": ([{"name": "milk", "category": "milk", "on": "shelf"}], "objects[0].on", "'shelf'"),
    "listed twice": ([{"name": "milk", "category": "milk", "on": "table"},
                      {"name": "milk", "category": "milk", "on": "table"}], "objects[1].name", "listed twice"),
    "wrong category for name": ([{"name": "milk carton", "category": "toy", "on": "table"}],
                                "objects[0].category", "is a milk"),
    "bad hand": ([{"name": "milk", "category": "milk", "hand": "third"}], "objects[0].hand", "left, right"),
    "unknown key": ([{"name": "milk", "category": "milk", "on": "table", "colour": "white"}],
                    "objects[0].colour", "unknown key"),
}


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_bad_world_names_file_field_and_expectation(case: str, tmp_path: Path) -> None:
    objects, field, text = BAD[case]
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump({"tables": ["table"], "robot": {"at": "table"}, "objects": objects}))
    with pytest.raises(WorldError) as err:
        World.from_yaml(f)
    msg = str(err.value)
    assert msg.startswith(f"{f}: {field}: "), msg
    assert text in msg and "\n" not in msg


def test_obstruction_across_tables_is_rejected() -> None:
    with pytest.raises(ValueError, match="different tables"):
        world([{"name": "pepper", "category": "shaker", "on": "table"},
               {"name": "milk", "category": "milk", "on": "side table"}], tables=("table", "side table"),
              obstructions=[{"blocker": "pepper", "target": "milk"}])


def test_yaml_syntax_error_names_the_line(tmp_path: Path) -> None:
    f = tmp_path / "broken.yaml"
    f.write_text("tables: [table\nrobot: {at: table}\n")
    with pytest.raises(WorldError, match=r"broken.yaml: line \d+: expected valid YAML"):
        World.from_yaml(f)


def test_a_locate_is_done_only_where_it_puts_the_object() -> None:
    """A held bread that stands on the toaster's top (just lifted out) is
    set down, but not on the plate: `bread locate white plate` is still to
    do (the executive once skipped it as already true and let go of the
    bread in the toaster)."""
    from core.language import Behaviour
    from core.progress import already_done

    w = world([{"name": "bread", "category": "bread", "hand": "left", "set_down": True, "near": ["toaster"]},
               {"name": "toaster", "category": "toaster", "on": "table"},
               {"name": "white plate", "category": "plate", "on": "table"}])
    assert already_done(w, Behaviour("bread", "locate", "toaster"))
    assert not already_done(w, Behaviour("bread", "locate", "white plate"))
    assert not already_done(w, Behaviour("bread", "locate", "table"))
    assert already_done(w, Behaviour("bread", "locate", "bread"))  # back at its place: wherever it stands
    on_table = world([{"name": "bread", "category": "bread", "hand": "left", "set_down": True, "near": ["table"]}])
    assert already_done(on_table, Behaviour("bread", "locate", "table"))
