"""What a checkpoint's payload must hold before a network is built from it
(`memory.checkpoint.load` applies these): a bad entry is a
`CheckpointError` "file: entry: expected ...", never a crash later or a
network that loads and answers nonsense."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import fields
from typing import Any

import numpy as np
import torch

from core.words import tokenize
from memory.config import MemoryConfig
from memory.errors import MemoryArgumentError, MemoryInputError
from memory.model import CELLS
from memory.vocab import SPECIAL


class CheckpointError(MemoryInputError):
    """A checkpoint that is missing, unreadable, corrupt or of another format."""


class CheckpointPathError(CheckpointError, MemoryArgumentError):
    """A checkpoint path that is neither a str nor an os.PathLike of str."""


#: Decoding steps a config may ask for: a decoder buffer is (batch, max_steps).
MAX_STEPS = 4096
#: Each int field's range; 4 steps is the least that holds one behaviour and
#: the plan's end (fewer would answer every command with an empty plan).
INT_RANGES: dict[str, tuple[int, int]] = {
    "vocab_size": (len(SPECIAL), 10_000_000), "emb": (1, 65_536), "hidden": (1, 65_536), "attn": (1, 65_536),
    "max_steps": (4, MAX_STEPS), "ngram_buckets": (0, 1 << 24), "max_count": (1, 1024),
}
#: Each float field's range: [low, high).
FLOAT_RANGES: dict[str, tuple[float, float]] = {"dropout": (0.0, 1.0), "word_dropout": (0.0, 1.0)}


def _type_name(value: object) -> str:
    return "None" if value is None else type(value).__name__


def check_config(src: str, raw: dict[Any, Any]) -> MemoryConfig:
    """A `MemoryConfig` of known fields, each of its type and in range
    (missing fields take their defaults, as older checkpoints lack newer ones)."""
    defaults = MemoryConfig()
    known = {f.name for f in fields(MemoryConfig)}
    for key, value in raw.items():
        if not isinstance(key, str) or key not in known:
            raise CheckpointError(src, "config", f"expected only MemoryConfig's fields, got {key!r}")
        entry, default = f"config.{key}", getattr(defaults, key)
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise CheckpointError(src, entry, f"expected true or false, got {value!r}")
        elif isinstance(default, int):
            low, high = INT_RANGES[key]
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
                raise CheckpointError(src, entry, f"expected an integer from {low} to {high}, got {value!r}")
            if key == "ngram_buckets" and value == 1:  # n-grams hash into 1..buckets-1
                raise CheckpointError(src, entry, "expected 0 (no n-grams) or at least 2 buckets, got 1")
        elif isinstance(default, float):
            low_f, high_f = FLOAT_RANGES[key]
            if isinstance(value, bool) or not isinstance(value, int | float) or not (
                    math.isfinite(value) and low_f <= value < high_f):
                raise CheckpointError(src, entry, f"expected a number from {low_f:g} up to (not including) {high_f:g}, "
                                                  f"got {value!r}")
        elif key == "cell" and value not in CELLS:
            raise CheckpointError(src, entry, f"expected one of {', '.join(CELLS)}, got {value!r}")
    return MemoryConfig(**raw)


def check_vocab(src: str, words: list[Any], size: int) -> tuple[str, ...]:
    """Unique words as the tokenizer writes them, the special tokens first,
    one per row of the word embedding (an id past it would crash a query,
    a shorter list would give the trained words other ids)."""
    seen: dict[str, int] = {}
    for i, w in enumerate(words):
        if not isinstance(w, str):
            raise CheckpointError(src, f"vocab[{i}]", f"expected a word (str), got {_type_name(w)}")
        if w in seen:
            raise CheckpointError(src, f"vocab[{i}]", f"expected unique words, got {w!r} again (first at {seen[w]})")
        if i >= len(SPECIAL) and tokenize(w) != [w]:
            raise CheckpointError(src, f"vocab[{i}]", f"expected a lower-case word of letters, digits and "
                                                      f"apostrophes, got {w!r}")
        seen[w] = i
    if tuple(words[: len(SPECIAL)]) != SPECIAL:
        raise CheckpointError(src, "vocab", f"expected the special tokens {', '.join(SPECIAL)} first, "
                                            f"got {words[: len(SPECIAL)]!r}")
    if len(words) != size:
        raise CheckpointError(src, "vocab", f"expected {size} words (config.vocab_size, the word embedding's rows), "
                                            f"got {len(words)}")
    return tuple(words)


#: Weights whose shapes fix every size the config gives (vocabulary,
#: embedding, n-gram buckets, hidden and attention widths), checked before
#: the network is built: a config asking for a huge network that no weights
#: match is refused without allocating it.
SIZE_ANCHORS: dict[str, Callable[[MemoryConfig], tuple[int, ...]]] = {
    "embed.weight": lambda c: (c.vocab_size, c.emb),
    "ngram.weight": lambda c: (max(c.ngram_buckets, 1), c.emb),
    "init.weight": lambda c: (2 * c.hidden, 4 * c.hidden),
    "att_obj.q.weight": lambda c: (c.attn, 2 * c.hidden),
}


def check_entries(src: str, state: dict[Any, Any]) -> None:
    """Each entry a weight name (str) and a dense, finite float32 tensor."""
    for key, value in state.items():
        if not isinstance(key, str):
            raise CheckpointError(src, "state", f"expected weight names (str), got the key {key!r}")
        entry = f"state[{key}]"
        if not isinstance(value, torch.Tensor):
            raise CheckpointError(src, entry, f"expected a tensor, got {_type_name(value)}")
        if value.layout != torch.strided or value.dtype != torch.float32:
            raise CheckpointError(src, entry, f"expected a dense float32 tensor, got {value.dtype} ({value.layout})")
        if value.device.type != "cpu":  # a meta tensor holds no values; a CUDA one is not for this build
            raise CheckpointError(src, entry, f"expected a tensor on the CPU, got one on '{value.device.type}'")
        if not bool(np.isfinite(value.detach().numpy()).all()):  # numpy: torch's threads would wait on a busy core
            raise CheckpointError(src, entry, "expected finite weights, got NaN or infinity")


def check_shapes(src: str, state: dict[str, torch.Tensor], shapes: Mapping[str, tuple[int, ...]],
                 every: bool = True) -> None:
    """The weights named in `shapes` of those shapes; with `every`, no other and none missing."""
    for key, shape in shapes.items():
        if key not in state:
            more = sorted(set(shapes) - set(state))
            tail = f" (and {len(more) - 1} more)" if len(more) > 1 else ""
            raise CheckpointError(src, f"state[{key}]", f"expected this weight of the network; the file lacks it{tail}")
        if tuple(state[key].shape) != shape:
            raise CheckpointError(src, f"state[{key}]", f"expected shape {list(shape)}, got {list(state[key].shape)}")
    extra = next((k for k in state if k not in shapes), None) if every else None
    if extra is not None:
        raise CheckpointError(src, f"state[{extra}]", "expected only the weights of the network the config describes; "
                                                      "this one is not among them")


def check_payload(src: str, payload: Any, fmt: str) -> tuple[MemoryConfig, tuple[str, ...]]:
    """(config, vocabulary) of a payload checked up to what needs the network
    built (every weight's shape: `check_shapes`) and the checksum, the caller's."""
    if not isinstance(payload, dict) or payload.get("format") != fmt:
        raise CheckpointError(src, "", f"expected a checkpoint of format {fmt}")
    for key, kind in (("state", dict), ("vocab", list), ("config", dict)):
        if key not in payload:
            raise CheckpointError(src, key, f"expected the checkpoint's {key} ({kind.__name__}); the file lacks it")
        if not isinstance(payload[key], kind):
            raise CheckpointError(src, key, f"expected a {kind.__name__}, got {_type_name(payload[key])}")
    if not isinstance(payload.get("checksum"), str):
        raise CheckpointError(src, "checksum", f"expected the weights' SHA-256 (str), got "
                                               f"{_type_name(payload.get('checksum'))}")
    for key in ("metrics", "extra"):
        if not isinstance(payload.get(key, {}), dict):
            raise CheckpointError(src, key, f"expected a dict, got {_type_name(payload[key])}")
    history = payload.get("metrics", {}).get("history", [])
    if not isinstance(history, list) or not all(isinstance(h, dict) for h in history):
        raise CheckpointError(src, "metrics.history", "expected a list of dicts (one per epoch)")
    cfg = check_config(src, payload["config"])
    words = check_vocab(src, payload["vocab"], cfg.vocab_size)
    check_entries(src, payload["state"])
    check_shapes(src, payload["state"], {k: size(cfg) for k, size in SIZE_ANCHORS.items()}, every=False)
    return cfg, words
