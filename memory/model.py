"""The episodic memory's network (paper Figs. 3 and 4); its layers are in `memory/layers.py`.

Two bidirectional encoders share one word embedding: E_obj over the
object list's words, E_com over the command's.  A word's vector is its
word embedding plus the mean of its hashed character n-grams (fastText
style), so a typo or an unseen word still lands near the word it resembles.
The generator G is a recurrent cell with Bahdanau attention over both
encoders' states.  Cells: GRU (the default), LSTM or SRU (the paper's,
written out in `memory/layers.py`); `bench/memory_variants.py` compares them.  Its output
symbols are the verbs, `table`, `button`, end-of-plan, and a *pointer* to
each distinct object of the list: the object's score is the decoder state
against the object's encoding (plus its coverage, its multiplicity and, with
`lexical_match`, how well the command's words match its name, and with
`order_rank`, where its next unserved occurrence stands in the list), so a
plan can only name listed objects and unseen names are copied, not generated.
E_hall, trained afterwards to reproduce E_com's
last state from the object list alone (Eq. 4), stands in for E_com when
the user acts instead of speaking.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn
from torch.nn.utils.rnn import pack_padded_sequence, pad_packed_sequence

from memory.config import MemoryConfig
from memory.grammar import EOS, N_FIXED, additive, grammar_mask, grammar_table, typed_mask
from memory.layers import SRU, Attention, LSTMCell, RelevanceNet, SRUCell, linear

CELLS = ("gru", "lstm", "sru")

#: the lexical-match level of a one-word name's modifiers: it has none
NO_MODIFIER = 4
#: `order_rank`: ranks saturate here, and served objects rank one past it
MAX_RANK = 63  # memory.dataset.MAX_OBJECTS - 1: a crowded table still orders its targets
#: `occ_pos` past an object's last occurrence (and for padding)
NO_POSITION = 1 << 20


class _Encoder(nn.Module):
    def __init__(self, cfg: MemoryConfig) -> None:
        super().__init__()
        self.kind = cfg.cell
        if cfg.cell == "sru":
            self.sru = SRU(cfg.emb, cfg.hidden)
        else:
            rnn = nn.GRU if cfg.cell == "gru" else nn.LSTM
            self.rnn = rnn(cfg.emb, cfg.hidden, batch_first=True, bidirectional=True)

    def forward(self, x: Tensor, lengths: Tensor) -> tuple[Tensor, Tensor]:
        if self.kind == "sru":
            states, last = self.sru(x, lengths)
            return states, last
        lengths = lengths.cpu()
        if bool((lengths == x.size(1)).all()):  # no padding (one command, say): packing would only cost time
            states, h = self.rnn(x)  # (B, T, 2H)
        else:
            packed = pack_padded_sequence(x, lengths, batch_first=True, enforce_sorted=False)
            out, h = self.rnn(packed)
            states, _ = pad_packed_sequence(out, batch_first=True, total_length=x.size(1))  # (B, T, 2H)
        if isinstance(h, tuple):  # LSTM: (h, c)
            h = h[0]
        return states, torch.cat([h[0], h[1]], dim=-1)  # (B, 2H)


class EpisodicNet(nn.Module):
    def __init__(self, cfg: MemoryConfig) -> None:
        super().__init__()
        self.cfg = cfg
        if cfg.cell not in CELLS:
            raise ValueError(f"unknown cell {cfg.cell!r}; expected one of {', '.join(CELLS)}")
        h2 = 2 * cfg.hidden
        self.embed = nn.Embedding(cfg.vocab_size, cfg.emb, padding_idx=0)
        self.ngram = nn.Embedding(max(cfg.ngram_buckets, 1), cfg.emb, padding_idx=0)
        self.e_obj, self.e_com, self.e_hall = _Encoder(cfg), _Encoder(cfg), _Encoder(cfg)
        self.init = nn.Linear(2 * h2, h2)
        self.sym = nn.Embedding(N_FIXED, cfg.emb)
        self.ptr_in = nn.Linear(h2, cfg.emb)
        # the generator's state: h (2H) for a GRU; h and c (2H each) for LSTM and SRU
        self.state_size = h2 if cfg.cell == "gru" else 2 * h2
        self.h2 = h2
        self.cell: nn.Module = {"gru": nn.GRUCell, "lstm": LSTMCell, "sru": SRUCell}[cfg.cell](cfg.emb, h2)
        self.att_obj, self.att_com = Attention(h2, h2, cfg.attn), Attention(h2, h2, cfg.attn)
        self.att_ent = Attention(h2, h2, cfg.attn) if cfg.coverage_attention else None
        self.out = nn.Linear((4 if cfg.coverage_attention else 3) * h2, h2)
        self.fixed = nn.Linear(h2, N_FIXED)
        self.ptr_out = nn.Linear(h2, h2)
        # coverage: how often each object was named so far, as subject and as
        # object (0, 1, 2, 3+), added to its key: "for each toy" needs it
        n = cfg.max_count + 1
        self.cov_subject, self.cov_object = nn.Embedding(n, h2), nn.Embedding(n, h2)
        # how many times a name stands in the list: repeated toys share one
        # pointer, and "for each toy" must know how many there are
        self.multiplicity = nn.Embedding(n, h2)
        if cfg.lexical_match:
            self.match_first, self.match_all = nn.Embedding(4, h2), nn.Embedding(4, h2)
            self.unserved = nn.Linear(h2, h2, bias=False)
            for e in (self.match_first, self.match_all, self.unserved):
                nn.init.zeros_(e.weight)
        if cfg.unserved_pool:
            self.pool_unserved = nn.Linear(h2, h2, bias=False)
            nn.init.zeros_(self.pool_unserved.weight)
        if cfg.lexical_match and cfg.modifier_match:
            self.match_modifier = nn.Embedding(NO_MODIFIER + 1, h2)  # match levels 0-3, no modifier
            nn.init.zeros_(self.match_modifier.weight)
        if cfg.occurrence_keys:
            self.occurrence = nn.Linear(h2, h2, bias=False)
            nn.init.zeros_(self.occurrence.weight)
        if cfg.order_rank:
            self.order = nn.Embedding(MAX_RANK + 2, h2)  # ranks 0..MAX_RANK, then served
            nn.init.zeros_(self.order.weight)
        if cfg.hall_named:
            with torch.random.fork_rng():  # starts at zero anyway: leave every other weight's draw as it was
                self.hall_named_head = nn.Linear(h2, h2)
            nn.init.zeros_(self.hall_named_head.weight)
            nn.init.zeros_(self.hall_named_head.bias)
        if cfg.table_named:
            self.table_match = nn.Embedding(4, h2)  # match levels 0-3
            nn.init.zeros_(self.table_match.weight)
        if cfg.waiting_max:
            self.waiting_in, self.waiting_out = nn.Linear(h2, h2), nn.Linear(h2, h2, bias=False)
            nn.init.zeros_(self.waiting_out.weight)
        for e in (self.cov_subject, self.cov_object, self.multiplicity):
            nn.init.zeros_(e.weight)  # start as the plain pointer; learn what counts
        self.relevance: RelevanceNet | None = None
        if cfg.relevance:
            with torch.random.fork_rng():  # leave every other weight's draw as it was
                self.relevance = RelevanceNet(h2, cfg.emb)
        self.user_relevance: RelevanceNet | None = None
        if cfg.user_relevance:
            with torch.random.fork_rng():
                self.user_relevance = RelevanceNet(h2, cfg.emb, marked=True)
        self.drop = nn.Dropout(cfg.dropout)

    # -- encoding ------------------------------------------------------------
    def words(self, ids: Tensor, grams: Tensor | None, word_dropout: float = 0.0) -> Tensor:
        """Word vectors (B, T, emb): word embedding plus the mean of the
        word's n-gram embeddings (`grams` (B, T, K), 0 = none)."""
        if word_dropout > 0:
            drop = (torch.rand(ids.shape, device=ids.device) < word_dropout) & (ids > 2)
            ids = ids.masked_fill(drop, 1)  # <unk>
        x: Tensor = self.embed(ids)  # (B, T, emb)
        if grams is not None and self.cfg.ngram_buckets > 0 and grams.size(-1) > 0:
            n = (grams != 0).sum(-1, keepdim=True).clamp(min=1)  # (B, T, 1)
            # a bag sum per word: no (B, T, K, emb) tensor (a third of a crowded batch's decoding time)
            b, t, k = grams.shape
            bags = F.embedding_bag(grams.reshape(b * t, k), self.ngram.weight, mode="sum", padding_idx=0)
            x = x + bags.view(b, t, -1) / n  # (B, T, emb)
        return x

    def _com_words(self, batch: dict[str, Tensor]) -> Tensor:
        p = self.cfg.word_dropout if self.training else 0.0
        x: Tensor = self.drop(self.words(batch["com"], batch.get("com_ng"), p))
        return x

    def _obj_words(self, batch: dict[str, Tensor]) -> Tensor:
        x: Tensor = self.drop(self.words(batch["obj"], batch.get("obj_ng")))
        return x

    def encode_objects(self, batch: dict[str, Tensor], mode: str = "command") -> dict[str, Tensor]:
        """The encoders' part of `encode`: each distinct object's encoding
        (`entries`, with how the command names it, `named`), the encoders'
        states and last states, and the list's word vectors (`obj_words`),
        what the relevance stage reads before anything is decoded."""
        obj_words = self._obj_words(batch)
        obj_states, obj_h = self.e_obj(obj_words, batch["obj_len"])
        if mode == "command":
            com_states, com_h = self.e_com(self._com_words(batch), batch["com_len"])
            com_mask = batch["com"] != 0
        elif mode == "hall":
            com_states, com_h = self.e_hall(obj_words, batch["obj_len"])
            com_mask = batch["obj"] != 0
        elif mode == "zero":
            com_states = torch.zeros_like(obj_states[:, :1])
            com_h = torch.zeros_like(obj_h)
            com_mask = torch.ones(obj_h.size(0), 1, dtype=torch.bool, device=obj_h.device)
        else:
            raise ValueError(f"unknown encoder mode {mode!r}")
        pool = batch["pool"]  # (B, E, W) mean-pooling of each distinct object's words
        entries = torch.bmm(pool, obj_states) + self.multiplicity(batch["mult"])  # (B, E, 2H)
        named = torch.zeros_like(entries)
        if self.cfg.lexical_match and (mode == "command" or self.cfg.unspoken_unnamed):
            match = batch["match"]  # (B, E, 3)
            if mode != "command":  # E_hall and the zero vector hear no words: nothing is named
                match = torch.where(match == NO_MODIFIER, match, torch.zeros_like(match))
            named = self.match_first(match[..., 0]) + self.match_all(match[..., 1])  # (B, E, 2H)
            if self.cfg.modifier_match:
                named = named + self.match_modifier(match[..., 2])  # (B, E, 2H)
        if mode == "hall" and self.cfg.hall_named:  # how E_hall imagines a command would name each object
            named = named + self.hall_named_head(torch.bmm(pool, com_states))  # (B, E, 2H)
        entries = entries + named
        return {"obj_words": obj_words, "obj": obj_states, "obj_h": obj_h, "com": com_states, "com_h": com_h,
                "com_mask": com_mask, "entries": entries, "named": named}

    def encode(self, batch: dict[str, Tensor], mode: str = "command") -> dict[str, Tensor]:
        """mode: "command" (E_com), "hall" (E_hall instead of E_com), "zero" (no E_com)."""
        enc = self.encode_objects(batch, mode)
        obj_states, obj_h, com_states, com_h = enc["obj"], enc["obj_h"], enc["com"], enc["com_h"]
        entries, named = enc["entries"], enc["named"]
        extra = {}
        if self.cfg.occurrence_keys:
            occ = batch["occ_pool"]  # (B, E, K, W) mean-pooling of each occurrence's words, then none
            b, e, k, w = occ.shape
            extra["occ"] = self.occurrence(torch.bmm(occ.view(b, e * k, w), obj_states)).view(b, e, k, -1)  # (B, E, K, 2H)
        if self.cfg.order_rank:
            extra["occ_pos"] = batch["occ_pos"]
        if self.cfg.table_named:  # E_hall and the zero vector hear no words: the table is not named
            level = batch["table_match"] if mode == "command" else torch.zeros_like(batch["table_match"])
            extra["table_named"] = self.table_match(level)  # (B, 2H)
        if self.cfg.waiting_max:
            extra["waiting_feats"] = torch.tanh(self.waiting_in(entries))  # (B, E, 2H)
        if self.cfg.lexical_match or self.cfg.unserved_pool:  # what each object adds to a step while unserved
            unserved = entries.new_zeros(entries.shape)
            if self.cfg.lexical_match:
                unserved = unserved + linear(self.unserved, named)
            if self.cfg.unserved_pool:
                unserved = unserved + linear(self.pool_unserved, entries)
            extra["unserved"] = unserved  # (B, E, 2H)
        return {**extra,
            # the pointer query's product with each key, folded into the keys: q.e = o.(e W) + b.e
            "ptr_keys": torch.matmul(entries, self.ptr_out.weight), "ptr_bias": torch.matmul(entries, self.ptr_out.bias),
            "obj": obj_states, "obj_mask": batch["obj"] != 0, "obj_proj": self.att_obj.k(obj_states),
            "com": com_states, "com_mask": enc["com_mask"], "com_proj": self.att_com.k(com_states),
            "entries": entries, "entry_mask": batch["entry_mask"], "com_h": com_h, "named": named,
            # (B, N_FIXED + E, emb): what each output symbol feeds the generator next, an object its encoding
            "inputs": torch.cat([self.sym.weight.expand(entries.size(0), -1, -1), self.ptr_in(entries)], dim=1),
            "h0": self._initial_state(torch.tanh(self.init(torch.cat([obj_h, com_h], dim=-1)))),
        }

    def _initial_state(self, h: Tensor) -> Tensor:
        return h if self.state_size == h.size(-1) else torch.cat([h, torch.zeros_like(h)], dim=-1)

    @staticmethod
    def _count(cov: Tensor, sym: Tensor, pos: Tensor | int) -> Tensor:
        """Coverage (B, E, 2) after emitting `sym` (B,) at triple positions `pos`
        (B,), or one position for the whole batch: a pointer as subject (pos
        0) counts in channel 0, as object (pos 2) in 1; a verb counts nothing."""
        channel: Tensor | int
        if isinstance(pos, int):
            if pos == 1:
                return cov
            counted, channel = sym >= N_FIXED, int(pos == 2)
        else:
            counted, channel = (sym >= N_FIXED) & (pos != 1), (pos == 2).long()  # (B,) each
        idx = (sym - N_FIXED).clamp(min=0, max=cov.size(1) - 1)
        cov = cov.clone()
        cov[torch.arange(cov.size(0), device=cov.device), idx, channel] += counted.to(cov.dtype)
        return cov

    @staticmethod
    def _coverage(prev: Tensor, n_entries: int) -> Tensor:
        """`_count`'s coverage before each step (B, T, E, 2) of a whole
        teacher-forced plan, from its symbols shifted by one (B, T)."""
        emitted = prev[:, 1:]  # (B, T-1): step t has seen the symbols before it
        pos = torch.arange(emitted.size(1), device=prev.device) % 3  # (T-1,)
        is_ptr = (emitted >= N_FIXED) & (pos != 1)
        add = F.one_hot((emitted - N_FIXED).clamp(min=0, max=n_entries - 1), n_entries).float()  # (B, T-1, E)
        add = add * is_ptr.unsqueeze(-1)
        per = torch.stack([add * (pos == 0)[None, :, None], add * (pos == 2)[None, :, None]], dim=-1)
        zero = per.new_zeros(prev.size(0), 1, n_entries, 2)
        return torch.cat([zero, per], dim=1).cumsum(1)  # (B, T, E, 2)

    @staticmethod
    def _rank(occ_pos: Tensor, served: Tensor) -> Tensor:
        """`order_rank`: how many objects' next unserved occurrence comes
        before each one's (B, T, E), `MAX_RANK + 1` once it is served; from
        the list positions of each object's occurrences (B, E, K) and how
        often each was an object so far (B, T, E)."""
        k = occ_pos.size(-1)
        idx = served.long().clamp(max=k - 1).unsqueeze(-1)  # (B, T, E, 1)
        nxt = occ_pos.unsqueeze(1).expand(-1, served.size(1), -1, -1).gather(3, idx).squeeze(-1)  # (B, T, E)
        earlier = (nxt.unsqueeze(-2) < nxt.unsqueeze(-1)).sum(-1)  # (B, T, E)
        return torch.where(nxt >= NO_POSITION, MAX_RANK + 1, earlier.clamp(max=MAX_RANK))

    def _inputs(self, enc: dict[str, Tensor], prev: Tensor) -> Tensor:
        """The generator's inputs (B, T, emb) for previous symbols (B, T)."""
        table = enc["inputs"]  # (B, N_FIXED + E, emb)
        return table.gather(1, prev.unsqueeze(-1).expand(-1, -1, table.size(-1)))

    def _dropped(self, x: Tensor) -> Tensor:
        """Dropout, and nothing at all (not even the module call) in decoding."""
        return self.drop(x) if self.training else x

    def _recur(self, x: Tensor, h0: Tensor) -> Tensor:
        """The generator's outputs (B, T, 2H) over inputs (B, T, emb): its
        recurrence never reads the attention, so a teacher-forced plan runs
        through torch's fused GRU/LSTM with the cell's own weights."""
        weights: list[Tensor] = list(self.cell.parameters())  # weight_ih, weight_hh, bias_ih, bias_hh: torch's order
        if self.cfg.cell == "gru":
            out: Tensor = torch.gru(x, h0.unsqueeze(0).contiguous(), weights, True, 1, 0.0, self.training, False, True)[0]
            return out
        if self.cfg.cell == "lstm":
            h, c = h0[:, : self.h2].unsqueeze(0).contiguous(), h0[:, self.h2:].unsqueeze(0).contiguous()
            out = torch.lstm(x, (h, c), weights, True, 1, 0.0, self.training, False, True)[0]
            return out
        state, hs = h0, []
        for t in range(x.size(1)):
            state = self.cell(x[:, t], state)
            hs.append(state[:, : self.h2])
        return torch.stack(hs, dim=1)

    def _head(self) -> tuple[Tensor, Tensor]:
        """The fixed symbols' output layer, stacked with the pointer query's
        product with each coverage (and rank) embedding table T, folded
        through the query's layer: q T' = o (T W)' + T b.  One product per
        step then scores them all; made once per decoding (or batch)."""
        w, b = self.ptr_out.weight, self.ptr_out.bias
        tables = [self.cov_subject.weight, self.cov_object.weight, *([self.order.weight] if self.cfg.order_rank else [])]
        return (torch.cat([self.fixed.weight, *(t @ w for t in tables)]),
                torch.cat([self.fixed.bias, *(t @ b for t in tables)]))

    def _readout(self, enc: dict[str, Tensor], h: Tensor, cov: Tensor, pointers: bool = True,
                 head: tuple[Tensor, Tensor] | None = None) -> Tensor:
        """Logits (B, T, N_FIXED + E) from the generator's outputs (B, T, 2H)
        and the coverage before each step (B, T, E, 2).  An object's key is
        its encoding plus embeddings of its coverage (and rank); scoring
        each embedding table against the query once and gathering is the
        same sum as building every key, without (B, T, E, 2H) tensors.
        `pointers=False` scores the fixed symbols only (the pointers' logits
        are -inf): at a verb's step the grammar leaves no pointer anyway.
        `head`: `_head()`, when the caller made it already."""
        c_obj = self.att_obj.forward(h, enc["obj"], enc["obj_proj"], enc["obj_mask"])  # (B, T, 2H)
        c_com = self.att_com.forward(h, enc["com"], enc["com_proj"], enc["com_mask"])  # (B, T, 2H)
        c = cov.clamp(max=self.cfg.max_count).long()  # (B, T, E, 2)
        reads = [h, c_obj, c_com]
        rank = None
        if self.cfg.order_rank and (pointers or self.att_ent is not None):
            rank = self._rank(enc["occ_pos"], cov[..., 1])  # (B, T, E)
        if self.att_ent is not None:  # this one needs the keys themselves
            keys = enc["entries"].unsqueeze(1) + self.cov_subject(c[..., 0]) + self.cov_object(c[..., 1])
            if rank is not None:
                keys = keys + self.order(rank)  # (B, T, E, 2H)
            reads.append(self.att_ent(h, keys, self.att_ent.k(keys), enc["entry_mask"]))  # (B, T, 2H)
        o = torch.tanh(linear(self.out, self._dropped(torch.cat(reads, dim=-1))))  # (B, T, 2H)
        waiting = ((cov[..., 1] == 0) & enc["entry_mask"].unsqueeze(1)).to(o.dtype)  # (B, T, E)
        if "unserved" in enc:  # what the command named (and what is listed) that no behaviour has served yet
            o = o + torch.bmm(waiting, enc["unserved"])  # (B, T, 2H)
        if self.cfg.waiting_max:  # whether anything of a kind still waits: -1 where nothing does
            feats = enc["waiting_feats"].unsqueeze(1).masked_fill(waiting.unsqueeze(-1) == 0, -1.0)  # (B, T, E, 2H)
            o = o + linear(self.waiting_out, feats.max(2).values)  # (B, T, 2H)
        if "table_named" in enc:
            o = o + enc["table_named"].unsqueeze(1)  # (B, T, 2H)
        # the fixed symbols' scores, then the pointer query against each coverage (and rank) embedding
        tables = F.linear(o, *(head if head is not None else self._head()))  # (B, T, N_FIXED + 2 n [+ MAX_RANK + 2])
        fixed = tables[..., :N_FIXED]
        if not pointers:
            return torch.cat([fixed, fixed.new_full((*fixed.shape[:-1], cov.size(-2)), float("-inf"))], dim=-1)
        n = self.cfg.max_count + 1
        ptr_logits = torch.bmm(o, enc["ptr_keys"].transpose(1, 2)) + enc["ptr_bias"].unsqueeze(1)  # (B, T, E)
        ptr_logits = ptr_logits + tables[..., N_FIXED:N_FIXED + n].gather(2, c[..., 0])  # (B, T, E)
        ptr_logits = ptr_logits + tables[..., N_FIXED + n:N_FIXED + 2 * n].gather(2, c[..., 1])
        if rank is not None:
            ptr_logits = ptr_logits + tables[..., N_FIXED + 2 * n:].gather(2, rank)
        if "occ" in enc:
            # the occurrence the next grasp of this name takes (grasps count as objects); none left: 0
            q = linear(self.ptr_out, o)  # (B, T, 2H)
            occ = enc["occ"]  # (B, E, K, 2H)
            nxt = cov[..., 1].long().clamp(max=occ.size(2) - 1)  # (B, T, E)
            per_occ = torch.einsum("btd,bekd->btek", q, occ)  # (B, T, E, K)
            ptr_logits = ptr_logits + per_occ.gather(3, nxt.unsqueeze(-1)).squeeze(-1)
        ptr_logits = ptr_logits.masked_fill(~enc["entry_mask"].unsqueeze(1), float("-inf"))
        return torch.cat([fixed, ptr_logits], dim=-1)

    def _advance(self, enc: dict[str, Tensor], prev: Tensor, h: Tensor) -> Tensor:
        """The generator's new state (B, state_size) after previous symbols (B,)."""
        x = self._dropped(self._inputs(enc, prev.unsqueeze(1)).squeeze(1))  # (B, emb)
        if isinstance(self.cell, nn.GRUCell):  # torch's cell itself, without the module call per step
            c = self.cell
            return torch.gru_cell(x, h, c.weight_ih, c.weight_hh, c.bias_ih, c.bias_hh)
        out: Tensor = self.cell(x, h)
        return out

    def _step(self, enc: dict[str, Tensor], prev: Tensor, h: Tensor, cov: Tensor, pointers: bool = True,
              head: tuple[Tensor, Tensor] | None = None) -> tuple[Tensor, Tensor]:
        """One generator step: previous symbols (B,) -> logits (B, N_FIXED + E), new state."""
        state = self._advance(enc, prev, h)  # (B, state_size)
        logits = self._readout(enc, state[:, : self.h2].unsqueeze(1), cov.unsqueeze(1), pointers, head).squeeze(1)
        return logits, state

    def forward(self, batch: dict[str, Tensor], mode: str = "command") -> tuple[Tensor, Tensor | None]:
        """Teacher-forced logits (B, T, N_FIXED + E) and the loss when targets
        are given: what `_step` computes one symbol at a time, over the whole
        plan at once."""
        enc = self.encode(batch, mode)
        target = batch["target"]  # (B, T), padded with -100
        sym = target.clamp(min=0)  # padding reads as <eos>, as the steps after the end would see it
        prev = torch.cat([torch.full_like(sym[:, :1], EOS), sym[:, :-1]], dim=1)  # <eos> doubles as start of plan
        h = self._recur(self._dropped(self._inputs(enc, prev)), enc["h0"])  # (B, T, 2H)
        out = self._readout(enc, h, self._coverage(prev, enc["entry_mask"].size(1)))
        loss = F.cross_entropy(out.reshape(-1, out.size(-1)), target.reshape(-1), ignore_index=-100)
        return out, loss

    def hall_loss(self, batch: dict[str, Tensor]) -> Tensor:
        """Eq. (4): the squared distance between E_com's and E_hall's last states."""
        with torch.no_grad():
            _, com_h = self.e_com(self.words(batch["com"], batch.get("com_ng")), batch["com_len"])
        _, hall_h = self.e_hall(self.words(batch["obj"], batch.get("obj_ng")), batch["obj_len"])
        loss: Tensor = ((com_h - hall_h) ** 2).sum(-1).mean()
        return loss

    @torch.no_grad()
    def generate(self, batch: dict[str, Tensor], mode: str = "command", constrained: bool = True,
                 prefix: Tensor | None = None, beam: int = 1) -> Tensor:
        """Decoding -> symbols (B, T), ending with <eos>: greedy, or with
        `beam` > 1 a beam search keeping the most probable whole plan.
        `prefix` (B, P) symbols are fed first (the user's behaviours,
        teacher-forced); the result holds only what follows them."""
        enc = self.encode(batch, mode)
        typed = "typed_subject" in batch and constrained
        if typed:  # typed decoding's masks travel with the rows (beam copies, finished rows dropped)
            enc = enc | additive({k: batch[k] for k in ("typed_subject", "typed_verb", "typed_object")},
                                 enc["h0"].device)
        if beam > 1:  # every example becomes `beam` rows, side by side
            enc = {k: v.repeat_interleave(beam, 0) for k, v in enc.items()}
            prefix = prefix.repeat_interleave(beam, 0) if prefix is not None else None
        b = enc["h0"].size(0)
        h = enc["h0"]
        dev = h.device
        prev = torch.full((b,), EOS, dtype=torch.long, device=dev)
        pos = 0  # every row's place in its triple: all rows move through the triples in step
        subject = torch.zeros(b, dtype=torch.long, device=dev)
        verb = torch.zeros(b, dtype=torch.long, device=dev)
        cov = torch.zeros(*enc["entry_mask"].shape, 2, device=dev)
        if prefix is not None:
            for t in range(prefix.size(1)):
                h = self._advance(enc, prev, h)  # teacher-forced: the scores are not needed
                prev = prefix[:, t]
                cov = self._count(cov, prev, t % 3)
            pos = prefix.size(1) % 3
        done = torch.zeros(b, dtype=torch.bool, device=dev)
        # only each example's first row is live at the start, or the beam would hold copies
        scores = torch.zeros(b // beam, beam, device=dev)
        scores[:, 1:] = float("-inf")
        scores = scores.flatten()  # (B * beam,)
        out: list[Tensor] = []
        # greedy: finished rows leave the batch, and their symbols wait in `res`
        res = torch.full((b, self.cfg.max_steps), EOS, dtype=torch.long, device=dev)
        rows, steps = torch.arange(b, device=dev), 0
        table, one_object = grammar_table(N_FIXED + enc["entry_mask"].size(1), dev)
        head = self._head()
        for t in range(self.cfg.max_steps):
            # the object of a one-object verb is its subject: the grammar leaves one symbol, so greedy
            # decoding needs only the new state, not the step's scores
            forced = beam == 1 and constrained and pos == 2 and bool(one_object[verb.clamp(max=N_FIXED - 1)].all())
            if forced:
                h = self._advance(enc, prev, h)
                logits = None
            else:
                logits, h = self._step(enc, prev, h, cov, pointers=not (constrained and pos == 1), head=head)
                if constrained:
                    logits = logits + grammar_mask(table, one_object, pos, subject, verb)
                if typed:
                    logits = logits + typed_mask(enc, pos, subject, verb)
            if beam == 1:
                nxt = torch.where(done, torch.full_like(prev, EOS), subject if logits is None else logits.argmax(-1))
                res[rows, t] = nxt
            else:
                assert logits is not None
                logp = F.log_softmax(logits, dim=-1)  # (B*k, V)
                # a row the masks leave no symbol is NaN: make it -inf, or topk would rank it first
                logp = logp.nan_to_num(nan=float("-inf"))
                ended = torch.full_like(logp, float("-inf"))
                ended[:, EOS] = 0.0
                logp = torch.where(done.unsqueeze(-1), ended, logp)  # a finished plan stays as it is
                v = logp.size(-1)
                top, idx = (scores.unsqueeze(-1) + logp).view(-1, beam * v).topk(beam, dim=-1)  # (B, k)
                src = (idx // v + torch.arange(idx.size(0), device=dev).unsqueeze(-1) * beam).flatten()
                nxt, scores = (idx % v).flatten(), top.flatten()
                h, cov, subject, verb, done = h[src], cov[src], subject[src], verb[src], done[src]
                out = [o[src] for o in out]
                out.append(nxt)
            steps = t + 1
            if pos == 0:
                subject = nxt
            elif pos == 1:
                verb = nxt
            done = done | (nxt == EOS)
            if beam > 1:  # a hypothesis of no probability (more rows than plans) is over, not decoded to the limit
                done = done | scores.isneginf()
            if bool(done.all()):
                break
            cov = self._count(cov, nxt, pos)
            prev, pos = nxt, (pos + 1) % 3
            if beam == 1 and int(done.sum()) * 4 >= done.numel():  # a quarter has ended: drop those rows
                live = ~done
                enc = {k: v[live] for k, v in enc.items()}
                rows, h, cov, prev, subject, verb, done = (
                    x[live] for x in (rows, h, cov, prev, subject, verb, done))
        if beam == 1:
            return res[:, :steps]
        return torch.stack(out, dim=1)[::beam]  # topk sorts: each example's first row is its best
