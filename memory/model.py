"""The episodic memory's network (paper Figs. 3 and 4), in one file.

Two bidirectional GRU encoders share one word embedding: E_obj over the
object list's words, E_com over the command's.  The generator G is a GRU
with Bahdanau attention over both encoders' states.  Its output symbols are
the verbs, `table`, `button`, end-of-plan, and a *pointer* to each distinct
object of the list: the object's score is the decoder state against the
object's encoding, so a plan can only name listed objects and unseen names
are copied, not generated.  E_hall, trained afterwards to reproduce E_com's
last state from the object list alone (Eq. 4), stands in for E_com when
the user acts instead of speaking.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torch.nn.utils.rnn import pack_padded_sequence, pad_packed_sequence

from memory.language import ONE_OBJECT_VERBS, VERBS

#: Fixed output symbols; pointers to objects follow them.
EOS, TABLE, BUTTON = 0, 1, 2
FIXED = ("<eos>", "table", "button", *VERBS)
N_FIXED = len(FIXED)
VERB_IDS = tuple(range(3, N_FIXED))
ONE_OBJECT_IDS = frozenset(3 + VERBS.index(v) for v in ONE_OBJECT_VERBS)


@dataclass
class MemoryConfig:
    vocab_size: int = 1000
    emb: int = 96
    hidden: int = 128
    attn: int = 128
    dropout: float = 0.1
    max_steps: int = 90  # output symbols, 3 per behaviour, plus end

    def to_dict(self) -> dict[str, float | int]:
        return asdict(self)


class _Encoder(nn.Module):
    def __init__(self, cfg: MemoryConfig) -> None:
        super().__init__()
        self.rnn = nn.GRU(cfg.emb, cfg.hidden, batch_first=True, bidirectional=True)

    def forward(self, x: Tensor, lengths: Tensor) -> tuple[Tensor, Tensor]:
        packed = pack_padded_sequence(x, lengths.cpu(), batch_first=True, enforce_sorted=False)
        out, h = self.rnn(packed)
        states, _ = pad_packed_sequence(out, batch_first=True, total_length=x.size(1))  # (B, T, 2H)
        return states, torch.cat([h[0], h[1]], dim=-1)  # (B, 2H)


class _Attention(nn.Module):
    """Bahdanau (additive) attention."""

    def __init__(self, query: int, key: int, dim: int) -> None:
        super().__init__()
        self.q, self.k, self.v = nn.Linear(query, dim, bias=False), nn.Linear(key, dim), nn.Linear(dim, 1, bias=False)

    def forward(self, query: Tensor, keys: Tensor, projected: Tensor, mask: Tensor) -> Tensor:
        scores = self.v(torch.tanh(projected + self.q(query).unsqueeze(1))).squeeze(-1)  # (B, T)
        scores = scores.masked_fill(~mask, float("-inf"))
        return torch.bmm(F.softmax(scores, dim=-1).unsqueeze(1), keys).squeeze(1)  # (B, key)


class EpisodicNet(nn.Module):
    def __init__(self, cfg: MemoryConfig) -> None:
        super().__init__()
        self.cfg = cfg
        h2 = 2 * cfg.hidden
        self.embed = nn.Embedding(cfg.vocab_size, cfg.emb, padding_idx=0)
        self.e_obj, self.e_com, self.e_hall = _Encoder(cfg), _Encoder(cfg), _Encoder(cfg)
        self.init = nn.Linear(2 * h2, h2)
        self.sym = nn.Embedding(N_FIXED, cfg.emb)
        self.ptr_in = nn.Linear(h2, cfg.emb)
        self.cell = nn.GRUCell(cfg.emb, h2)
        self.att_obj, self.att_com = _Attention(h2, h2, cfg.attn), _Attention(h2, h2, cfg.attn)
        self.out = nn.Linear(3 * h2, h2)
        self.fixed = nn.Linear(h2, N_FIXED)
        self.ptr_out = nn.Linear(h2, h2)
        # coverage: how often each object was named so far, as subject and as
        # object (0, 1, 2, 3+), added to its key: "for each toy" needs it
        self.cov_subject, self.cov_object = nn.Embedding(4, h2), nn.Embedding(4, h2)
        # how many times a name stands in the list (1, 2, 3+): repeated toys
        # share one pointer, and "for each toy" must know how many there are
        self.multiplicity = nn.Embedding(4, h2)
        for e in (self.cov_subject, self.cov_object, self.multiplicity):
            nn.init.zeros_(e.weight)  # start as the plain pointer; learn what counts
        self.drop = nn.Dropout(cfg.dropout)

    # -- encoding ------------------------------------------------------------
    def encode(self, batch: dict[str, Tensor], mode: str = "command") -> dict[str, Tensor]:
        """mode: "command" (E_com), "hall" (E_hall instead of E_com), "zero" (no E_com)."""
        obj_states, obj_h = self.e_obj(self.drop(self.embed(batch["obj"])), batch["obj_len"])
        if mode == "command":
            com_states, com_h = self.e_com(self.drop(self.embed(batch["com"])), batch["com_len"])
            com_mask = batch["com"] != 0
        elif mode == "hall":
            com_states, com_h = self.e_hall(self.drop(self.embed(batch["obj"])), batch["obj_len"])
            com_mask = batch["obj"] != 0
        elif mode == "zero":
            com_states = torch.zeros_like(obj_states[:, :1])
            com_h = torch.zeros_like(obj_h)
            com_mask = torch.ones(obj_h.size(0), 1, dtype=torch.bool, device=obj_h.device)
        else:
            raise ValueError(f"unknown encoder mode {mode!r}")
        pool = batch["pool"]  # (B, E, W) mean-pooling of each distinct object's words
        entries = torch.bmm(pool, obj_states) + self.multiplicity(batch["mult"])  # (B, E, 2H)
        return {
            "obj": obj_states, "obj_mask": batch["obj"] != 0, "obj_proj": self.att_obj.k(obj_states),
            "com": com_states, "com_mask": com_mask, "com_proj": self.att_com.k(com_states),
            "entries": entries, "entry_mask": batch["entry_mask"], "com_h": com_h,
            "h0": torch.tanh(self.init(torch.cat([obj_h, com_h], dim=-1))),
        }

    @staticmethod
    def _count(cov: Tensor, sym: Tensor, pos: Tensor) -> Tensor:
        """Coverage (B, E, 2) after emitting `sym` (B,) at triple positions `pos` (B,)."""
        is_ptr = (sym >= N_FIXED) & (pos != 1)
        idx = (sym - N_FIXED).clamp(min=0, max=cov.size(1) - 1)
        add = F.one_hot(idx, cov.size(1)).to(cov.dtype) * is_ptr.unsqueeze(-1).to(cov.dtype)  # (B, E)
        return cov + torch.stack([add * (pos == 0).unsqueeze(-1), add * (pos == 2).unsqueeze(-1)], dim=-1)

    def _step(self, enc: dict[str, Tensor], prev: Tensor, h: Tensor, cov: Tensor) -> tuple[Tensor, Tensor]:
        """One generator step: previous symbols (B,) -> logits (B, N_FIXED + E), new state."""
        n_fixed = prev < N_FIXED
        ptr = (prev - N_FIXED).clamp(min=0)
        ptr_vec = enc["entries"][torch.arange(prev.size(0)), ptr]  # (B, 2H)
        x = torch.where(n_fixed.unsqueeze(-1), self.sym(prev.clamp(max=N_FIXED - 1)), self.ptr_in(ptr_vec))
        h = self.cell(self.drop(x), h)  # (B, 2H)
        c_obj = self.att_obj(h, enc["obj"], enc["obj_proj"], enc["obj_mask"])
        c_com = self.att_com(h, enc["com"], enc["com_proj"], enc["com_mask"])
        o = torch.tanh(self.out(self.drop(torch.cat([h, c_obj, c_com], dim=-1))))  # (B, 2H)
        c = cov.clamp(max=3).long()
        keys = enc["entries"] + self.cov_subject(c[..., 0]) + self.cov_object(c[..., 1])  # (B, E, 2H)
        ptr_logits = torch.bmm(keys, self.ptr_out(o).unsqueeze(-1)).squeeze(-1)  # (B, E)
        ptr_logits = ptr_logits.masked_fill(~enc["entry_mask"], float("-inf"))
        return torch.cat([self.fixed(o), ptr_logits], dim=-1), h

    def forward(self, batch: dict[str, Tensor], mode: str = "command") -> tuple[Tensor, Tensor | None]:
        """Teacher-forced logits (B, T, N_FIXED + E) and the loss when targets are given."""
        enc = self.encode(batch, mode)
        target = batch["target"]  # (B, T), padded with -100
        prev = torch.full_like(target[:, 0], EOS)  # <eos> doubles as start of plan
        h, logits = enc["h0"], []
        cov = torch.zeros(*enc["entry_mask"].shape, 2, device=h.device)
        for t in range(target.size(1)):
            step, h = self._step(enc, prev, h, cov)
            logits.append(step)
            prev = target[:, t].clamp(min=0)
            cov = self._count(cov, prev, torch.full_like(prev, t % 3))
        out = torch.stack(logits, dim=1)
        loss = F.cross_entropy(out.reshape(-1, out.size(-1)), target.reshape(-1), ignore_index=-100)
        return out, loss

    def hall_loss(self, batch: dict[str, Tensor]) -> Tensor:
        """Eq. (4): the squared distance between E_com's and E_hall's last states."""
        with torch.no_grad():
            _, com_h = self.e_com(self.embed(batch["com"]), batch["com_len"])
        _, hall_h = self.e_hall(self.embed(batch["obj"]), batch["obj_len"])
        loss: Tensor = ((com_h - hall_h) ** 2).sum(-1).mean()
        return loss

    @torch.no_grad()
    def generate(self, batch: dict[str, Tensor], mode: str = "command", constrained: bool = True,
                 prefix: Tensor | None = None) -> Tensor:
        """Greedy decoding -> symbols (B, T), ending with <eos>.  `prefix`
        (B, P) symbols are fed first (the user's behaviours, teacher-forced);
        the result holds only what follows them."""
        enc = self.encode(batch, mode)
        b = enc["h0"].size(0)
        h = enc["h0"]
        prev = torch.full((b,), EOS, dtype=torch.long, device=h.device)
        pos = torch.zeros(b, dtype=torch.long, device=h.device)
        subject = torch.zeros(b, dtype=torch.long, device=h.device)
        verb = torch.zeros(b, dtype=torch.long, device=h.device)
        cov = torch.zeros(*enc["entry_mask"].shape, 2, device=h.device)
        if prefix is not None:
            for t in range(prefix.size(1)):
                _, h = self._step(enc, prev, h, cov)
                prev = prefix[:, t]
                cov = self._count(cov, prev, torch.full_like(prev, t % 3))
            pos = torch.full((b,), prefix.size(1) % 3, dtype=torch.long, device=h.device)
        done = torch.zeros(b, dtype=torch.bool, device=h.device)
        out = []
        for _ in range(self.cfg.max_steps):
            logits, h = self._step(enc, prev, h, cov)
            if constrained:
                logits = logits + self._grammar(logits, pos, subject, verb)
            nxt = logits.argmax(-1)
            nxt = torch.where(done, torch.full_like(nxt, EOS), nxt)
            out.append(nxt)
            subject = torch.where(pos == 0, nxt, subject)
            verb = torch.where(pos == 1, nxt, verb)
            done |= nxt == EOS
            if bool(done.all()):
                break
            cov = self._count(cov, nxt, pos)
            prev, pos = nxt, (pos + 1) % 3
        return torch.stack(out, dim=1)

    @staticmethod
    def _grammar(logits: Tensor, pos: Tensor, subject: Tensor, verb: Tensor) -> Tensor:
        """Additive mask: subjects are objects (or button) or the end; verbs are
        verbs; objects are objects, table or button, and equal the subject
        for one-object verbs."""
        b, n = logits.shape
        idx = torch.arange(n, device=logits.device).expand(b, n)
        is_ptr, is_verb = idx >= N_FIXED, (idx >= 3) & (idx < N_FIXED)
        ok_subject = is_ptr | (idx == BUTTON) | (idx == EOS)
        ok_object = is_ptr | (idx == TABLE) | (idx == BUTTON)
        one_object = torch.zeros_like(pos, dtype=torch.bool)
        for v in ONE_OBJECT_IDS:
            one_object |= verb == v
        ok_object = torch.where(one_object.unsqueeze(-1), idx == subject.unsqueeze(-1), ok_object)
        ok = torch.where((pos == 0).unsqueeze(-1), ok_subject, torch.where((pos == 1).unsqueeze(-1), is_verb, ok_object))
        return torch.zeros_like(logits).masked_fill(~ok, float("-inf"))
