"""The dataset's files: a split file per split (`NAME.tsv`, tab-separated:
command, object list, the plan's words, the family) in a dataset folder,
read and checked so a bad one is a one-line `DatasetError` naming the file
and the line, never a crash or a hang."""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Sequence
from pathlib import Path

from core.paths import writable_folder
from memory.errors import MemoryInputError


class DatasetError(MemoryInputError):
    """A dataset folder or split file that cannot be read as the memory's dataset."""


def read_split(path: Path) -> str:
    """A split file's text: a regular UTF-8 file, opened without blocking
    and checked on its descriptor (a FIFO would block the read forever)."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise DatasetError(str(path), "", f"cannot read the split file ({exc.strerror or type(exc).__name__})") from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise DatasetError(str(path), "", "expected a split file (tab-separated text), got something that is not "
                                          "a regular file")
    with os.fdopen(fd, "rb") as file:
        data = file.read()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise DatasetError(str(path), "", f"expected UTF-8 text (byte {exc.start} is not UTF-8)") from None


def read_pairs(path: Path) -> list[tuple[str, list[str], str, str]]:
    """(command, objects, plan words, family) per line of a split file."""
    rows = []
    for n, line in enumerate(read_split(Path(path)).splitlines(), 1):
        fields = line.split("\t")
        if len(fields) != 4:
            raise DatasetError(f"{path}:{n}", "", f"expected 4 tab-separated fields (command, objects, plan, family), "
                                                  f"got {len(fields)}")
        command, objects, plan, family = fields
        rows.append((command, [o.strip() for o in objects.split(",") if o.strip()], plan, family))
    return rows


def dataset_folder(data: Path, field: str, splits: Sequence[str], *, generated: bool = False) -> Path:
    """`data` as a dataset folder holding `splits` (`NAME.tsv`, regular
    files), checked before the work: with `generated`, a folder that lacks
    them is fine if it can take them (training writes the dataset then)."""
    if data.exists() and not data.is_dir():
        raise DatasetError(str(data), field, "expected the dataset's folder (`bt-exec memory generate --out FOLDER` "
                                             "writes one), got a file")
    missing = [s for s in splits if not (data / f"{s}.tsv").exists()]
    for s in splits:
        split = data / f"{s}.tsv"
        if s not in missing and not split.is_file():
            raise DatasetError(str(split), field, "expected a split file (tab-separated text), got something else")
    if missing and generated:
        writable_folder(data, field)
    elif missing:
        ancestor = next(p for p in (data, *data.parents) if p.exists())  # what `generate --out` would write into
        advice = (f"`bt-exec memory generate --out {data}`" if _takes_folders(ancestor)
                  else f"`bt-exec memory generate --out FOLDER` where you can write, then give it as {field}")
        raise DatasetError(str(data), field, f"no {missing[0]}.tsv; write the dataset with {advice}")
    return data


def _takes_folders(folder: Path) -> bool:
    """Whether a folder can be made in `folder` (tried, then removed): the
    advice to generate the dataset there must not be refused in its turn."""
    try:
        probe = tempfile.mkdtemp(dir=folder, prefix=".bt-exec-probe-")
    except OSError:
        return False
    os.rmdir(probe)
    return True
