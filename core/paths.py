"""Output paths checked before the work that fills them starts, so a run
never ends by losing its results to a path it cannot write."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from core.errors import InputError


def writable_folder(path: str | Path, field: str) -> Path:
    """`path` as a folder that exists (made if missing) and takes files."""
    _named(path, field)
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise InputError(str(folder), field, "expected a folder, got an existing file")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".bt-exec-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(str(folder), field, f"expected a folder this user can write ({exc.strerror or exc})") from None
    return folder


def writable_file(path: str | Path, field: str) -> Path:
    """`path` as a file that can be written (its folder made if missing)."""
    _named(path, field)
    file = Path(path)
    if file.is_dir():
        raise InputError(str(file), field, "expected a file name, got an existing folder")
    writable_folder(file.parent if str(file.parent) else Path("."), field)
    if file.exists() and not os.access(file, os.W_OK):
        raise InputError(str(file), field, "expected a file this user can write")
    return file


def _named(path: str | Path, field: str) -> None:
    """An empty name would be the current folder (`Path("")` is "."): refused."""
    if not str(path).strip():
        raise InputError("", field, "expected a path, got an empty name")
