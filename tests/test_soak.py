"""The soak's fast part: runs one after another in one process leave no
threads, no PyBullet clients and no growing memory behind."""

from __future__ import annotations

import sys
import threading
from pathlib import Path

import pytest

from core.ports import MemoryPort

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from bench.soak import pybullet_clients, soak  # noqa: E402


@pytest.mark.slow
def test_runs_in_one_process_leave_nothing_behind() -> None:
    from memory.episodic import EpisodicMemory
    memory: MemoryPort = EpisodicMemory.load()
    threads, clients = threading.active_count(), pybullet_clients()
    result = soak(4, ("toys", "sprinkle_salt"), memory)
    assert result["failed_runs"] == 0, result["samples"]
    assert [s["threads"] for s in result["samples"]] == [threads] * 4, result["samples"]
    assert [s["clients"] for s in result["samples"]] == [clients] * 4, result["samples"]
    assert result["rss_mb"]["growth_after_first"] < 100, [s["rss_mb"] for s in result["samples"]]
