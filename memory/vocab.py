"""Words to ids, examples to padded tensors, output symbols back to triples.

Commands are matched case-insensitively and ignore punctuation (the
contract), so tokenising lower-cases and splits on anything that is not a
letter, digit or apostrophe.  Unknown words become <unk> but keep their
hashed character n-grams, so "sprte" still reads much like "sprite"; the
object names come from the list and are pointed at, never generated.
"""

from __future__ import annotations

import zlib
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from difflib import SequenceMatcher
from itertools import chain

import torch
from torch import Tensor

from core.catalogue import catalogue
from core.errors import BehaviourError
from core.language import MEMORY_VERBS, Behaviour
from core.words import tokenize
from memory.config import MemoryConfig
from memory.grammar import BUTTON, EOS, N_FIXED, TABLE
from memory.model import NO_MODIFIER, NO_POSITION

PAD, UNK, SEP = 0, 1, 2
#: (command, name) lexical matches kept at most: the training split's 190,594 pairs fit
MAX_MEMOISED = 1_000_000
#: The ids 0, 1 and 2 (PAD, UNK, SEP): every vocabulary starts with them.
SPECIAL = ("<pad>", "<unk>", "<sep>")
#: n-gram lengths of the character fallback; `<` and `>` mark the word's ends
NGRAM_SIZES = (3, 4)


def ngrams(word: str, buckets: int) -> list[int]:
    """The word's character n-grams hashed into 1..buckets-1 (0 pads).  crc32,
    not hash(): the ids must not change between processes."""
    w = f"<{word}>"
    grams = {w[i:i + n] for n in NGRAM_SIZES for i in range(len(w) - n + 1)} | {w}
    return sorted(1 + zlib.crc32(g.encode()) % (buckets - 1) for g in grams)


@dataclass(frozen=True)
class Vocab:
    words: tuple[str, ...]

    @classmethod
    def build(cls, texts: Iterable[str], min_count: int = 2) -> Vocab:
        """Words seen `min_count` times in `texts`, plus every catalogue word."""
        counts = Counter(w for t in texts for w in tokenize(t))
        known = {w for names in catalogue().values() for n in names for w in tokenize(n)}
        words = sorted(known | {w for w, c in counts.items() if c >= min_count})
        return cls(SPECIAL + tuple(words))

    def __len__(self) -> int:
        return len(self.words)

    def ids(self, text: str) -> list[int]:
        index = self._index
        return [index.get(w, UNK) for w in tokenize(text)]

    def lexical_match(self, command: str, name: str) -> tuple[int, int, int]:
        """How well the command names an object: (its first word's best match
        among the command's words, its worst-matched word's, its worst-matched
        modifier's: all words but the last, `NO_MODIFIER` for a one-word name),
        as `match_level`s; memoised per pair and per word pair (training
        asks again every epoch).  "the green pot" names the green
        flowerpot's modifier, and the plain pot's noun only."""
        pairs: dict[tuple[str, str], tuple[int, int, int]] = self.__dict__.setdefault("_match_cache", {})
        found = pairs.get((command, name))
        if found is not None:
            return found
        cache: dict[tuple[str, str], float] = self.__dict__.setdefault("_sim_cache", {})

        def sim(a: str, b: str) -> float:
            v = cache.get((a, b))
            if v is None:
                v = cache[(a, b)] = similarity(a, b)
            return v

        if len(pairs) >= MAX_MEMOISED:  # a long-lived executive hears new commands without end
            pairs.clear()
        found = pairs[(command, name)] = _lexical_match(tokenize(command), tokenize(name), sim)
        return found

    def name_tokens(self, name: str, buckets: int) -> tuple[list[int], list[list[int]]]:
        """A listed name's word ids then `SEP`, and with `buckets` each word's
        n-gram ids then none for `SEP` (else no n-grams); memoised per name,
        since lists repeat the catalogue's names.  Callers copy, never edit."""
        cache: dict[tuple[str, int], tuple[list[int], list[list[int]]]] = self.__dict__.setdefault("_name_cache", {})
        found = cache.get((name, buckets))
        if found is None:
            if len(cache) >= MAX_MEMOISED:
                cache.clear()
            grams = [*(self.grams(name, buckets) or [[]]), []] if buckets else []
            found = cache[(name, buckets)] = ([*(self.ids(name) or [UNK]), SEP], grams)
        return found

    def grams(self, text: str, buckets: int) -> list[list[int]]:
        """Each word's n-gram ids, memoised per word (commands repeat words)."""
        cache: dict[tuple[str, int], list[int]] = self.__dict__.setdefault("_gram_cache", {})
        out = []
        for w in tokenize(text):
            g = cache.get((w, buckets))
            if g is None:
                g = cache[(w, buckets)] = ngrams(w, buckets)
            out.append(g)
        return out

    @property
    def _index(self) -> dict[str, int]:
        cached = self.__dict__.get("_cached_index")
        if cached is None:
            cached = {w: i for i, w in enumerate(self.words)}
            object.__setattr__(self, "_cached_index", cached)
        return cached


def distinct(objects: Sequence[str]) -> list[str]:
    return list(dict.fromkeys(objects))


def plan_symbols(plan: Sequence[tuple[str, str, str]], objects: Sequence[str]) -> list[int]:
    """A plan as output symbols: (subject, verb, object) per behaviour, no end."""
    entries = {n: i for i, n in enumerate(distinct(objects))}

    def sym(name: str) -> int:
        if name == "table":
            return TABLE
        if name == "button":
            return BUTTON
        if name not in entries:
            raise BehaviourError(f"'{name}' is not in the object list")
        return N_FIXED + entries[name]

    out: list[int] = []
    for s, v, o in plan:
        if v not in MEMORY_VERBS:
            raise BehaviourError(f"verb '{v}' is not in the behaviour language")
        out += [sym(s), 3 + MEMORY_VERBS.index(v), sym(o)]
    return out


def symbols_to_plan(symbols: Sequence[int], objects: Sequence[str]) -> tuple[list[Behaviour], bool]:
    """Decoded symbols -> (plan, well_formed).  Stops at <eos>."""
    names = distinct(objects)
    words: list[str] = []
    ok = True
    for s in symbols:
        if s == EOS:
            break
        if s == TABLE:
            words.append("table")
        elif s == BUTTON:
            words.append("button")
        elif s >= N_FIXED:
            words.append(names[s - N_FIXED] if s - N_FIXED < len(names) else "<bad>")
        else:
            words.append(MEMORY_VERBS[s - 3])
    if len(words) % 3:
        ok = False
        words = words[: len(words) - len(words) % 3]
    plan = [Behaviour(*words[i:i + 3]) for i in range(0, len(words), 3)]
    for b in plan:
        if b.verb not in MEMORY_VERBS or b.subject in MEMORY_VERBS or b.object in MEMORY_VERBS or "<bad>" in b:
            ok = False
    return plan, ok


def similarity(a: str, b: str) -> float:
    """difflib's ratio of two words: 1.0 the same, about 0.8 a typo away
    ("brwon", "brown"), 0.5 for "pot" against "flowerpot"."""
    return SequenceMatcher(None, a, b, autojunk=False).ratio()


def match_level(sim: float) -> int:
    """0: unrelated, 1: a loose match, 2: a typo away, 3: the same word."""
    return 3 if sim >= 1.0 else 2 if sim >= 0.75 else 1 if sim >= 0.6 else 0


def _lexical_match(command: Sequence[str], name: Sequence[str],
                   sim: Callable[[str, str], float]) -> tuple[int, int, int]:
    if not command:  # nothing heard: nothing named (a one-word name still has no modifier)
        return 0, 0, 0 if len(name) > 1 else NO_MODIFIER
    best = [max(sim(w, c) for c in command) for w in name] or [0.0]
    modifier = match_level(min(best[:-1])) if len(best) > 1 else NO_MODIFIER
    return match_level(best[0]), match_level(min(best)), modifier


def _gram_tensor(rows: Sequence[Sequence[Sequence[int]]], width: int) -> Tensor:
    """Per-token n-gram id lists -> (B, width, K), zero-padded, written in
    one indexed assignment rather than a tensor per token."""
    k = max((len(g) for r in rows for g in r), default=0)
    out = torch.zeros(len(rows), width, k, dtype=torch.long)
    lens = torch.tensor([len(g) for r in rows for g in r], dtype=torch.long)  # per token, row after row
    slot = torch.tensor([i * width + j for i, r in enumerate(rows) for j in range(len(r))], dtype=torch.long)
    values = torch.tensor(list(chain.from_iterable(g for r in rows for g in r)), dtype=torch.long)
    if values.numel():
        start = torch.repeat_interleave(lens.cumsum(0) - lens, lens)  # each value's token's first value
        at = torch.repeat_interleave(slot, lens) * k + torch.arange(values.numel()) - start
        out.view(-1)[at] = values
    return out


def _padded(rows: Sequence[Sequence[int]], fill: int = 0) -> Tensor:
    """Rows of ints -> (B, longest row) long, padded with `fill`: one tensor from lists."""
    width = max(map(len, rows), default=0)
    return torch.tensor([[*r, *([fill] * (width - len(r)))] for r in rows], dtype=torch.long)


def collate(vocab: Vocab, examples: Sequence[tuple[str, Sequence[str], Sequence[tuple[str, str, str]] | None]],
            cfg: MemoryConfig | None = None) -> dict[str, Tensor]:
    """(command, objects, plan or None) examples -> padded tensors, shaped for
    the network of `cfg`: with n-gram buckets, each token's character n-grams
    as well (`com_ng`, `obj_ng`)."""
    buckets, max_count = (cfg.ngram_buckets, cfg.max_count) if cfg is not None else (0, 3)
    lexical = cfg is not None and cfg.lexical_match
    b = len(examples)
    coms = [vocab.ids(c) or [UNK] for c, _, _ in examples]
    com_grams = [vocab.grams(c, buckets) if buckets else [] for c, _, _ in examples]
    listed = [distinct(o) for _, o, _ in examples]
    objs, owners, occurrences, obj_grams = [], [], [], []
    for (_, objects, _), names in zip(examples, listed, strict=True):
        entry = {n: i for i, n in enumerate(names)}
        ids: list[int] = []
        owner: list[int] = []
        occurrence: list[int] = []  # per word: which occurrence of its name, 0 first
        seen: Counter[str] = Counter()
        grams: list[list[int]] = []
        for o in objects:
            w, g = vocab.name_tokens(o, buckets)
            ids += w
            owner += [entry[o]] * (len(w) - 1) + [-1]
            occurrence += [min(seen[o], max_count - 1)] * (len(w) - 1) + [-1]
            seen[o] += 1
            grams += g
        objs.append(ids)
        owners.append(owner)
        occurrences.append(occurrence)
        obj_grams.append(grams)
    # tensors come from whole Python lists, not element-wise writes: with the n-grams' one assignment
    # and the memoised lexical match, collating a training batch of 128 went from 59 ms to 25 ms
    n_entries = max(map(len, listed))
    wc, wo = max(map(len, coms)), max(map(len, objs))
    com, obj = _padded(coms), _padded(objs)
    pool = torch.zeros(b, n_entries, wo)
    word_of = [(i, e, j) for i, owner in enumerate(owners) for j, e in enumerate(owner) if e >= 0]
    if word_of:
        pool[tuple(torch.tensor(c) for c in zip(*word_of, strict=True))] = 1.0
    entry_mask = torch.arange(n_entries) < torch.tensor([len(n) for n in listed]).unsqueeze(1)  # (B, E)
    counts = [Counter(o) for _, o, _ in examples]
    mult = _padded([[min(max_count, c[n]) for n in names] for c, names in zip(counts, listed, strict=True)])
    pool = pool / pool.sum(-1, keepdim=True).clamp(min=1.0)
    batch = {"com": com, "com_len": torch.tensor([len(c) for c in coms]), "obj": obj,
             "obj_len": torch.tensor([len(o) for o in objs]), "pool": pool, "entry_mask": entry_mask,
             "mult": mult}
    if cfg is not None and cfg.occurrence_keys:
        # each name's occurrences, then at least one empty slot: once every occurrence is served the
        # key holds none of them, whatever else the batch holds
        k = max(max(occ, default=0) for occ in occurrences) + 2
        occ_pool = torch.zeros(b, n_entries, k, wo)  # (B, E, K, W)
        for i in range(b):
            for j, (e, n) in enumerate(zip(owners[i], occurrences[i], strict=True)):
                if e >= 0:
                    occ_pool[i, e, n, j] = 1.0
        batch["occ_pool"] = occ_pool / occ_pool.sum(-1, keepdim=True).clamp(min=1.0)
    if cfg is not None and cfg.order_rank:
        # where each name's occurrences stand in the list, then one slot past the last (none left)
        k = max(max(c.values(), default=0) for c in counts) + 1
        positions = []
        for (_, objects, _), names in zip(examples, listed, strict=True):
            at: dict[str, list[int]] = {n: [] for n in names}
            for j, o in enumerate(objects):
                at[o].append(j)
            rows = [p + [NO_POSITION] * (k - len(p)) for p in at.values()]
            positions.append(rows + [[NO_POSITION] * k] * (n_entries - len(rows)))
        batch["occ_pos"] = torch.tensor(positions, dtype=torch.long)  # (B, E, K)
    if lexical:
        match = [[vocab.lexical_match(c, n) for n in names] + [(0, 0, 0)] * (n_entries - len(names))
                 for (c, _, _), names in zip(examples, listed, strict=True)]
        batch["match"] = torch.tensor(match, dtype=torch.long)  # (B, E, 3)
    if cfg is not None and cfg.table_named:
        batch["table_match"] = torch.tensor([vocab.lexical_match(c, "table")[0] for c, _, _ in examples])
    if buckets:
        batch["com_ng"] = _gram_tensor(com_grams, wc)
        batch["obj_ng"] = _gram_tensor(obj_grams, wo)
    if all(p is not None for _, _, p in examples):
        batch["target"] = _padded([[*plan_symbols(p or [], o), EOS] for _, o, p in examples], fill=-100)
    return batch
