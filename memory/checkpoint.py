"""Checkpoints: config, vocabulary, weights, metrics and a checksum, read
with `weights_only=True` so a file can never run code when loaded."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import torch

from memory.errors import EpisodicMemoryError
from memory.model import EpisodicNet, MemoryConfig
from memory.vocab import Vocab

FORMAT = "bt-exec-episodic-memory/1"
DEFAULT_CHECKPOINT = Path(__file__).resolve().parent / "checkpoints" / "episodic.pt"


class CheckpointError(EpisodicMemoryError):
    """A checkpoint that is missing, unreadable, corrupt or of another format."""


def checksum(state: dict[str, torch.Tensor]) -> str:
    h = hashlib.sha256()
    for k in sorted(state):
        h.update(k.encode())
        h.update(state[k].detach().cpu().contiguous().numpy().tobytes())
    return h.hexdigest()


def save(path: Path, net: EpisodicNet, vocab: Vocab, metrics: dict[str, Any], extra: dict[str, Any] | None = None) -> None:
    state = {k: v.detach().cpu() for k, v in net.state_dict().items()}
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {"format": FORMAT, "config": net.cfg.to_dict(), "vocab": list(vocab.words), "state": state,
               "metrics": metrics, "checksum": checksum(state), "extra": extra or {}}
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(payload, tmp)
    tmp.replace(path)


def load(path: Path) -> tuple[EpisodicNet, Vocab, dict[str, Any]]:
    """The network (in eval mode), its vocabulary and the whole payload."""
    if not path.exists():
        raise CheckpointError(f"{path}: no such checkpoint; train one with `bt-exec memory train`")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises pickle, zip and runtime errors alike
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise CheckpointError(f"{path}: not a readable checkpoint ({first[:160]})") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"{path}: expected a checkpoint of format {FORMAT}")
    for key, kind in (("state", dict), ("vocab", list), ("config", dict)):
        if not isinstance(payload.get(key), kind):
            raise CheckpointError(f"{path}: {key}: expected the checkpoint's {key} ({kind.__name__}); the file lacks it")
    state = payload["state"]
    if checksum(state) != payload.get("checksum"):
        raise CheckpointError(f"{path}: checksum mismatch; the weights are corrupt")
    try:
        net = EpisodicNet(MemoryConfig(**payload["config"]))
        net.load_state_dict(state)
    except (TypeError, ValueError, RuntimeError) as exc:
        raise CheckpointError(f"{path}: weights do not fit the model ({str(exc).splitlines()[0][:160]})") from None
    net.eval()
    return net, Vocab(tuple(payload["vocab"])), payload
