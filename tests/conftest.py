"""Shared fixtures: worlds from the shipped example files, a clean py_trees
blackboard for every test (no state leaks between tests).

The test process sets what the CLI sets for its process (and a library
never does): Python's thread switch interval, for OMPL's callbacks, and,
in each of pytest-xdist's workers, one torch thread: two workers of two
threads each on two cores spin in OpenMP's barriers (a test of 80 s ran
past 500 s beside a training test)."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path

import py_trees
import pytest

from core.jobs import SWITCH_INTERVAL_S
from core.language import Behaviour, parse_behaviour
from core.world import World
from core.yamlio import load_yaml

sys.setswitchinterval(SWITCH_INTERVAL_S)
if "PYTEST_XDIST_WORKER" in os.environ:
    try:
        import torch
    except ImportError:  # the tests run without torch too (.ci/without_pybullet.py --torch)
        pass
    else:
        torch.set_num_threads(1)

ROOT = Path(__file__).resolve().parents[1]
WORLDS = ROOT / "scenarios" / "worlds"


@pytest.fixture(autouse=True)
def _clean_blackboard() -> Iterator[None]:
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def example(name: str) -> tuple[World, Behaviour]:
    """A shipped example world and the behaviour that fails in it."""
    path = WORLDS / f"{name}.yaml"
    data = load_yaml(path)
    return World.from_yaml(path, extra_keys=("behaviour",)), parse_behaviour(data["behaviour"])


def world(objects: list[dict[str, object]], tables: tuple[str, ...] = ("table",), at: str = "table",
          obstructions: list[dict[str, object]] | None = None) -> World:
    return World.from_dict({"tables": list(tables), "robot": {"at": at}, "objects": objects,
                            "obstructions": obstructions or []})


def cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, list[str]]:
    """The exit code and stderr's lines of `bt-exec argv`, in this process."""
    from bt_exec.cli import main

    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's usage errors
        code = int(exc.code or 0)
    return code, capsys.readouterr().err.strip().splitlines()
