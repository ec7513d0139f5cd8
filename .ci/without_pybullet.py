"""Unit tests with the robot's libraries made unimportable: they must pass
and skip nothing.

    python .ci/without_pybullet.py            planning, memory, tree, API: no PyBullet, no OMPL
    python .ci/without_pybullet.py --torch    the tree and the scheduler: no PyBullet, OMPL or torch
"""

import importlib.abc
import sys

import pytest

NO_TORCH = "--torch" in sys.argv[1:]
BLOCKED = ("pybullet", "pybullet_data", "ompl", *(("torch",) if NO_TORCH else ()))


class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name: str, path: object = None, target: object = None) -> None:
        if name.partition(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {name!r} (blocked)", name=name)


sys.meta_path.insert(0, Block())
TREE = ["test_tree_ticks", "test_scheduler", "test_scheduler_properties"]
FILES = TREE if NO_TORCH else [*TREE, "test_internal_sim", "test_repair", "test_properties", "test_world", "test_extending",
                               "test_language", "test_memory_data", "test_memory_model", "test_api", "test_cli"]


class NoSkips:
    """Counts skipped tests (one process: xdist's workers would not inherit the block)."""

    skipped = 0

    def pytest_runtest_logreport(self, report: pytest.TestReport) -> None:
        if report.skipped:
            self.skipped += 1


watch = NoSkips()
code = pytest.main(["-q", "-p", "no:cacheprovider", "-p", "no:xdist", "-m", "not slow",
                    *(f"tests/{f}.py" for f in FILES)], plugins=[watch])
if watch.skipped:
    print(f"{watch.skipped} tests skipped without {', '.join(BLOCKED)}; expected none", file=sys.stderr)
sys.exit(code or (1 if watch.skipped else 0))
