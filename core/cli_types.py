"""argparse types for numbers in a range: a value out of range is a clear
one-line usage error instead of a run that hangs or trains nothing."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn


def int_in(low: int, high: int | None = None) -> Callable[[str], int]:
    """An argparse type: an integer from `low` (to `high`)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < low or (high is not None and value > high):
            span = f"from {low} to {high}" if high is not None else f"of at least {low}"
            raise argparse.ArgumentTypeError(f"expected an integer {span}, got {text!r}")
        return value
    return parse


#: The largest seed a run or a dataset takes (numpy's and torch's seeds are 32-bit).
MAX_SEED = 2**32 - 1


def positive_float(text: str) -> float:
    """An argparse type: a finite number above 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"expected a finite number above 0, got {text!r}")
    return value


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (`prog: error: ...`, exit
    2) instead of the usage block; `--help` still shows the usage."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


#: An argparse type for a seed.
seed_arg = int_in(0, MAX_SEED)


def path_arg(text: str) -> Path:
    """An argparse type: a path with a name (`Path("")` would be the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a path, got an empty name")
    return Path(text)


def name_list(text: str) -> list[str]:
    """An argparse type: names separated by commas (`bowl, cereal box`); an
    empty one (`bowl,,cereal box`, a trailing comma) is a typing slip that
    would silently leave an object out."""
    names = [n.strip() for n in text.split(",")]
    empty = next((i for i, n in enumerate(names) if not n), None)
    if empty is not None:
        raise argparse.ArgumentTypeError(f"expected names separated by commas, got an empty name at "
                                         f"position {empty + 1} of {text!r}")
    return names
