"""The executive's tree: turn-taking (interrupt, watch, resume), ticks that
never wait for a planner, the go-home path with an object in hand, the
dot export."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import py_trees
import pytest

from bt_exec.cli import main
from bt_exec.runner import ScenarioRunner
from bt_exec.scenario import Scenario
from bt_exec.tree.build import build_tree
from memory.episodic import EpisodicMemory
from tests.conftest import WORLDS


@pytest.fixture(scope="module")
def memory() -> EpisodicMemory:
    return EpisodicMemory.load()


def scenario(objects: list[dict[str, object]], timeline: list[dict[str, object]], **extra: object) -> Scenario:
    return Scenario.model_validate({"name": "test", "world": {"tables": ["table"], "robot": {"at": "table"},
                                                             "objects": objects},
                                    "timeline": timeline, "time_limit": 80, **extra})


TOYS = [{"name": "red arc toy", "category": "toy", "on": "table", "position": [0.45, -0.45, 0.75]},
        {"name": "green square toy", "category": "toy", "on": "table", "position": [0.45, -0.1, 0.75]},
        {"name": "toy box a", "category": "toy box", "on": "table", "position": [0.63, -0.42, 0.75]},
        {"name": "toy box b", "category": "toy box", "on": "table", "position": [0.64, -0.12, 0.75]},
        {"name": "cereal box", "category": "cereal", "on": "table", "position": [0.6, 0.3, 0.85]},
        {"name": "bowl", "category": "bowl", "on": "table", "position": [0.45, 0.18, 0.76]}]


def show(runner: ScenarioRunner) -> str:
    return py_trees.display.unicode_tree(runner.root, show_status=True)


@pytest.mark.slow
def test_the_user_interrupts_the_robot_pauses_then_resumes(memory: EpisodicMemory) -> None:
    from core.language import parse_behaviour

    s = scenario(TOYS, [{"at": 0.5, "command": "Arrange toys"}])
    user = [parse_behaviour(b) for b in ("cereal box grasp cereal box", "cereal box move bowl", "cereal box pour bowl",
                                         "cereal box locate cereal box", "cereal box release cereal box")]
    runner = ScenarioRunner(s, memory=memory)
    try:
        # the user steps in while the arms are moving
        while not (runner.log.of("started") and runner.robot.time > runner.log.of("started")[0]["t"] + 0.5):
            runner.step()
        runner.robot.user.perform(user)
        while not runner.log.of("pause") and runner.robot.time < 30:
            runner.step()
        assert runner.log.of("pause"), show(runner)
        interrupted = runner.log.of("interrupted")
        assert interrupted, "the running behaviour was not terminated:\n" + show(runner)
        q = {h: runner.robot.live.robot.q(h) for h in ("left", "right")}
        for _ in range(90):  # 1.5 s of the user's turn
            runner.step()
        drift = max(float(np.max(np.abs(runner.robot.live.robot.q(h) - q[h]))) for h in q)
        assert drift < 0.05, f"the arms moved {drift:.3f} rad while the user acted\n" + show(runner)
        report = runner.run()
    finally:
        runner.close()
    assert report.success, show(runner)
    resumed = runner.log.of("resume")
    assert resumed and resumed[0]["t"] > runner.log.of("pause")[0]["t"]
    behaviour = interrupted[0]["behaviour"]
    finished = [e for e in runner.log.of("finished") if e["behaviour"] == behaviour]
    assert finished and finished[-1]["t"] > resumed[0]["t"], "the interrupted behaviour was not taken up again"
    assert "toy box" in " ".join(report.behaviours_executed)


@pytest.mark.slow
def test_ticks_do_not_wait_for_a_planner_job(memory: EpisodicMemory) -> None:
    from bench.repair import synthetic
    from planning.repair import RepairPlanner

    s = scenario(TOYS, [{"at": 0.0, "command": "Arrange toys"}])
    runner = ScenarioRunner(s, memory=memory)
    try:
        world, behaviour = synthetic(20, 2, 40)
        # 0.5-2 s of search, more beside the ticking tree: the planner's own 2 s budget is not what this tests
        job = runner.ctx.worker.submit("repair", RepairPlanner(timeout=60).repair, world, behaviour)
        ticks = []
        while not job.done():
            t0 = time.perf_counter()
            runner.tree.tick()
            ticks.append(time.perf_counter() - t0)
            runner.perceive.see(runner.robot.step())
        assert job.result().ok
    finally:
        runner.close()
    assert len(ticks) >= 10, "the tree did not keep ticking while the planner ran"
    assert sorted(ticks)[len(ticks) // 2] < 0.02, f"median tick {1000 * sorted(ticks)[len(ticks) // 2]:.1f} ms"


@pytest.mark.slow
def test_no_executable_behaviour_sends_the_robot_home_setting_down_what_it_holds(memory: EpisodicMemory) -> None:
    # the toaster is taken away once the bagel is in hand: the put has nowhere to go
    s = scenario([{"name": "bagel", "category": "bread", "on": "table", "position": [0.45, -0.2, 0.8]},
                  {"name": "toaster", "category": "toaster", "on": "table", "position": [0.6, 0.1, 0.8]},
                  {"name": "white plate", "category": "plate", "on": "table", "position": [0.5, 0.35, 0.75]}],
                 [{"at": 0.5, "command": "toast the bagel please"},
                  {"after": {"finished": "bagel grasp bagel"}, "disturbance": {"remove": "toaster"}}],
                 expect={"end": ["hands empty", "nothing on the floor", "every object on a surface"],
                         "run": {"stopped": True}})
    runner = ScenarioRunner(s, memory=memory)
    try:
        report = runner.run()
        rest_error = runner.robot.rest_arms_error()
    finally:
        runner.close()
    assert report.success, [e for e in report.expectations if not e["ok"]]
    assert rest_error < 0.1
    homes = runner.log.of("home")
    assert homes and "setting down bagel" in homes[0]["text"] and homes[-1]["text"] == "at the initial state"


def test_dot_export(tmp_path: Path) -> None:
    root = build_tree()
    names = {b.name for b in root.iterate()}
    assert {"Perceive", "Watch user", "Infer intention", "Internal simulation", "Execute", "Repair", "Go home"} <= names
    assert main(["dot", "--out", str(tmp_path / "tree.dot")]) == 0
    text = (tmp_path / "tree.dot").read_text()
    assert text.startswith("digraph") and "Internal simulation" in text
    assert (WORLDS / "obstruction.yaml").exists()
