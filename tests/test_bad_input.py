"""Bad input of every kind gets one line naming the file, the field and
what was expected, and exit code 2 (the CLI) or a project exception (the
Python API): never a traceback, a hang or a silent wrong result."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

from bt_exec.cli import EXIT_BAD_INPUT, main
from core.errors import BtExecError
from core.yamlio import parse_yaml
from tests.conftest import cli

ROOT = Path(__file__).resolve().parents[1]
OBSTRUCTION = ROOT / "scenarios" / "worlds" / "obstruction.yaml"
TOYS = ROOT / "scenarios" / "toys.yaml"


def one_line(code: int, err: list[str], *words: str) -> None:
    assert code == EXIT_BAD_INPUT, (code, err)
    assert len(err) == 1 and "Traceback" not in err[0], err
    assert len(err[0]) < 700, len(err[0])
    for w in words:
        assert w in err[0], (w, err[0])


def scenario_with(tmp_path: Path, edit: Callable[[dict[str, Any]], object], name: str = "bad.yaml") -> Path:
    data = parse_yaml(TOYS.read_text(encoding="utf-8"))  # YAML 1.2: the key `on` stays "on"
    edit(data)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def obj(data: dict[str, Any], i: int = 0) -> dict[str, Any]:
    return data["world"]["objects"][i]  # type: ignore[no-any-return]


def grasp(data: dict[str, Any]) -> str:
    name = obj(data)["name"]
    return f"{name} grasp {name}"


def fault(data: dict[str, Any], disturbance: dict[str, Any], **when: Any) -> None:
    data["timeline"].append({**when, "disturbance": disturbance})


# -- files that are not what they should be ---------------------------------------
RAW_FILES: dict[str, tuple[bytes, tuple[str, ...]]] = {
    "utf-16": ("name: x\n".encode("utf-16"), ("UTF-8",)),
    "binary": (bytes(range(256)), ("UTF-8",)),
    "latin-1": ("name: caf\xe9\n".encode("latin-1"), ("UTF-8",)),
    "empty": (b"", ("a mapping",)),
    "a list": (b"- a\n- b\n", ("a mapping",)),
    "a scalar": (b"42\n", ("a mapping",)),
    "bad yaml": (b"name: [unclosed\n", ("valid YAML",)),
    "tabs": (b"name:\n\t- x\n", ("valid YAML",)),
    "duplicate key": (b"name: a\nname: b\n", ("given twice", "line 2")),
    "alias bomb": (b"a: &a [1,1,1,1,1,1,1,1,1,1]\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a,*a]\n"
                   b"c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b,*b]\nd: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c,*c]\n"
                   b"e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d,*d]\nf: [*e,*e,*e,*e,*e,*e,*e,*e,*e,*e]\n", ("aliases",)),
    "deep nesting": (b"a: " + b"[" * 3000 + b"]" * 3000 + b"\n", ("",)),
    "a NUL byte": (b"name: a\nworld:\x00 x\n", ("NUL", "line 2")),
    "a lone surrogate escape": (b'name: "toys \\ud800"\n', ("surrogate",)),
    "too large": (b"name: a\n" + b"#" * 4_100_000 + b"\n", ("at most",)),
    "a number of 5,000 digits": (b"time_limit: " + b"9" * 5000 + b"\n", ("line 1", "reasonable size")),
}


@pytest.mark.parametrize("kind", sorted(RAW_FILES))
@pytest.mark.parametrize("command", ["validate", "run", "repair"])
def test_files_that_are_not_yaml_mappings(kind: str, command: str, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    raw, words = RAW_FILES[kind]
    path = tmp_path / "f.yaml"
    path.write_bytes(raw)
    argv = {"validate": ["validate", str(path)], "run": ["run", str(path)],
            "repair": ["repair", "--world", str(path), "--behaviour", "milk grasp milk"]}[command]
    code, err = cli(argv, capsys)
    one_line(code, err, str(path), *words)
    assert "--behaviour" not in err[0]  # the file's fault, not the behaviour's


@pytest.mark.parametrize("kind", ["fifo", "device", "folder"])
@pytest.mark.parametrize("command", ["validate", "run", "repair"])
def test_files_that_are_not_regular_files_are_refused_without_reading(kind: str, command: str, tmp_path: Path,
                                                                        capsys: pytest.CaptureFixture[str]) -> None:
    """A FIFO would block the read forever and a device never end: refused before opening."""
    import os

    if kind == "fifo":
        path = tmp_path / "f.yaml"
        os.mkfifo(path)
    else:
        path = Path("/dev/zero") if kind == "device" else tmp_path
    argv = {"validate": ["validate", str(path)], "run": ["run", str(path)],
            "repair": ["repair", "--world", str(path), "--behaviour", "milk grasp milk"]}[command]
    code, err = cli(argv, capsys)
    one_line(code, err, str(path), "expected a text file")


# -- scenario fields ------------------------------------------------------------------
SCENARIO_EDITS: dict[str, tuple[Callable[[dict[str, Any]], object], str]] = {
    "command of punctuation": (lambda d: d["timeline"][0].update(command="?!..."), "words"),
    "command empty": (lambda d: d["timeline"][0].update(command="   "), "words"),
    "command in another script": (lambda d: d["timeline"][0].update(command="Сделай мне кофе"), "Latin letters"),
    "command not text": (lambda d: d["timeline"][0].update(command=["a"]), "timeline[0].command"),
    "event at negative time": (lambda d: d["timeline"][0].update(at=-1), "timeline[0]"),
    "event at NaN": (lambda d: d["timeline"][0].update(at=math.nan), "timeline[0]"),
    "disturbance to NaN": (lambda d: d["timeline"].append({"at": 1, "disturbance": {"move": obj(d)["name"],
                                                                                     "to": [math.nan, 0]}}), "finite"),
    "disturbance far away": (lambda d: d["timeline"].append({"at": 1, "disturbance": {"move": obj(d)["name"],
                                                                                       "to": [1e12, 0]}}), "finite"),
    "disturbance of nothing": (lambda d: d["timeline"].append({"at": 1, "disturbance": {"remove": "ghost"}}), "ghost"),
    "fault at and after": (lambda d: fault(d, {"remove": obj(d)["name"]}, at=1, after={"started": grasp(d)}),
                           "exactly one of at"),
    "fault neither at nor after": (lambda d: fault(d, {"remove": obj(d)["name"]}), "exactly one of at"),
    "delay with at": (lambda d: fault(d, {"remove": obj(d)["name"]}, at=1, delay=2), "delay"),
    "negative delay": (lambda d: fault(d, {"remove": obj(d)["name"]}, after={"started": grasp(d)}, delay=-1),
                       "delay"),
    "endless delay": (lambda d: fault(d, {"remove": obj(d)["name"]}, after={"started": grasp(d)}, delay=1e9),
                      "delay"),
    "after a verb that is none": (lambda d: fault(d, {"remove": obj(d)["name"]},
                                                  after={"started": "toy box a fly toy box a"}), "started"),
    "after started and finished": (lambda d: fault(d, {"remove": obj(d)["name"]},
                                                   after={"started": grasp(d), "finished": grasp(d)}),
                                   "exactly one of started"),
    "after a ghost's behaviour": (lambda d: fault(d, {"remove": obj(d)["name"]}, after={"started": "ghost grasp ghost"}),
                                  "ghost"),
    "two fault kinds": (lambda d: fault(d, {"move": obj(d)["name"], "remove": obj(d)["name"]}, at=1),
                        "exactly one of move"),
    "move with no target": (lambda d: fault(d, {"move": obj(d)["name"]}, at=1), "exactly one of to"),
    "move to and onto": (lambda d: fault(d, {"move": obj(d)["name"], "to": [0.5, 0], "onto": "table"}, at=1),
                         "exactly one of to"),
    "move onto itself": (lambda d: fault(d, {"move": obj(d)["name"], "onto": obj(d)["name"]}, at=1), "onto"),
    "move onto a ghost": (lambda d: fault(d, {"move": obj(d)["name"], "onto": "ghost"}, at=1), "ghost"),
    "move to a ghost table": (lambda d: fault(d, {"move": obj(d)["name"], "to": [0.5, 0], "table": "attic"}, at=1),
                              "attic"),
    "move onto with a table": (lambda d: fault(d, {"move": obj(d)["name"], "onto": "toy box a", "table": "table"},
                                               at=1), "table"),
    "drop with a spot": (lambda d: fault(d, {"drop": obj(d)["name"], "to": [0.5, 0]}, at=1), "not with drop"),
    "remove onto the floor": (lambda d: fault(d, {"remove": obj(d)["name"], "floor": True}, at=1), "floor"),
    "add with no category": (lambda d: fault(d, {"add": "yellow arc toy"}, at=1), "category"),
    "add of an unknown category": (lambda d: fault(d, {"add": "yellow arc toy", "category": "spaceship"}, at=1),
                                   "spaceship"),
    "add of a name already there": (lambda d: fault(d, {"add": obj(d)["name"], "category": "toy"}, at=1), "already"),
    "add in upper case": (lambda d: fault(d, {"add": "Yellow Arc Toy", "category": "toy"}, at=1), "lower case"),
    "move off the table": (lambda d: fault(d, {"move": obj(d)["name"], "to": [0.2, 0.0]}, at=1), "off table"),
    "move onto a toy": (lambda d: fault(d, {"move": obj(d)["name"], "onto": obj(d, 1)["name"]}, at=1), "cannot hold"),
    "add off the table": (lambda d: fault(d, {"add": "yellow arc toy", "category": "toy", "to": [0.7, 0.9]}, at=1),
                          "off table"),
    "obstructions in a scenario": (lambda d: d["world"].update(obstructions=[{"blocker": obj(d)["name"],
                                                                              "target": obj(d, 1)["name"]}]),
                                   "obstructions"),
    "reachable_by in a scenario": (lambda d: obj(d).update(reachable_by=[]), "reachable_by"),
    "position NaN": (lambda d: obj(d).update(position=[math.nan, 0, 0.8]), "position"),
    "position infinite": (lambda d: obj(d).update(position=[math.inf, 0, 0.8]), "position"),
    "position 1e12": (lambda d: obj(d).update(position=[1e12, 0, 0.8]), "position"),
    "position of two numbers": (lambda d: obj(d).update(position=[0.5, 0]), "position"),
    "position with a bool": (lambda d: obj(d).update(position=[0.5, 0.2, True]), "position[2]: expected a number"),
    "contains a ghost": (lambda d: obj(d).update(contains=["ghost"]), "contains"),
    "upper-case name": (lambda d: obj(d).update(name="Red Arc Toy"), "lower-case"),
    "double spaces in a name": (lambda d: obj(d).update(name="red  arc toy"), "lower-case"),
    "upper-case table": (lambda d: d["world"].update(tables=["Table"], robot={"at": "Table"}), "lower-case"),
    "unknown category": (lambda d: obj(d).update(category="spaceship"), "category"),
    "wrong category for a name": (lambda d: obj(d).update(category="bowl"), "category"),
    "object nowhere": (lambda d: obj(d).pop("on"), "nowhere"),
    "object in two places": (lambda d: obj(d).update(hand="left"), "two places"),
    "on a ghost": (lambda d: obj(d).update(on="ghost"), "ghost"),
    "robot at a ghost table": (lambda d: d["world"].update(robot={"at": "attic"}), "robot.at"),
    "no tables": (lambda d: d["world"].update(tables=[]), "tables"),
    "unknown top-level key": (lambda d: d.update(colour="red"), "colour"),
    "unknown object key": (lambda d: obj(d).update(weight=3), "weight"),
    "time limit zero": (lambda d: d.update(time_limit=0), "time_limit"),
    "time limit text": (lambda d: d.update(time_limit="long"), "time_limit"),
    "expectation unknown": (lambda d: d["expect"].update(end=["levitating(red arc toy)"]), "expect"),
    "expectation of a ghost": (lambda d: d["expect"].update(end=["in(ghost, toy box a)"]), "ghost"),
    "hand holds two": (lambda d: [obj(d, i).update(hand="left", on=None) for i in (0, 1)], "hand"),
    "name listed twice": (lambda d: obj(d, 1).update(name=obj(d)["name"]), "twice"),
    # numbers: a bool is no number, infinity no time, and a seed is 32-bit and not negative
    "seed negative": (lambda d: d.update(seed=-1), "seed"),
    "seed past 32 bits": (lambda d: d.update(seed=2**40), "seed"),
    "seed true": (lambda d: d.update(seed=True), "seed"),
    "event at true": (lambda d: d["timeline"][0].update(at=True), "a number"),
    "delay true": (lambda d: fault(d, {"remove": obj(d)["name"]}, after={"started": grasp(d)}, delay=True), "a number"),
    "time limit true": (lambda d: d.update(time_limit=True), "time_limit"),
    "time limit infinite": (lambda d: d.update(time_limit=math.inf), "time_limit"),
    "time limit 1e300": (lambda d: d.update(time_limit=1e300), "time_limit"),
    "quiet period infinite": (lambda d: d.update(quiet_period=math.inf), "quiet_period"),
    "quiet period past the time limit": (lambda d: d.update(quiet_period=1e4), "quiet_period"),
    "move to a bool spot": (lambda d: fault(d, {"move": obj(d)["name"], "to": [True, 0]}, at=1), "a number"),
    "name empty": (lambda d: d.update(name=""), "name"),
    "name blank": (lambda d: d.update(name="   "), "name"),
    # where an object is and what state it is in: only what its category can be
    "far above the table": (lambda d: obj(d).update(position=[0.45, 0.45, 50.0]), "height"),
    "below the floor": (lambda d: obj(d).update(position=[0.45, 0.45, -1.0]), "height"),
    "in a toy": (lambda d: obj(d, 3).update(on=None, **{"in": obj(d, 1)["name"]}), "holds nothing"),
    "contains itself": (lambda d: obj(d, 3).update(contains=[obj(d, 3)["name"]]), "contains[0]"),
    "contains the table": (lambda d: obj(d, 3).update(contains=["table"]), "contains[0]"),
    "contents in a toy": (lambda d: obj(d).update(contains=[obj(d, 1)["name"]]), "holds nothing"),
    "a watered toy": (lambda d: obj(d).update(watered=True), "watered"),
    "a running toy box": (lambda d: obj(d, 3).update(running=True), "running"),
    "a toasted toy": (lambda d: obj(d).update(toasted=True), "toasted"),
    # names a behaviour, an expectation or a reader cannot tell apart or write
    "name with a zero-width space": (lambda d: obj(d).update(name="blue square\u200b toy"), "U+200B"),
    "name with a right-to-left mark": (lambda d: obj(d).update(name="\u202eblue square toy"), "U+202E"),
    "name with a no-break space": (lambda d: obj(d).update(name="blue\xa0square toy"), "\\xa0"),
    "name with a newline": (lambda d: obj(d).update(name="blue\nsquare toy"), "lower-case"),
    "name of mixed scripts": (lambda d: obj(d).update(name="blue squ\u0430re toy"), "one script"),
    "name with a comma": (lambda d: obj(d).update(name="blue, square toy"), "commas"),
    "name with brackets": (lambda d: obj(d).update(name="blue (square) toy"), "brackets"),
    "name holding a verb": (lambda d: obj(d).update(name="pour toy"), "verb"),
    "name that is a verb": (lambda d: obj(d).update(name="grasp"), "verb"),
    "name reserved for the button": (lambda d: obj(d).update(name="button"), "button"),
    # numbers are numbers and flags are true or false (pydantic would read "120", "yes", "off" and 0)
    "a time limit as text": (lambda d: d.update(time_limit=" 120 "), "the text"),
    "a coordinate as text": (lambda d: obj(d).update(position=["0.45", 0.45, 0.75]), "the text"),
    "a run flag as text": (lambda d: d["expect"].setdefault("run", {}).update(paused="off"), "true or false"),
    "a run flag as a number": (lambda d: d["expect"].setdefault("run", {}).update(repaired=0), "true or false"),
    "name of 200 characters": (lambda d: obj(d).update(name="toy " + "x" * 196), "at most 100"),
    "name with a semicolon": (lambda d: obj(d).update(name="blue; square toy"), "semicolons"),
    "a table with no name": (lambda d: d["world"]["tables"].append(""), "empty"),
    "a table named by a verb": (lambda d: d["world"]["tables"].append("grasp"), "verb"),
    "a table named robot": (lambda d: d["world"]["tables"].append("robot"), "robot"),
    # the simulated user acts with one hand, on what is there: else the robot waited for it until the time limit
    "user throws before a grasp": (lambda d: d["timeline"].append(
        {"at": 1, "user": [f"{obj(d)['name']} throw toy box a"]}), "needs"),
    "user takes up a second object": (lambda d: d["timeline"].append(
        {"at": 1, "user": [grasp(d), f"{obj(d, 1)['name']} grasp {obj(d, 1)['name']}"]}), "one hand"),
    "user grasps in two events": (lambda d: d["timeline"].extend(
        [{"at": 1, "user": [grasp(d)]}, {"at": 2, "user": [f"{obj(d, 1)['name']} grasp {obj(d, 1)['name']}"]}]),
                                  "one hand"),
    "user ends holding what it took up": (lambda d: d["timeline"].append({"at": 1, "user": [grasp(d)]}),
                                          "ends holding"),
    "user pushes a button": (lambda d: d["timeline"].append({"at": 1, "user": ["button push button"]}),
                             "cannot 'push'"),
    "user acts on what was taken away": (lambda d: [fault(d, {"remove": obj(d)["name"]}, at=1),
                                                    d["timeline"].append({"at": 2, "user": [grasp(d)]})], "takes away"),
    # behaviours and expectations of kinds their verb or predicate does not take
    "user grasps a table": (lambda d: d["timeline"].append({"at": 1, "user": ["table grasp table"]}), "grasp"),
    "user throws into a toy": (lambda d: d["timeline"].append(
        {"at": 1, "user": [grasp(d), f"{obj(d)['name']} throw {obj(d, 1)['name']}"]}), "throw"),
    "after a throw into a toy": (lambda d: fault(d, {"remove": obj(d, 2)["name"]},
                                                 after={"started": f"{obj(d)['name']} throw {obj(d, 1)['name']}"}),
                                 "after.started"),
    "order of a pour from a toy": (lambda d: d["expect"]["run"].update(order=[f"{obj(d)['name']} pour toy box a"]),
                                   "order[0]"),
    "absent and in order": (lambda d: d["expect"]["run"].update(absent=[d["expect"]["run"]["order"][0]]), "absent"),
    "expect in itself": (lambda d: d["expect"].update(end=[f"in({obj(d)['name']}, {obj(d)['name']})"]), "itself"),
    "expect in a toy": (lambda d: d["expect"].update(end=[f"in({obj(d)['name']}, {obj(d, 1)['name']})"]), "no receptacle"),
    "expect a watered box": (lambda d: d["expect"].update(end=["watered(toy box a)"]), "plant"),
    "expect a toasted toy": (lambda d: d["expect"].update(end=[f"toasted({obj(d)['name']})"]), "bread"),
    "expect the robot at a toy": (lambda d: d["expect"].update(end=[f"robot at({obj(d)['name']})"]), "table"),
    "expect one toy in two boxes": (lambda d: d["expect"]["end"].append(f"in({obj(d, 1)['name']}, toy box b)"),
                                    "also expected at"),
    # expectations no end state meets at once: the run would fail whatever the robot did
    "expect it and not it": (lambda d: d["expect"].update(end=[f"held({obj(d)['name']})",
                                                               f"not held({obj(d)['name']})"]), "contradicts"),
    "expect held with the hands empty": (lambda d: d["expect"].update(end=["hands empty", f"held({obj(d)['name']})"]),
                                         "cannot hold with"),
    "expect held and in a box": (lambda d: d["expect"].update(end=[f"in({obj(d)['name']}, toy box a)",
                                                                   f"held({obj(d)['name']})"]), "cannot hold with"),
    "expect three held": (lambda d: d["expect"].update(end=[f"held({obj(d, i)['name']})" for i in range(3)]),
                          "two hands"),
    "expect the robot at two tables": (lambda d: [d["world"]["tables"].append("side table"), d["expect"].update(
        end=["robot at(table)", "robot at(side table)"])], "cannot hold with"),
    # the timeline's faults act on what is there at that moment
    "add twice": (lambda d: [fault(d, {"add": "yellow arc toy", "category": "toy"}, at=t) for t in (1, 2)],
                  "already there"),
    "remove before the add": (lambda d: [fault(d, {"add": "yellow arc toy", "category": "toy"}, at=5),
                                         fault(d, {"remove": "yellow arc toy"}, at=1)], "not there at 1"),
    "move after the remove": (lambda d: [fault(d, {"remove": obj(d)["name"]}, at=1),
                                         fault(d, {"move": obj(d)["name"], "onto": "table"}, at=2)], "not there at 2"),
    "add the button": (lambda d: fault(d, {"add": "button", "category": "toy"}, at=1), "button"),
    "add a bowl as a toy": (lambda d: fault(d, {"add": "bowl", "category": "toy"}, at=1), "catalogue"),
    "add a name holding a verb": (lambda d: fault(d, {"add": "throw toy", "category": "toy"}, at=1), "verb"),
}


@pytest.mark.parametrize("kind", sorted(SCENARIO_EDITS))
def test_bad_scenario_fields(kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    edit, word = SCENARIO_EDITS[kind]
    path = scenario_with(tmp_path, edit)
    for argv in (["validate", str(path)], ["run", str(path), "--quiet"]):
        code, err = cli(argv, capsys)
        one_line(code, err, str(path), word)


@pytest.mark.parametrize("hands, word", [([], "hands"), (["left", "left"], "hands")])
def test_an_obstruction_blocks_some_hand_each_once(hands: list[str], word: str, tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    data = parse_yaml(OBSTRUCTION.read_text(encoding="utf-8"))
    data["obstructions"][0]["hands"] = hands
    path = tmp_path / "w.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    code, err = cli(["repair", "--world", str(path)], capsys)
    one_line(code, err, str(path), word)


@pytest.mark.parametrize("report, word", [
    ({}, "empty object"),
    ({"scenario": "x", "success": "yes", "expectations": []}, "success"),
    ({"scenario": "x", "success": True, "expectations": "none"}, "expectations"),
    ({"scenario": "x", "success": True, "expectations": [{"expectation": "hands empty"}]}, "expectations[0]"),
    ({"scenario": "x", "success": True, "time_share": {"physics": "half"}}, "time_share"),
    ({"success": True}, "scenario and success"),
    ({"scenario": "x", "success": True, "sim_time_s": float("nan")}, "sim_time_s"),
    ({"scenario": "x", "success": True, "wall_time_s": -3.0}, "wall_time_s"),
    ({"scenario": "x", "success": True, "sim_time_s": float("inf")}, "sim_time_s"),
    ({"scenario": "x", "success": True, "time_share": {"physics": 7.5}}, "time_share"),
])
def test_a_damaged_run_report_is_refused_not_drawn(report: dict[str, Any], word: str, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    """A page drawn from a damaged report.json would show a verdict the run never had."""
    import json

    (tmp_path / "events.jsonl").write_text(json.dumps({"t": 0.0, "kind": "gaze", "text": "ahead"}) + "\n",
                                           encoding="utf-8")
    (tmp_path / "report.json").write_text(json.dumps(report), encoding="utf-8")
    code, err = cli(["report", str(tmp_path)], capsys)
    one_line(code, err, "report.json", word)
    assert not (tmp_path / "report.html").exists()


@pytest.mark.parametrize("runs, word", [
    ("none", "runs"), (["a run"], "runs[0]"), ([{"scenario": "x", "success": True, "wall_s": float("nan")}], "runs[0].wall_s"),
    ([{"scenario": "x", "success": True, "sim_time_s": 3.0}, {"scenario": "x", "sim_time_s": -1}], "runs[1].sim_time_s"),
])
def test_a_damaged_batch_summary_is_refused_not_drawn(runs: object, word: str, tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    import json

    (tmp_path / "summary.json").write_text(json.dumps({"runs": runs}), encoding="utf-8")
    code, err = cli(["report", str(tmp_path)], capsys)
    one_line(code, err, "summary.json", word)
    assert not (tmp_path / "report.html").exists()


def test_validate_checks_every_file_given(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = scenario_with(tmp_path, lambda d: obj(d).update(category="spaceship"))
    code = main(["validate", str(TOYS), str(bad), str(ROOT / "scenarios" / "watering.yaml")])
    out = capsys.readouterr()
    assert code == EXIT_BAD_INPUT
    assert out.out.count(": ok (") == 2 and "watering.yaml: ok" in out.out
    assert len(out.err.strip().splitlines()) == 1 and str(bad) in out.err


# -- command-line arguments ---------------------------------------------------------------
@pytest.mark.parametrize("argv, word", [
    (["run", str(TOYS), "--seed", "-1"], "--seed"),
    (["run", str(TOYS), "--seed", "x"], "--seed"),
    (["run", str(TOYS), "--seed", str(2**32)], "--seed"),
    (["run", str(TOYS), "--engine", "magic"], "--engine"),
    (["run", str(TOYS), "--snapshots"], "--out"),
    (["run", str(ROOT / "no-such.yaml")], "cannot read"),
    (["repair", "--world", str(OBSTRUCTION), "--behaviour", "table grasp table"], "'table' is not an object"),
    (["repair", "--world", str(OBSTRUCTION), "--behaviour", "milk carton pour table"], "not a table"),
    (["repair", "--world", str(OBSTRUCTION), "--behaviour", "bowl go bowl"], "table to drive to"),
    (["repair", "--world", str(OBSTRUCTION), "--behaviour", "bowl push bowl"], "appliance"),
    (["repair", "--world", str(OBSTRUCTION), "--behaviour", "ghost grasp ghost"], "ghost"),
    (["repair", "--world", str(OBSTRUCTION), "--behaviour", "milk carton"], "no verb"),
    (["repair", "--world", str(OBSTRUCTION), "--behaviour", "milk carton grasp bowl"], "one object"),
    (["repair", "--world", str(OBSTRUCTION), "--timeout", "0"], "--timeout"),
    (["repair", "--world", str(OBSTRUCTION), "--timeout", "-1"], "--timeout"),
    (["repair", "--world", str(OBSTRUCTION), "--timeout", "nan"], "--timeout"),
    (["repair", "--world", str(OBSTRUCTION), "--timeout", "1e9"], "--timeout"),
    (["repair", "--world", str(OBSTRUCTION), "--engine", "magic"], "--engine"),
    (["memory", "train", "--epochs", "-1"], "--epochs"),
    (["memory", "train", "--epochs", "0"], "--epochs"),
    (["memory", "train", "--hall-epochs", "-2"], "--hall-epochs"),
    (["memory", "train", "--batch", "0"], "--batch"),
    (["memory", "train", "--lr", "0"], "--lr"),
    (["memory", "train", "--lr", "nan"], "--lr"),
    (["memory", "train", "--seed", "-3"], "--seed"),
    (["memory", "train", "--limit", "0"], "--limit"),
    (["memory", "generate", "--size", "-5"], "--size"),
    (["memory", "generate", "--held-out-size", "0"], "--held-out-size"),
    (["memory", "eval", "--limit", "0"], "--limit"),
    (["-v", "memory", "eval", "--limit", "0"], "--limit"),  # the options before any command, then handed on
    (["-q", "memory", "generate", "--size", "-5"], "--size"),
    (["memory", "ask", "water", "--objects", "pot", "--checkpoint", str(ROOT / "missing.pt")], "no such checkpoint"),
    (["memory", "ask", "--objects", "pot"], "expected a command"),
    (["no-such-command"], "invalid choice"),
    (["run", str(TOYS), "--out", ""], "empty name"),
    (["run", str(TOYS), "--video", " "], "empty name"),
    (["dot", "--out", ""], "empty name"),
    (["repair", "--world", str(OBSTRUCTION), "--dump-pddl", ""], "empty name"),
    (["batch", str(TOYS), "--out", ""], "empty name"),
    (["repair", "--world", str(OBSTRUCTION), "--behaviour", "bowl wait bowl"], "wait"),
    (["repair", "--world", str(OBSTRUCTION), "--behaviour", "pepper throw bowl"], "throw"),
    (["repair", "--world", str(OBSTRUCTION), "--behaviour", "button grasp button"], "button"),
])
def test_bad_arguments(argv: list[str], word: str, capsys: pytest.CaptureFixture[str]) -> None:
    code, err = cli(argv, capsys)
    one_line(code, err, word)


def test_outputs_are_checked_before_the_work(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a_file = tmp_path / "a-file"
    a_file.write_text("x", encoding="utf-8")
    under_a_file = a_file / "sub"
    for argv, word in [
        (["run", str(TOYS), "--out", str(a_file)], "existing file"),
        (["run", str(TOYS), "--out", str(under_a_file)], "--out"),
        (["repair", "--world", str(OBSTRUCTION), "--dump-pddl", str(a_file)], "existing file"),
        (["dot", "--out", str(tmp_path)], "existing folder"),
        (["dot", "--out", str(under_a_file / "tree.dot")], "--out"),
        (["memory", "generate", "--out", str(a_file), "--size", "100"], "existing file"),
        (["memory", "eval", "--data", str(tmp_path / "no-data"), "--out", str(tmp_path / "e")], "memory generate"),
        (["memory", "eval", "--out", str(a_file)], "existing file"),
    ]:
        code, err = cli(argv, capsys)
        one_line(code, err, word)
    assert a_file.read_text(encoding="utf-8") == "x"
    assert not (tmp_path / "e" / "eval.json").exists()


def test_training_and_evaluation_never_write_inside_the_package_unless_asked() -> None:
    from memory.evaluate import DEFAULT_OUT, RESULTS
    from memory.train import DEFAULT_OUT as TRAIN_OUT
    from memory.train import TrainConfig

    package = ROOT / "memory"
    assert package not in Path(DEFAULT_OUT).resolve().parents and Path(DEFAULT_OUT).resolve() != RESULTS
    assert package not in Path(TRAIN_OUT).resolve().parents
    assert TrainConfig(data=Path("data")).out == TRAIN_OUT


def test_a_checkpoint_without_its_weights_or_vocabulary(tmp_path: Path) -> None:
    import torch

    from memory import EpisodicMemory
    from memory.checkpoint import FORMAT

    good = torch.load(ROOT / "memory" / "checkpoints" / "episodic.pt", map_location="cpu", weights_only=True)
    for key in ("state", "vocab", "config"):
        path = tmp_path / f"no-{key}.pt"
        torch.save({k: v for k, v in good.items() if k != key}, path)
        with pytest.raises(BtExecError, match=key):
            EpisodicMemory.load(path)
    path = tmp_path / "wrong-vocab.pt"
    torch.save({**good, "vocab": "not a list", "format": FORMAT}, path)
    with pytest.raises(BtExecError, match="vocab"):
        EpisodicMemory.load(path)


# -- the Python API -----------------------------------------------------------------------------
def _api_cases() -> dict[str, Callable[[], object]]:
    import bt_exec
    from bt_exec.scheduler import TaskScheduler
    from core.world import World
    from planning.internal_sim import InternalSimulator
    from planning.repair import RepairPlanner

    world = World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
        {"name": "milk", "category": "milk", "on": "table"}]})
    sim, planner = InternalSimulator(), RepairPlanner()
    return {
        "run_scenario of a number": lambda: bt_exec.run_scenario(42),  # type: ignore[arg-type]
        "run_scenario seed -1": lambda: bt_exec.run_scenario(TOYS, seed=-1),
        "run_scenario seed float": lambda: bt_exec.run_scenario(TOYS, seed=1.5),  # type: ignore[arg-type]
        "run_scenario engine": lambda: bt_exec.run_scenario(TOYS, engine="magic"),
        "run_scenario out a file": lambda: bt_exec.run_scenario(TOYS, out=TOYS),
        "load_scenario missing": lambda: bt_exec.load_scenario(ROOT / "missing.yaml"),
        "World.from_dict list": lambda: World.from_dict([1, 2]),
        "World.from_dict NaN": lambda: World.from_dict({"tables": ["table"], "robot": {"at": "table"}, "objects": [
            {"name": "milk", "category": "milk", "on": "table", "position": [math.nan, 0, 0]}]}),
        "check a dict world": lambda: sim.check({"tables": []}, ("milk", "grasp", "milk")),  # type: ignore[arg-type]
        "check a string behaviour": lambda: sim.check(world, "milk grasp milk"),  # type: ignore[arg-type]
        "check a 2-tuple": lambda: sim.check(world, ("milk", "grasp")),  # type: ignore[arg-type]
        "check a float in a triple": lambda: sim.check(world, ("milk", "grasp", 1.0)),  # type: ignore[arg-type]
        "check prefer a foot": lambda: sim.check(world, ("milk", "grasp", "milk"), "foot"),  # type: ignore[arg-type]
        "check an unknown verb": lambda: sim.check(world, ("milk", "fly", "milk")),
        "repair a dict world": lambda: planner.repair({}, ("milk", "grasp", "milk")),  # type: ignore[arg-type]
        "internal simulator of a string domain": lambda: InternalSimulator(domain="x"),  # type: ignore[arg-type]
        "internal simulator of a number geometry": lambda: InternalSimulator(geometry=5),  # type: ignore[arg-type]
        "repair timeout text": lambda: RepairPlanner(timeout="2"),  # type: ignore[arg-type]
        "repair timeout zero": lambda: RepairPlanner(timeout=0),
        "repair engine": lambda: RepairPlanner("magic"),
        "scheduler receives a string": lambda: TaskScheduler().receive("milk grasp milk"),  # type: ignore[arg-type]
        "scheduler receives a float": lambda: TaskScheduler().receive([("milk", "grasp", 1.0)]),  # type: ignore[list-item]
        "scheduler receives a number": lambda: TaskScheduler().receive(3),  # type: ignore[arg-type]
    }


def _memory_cases() -> dict[str, Callable[[Any], object]]:
    return {
        "objects as one string": lambda m: m.from_command("water the pot", "yellow pot"),
        "objects of numbers": lambda m: m.from_command("water the pot", [1, 2]),
        "objects None": lambda m: m.from_command("water the pot", None),
        "command a number": lambda m: m.from_command(5, ["yellow pot"]),
        "command empty": lambda m: m.from_command("   ", ["yellow pot"]),
        "objects empty": lambda m: m.from_command("water", []),
        "pairs a string": lambda m: m.from_commands("water"),
        "pairs of one": lambda m: m.from_commands([("water",)]),
        "pairs a number": lambda m: m.from_commands(5),
        "user behaviours a string": lambda m: m.from_user_behaviors("cereal box grasp cereal box", ["cereal box"]),
        "user triple with a float": lambda m: m.from_user_behaviors([("cereal box", "grasp", 1.0)], ["cereal box"]),
        "user 2-tuple": lambda m: m.from_user_behaviors([("cereal box", "grasp")], ["cereal box"]),
        "user none": lambda m: m.from_user_behaviors([], ["cereal box"]),
        "user names a ghost": lambda m: m.from_user_behaviors([("ghost", "grasp", "ghost")], ["cereal box"]),
    }


@pytest.mark.parametrize("kind", sorted(_api_cases()))
def test_the_python_api_raises_project_errors(kind: str) -> None:
    with pytest.raises(BtExecError) as err:
        _api_cases()[kind]()
    assert "\n" not in str(err.value) and str(err.value)


@pytest.fixture(scope="module")
def mem() -> Any:
    from memory import EpisodicMemory

    return EpisodicMemory.load()


@pytest.mark.parametrize("kind", sorted(_memory_cases()))
def test_the_memory_api_raises_project_errors(kind: str, mem: Any) -> None:
    with pytest.raises(BtExecError) as err:
        _memory_cases()[kind](mem)
    assert "\n" not in str(err.value) and str(err.value)


def test_long_bad_values_give_short_messages(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = scenario_with(tmp_path, lambda d: obj(d).update(category="x" * 100_000))
    code, err = cli(["validate", str(path)], capsys)
    one_line(code, err, "category")
