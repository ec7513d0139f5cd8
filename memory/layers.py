"""The layers the episodic memory's network is built of, beside torch's own:
an SRU (Lei et al. 2018) for the encoders and the generator, an LSTM cell
with its state packed as one tensor, Bahdanau attention for many queries at
once, a linear call without the module call's overhead, and the relevance
stage's self-attention over the listed objects (`memory/relevance.py`)."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn


def linear(layer: nn.Linear, x: Tensor) -> Tensor:
    """`layer(x)` without the module call, which costs as much as the product
    itself at one decoding step of one command."""
    return F.linear(x, layer.weight, layer.bias)


class SRU(nn.Module):
    """The Simple Recurrent Unit (Lei et al. 2018), one bidirectional layer:
    every matrix product runs over the whole sequence at once, and only an
    element-wise recurrence is left to the time loop."""

    def __init__(self, inp: int, hidden: int) -> None:
        super().__init__()
        self.hidden = hidden
        self.w = nn.Linear(inp, 2 * 4 * hidden)  # candidate, forget, reset, highway input; both directions
        self.v = nn.Parameter(torch.zeros(2, 2, hidden))  # peephole weights of forget and reset gates

    def forward(self, x: Tensor, lengths: Tensor) -> tuple[Tensor, Tensor]:
        b, t, _ = x.shape
        u = self.w(x).view(b, t, 2, 4, self.hidden)  # (B, T, dir, 4, H)
        valid = (torch.arange(t, device=x.device).unsqueeze(0) < lengths.to(x.device).unsqueeze(1))  # (B, T)
        outs, lasts = [], []
        for d in range(2):
            c = x.new_zeros(b, self.hidden)
            hs: list[Tensor] = [x.new_zeros(0)] * t
            steps = range(t) if d == 0 else range(t - 1, -1, -1)
            for i in steps:
                cand, f_in, r_in, hw = u[:, i, d].unbind(1)  # (B, H) each
                f = torch.sigmoid(f_in + self.v[d, 0] * c)
                r = torch.sigmoid(r_in + self.v[d, 1] * c)
                c_new = f * c + (1 - f) * cand
                c = torch.where(valid[:, i].unsqueeze(-1), c_new, c)  # padding leaves the state alone
                hs[i] = r * torch.tanh(c) + (1 - r) * hw
            outs.append(torch.stack(hs, dim=1) * valid.unsqueeze(-1))  # (B, T, H)
            lasts.append(torch.tanh(c))
        return torch.cat(outs, dim=-1), torch.cat(lasts, dim=-1)  # (B, T, 2H), (B, 2H)


class SRUCell(nn.Module):
    """The SRU's recurrence for the generator, one step at a time; the state
    is (h, c) packed side by side so the generator code stays cell-agnostic."""

    def __init__(self, inp: int, hidden: int) -> None:
        super().__init__()
        self.hidden = hidden
        self.w = nn.Linear(inp, 4 * hidden)
        self.v = nn.Parameter(torch.zeros(2, hidden))

    def forward(self, x: Tensor, state: Tensor) -> Tensor:
        c = state[:, self.hidden:]
        cand, f_in, r_in, hw = self.w(x).chunk(4, dim=-1)  # (B, H) each
        f = torch.sigmoid(f_in + self.v[0] * c)
        r = torch.sigmoid(r_in + self.v[1] * c)
        c = f * c + (1 - f) * cand
        return torch.cat([r * torch.tanh(c) + (1 - r) * hw, c], dim=-1)  # (B, 2H): h, c


class LSTMCell(nn.Module):
    """nn.LSTMCell with (h, c) packed side by side as one state tensor."""

    def __init__(self, inp: int, hidden: int) -> None:
        super().__init__()
        self.hidden = hidden
        self.cell = nn.LSTMCell(inp, hidden)

    def forward(self, x: Tensor, state: Tensor) -> Tensor:
        h, c = self.cell(x, (state[:, : self.hidden], state[:, self.hidden:]))
        return torch.cat([h, c], dim=-1)


class Attention(nn.Module):
    """Bahdanau (additive) attention for T queries at once; the keys are
    shared by every query (B, W, key) or one set per query (B, T, W, key)."""

    def __init__(self, query: int, key: int, dim: int) -> None:
        super().__init__()
        self.q, self.k, self.v = nn.Linear(query, dim, bias=False), nn.Linear(key, dim), nn.Linear(dim, 1, bias=False)

    def forward(self, query: Tensor, keys: Tensor, projected: Tensor, mask: Tensor) -> Tensor:
        shared = keys.dim() == 3
        proj = projected.unsqueeze(1) if shared else projected  # (B, 1 or T, W, dim)
        q = F.linear(query, self.q.weight)  # (B, T, dim); functional: no module-call overhead per step
        scores = F.linear(torch.tanh(proj + q.unsqueeze(2)), self.v.weight).squeeze(-1)  # (B, T, W)
        weights = F.softmax(scores.masked_fill(~mask.unsqueeze(1), float("-inf")), dim=-1)  # (B, T, W)
        if shared:
            return torch.bmm(weights, keys)  # (B, T, key)
        return (weights.unsqueeze(-1) * keys).sum(2)  # (B, T, key)


class RelevanceNet(nn.Module):
    """Per distinct object, the logit of its being named by the plan (B, E):
    a per-object layer over its encoding, its words and the command, then
    self-attention among the objects (pre-norm: the post-norm stack learnt
    next to nothing in four epochs here).  `marked`: each object also says
    whether the user's part names it, for user mode, where no command tells
    the task and what the user handled does."""

    def __init__(self, h2: int, emb: int, width: int = 128, heads: int = 4, layers: int = 2,
                 marked: bool = False) -> None:
        super().__init__()
        self.inp, self.words, self.com = nn.Linear(h2, width), nn.Linear(emb, width), nn.Linear(h2, width)
        self.mark = nn.Embedding(2, width) if marked else None
        self.per_object = nn.Sequential(nn.ReLU(), nn.Linear(width, width))
        layer = nn.TransformerEncoderLayer(width, heads, 2 * width, dropout=0.0, batch_first=True, norm_first=True)
        self.mix = nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)
        self.head = nn.Linear(width, 1)
        # untrained, it keeps everything: a network grown with this stage decodes as it did
        nn.init.zeros_(self.head.weight)
        nn.init.constant_(self.head.bias, 8.0)

    def forward(self, entries: Tensor, words: Tensor, com_h: Tensor, entry_mask: Tensor,
                marks: Tensor | None = None) -> Tensor:
        """entries (B, E, 2H), each object's mean word vector (B, E, emb), E_com's (or E_hall's) last
        state (B, 2H); marks (B, E), 1 where the user's part names the object (a `marked` stage only)."""
        x = self.inp(entries) + self.words(words) + self.com(com_h).unsqueeze(1)  # (B, E, W)
        if self.mark is not None and marks is not None:
            x = x + self.mark(marks.long())  # (B, E, W)
        x = self.per_object(x)  # (B, E, W)
        x = self.mix(x, src_key_padding_mask=~entry_mask)  # (B, E, W)
        out: Tensor = self.head(torch.relu(x)).squeeze(-1)  # (B, E)
        return out
