"""The planning, memory, tree and API unit tests with PyBullet and OMPL
made unimportable: they must pass and skip nothing (the issue's promise
that those layers do not need the robot)."""

import importlib.abc
import sys

import pytest

BLOCKED = ("pybullet", "pybullet_data", "ompl")


class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name: str, path: object = None, target: object = None) -> None:
        if name.partition(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {name!r} (blocked)", name=name)


sys.meta_path.insert(0, Block())
FILES = ["test_internal_sim", "test_repair", "test_properties", "test_world", "test_scheduler", "test_tree_ticks",
         "test_extending", "test_language", "test_memory_data", "test_memory_model", "test_api", "test_cli"]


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
    print(f"{watch.skipped} tests skipped without PyBullet; expected none", file=sys.stderr)
sys.exit(code or (1 if watch.skipped else 0))
