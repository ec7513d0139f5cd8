"""The random-layout benchmark (bench/layouts.py): every family draws valid
scenarios, a layout is the same every time it is drawn, `--write` gives a
file `bt-exec run` takes, and a failed run's class comes from its events."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pytest

from bt_exec.api import ScenarioCheck, check_scenario
from bt_exec.scenario import Scenario, load_scenario
from core.language import parse_behaviour
from memory.rules import Intent

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from bench.layout_families import FAMILIES, Layout, Query, draw  # noqa: E402
from bench.layouts import CLASSES, classify, main  # noqa: E402


@pytest.mark.parametrize("family", list(FAMILIES))
def test_every_family_draws_valid_layouts(family: str) -> None:
    checked: list[ScenarioCheck] = []

    def check(scenario: Scenario) -> ScenarioCheck:
        checked.append(check_scenario(scenario))
        return checked[-1]

    layout = draw(family, 0, check=check)
    assert checked[-1].scenario == layout.scenario and checked[-1].out_of_reach == []
    assert layout.scenario.expect.end[-2:] == ["hands empty", "nothing on the floor"]
    assert layout.queries, "the layout says what it relies on the memory for"


def test_a_layout_is_the_same_every_time() -> None:
    calls: list[str] = []

    def no_check(scenario: Any) -> None:
        calls.append(scenario.name)

    for family in FAMILIES:
        first, again = draw(family, 7, check=no_check), draw(family, 7, check=no_check)
        assert first.scenario == again.scenario and first.queries == again.queries
        assert draw(family, 8, check=no_check).scenario != first.scenario
    assert len(calls) == 3 * len(FAMILIES)


def test_write_gives_a_scenario_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "toys_3.yaml"
    assert main(["--family", "toys", "--index", "3", "--write", str(path)]) == 0
    assert "bt-exec run" in capsys.readouterr().out
    scenario = load_scenario(path)
    assert scenario == draw("toys", 3).scenario  # the robot's check picks the same attempt each time
    assert check_scenario(path).out_of_reach == []
    assert path.read_text(encoding="utf-8").startswith("# python bench/layouts.py --family toys --index 3")


def _layout() -> Layout:
    return Layout("drinks", 0, draw("drinks", 0, check=lambda s: None).scenario,
                  (Query("command", "drinks", Intent(named=("coke",))),))


def _report(*failed: str, timed_out: bool = False) -> dict[str, Any]:
    return {"success": False, "timed_out": timed_out,
            "expectations": [{"expectation": f, "ok": False, "detail": "no"} for f in failed]}


def _plan(*behaviours: str) -> dict[str, Any]:
    return {"kind": "sequence", "source": "command", "text": "plan",
            "behaviours": [list(parse_behaviour(b)) for b in behaviours]}


COMMAND = {"kind": "command", "objects": ["red cup", "coke"]}
GOOD = _plan("coke grasp coke", "coke pour red cup", "coke locate coke", "coke release coke")


@pytest.mark.parametrize(("events", "report", "want"), [
    ([COMMAND, _plan("coke grasp coke")], _report("contains(red cup, coke)"), "memory"),
    ([COMMAND, {"kind": "sequence", "text": '"..": unknown word'}], _report("contains(red cup, coke)"), "memory"),
    ([COMMAND, GOOD], _report("finishes within 90 s", timed_out=True), "timeout"),
    ([COMMAND, GOOD, {"kind": "failed", "job": "repair", "text": "repair raised"}], _report("x"), "repair"),
    ([COMMAND, GOOD, {"kind": "verdict", "behaviour": ["coke", "grasp", "coke"], "executable": False,
                      "reason": {"kind": "no path", "message": "the right arm: no path"}},
      {"kind": "stopped", "behaviour": ["coke", "grasp", "coke"], "text": "no executable behaviour"}],
     _report("contains(red cup, coke)"), "motion"),
    ([COMMAND, GOOD, {"kind": "verdict", "behaviour": ["coke", "grasp", "coke"], "executable": False,
                      "reason": {"kind": "obstructed", "message": "behind the cup"}},
      {"kind": "stopped", "behaviour": ["coke", "grasp", "coke"], "text": "no executable behaviour"}],
     _report("contains(red cup, coke)"), "repair"),
    ([COMMAND, GOOD, {"kind": "failed", "behaviour": ["coke", "pour", "red cup"], "text": "slipped",
                      "reason": {"kind": "disturbed", "message": "'coke' is no longer in the left hand"}}],
     _report("contains(red cup, coke)"), "execution"),
])
def test_a_failed_run_gets_one_class(events: list[dict[str, Any]], report: dict[str, Any], want: str) -> None:
    cls, reason = classify(_layout(), report, events)
    assert cls == want and cls in CLASSES and reason


@pytest.mark.slow
def test_one_layout_runs_to_success() -> None:
    from bench.layouts import run_layout
    from memory.episodic import EpisodicMemory

    row = run_layout("toys", 0, EpisodicMemory.load())
    assert row["success"], row


def test_rest_completes_a_cut_run_with_its_rows(tmp_path: Path) -> None:
    """`--rest RESULTS` runs only what a budget-cut run lacks and writes the
    whole: here nothing is missing, so nothing runs and its rows stay."""
    import json

    row = {"family": "toys", "index": 0, "success": True, "failure_class": "", "reason": "", "wall_s": 1.0,
           "sim_s": 9.0}
    cut = tmp_path / "cut.json"
    cut.write_text(json.dumps({"runs": [row, {**row, "index": 1}, {**row, "family": "tidy"}]}), encoding="utf-8")
    out = tmp_path / "all.json"
    assert main(["--families", "toys", "--per-family", "1", "--rest", str(cut), "--out", str(out)]) == 0
    written = json.loads(out.read_text(encoding="utf-8"))
    assert written["runs"] == [row] and written["runs_asked"] == written["runs_done"] == 1
    assert written["families"] == {"toys": {"runs": 1, "success": 1, "failures": {}}}
    with pytest.raises(SystemExit):  # one of the two
        main(["--again", str(cut), "--rest", str(cut), "--out", str(out)])
