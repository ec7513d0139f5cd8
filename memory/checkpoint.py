"""Checkpoints: config, vocabulary, weights, metrics and a checksum, read
with `weights_only=True` so a file can never run code when loaded.

`load` checks a file completely before the network takes its weights, since
a bad one would otherwise load and answer nonsense (int32 or NaN weights, a
shortened vocabulary) or crash later: only a regular file is opened (a FIFO
would block `torch.load` forever); then the payload's structure, the
config's values and the vocabulary; the weights that fix the network's
sizes, before it is built (a config asking for a huge network allocates
nothing); then every weight's name, dtype, shape and finiteness against the
built network, and last the checksums (the weights'; the config's and
vocabulary's with them).  The rules are `memory/checkpoint_rules.py`.
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
import warnings
from pathlib import Path
from typing import Any

import torch

from core.errors import clip
from memory.checkpoint_rules import CheckpointError, CheckpointPathError, check_payload, check_shapes
from memory.model import EpisodicNet
from memory.vocab import Vocab

__all__ = ["DEFAULT_CHECKPOINT", "FORMAT", "MAX_BYTES", "CheckpointError", "CheckpointPathError", "checkpoint_path",
           "checksum", "content_checksum", "load", "read", "save"]

FORMAT = "bt-exec-episodic-memory/1"
DEFAULT_CHECKPOINT = Path(__file__).resolve().parent / "checkpoints" / "episodic.pt"
#: The largest checkpoint file read (bytes); the shipped one is 11 MB.
MAX_BYTES = 1 << 30


def checksum(state: dict[str, torch.Tensor]) -> str:
    h = hashlib.sha256()
    for k in sorted(state):
        h.update(k.encode())
        h.update(state[k].detach().cpu().contiguous().numpy().tobytes())
    return h.hexdigest()


def content_checksum(config: dict[str, Any], vocab: list[str], weights: str) -> str:
    """SHA-256 of what makes the memory answer as it does beside the weights
    (their checksum `weights`): the config and the vocabulary, in order.  Two
    words swapped in the vocabulary load as a valid checkpoint that names
    the wrong objects; this catches that."""
    text = json.dumps({"config": config, "vocab": vocab, "weights": weights}, sort_keys=True, allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()


def save(path: Path, net: EpisodicNet, vocab: Vocab, metrics: dict[str, Any], extra: dict[str, Any] | None = None) -> None:
    state = {k: v.detach().cpu() for k, v in net.state_dict().items()}
    path.parent.mkdir(parents=True, exist_ok=True)
    config, words, weights = net.cfg.to_dict(), list(vocab.words), checksum(state)
    payload = {"format": FORMAT, "config": config, "vocab": words, "state": state, "metrics": metrics,
               "checksum": weights, "content_checksum": content_checksum(config, words, weights), "extra": extra or {}}
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(payload, tmp)
    tmp.replace(path)


def checkpoint_path(path: object, field: str = "checkpoint path") -> Path:
    """`path` (str or os.PathLike of str) as a `Path`; bytes, numbers and
    empty names are refused (`Path("")` would be the current folder)."""
    if not isinstance(path, str | os.PathLike) or not isinstance(os.fspath(path), str):
        shown = "None" if path is None else type(path).__name__
        raise CheckpointPathError("", field, f"expected a path (str or os.PathLike), got {shown}")
    if not str(path).strip():
        raise CheckpointError("", field, "expected a file name, got an empty one")
    return Path(path)


def read(path: Path) -> Any:
    """What a checkpoint-like file holds (a checkpoint, a training's resume
    state): a regular file of at most `MAX_BYTES`, opened without blocking
    and checked on its descriptor (no FIFO swapped in after the check), read
    by `torch.load(weights_only=True)` with torch's warnings kept off stderr."""
    src = str(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise CheckpointError(src, "", "no such checkpoint; train one with `bt-exec memory train`") from None
    except OSError as exc:
        raise CheckpointError(src, "", f"cannot read the file ({exc.strerror or type(exc).__name__})") from None
    info = os.fstat(fd)
    problem = None
    if not stat.S_ISREG(info.st_mode):
        what = "a folder" if stat.S_ISDIR(info.st_mode) else "something that is not a regular file (a pipe, a device)"
        problem = f"expected a checkpoint file, got {what}"
    elif info.st_size > MAX_BYTES:
        problem = f"expected a checkpoint of at most {MAX_BYTES:,} bytes, got {info.st_size:,}"
    if problem is not None:
        os.close(fd)
        raise CheckpointError(src, "", problem)
    with os.fdopen(fd, "rb") as file:
        try:
            with warnings.catch_warnings():  # torch warns on stderr about pickle protocols and the like
                warnings.simplefilter("ignore")
                return torch.load(file, map_location="cpu", weights_only=True)
        except Exception as exc:  # torch raises pickle, zip, EOF and runtime errors alike
            raise CheckpointError(src, "", f"not a readable checkpoint ({_reason(exc)})") from None


def _reason(exc: Exception) -> str:
    """Why torch could not read the file: the zip reader's and the OS's own
    words; anything else came from the unpickler reading what is no torch file."""
    text = " ".join(str(exc).split())
    if isinstance(exc, EOFError) or not text:
        return "the file is empty or cut short"
    if isinstance(exc, RuntimeError | OSError):
        return clip(text, 160)
    return "not a torch file of tensors and plain data; torch.load(weights_only=True) refused it"


def load(path: str | os.PathLike[str]) -> tuple[EpisodicNet, Vocab, dict[str, Any]]:
    """The network (in eval mode), its vocabulary and the whole payload, or
    a `CheckpointError` naming the file and the entry that is wrong."""
    p = checkpoint_path(path)
    src = str(p)
    payload = read(p)
    cfg, words = check_payload(src, payload, FORMAT)
    try:
        net = EpisodicNet(cfg)  # its sizes agree with the weights already (check_payload)
    except (TypeError, ValueError, RuntimeError) as exc:
        raise CheckpointError(src, "config", f"expected a config the network can be built from ({clip(str(exc), 160)})") from None
    state: dict[str, torch.Tensor] = payload["state"]  # names and tensors checked (check_payload)
    check_shapes(src, state, {k: tuple(v.shape) for k, v in net.state_dict().items()})
    if checksum(state) != payload["checksum"]:
        raise CheckpointError(src, "state", "checksum mismatch; the weights are corrupt")
    # a file written before 2026-12-24 has no content checksum; its weights' checksum is all it has
    if "content_checksum" in payload and payload["content_checksum"] != content_checksum(
            payload["config"], list(words), payload["checksum"]):
        raise CheckpointError(src, "content_checksum", "mismatch; the config or the vocabulary was changed after the "
                                                       "checkpoint was written")
    try:
        net.load_state_dict(state)
    except (TypeError, ValueError, RuntimeError) as exc:  # check_shapes leaves none; kept as a guard
        raise CheckpointError(src, "state", f"weights do not fit the model ({clip(str(exc), 160)})") from None
    net.eval()
    return net, Vocab(words), payload
