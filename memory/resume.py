"""A training's resume state: where it is written beside the checkpoint,
what it holds, and how it is read back (as safely as a checkpoint)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from memory import checkpoint
from memory.checkpoint import CheckpointError

#: What a resume state holds (`memory.train` writes it after every main epoch).
RESUME_KEYS = ("model", "optimizer", "schedule", "epoch", "best", "bad", "history", "rng")


def state_path(out: Path) -> Path:
    return out.with_name(out.stem + ".resume.pt")


def read_resume(path: Path) -> dict[str, Any]:
    """A resume state file, read as safely as a checkpoint (`checkpoint.read`)."""
    state = checkpoint.read(path)
    missing = [k for k in RESUME_KEYS if not isinstance(state, dict) or k not in state]
    if missing:
        raise CheckpointError(str(path), missing[0], "expected a training's resume state, which holds it; "
                                                     "delete the file to start afresh")
    return dict(state)


def rng_list(state: tuple[Any, ...]) -> list[Any]:
    """random's state as plain lists, so weights_only loading accepts it."""
    return [state[0], list(state[1]), state[2]]


def rng_state(saved: list[Any]) -> tuple[Any, ...]:
    return (saved[0], tuple(saved[1]), saved[2])
