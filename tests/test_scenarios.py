"""Every scenario file runs headless and meets its expectations; bad
scenario files get one-line errors and exit code 2."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import pytest

from bt_exec.cli import main
from bt_exec.runner import ScenarioRunner
from bt_exec.scenario import ScenarioError, load_scenario
from memory.episodic import EpisodicMemory
from robot.feasibility import ArmFeasibility

SCENARIOS = sorted((Path(__file__).resolve().parents[1] / "scenarios").glob("*.yaml"))


@pytest.fixture(scope="module")
def memory() -> EpisodicMemory:
    return EpisodicMemory.load()


@pytest.mark.slow
@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_scenario(path: Path, memory: EpisodicMemory, tmp_path: Path) -> None:
    scenario = load_scenario(path)
    runner = ScenarioRunner(scenario, str(path), memory=memory, out=tmp_path)
    try:
        report = runner.run()
    finally:
        runner.close()
    failed = [f"{e['expectation']} ({e['detail']})" for e in report.expectations if not e["ok"]]
    assert report.success, f"{path.name}: " + "; ".join(failed)
    assert (tmp_path / "events.jsonl").exists() and (tmp_path / "report.json").exists()
    assert (tmp_path / "tree.dot").read_text().startswith("digraph")
    assert (tmp_path / "timeline.png").stat().st_size > 10_000 and "<svg" in (tmp_path / "tree.svg").read_text()


def _run_events(path: Path, memory: EpisodicMemory, out: Path) -> list[dict[str, Any]]:
    runner = ScenarioRunner(load_scenario(path), str(path), memory=memory, out=out)
    try:
        runner.run()
    finally:
        runner.close()
    rows = [json.loads(line) for line in (out / "events.jsonl").read_text(encoding="utf-8").splitlines()]
    for r in rows:
        r.pop("time_s", None)  # a repair's planning time, the one wall-clock field
    return rows


@pytest.mark.slow
def test_a_run_does_not_depend_on_how_fast_the_worker_is(memory: EpisodicMemory, tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    """A slower machine does the same run: with every geometric check 30 ms
    slower in wall time, the loop steps further before the worker gets to a
    check, and the check still reads the scene it was asked about (the
    paused grasp's outcome once followed the machine's speed)."""
    path = SCENARIOS[0].parent / "paused_grasp.yaml"
    plain = _run_events(path, memory, tmp_path / "plain")
    check_now = ArmFeasibility._check_now

    def slow(self: ArmFeasibility, *args: Any, **kwargs: Any) -> Any:
        time.sleep(0.03)
        return check_now(self, *args, **kwargs)

    monkeypatch.setattr(ArmFeasibility, "_check_now", slow)
    assert _run_events(path, memory, tmp_path / "slow") == plain


def test_there_are_the_three_experiments_and_twelve_more() -> None:
    names = {p.stem for p in SCENARIOS}
    assert {"experiment1", "experiment2", "experiment3"} <= names and len(names) >= 15


GOOD = """\
name: minimal
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: salt, category: shaker, on: table, position: [0.5, 0.0, 0.78]}
timeline:
  - {at: 0.5, command: salt please}
expect:
  end: [hands empty]
time_limit: 30
"""


@pytest.mark.parametrize("text, where, expected", [
    (GOOD.replace("robot: {at: table}", "robot: {at: table"), "line 5", "expected valid YAML"),
    (GOOD.replace("time_limit: 30", "time_limit: 30\nspeed: 2"), "speed", "unknown key"),
    (GOOD.replace("category: shaker", "category: spice"), "world.objects[0].category", "unknown category 'spice'"),
    (GOOD.replace("end: [hands empty]", "end: [watered(rose)]"), "expect.end[0]", "'rose' is not an object"),
    (GOOD.replace("{at: 0.5, command", "{at: 99, command"), "timeline[0].at", "after the time limit"),
    (GOOD.replace("end: [hands empty]", "end: [hands full]"), "expect.end[0]", "not an expectation"),
], ids=["yaml-syntax", "unknown-key", "unknown-category", "unknown-object", "event-after-limit", "bad-predicate"])
def test_bad_scenarios_are_one_line_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, where: str,
                                           expected: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    message = str(err.value)
    assert str(path) in message and where in message and expected in message and "\n" not in message
    assert main(["validate", str(path)]) == 2
    out = capsys.readouterr()
    assert out.err.count("\n") == 1 and expected in out.err


def test_errors_name_the_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(GOOD.replace("{at: 0.5, command", "{at: 99, command"))
    with pytest.raises(ScenarioError, match=r"bad\.yaml:8: timeline\[0\]\.at"):
        load_scenario(path)


def test_schema_and_validate_from_the_cli(capsys: pytest.CaptureFixture[str]) -> None:
    import json
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert {"world", "timeline", "expect", "time_limit"} <= set(schema["properties"])
    assert main(["validate", *map(str, SCENARIOS)]) == 0


def test_validate_builds_the_scene_and_names_what_the_arms_cannot_reach(capsys: pytest.CaptureFixture[str]) -> None:
    scenarios = SCENARIOS[0].parent
    assert main(["validate", str(scenarios / "unreachable.yaml"), str(scenarios / "toys.yaml")]) == 0
    out = capsys.readouterr().out.splitlines()
    warnings = [line for line in out if "warning:" in line]
    assert len(warnings) == 1 and "'soda' at (0.98, 0.00) on table is out of both arms' reach" in warnings[0], out
    assert "x 0.34-0.94 m ahead of its stand pose" in warnings[0], out
