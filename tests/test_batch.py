"""`bt-exec batch`: the plan of runs, bad input before anything runs, and
(slow) real batches on Ray: the local default, a head node started here on
127.0.0.1 with `ray start --head`, a worker that dies, `--resume`, and the
batch's report page."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from bt_exec import batch
from bt_exec.cli import main
from core.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
SHORT = ROOT / "scenarios" / "unreachable.yaml"  # 4 s of sim time
OTHER = ROOT / "scenarios" / "missing_object.yaml"
RAY = shutil.which("ray", path=str(Path(sys.executable).parent)) or shutil.which("ray")


@pytest.mark.parametrize(("text", "seeds"), [("0-3", [0, 1, 2, 3]), ("1,4,7", [1, 4, 7]), ("5", [5]),
                                             ("0-1, 10", [0, 1, 10]), ("2,2", [2])])
def test_seeds_are_ranges_and_lists(text: str, seeds: list[int]) -> None:
    assert batch.parse_seeds(text) == seeds


@pytest.mark.parametrize("text", ["", "a", "-1", "3-1", "0-99999999999", "1;2", "0-200000"])
def test_bad_seeds_are_one_line_errors(text: str) -> None:
    with pytest.raises(InputError, match="--seeds"):
        batch.parse_seeds(text)


def test_the_plan_is_every_scenario_by_seed_by_layout_each_in_its_own_folder() -> None:
    runs = batch.plan([SHORT, OTHER, SHORT], [0, 1], 2)
    assert len(runs) == 12 and len({r.run_dir for r in runs}) == 12
    assert runs[0].run_dir == "runs/unreachable/seed0-layout0" and runs[-1].run_dir == "runs/unreachable-2/seed1-layout1"
    assert batch.plan([SHORT])[0].run_dir == "runs/unreachable/own-seed-as-written"
    with pytest.raises(InputError, match="--layouts"):
        batch.plan([SHORT], None, -1)


def test_bad_scenarios_are_one_line_each_and_exit_2_before_anything_runs(tmp_path: Path,
                                                                         capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nworld: {}\n", encoding="utf-8")
    out = tmp_path / "out"
    assert main(["batch", str(tmp_path / "missing.yaml"), str(SHORT), str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "missing.yaml" in err[0] and "bad.yaml" in err[1]
    assert not out.exists()


def test_an_unreachable_address_is_one_line_naming_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    assert main(["batch", str(SHORT), "--address", f"127.0.0.1:{port}", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"127.0.0.1:{port}" in err[0] and "--address" in err[0]
    assert main(["batch", str(SHORT), "--address", "nowhere", "--out", str(tmp_path)]) == 2


def test_failure_classes_name_why_a_run_failed() -> None:
    lost = {"success": False, "expectations": [{"ok": False, "check": "nothing lost", "expectation": "hands"}]}
    assert batch.failure_class(lost, stopped=True) == "lost"
    assert batch.failure_class({"success": False, "timed_out": True, "expectations": [{"ok": False}]}, False) \
        == "timed out"
    assert batch.failure_class({"success": False, "expectations": [{"ok": False}]}, True).startswith("stopped")
    assert batch.failure_class({"success": True}, False) is None


def test_layouts_move_every_object_by_at_most_the_radius_and_repeat() -> None:
    import math

    from bt_exec.layouts import layout
    from bt_exec.scenario import load_scenario

    scenario = load_scenario(ROOT / "scenarios" / "experiment2.yaml")
    seen = []
    for i in range(3):
        moved = layout(scenario, i, check=lambda s: None)
        assert moved == layout(scenario, i, check=lambda s: None)  # the same layout every time
        shifts = [math.dist(a.position[:2], b.position[:2]) for a, b in zip(
            scenario.world.objects, moved.world.objects, strict=True) if a.position and b.position]
        assert all(d <= 0.03 + 1e-9 for d in shifts) and any(d > 0.001 for d in shifts)
        seen.append(moved)
    assert seen[0] != seen[1] != seen[2]


def test_a_layout_the_scene_refuses_is_drawn_again_then_bad_input() -> None:
    from bt_exec.layouts import layout
    from bt_exec.scenario import load_scenario

    scenario = load_scenario(SHORT)
    calls: list[int] = []

    def refuse_first(s: object) -> None:
        calls.append(1)
        if len(calls) == 1:
            raise InputError("scene", "objects", "overlap")

    layout(scenario, 0, check=refuse_first)
    assert len(calls) == 2

    def refuse(s: object) -> None:
        raise InputError("scene", "objects", "overlap")

    with pytest.raises(InputError, match="no layout 0 within"):
        layout(scenario, 0, check=refuse)


def _events(path: Path) -> list[dict[str, Any]]:
    """A run's events without the one wall-clock field (a repair's planning time)."""
    rows = [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]
    for r in rows:
        r.pop("time_s", None)
    return rows


@pytest.mark.slow
def test_a_local_batch_runs_resumes_and_reports(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from bt_exec.api import run_scenario

    out = tmp_path / "batch"
    assert main(["batch", str(SHORT), str(OTHER), "--seeds", "0-1", "--workers", "2", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert [r["success"] for r in summary["runs"]] == [True] * 4
    assert set(summary["runs"][0]) >= set(batch.FIELDS) and summary["totals"]["passed"] == 4
    assert (out / "summary.csv").read_text(encoding="utf-8").startswith("scenario,seed,layout,success")
    assert "| Out of reach | 2 | 2 | 100 % |" in (out / "summary.md").read_text(encoding="utf-8")
    # the same run alone gives the same events as in the batch
    alone = tmp_path / "alone"
    run_scenario(OTHER, seed=1, out=alone)
    assert _events(alone / "events.jsonl") == _events(out / "runs/missing_object/seed1-as-written/events.jsonl")
    # --resume runs nothing that finished
    capsys.readouterr()
    assert main(["batch", str(SHORT), str(OTHER), "--seeds", "0-1", "--out", str(out), "--resume"]) == 0
    assert json.loads((out / "summary.json").read_text(encoding="utf-8"))["totals"]["resumed"] == 4
    assert main(["report", str(out)]) == 0
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "4/4 runs succeeded" in html and 'id="distributions"' in html


def _dies_on_seed_1(spec: batch.RunSpec, out: str, memory: Any) -> dict[str, Any]:
    if spec.seed == 1:
        os._exit(1)  # the worker process dies mid-run
    return batch.run_one(spec, out, memory)


@pytest.mark.slow
def test_a_worker_that_dies_is_a_failed_run_and_the_batch_goes_on(tmp_path: Path) -> None:
    from ray import cloudpickle  # Ray's own copy

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    runs = batch.plan([SHORT], [0, 1, 2])
    summary = batch.run_batch(runs, tmp_path, workers=2, fn=_dies_on_seed_1)
    assert [(r["seed"], r["success"], r["failure_class"]) for r in summary["runs"]] == [
        (0, True, None), (1, False, "worker died"), (2, True, None)]
    # a died run is not finished: --resume runs it again
    assert batch._finished(tmp_path / runs[1].run_dir) is None


@pytest.fixture
def ray_head() -> Iterator[str]:
    """A Ray head node on 127.0.0.1, started here and stopped after."""
    if RAY is None:
        pytest.fail("the ray command is missing: pip install 'bt-exec[scale]'")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    temp = tempfile.mkdtemp(prefix="ray", dir="/tmp")  # short: Ray's socket paths have a length limit
    head = subprocess.Popen([RAY, "start", "--head", "--block", f"--port={port}", "--node-ip-address=127.0.0.1",
                             "--num-cpus=2", "--include-dashboard=false", f"--temp-dir={temp}"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                time.sleep(0.5)
        else:
            pytest.fail("the Ray head node did not start within 60 s")
        time.sleep(3)  # the raylet joins after the GCS answers
        yield f"127.0.0.1:{port}"
    finally:
        os.killpg(head.pid, signal.SIGTERM)  # --block stops every process it started
        try:
            head.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(head.pid, signal.SIGKILL)
        shutil.rmtree(temp, ignore_errors=True)


@pytest.mark.slow
def test_a_batch_joins_a_ray_head_node(ray_head: str, tmp_path: Path) -> None:
    out = tmp_path / "batch"
    assert main(["batch", str(SHORT), "--layouts", "2", "--address", ray_head, "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert [(r["layout"], r["success"]) for r in summary["runs"]] == [(0, True), (1, True)]
    assert (out / "runs/unreachable/own-seed-layout1/report.json").exists()
