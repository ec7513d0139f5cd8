"""The network, checkpoints, and the training pipeline on a tiny dataset."""

from __future__ import annotations

import random
from dataclasses import replace
from pathlib import Path

import pytest
import torch

from core.language import parse_sequence
from memory import checkpoint
from memory.checkpoint import CheckpointError
from memory.config import MemoryConfig
from memory.dataset import write_splits
from memory.grammar import EOS, N_FIXED
from memory.model import MAX_RANK, NO_POSITION, EpisodicNet
from memory.scoring import Example, evaluate, predict, token_f1
from memory.train import TrainConfig, batches, load_examples, train
from memory.user_phase import train_user, unspoken_pairs
from memory.vocab import NO_MODIFIER, Vocab, collate, plan_symbols, symbols_to_plan

OBJECTS = ("green pot", "yellow pot", "big pot", "red sprinkler")
PLAN = (("red sprinkler", "grasp", "red sprinkler"), ("red sprinkler", "pour", "yellow pot"),
        ("red sprinkler", "locate", "red sprinkler"))


@pytest.fixture(scope="module")
def vocab() -> Vocab:
    return Vocab.build(["water the yellow pot"])


def test_symbols_round_trip() -> None:
    syms = plan_symbols(PLAN, OBJECTS)
    assert syms[0] == N_FIXED + 3 and len(syms) == 9
    plan, ok = symbols_to_plan([*syms, EOS], OBJECTS)
    assert ok and plan == list(PLAN)


def test_repeated_objects_share_one_pointer() -> None:
    objs = ("red arc toy", "red arc toy", "toy box a")
    assert plan_symbols([("red arc toy", "grasp", "red arc toy")], objs)[0] == N_FIXED


def test_forward_shapes_and_loss(vocab: Vocab) -> None:
    net = EpisodicNet(MemoryConfig(vocab_size=len(vocab)))
    batch = collate(vocab, [("water the yellow pot", OBJECTS, PLAN), ("water them", OBJECTS[:2] + OBJECTS[3:], ())])
    logits, loss = net(batch)
    assert logits.shape == (2, 10, N_FIXED + 4)  # 9 symbols + end; 4 distinct objects
    assert loss is not None and loss.item() > 0


def test_constrained_decoding_is_well_formed_even_untrained(vocab: Vocab) -> None:
    torch.manual_seed(0)
    net = EpisodicNet(MemoryConfig(vocab_size=len(vocab), max_steps=30))
    examples = [Example(c, OBJECTS, ()) for c in ("water the yellow pot", "hello", "make toast")]
    for mode in ("command", "hall", "zero"):
        for plan, ok in predict(net, vocab, examples, mode=mode):
            assert ok
            assert all(b.subject in (*OBJECTS, "button") and b.object in (*OBJECTS, "table", "button") for b in plan)
            assert all(b.subject == b.object for b in plan if b.verb in ("grasp", "release", "push", "wait"))


def test_token_f1() -> None:
    assert token_f1(list(PLAN), list(PLAN)) == 1.0
    assert token_f1([], []) == 1.0
    assert 0 < token_f1(list(PLAN[:1]), list(PLAN)) < 1


def test_checkpoint_round_trip_and_corruption(tmp_path: Path, vocab: Vocab) -> None:
    net = EpisodicNet(MemoryConfig(vocab_size=len(vocab)))
    path = tmp_path / "m.pt"
    checkpoint.save(path, net, vocab, {"val": {"em": 0.5}})
    loaded, v2, payload = checkpoint.load(path)
    assert v2 == vocab and payload["metrics"]["val"]["em"] == 0.5
    assert all(torch.equal(a, b) for a, b in zip(net.state_dict().values(), loaded.state_dict().values(), strict=True))
    with pytest.raises(CheckpointError, match="no such checkpoint"):
        checkpoint.load(tmp_path / "missing.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint at all")
    with pytest.raises(CheckpointError, match=r"junk\.pt: not a readable checkpoint"):
        checkpoint.load(tmp_path / "junk.pt")
    payload = torch.load(path, weights_only=True)
    payload["state"]["fixed.bias"] += 1.0
    torch.save(payload, tmp_path / "tampered.pt")
    with pytest.raises(CheckpointError, match="checksum mismatch"):
        checkpoint.load(tmp_path / "tampered.pt")


@pytest.mark.slow
def test_training_pipeline_on_a_tiny_dataset(tmp_path: Path) -> None:
    """CI's proof of the pipeline: a tiny model, one epoch of each phase."""
    write_splits(tmp_path / "data", seed=5, size=900, held_out_size=50)
    out = tmp_path / "tiny.pt"
    metrics = train(TrainConfig(data=tmp_path / "data", out=out, epochs=2, hall_epochs=1, user_epochs=1,
                                relevance_epochs=2, user_relevance_epochs=2, batch=32, val=100))
    assert out.exists()
    phases = [h["phase"] for h in metrics["history"]]
    assert phases == ["main", "main", "hall", "user", "relevance", "relevance", "user_relevance", "user_relevance"]
    # it learns: the first epoch starts near a uniform guess (about 3 nats), the second is well below it
    assert metrics["history"][1]["train_loss"] < 0.7 * metrics["history"][0]["train_loss"]
    for stage in (metrics["history"][4:6], metrics["history"][6:]):
        first, second = (h["relevance_loss"] for h in stage)
        assert second < first
    net, vocab, _ = checkpoint.load(out)
    result = evaluate(net, vocab, [Example("water the yellow pot", OBJECTS, PLAN)])
    assert result["well_formed"] == 1.0


def test_the_user_phase_leaves_command_mode_as_it_was(tmp_path: Path) -> None:
    """It trains E_hall alone: every command gets the plan it got before."""
    write_splits(tmp_path / "data", seed=6, size=400, held_out_size=20)
    cfg = TrainConfig(data=tmp_path / "data", out=tmp_path / "t.pt", epochs=1, hall_epochs=0, user_epochs=0,
                      batch=32, val=40)
    train(cfg)
    net, vocab, _ = checkpoint.load(cfg.out)
    batch = collate(vocab, [("water the yellow pot", OBJECTS, PLAN), ("make me a cereal", OBJECTS, PLAN)], net.cfg)
    before, _ = net.eval()(batch)
    hall_before = [t.detach().clone() for t in net.e_hall.parameters()]
    pairs = load_examples(cfg.data / "train.tsv")
    rows = train_user(net, vocab, pairs, unspoken_pairs(pairs, 0), replace(cfg, user_epochs=1), random.Random(0), 0.0,
                      batches)
    assert [r["phase"] for r in rows] == ["user"]
    after, _ = net.eval()(batch)
    assert torch.equal(before, after)
    assert any(not torch.equal(a, b) for a, b in zip(hall_before, net.e_hall.parameters(), strict=True))
    assert all(t.requires_grad for t in net.parameters())  # the next phase or a fine-tune can train them all


@pytest.mark.slow
def test_user_rounds_train_the_user_phase_and_its_stage_in_turn(tmp_path: Path) -> None:
    # the shipped recipe in one command: each round trains E_hall on the lists user mode's stage cut last,
    # then the stage on E_hall as it became
    write_splits(tmp_path / "data", seed=6, size=400, held_out_size=20)
    cfg = TrainConfig(data=tmp_path / "data", out=tmp_path / "t.pt", epochs=1, hall_epochs=0, user_epochs=1,
                      relevance_epochs=1, user_relevance_epochs=1, user_rounds=2, batch=32, val=40)
    metrics = train(cfg)
    after_main = [(h["phase"], h.get("round")) for h in metrics["history"] if h["phase"] != "main"]
    assert after_main == [("user", 1), ("relevance", None), ("user_relevance", 1), ("user", 2), ("user_relevance", 2)]


@pytest.mark.slow
def test_training_resumes_after_the_last_finished_epoch(tmp_path: Path) -> None:
    import random

    from memory.train import _train_main, load_examples

    write_splits(tmp_path / "data", seed=6, size=500, held_out_size=10)
    examples = load_examples(tmp_path / "data" / "train.tsv")
    vocab = Vocab.build([e.command for e in examples])
    cfg = TrainConfig(data=tmp_path / "data", out=tmp_path / "m.pt", epochs=1, batch=32, patience=5)
    _train_main(cfg, vocab, examples[50:], examples[:50], random.Random(0), 0.0, 1, 0)
    again = TrainConfig(data=cfg.data, out=cfg.out, epochs=2, batch=32, patience=5, resume=True)
    _train_main(again, vocab, examples[50:], examples[:50], random.Random(0), 0.0, 1, 0)
    assert [h["epoch"] for h in again.history] == [1, 2]


@pytest.mark.slow
def test_data_parallel_training_with_two_processes(tmp_path: Path) -> None:
    import subprocess
    import sys

    write_splits(tmp_path / "data", seed=4, size=600, held_out_size=10)
    torchrun = Path(sys.executable).with_name("torchrun")
    cmd = [str(torchrun), "--nproc_per_node", "2", "--master_port", "29533", "-m", "memory.train",
           "--data", str(tmp_path / "data"), "--out", str(tmp_path / "ddp.pt"), "--epochs", "1",
           "--hall-epochs", "1", "--user-epochs", "0", "--batch", "32"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    _, _, payload = checkpoint.load(tmp_path / "ddp.pt")
    assert payload["metrics"]["world_size"] == 2


ALL_FEATURES = {"lexical_match": True, "modifier_match": True, "unserved_pool": True, "coverage_attention": True,
                "occurrence_keys": True, "unspoken_unnamed": True, "order_rank": True,
                "waiting_max": True, "hall_named": True, "table_named": True}


@pytest.mark.parametrize(("cell", "features"), [("gru", {}), ("lstm", {}), ("sru", {}), ("gru", ALL_FEATURES)],
                         ids=["gru", "lstm", "sru", "gru-every-feature"])
def test_every_cell_learns_a_plan_and_decodes_it(vocab: Vocab, cell: str, features: dict[str, bool]) -> None:
    torch.manual_seed(0)
    net = EpisodicNet(MemoryConfig(vocab_size=len(vocab), cell=cell, max_steps=30, **features))
    batch = collate(vocab, [("water the yellow pot", OBJECTS, PLAN)], net.cfg)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    losses: list[float] = []
    learnt = None
    # up to 200 steps, checked every 20: how many it takes moves with the float sums' order (torch's threads)
    for step in range(1, 201):
        net.train()
        _, loss = net(batch)
        assert loss is not None
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(net.parameters(), 1.0)  # as training does
        opt.step()
        losses.append(loss.item())
        if step % 20 == 0:
            _, learnt = net.eval()(batch)  # without dropout: a dropped "yellow" in the last batch names no pot
            if learnt is not None and learnt.item() < losses[0] / 10:
                break
    assert learnt is not None and learnt.item() < losses[0] / 10
    ((plan, ok),) = predict(net, vocab, [Example("water the yellow pot", OBJECTS, ())])
    assert ok and plan == list(PLAN)


def test_beam_of_one_is_greedy_and_wider_beams_stay_well_formed(vocab: Vocab) -> None:
    torch.manual_seed(1)
    net = EpisodicNet(MemoryConfig(vocab_size=len(vocab), max_steps=30))
    examples = [Example(c, OBJECTS, ()) for c in ("water the yellow pot", "hello", "make toast")]
    assert predict(net, vocab, examples, beam=1) == predict(net, vocab, examples)
    for plan, ok in predict(net, vocab, examples, beam=4):
        assert ok
        assert all(b.subject in (*OBJECTS, "button") and b.object in (*OBJECTS, "table", "button") for b in plan)


def test_a_typo_keeps_most_of_its_character_ngrams(vocab: Vocab) -> None:
    from memory.vocab import ngrams

    sprite, typo = set(ngrams("sprite", 4096)), set(ngrams("sprte", 4096))
    assert ngrams("sprite", 4096) == sorted(sprite)  # stable ids, from crc32
    assert len(sprite & typo) >= 3 > len(sprite & set(ngrams("ketchup", 4096)))
    batch = collate(vocab, [("give me sprte", OBJECTS, None)], MemoryConfig(vocab_size=len(vocab)))
    assert batch["com"][0, 2].item() == 1  # <unk> as a word...
    assert batch["com_ng"][0, 2].count_nonzero().item() == len(typo)  # ...but its n-grams stay


def test_memoised_lexical_matches_stay_bounded(monkeypatch: pytest.MonkeyPatch, vocab: Vocab) -> None:
    import memory.vocab

    monkeypatch.setattr(memory.vocab, "MAX_MEMOISED", 3)
    for i in range(10):
        assert vocab.lexical_match(f"water the pot {i}", "pot")[0] == 3
    assert len(vocab.__dict__["_match_cache"]) <= 3
    assert vocab.lexical_match("water the pot 9", "pot") == vocab.lexical_match("water the pot 9", "pot")


def test_ngram_ids_land_on_their_own_token() -> None:
    from memory.vocab import _gram_tensor

    rows = [[[5, 6], [], [7]], [[8, 9, 10]]]  # a word with no n-grams in between, rows of other lengths
    assert _gram_tensor(rows, 4).tolist() == [[[5, 6, 0], [0, 0, 0], [7, 0, 0], [0, 0, 0]],
                                              [[8, 9, 10], [0, 0, 0], [0, 0, 0], [0, 0, 0]]]
    assert _gram_tensor([[], [[]]], 2).shape == (2, 2, 0)


def test_the_network_counts_repeats_past_three(vocab: Vocab) -> None:
    toys = ("red arc toy",) * 5 + ("toy box a",)
    batch = collate(vocab, [("sort the toys", toys, None)], MemoryConfig(vocab_size=len(vocab)))
    assert batch["mult"][0].tolist() == [5, 1]


def test_lexical_match_levels(vocab: Vocab) -> None:
    assert vocab.lexical_match("water the small pot", "small pot") == (3, 3, 3)
    assert vocab.lexical_match("water the small pot", "small flowerpot") == (3, 0, 3)  # its modifier named
    assert vocab.lexical_match("water the small pot", "pot") == (3, 3, NO_MODIFIER)  # only its noun
    assert vocab.lexical_match("water the small pot", "red pot") == (0, 0, 0)
    assert vocab.lexical_match("i want some sprte", "sprite") == (2, 2, NO_MODIFIER)  # a typo away
    assert vocab.lexical_match("i want some sprte", "salt") == (0, 0, NO_MODIFIER)
    assert vocab.lexical_match("", "salt") == (0, 0, NO_MODIFIER)  # user mode: nothing heard
    assert vocab.lexical_match("", "small pot") == (0, 0, 0)


def test_user_mode_sees_every_object_as_a_command_that_names_none(vocab: Vocab) -> None:
    # the generator learnt its keys from commands: in user mode (nothing heard) they must look like a
    # generic command's ("sort the toys"), not like nothing it ever saw
    torch.manual_seed(3)
    cfg = MemoryConfig(vocab_size=len(vocab), max_steps=30, lexical_match=True, modifier_match=True,
                       unspoken_unnamed=True)
    net = EpisodicNet(cfg).eval()
    for m in (net.match_first, net.match_all, net.match_modifier):
        torch.nn.init.normal_(m.weight)  # trained levels differ; zero-initialised ones would hide a mix-up
    objects = ("small pot", "red sprinkler", "salt")
    named = net.encode(collate(vocab, [("water the small pot", objects, None)], cfg))["named"]
    none = net.encode(collate(vocab, [("bring me that", objects, None)], cfg))["named"]
    heard_nothing = net.encode(collate(vocab, [("", objects, None)], cfg), mode="hall")["named"]
    hall_with_words = net.encode(collate(vocab, [("water the small pot", objects, None)], cfg), mode="hall")["named"]
    assert torch.allclose(heard_nothing, none) and torch.allclose(hall_with_words, none)
    assert not torch.allclose(named, none)
    old = EpisodicNet(replace(cfg, unspoken_unnamed=False)).eval()
    old.load_state_dict(net.state_dict())
    assert not old.encode(collate(vocab, [("", objects, None)], cfg), mode="hall")["named"].any()


def test_growing_features_keeps_what_a_network_computes(vocab: Vocab) -> None:
    from memory.train import TrainConfig, grown

    torch.manual_seed(2)
    net = EpisodicNet(MemoryConfig(vocab_size=len(vocab), max_steps=30)).eval()
    everything = TrainConfig(lexical_match=True, modifier_match=True, unserved_pool=True, occurrence_keys=True,
                             order_rank=True, waiting_max=True, hall_named=True, table_named=True)
    bigger = grown(net, everything).eval()
    assert bigger.cfg.lexical_match and bigger.cfg.modifier_match and bigger.cfg.unserved_pool
    assert bigger.cfg.occurrence_keys and bigger.cfg.order_rank and bigger.cfg.waiting_max
    assert bigger.cfg.hall_named and bigger.cfg.table_named
    examples = [("water the yellow pot", OBJECTS, PLAN)]
    a, _ = net(collate(vocab, examples, net.cfg))
    b, _ = bigger(collate(vocab, examples, bigger.cfg))
    assert torch.allclose(a, b)  # the new features start at zero; fine-tuning moves them
    assert grown(bigger, everything) is bigger  # nothing left to add


def test_an_untrained_relevance_stage_keeps_every_object(vocab: Vocab) -> None:
    """A network grown with the stage decodes every list as it did before."""
    from memory.relevance import APPLY_ABOVE, kept
    from memory.train import TrainConfig, grown

    torch.manual_seed(3)
    net = EpisodicNet(MemoryConfig(vocab_size=len(vocab), max_steps=30)).eval()
    bigger = grown(net, TrainConfig(relevance=True)).eval()
    assert bigger.relevance is not None and net.relevance is None
    crowded = OBJECTS + tuple(f"toy {i}" for i in range(APPLY_ABOVE))
    examples = [Example("water the yellow pot", crowded, ()), Example("water the yellow pot", OBJECTS, ())]
    assert kept(bigger, vocab, examples) == examples
    assert predict(net, vocab, examples) == predict(bigger, vocab, examples)


def test_the_relevance_stage_cuts_long_lists_only_to_what_it_keeps(vocab: Vocab) -> None:
    """Every occurrence of a kept name, in list order; short lists whole; a
    list the stage would empty stays whole."""
    from memory.layers import RelevanceNet
    from memory.relevance import APPLY_ABOVE, kept

    class FirstAndLast(RelevanceNet):  # keeps the first and the last distinct name
        def __init__(self, keep: bool) -> None:
            super().__init__(2 * MemoryConfig().hidden, MemoryConfig().emb)
            self.keep = keep

        def forward(self, entries: torch.Tensor, words: torch.Tensor, com_h: torch.Tensor,
                    entry_mask: torch.Tensor, marks: torch.Tensor | None = None) -> torch.Tensor:
            logits = torch.full(entry_mask.shape, -8.0)
            if self.keep:
                last = entry_mask.sum(1) - 1
                logits[:, 0] = 8.0
                logits[torch.arange(len(last)), last] = 8.0
            return logits

    net = EpisodicNet(MemoryConfig(vocab_size=len(vocab), max_steps=30, relevance=True)).eval()
    crowded = ("yellow pot", *(f"toy {i}" for i in range(APPLY_ABOVE)), "red sprinkler", "yellow pot")
    short = Example("water the yellow pot", OBJECTS, ())
    examples = [Example("water the yellow pot", crowded, ()), short]
    net.relevance = FirstAndLast(keep=True)
    assert [e.objects for e in kept(net, vocab, examples)] == [("yellow pot", "red sprinkler", "yellow pot"), OBJECTS]
    net.relevance = FirstAndLast(keep=False)
    assert kept(net, vocab, examples) == examples


def test_user_mode_cuts_long_lists_with_its_own_stage_and_keeps_what_the_user_handled(vocab: Vocab) -> None:
    """In user mode the stage hears which objects the user's part names and
    the cut list keeps them (the generator is fed that part); command mode's
    stage is not asked, and the zero vector decodes whole lists."""
    from memory.layers import RelevanceNet
    from memory.relevance import APPLY_ABOVE, kept

    class NextToMarked(RelevanceNet):  # keeps the object listed after each marked one
        def __init__(self) -> None:
            super().__init__(2 * MemoryConfig().hidden, MemoryConfig().emb, marked=True)

        def forward(self, entries: torch.Tensor, words: torch.Tensor, com_h: torch.Tensor,
                    entry_mask: torch.Tensor, marks: torch.Tensor | None = None) -> torch.Tensor:
            assert marks is not None
            logits = torch.full(entry_mask.shape, -8.0)
            logits[:, 1:][marks[:, :-1] == 1] = 8.0
            return logits

    class FirstOnly(RelevanceNet):  # command mode's stage: keeps the first distinct name
        def __init__(self) -> None:
            super().__init__(2 * MemoryConfig().hidden, MemoryConfig().emb)

        def forward(self, entries: torch.Tensor, words: torch.Tensor, com_h: torch.Tensor,
                    entry_mask: torch.Tensor, marks: torch.Tensor | None = None) -> torch.Tensor:
            logits = torch.full(entry_mask.shape, -8.0)
            logits[:, 0] = 8.0
            return logits

    net = EpisodicNet(MemoryConfig(vocab_size=len(vocab), max_steps=30, relevance=True, user_relevance=True)).eval()
    net.relevance, net.user_relevance = FirstOnly(), NextToMarked()
    crowded = ("red arc toy", "toy box a", *(f"toy {i}" for i in range(APPLY_ABOVE)), "red arc toy")
    prefix = parse_sequence("red arc toy grasp red arc toy red arc toy throw toy box a", crowded)
    user = Example("", crowded, (), prefix=tuple(prefix))
    # the stage keeps "toy box a" (after the marked toy) and "toy 0" (after the marked box)
    assert kept(net, vocab, [user], mode="hall")[0].objects == ("red arc toy", "toy box a", "toy 0", "red arc toy")
    assert kept(net, vocab, [user], mode="zero") == [user]
    assert kept(net, vocab, [Example("sort the toys", crowded, ())])[0].objects == ("red arc toy", "red arc toy")
    # training's user phase reads the lists so cut, less nothing its plan names: "toy 5" was dropped
    from memory.user_phase import as_user_mode_reads

    plan = parse_sequence("red arc toy grasp red arc toy red arc toy throw toy box a "
                          "toy 5 grasp toy 5 toy 5 throw toy box a", crowded)
    read = as_user_mode_reads(net, vocab, [Example("", crowded, tuple(plan), "toys")])[0]
    assert read.objects == ("red arc toy", "toy box a", "toy 0", "toy 5", "red arc toy")


def test_occurrence_keys_tell_the_repeats_of_a_name_apart(vocab: Vocab) -> None:
    # "red toys in list order" with another red toy between two red arc toys: one pointer for both, so
    # the key must say which occurrence the next grasp takes
    objects = ("red arc toy", "red square toy", "red arc toy", "toy box a")
    cfg = MemoryConfig(vocab_size=len(vocab), max_steps=30, occurrence_keys=True)
    batch = collate(vocab, [("sort the toys", objects, None)], cfg)
    occ = batch["occ_pool"][0]  # (E, K, W)
    assert occ.shape[:2] == (3, 3)  # two occurrences at most, then none
    assert occ[:, 2].sum() == 0
    words = [w for w in range(occ.size(-1)) if occ[0, 0, w] > 0]  # the first red arc toy's words
    assert len(words) == 3 and max(words) < 4  # "red arc toy" before the first separator
    assert occ[0, 1].nonzero().min() > occ[1, 0].nonzero().max()  # the second one after the red square toy
    assert occ[1, 1].sum() == 0 and torch.allclose(occ[:, 0].sum(-1), torch.ones(3))
    torch.manual_seed(4)
    net = EpisodicNet(cfg).eval()
    torch.nn.init.eye_(net.occurrence.weight)
    enc = net.encode(batch)
    assert not torch.allclose(enc["occ"][0, 0, 0], enc["occ"][0, 0, 1])


@pytest.mark.parametrize("cell", ["gru", "lstm", "sru"])
def test_teacher_forcing_computes_what_decoding_steps_do(vocab: Vocab, cell: str) -> None:
    # training runs a whole plan at once; decoding runs `_step` one symbol at a time: they must agree, or
    # what training taught is not what decoding asks
    torch.manual_seed(5)
    net = EpisodicNet(MemoryConfig(vocab_size=len(vocab), cell=cell, max_steps=30, **ALL_FEATURES)).eval()
    with torch.no_grad():
        for p in net.parameters():  # the features' zero-initialised weights would hide a mismatch
            p.add_(0.1 * torch.randn_like(p))
    toys = ("red arc toy", "red square toy", "red arc toy", "toy box a")
    toy_plan = [(t, v, t if v == "grasp" else "toy box a") for t in toys[:3] for v in ("grasp", "throw")]
    batch = collate(vocab, [("water the yellow pot", OBJECTS, PLAN), ("sort the toys", toys, toy_plan)], net.cfg)
    logits, _ = net(batch)
    enc = net.encode(batch)
    target = batch["target"]
    prev, h, cov, steps = torch.full_like(target[:, 0], EOS), enc["h0"], torch.zeros(2, 4, 2), []
    with torch.no_grad():
        for t in range(target.size(1)):
            step, h = net._step(enc, prev, h, cov)
            steps.append(step)
            prev = target[:, t].clamp(min=0)
            cov = net._count(cov, prev, torch.full_like(prev, t % 3))
    stepped = torch.stack(steps, dim=1)
    finite = torch.isfinite(stepped)
    assert torch.equal(finite, torch.isfinite(logits))
    assert torch.allclose(logits[finite], stepped[finite], atol=1e-4)


@pytest.mark.parametrize("cell", ["gru", "lstm"])
def test_an_encoder_reads_a_list_alone_as_it_does_in_a_padded_batch(vocab: Vocab, cell: str) -> None:
    # a lone list (one command's) skips packing: its states must be the ones the same list gets in a batch
    torch.manual_seed(8)
    net = EpisodicNet(MemoryConfig(vocab_size=len(vocab), cell=cell)).eval()
    batch = collate(vocab, [("water the yellow pot", OBJECTS, None), ("water it", OBJECTS[:1], None)], net.cfg)
    alone = collate(vocab, [("water the yellow pot", OBJECTS, None)], net.cfg)
    with torch.no_grad():
        states, last = net.e_obj(net.words(batch["obj"], batch["obj_ng"]), batch["obj_len"])
        a_states, a_last = net.e_obj(net.words(alone["obj"], alone["obj_ng"]), alone["obj_len"])
    assert batch["obj_len"][0] == batch["obj"].size(1) > batch["obj_len"][1]
    assert torch.allclose(states[:1], a_states, atol=1e-6) and torch.allclose(last[:1], a_last, atol=1e-6)


def test_a_verbs_step_scores_the_fixed_symbols_as_the_whole_step_does(vocab: Vocab) -> None:
    # decoding skips the pointers' scores where the grammar allows no pointer (a verb's place): the fixed
    # symbols' scores, the ones the verb is picked from, must be the same as a full step's
    torch.manual_seed(7)
    net = EpisodicNet(MemoryConfig(vocab_size=len(vocab), max_steps=30, **ALL_FEATURES)).eval()
    with torch.no_grad():
        for p in net.parameters():
            p.add_(0.1 * torch.randn_like(p))
        batch = collate(vocab, [("water the yellow pot", OBJECTS, None)], net.cfg)
        enc = net.encode(batch)
        prev, cov = torch.tensor([N_FIXED + 3]), torch.zeros(1, 4, 2)
        full, _ = net._step(enc, prev, enc["h0"], cov)
        fixed_only, _ = net._step(enc, prev, enc["h0"], cov, pointers=False)
    assert torch.equal(fixed_only[:, :N_FIXED], full[:, :N_FIXED])
    assert bool(torch.isneginf(fixed_only[:, N_FIXED:]).all()) and bool(torch.isfinite(full[:, N_FIXED:]).all())


def test_order_rank_follows_the_list_past_what_is_served(vocab: Vocab) -> None:
    # "same colour: list order" with a red square toy between two red arc toys: after the first red arc
    # toy the red square toy comes first, then the second red arc toy
    toys = ("red arc toy", "red square toy", "red arc toy", "toy box a")
    batch = collate(vocab, [("sort the toys", toys, None)], MemoryConfig(vocab_size=len(vocab), order_rank=True))
    assert batch["occ_pos"][0].tolist() == [[0, 2, NO_POSITION], [1, NO_POSITION, NO_POSITION],
                                            [3, NO_POSITION, NO_POSITION]]
    served = torch.tensor([[[0, 0, 0], [1, 0, 0], [1, 1, 0], [2, 1, 0]]])  # (1, T, E): times each was an object
    rank = EpisodicNet._rank(batch["occ_pos"], served)[0].tolist()
    assert rank == [[0, 1, 2], [1, 0, 2], [0, MAX_RANK + 1, 1], [MAX_RANK + 1, MAX_RANK + 1, 0]]


def test_e_hall_imagines_how_a_command_would_name_each_object(vocab: Vocab) -> None:
    # the generator picks a drink on request by its name; in user mode nobody says it, so E_hall's head must
    # give the objects what a command's lexical match would, and command mode must never see that head
    torch.manual_seed(6)
    cfg = MemoryConfig(vocab_size=len(vocab), max_steps=30, lexical_match=True, unspoken_unnamed=True, hall_named=True)
    net = EpisodicNet(cfg).eval()
    batch = collate(vocab, [("bring me a cup of coke", ("cup", "pepper", "coke"), None)], cfg)
    assert torch.equal(net.encode(batch, "hall")["named"], net.encode(batch, "zero")["named"])  # starts at zero
    torch.nn.init.normal_(net.hall_named_head.weight)
    hall, command = net.encode(batch, "hall")["named"], net.encode(batch, "command")["named"]
    assert not torch.allclose(hall, net.encode(batch, "zero")["named"])
    assert not torch.allclose(hall[0, 1], hall[0, 2])  # one imagined name per object, from E_hall's own states
    torch.nn.init.normal_(net.hall_named_head.bias)
    assert torch.equal(command, net.encode(batch, "command")["named"])


def test_every_step_hears_whether_the_command_named_the_table(vocab: Vocab) -> None:
    # a tidy goes to the table only when the command says so: "breakfast cereal please" names no place
    torch.manual_seed(7)
    cfg = MemoryConfig(vocab_size=len(vocab), max_steps=30, table_named=True)
    net = EpisodicNet(cfg).eval()
    torch.nn.init.normal_(net.table_match.weight)
    objects = ("corn flake cereal", "fresh milk", "tray")
    commands = ["put the cereal on the table", "put the cereal on the tabel", "breakfast cereal please"]
    batch = collate(vocab, [(c, objects, None) for c in commands], cfg)
    assert batch["table_match"].tolist() == [3, 2, 0]
    told = net.encode(batch)["table_named"]
    assert not torch.allclose(told[0], told[2]) and not torch.allclose(told[1], told[2])
    # with no command to hear, the table is not named, whatever words the batch holds
    assert torch.equal(net.encode(batch, "hall")["table_named"], told[2].expand(3, -1))


def test_user_phase_leaves_out_requests_only_a_command_could_settle() -> None:
    from memory.user_phase import settled

    plan = tuple(parse_sequence("cup grasp cup cup move table cup locate table cup release cup coke grasp coke "
                                "coke pour cup coke locate coke coke release coke", ("cup", "coke")))
    assert settled(Example("bring me coke", ("cup", "pepper", "coke", "bowl"), plan, "drink on request"))
    assert not settled(Example("bring me coke", ("cup", "fanta", "coke"), plan, "drink on request"))
    toys = Example("sort the toys", ("red arc toy", "toy box a"), (), "toys")
    assert settled(toys)
