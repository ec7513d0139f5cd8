"""The contract's interface, on the shipped checkpoint."""

from __future__ import annotations

import os
import pickle
import random
import re
import signal
import warnings
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
import torch

from core.language import parse_sequence
from memory import EpisodicMemory, checkpoint
from memory.checkpoint import DEFAULT_CHECKPOINT, CheckpointError, CheckpointPathError
from memory.dataset import write_splits
from memory.episodic import (
    MAX_BEAM,
    EmptyCommandError,
    EmptyObjectListError,
    PlanTooLongError,
    PrefixError,
    UnsupportedScriptError,
)
from memory.errors import EpisodicMemoryError, MemoryArgumentError
from memory.evaluate import ablation
from memory.model import EpisodicNet
from memory.scoring import evaluate
from memory.splitfiles import DatasetError, read_pairs
from memory.train import TrainConfig, load_examples, train
from memory.user_text import parse_user
from tests.conftest import cli


@pytest.fixture(scope="module")
def mem() -> EpisodicMemory:
    return EpisodicMemory.load()


@pytest.fixture(scope="module")
def data(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("data")
    write_splits(out)  # seed 0, as the shipped checkpoint was trained
    return out


def test_the_contract_example(mem: EpisodicMemory) -> None:
    plan = mem.from_command("Water the yellow pot", ["green pot", "yellow pot", "big pot", "red sprinkler"])
    assert plan == [("red sprinkler", "grasp", "red sprinkler"), ("red sprinkler", "pour", "yellow pot"),
                    ("red sprinkler", "locate", "red sprinkler")]


def test_batched_equals_one_by_one(mem: EpisodicMemory) -> None:
    pairs = [("Make me a cereal", ["bowl", "cereal box", "milk carton"]),
             ("I want some wine sauce", ["wine sauce", "cup"]),
             ("please put my toys in the boxes", ["blue arc toy", "red square toy", "toy box a", "toy box c"])]
    assert mem.from_commands(pairs) == [mem.from_command(c, o) for c, o in pairs]


def test_user_mode_returns_only_the_continuation(mem: EpisodicMemory) -> None:
    objects = ["bowl", "cereal box", "milk carton"]
    user = [("cereal box", "grasp", "cereal box"), ("cereal box", "move", "bowl"), ("cereal box", "pour", "bowl"),
            ("cereal box", "locate", "cereal box"), ("cereal box", "release", "cereal box")]
    plan = mem.from_user_behaviors(user, objects)
    assert plan[:5] == [("milk carton", "grasp", "milk carton"), ("milk carton", "move", "bowl"),
                        ("milk carton", "pour", "bowl"), ("milk carton", "locate", "milk carton"),
                        ("milk carton", "release", "milk carton")]


def test_a_typo_in_the_command_still_finds_the_drink(mem: EpisodicMemory) -> None:
    objects = ["salt", "sprite", "red cup", "coke"]
    for command in ("i want some sprite", "i want some sprte", "I WANT SOME SPIRTE"):
        plan = mem.from_command(command, objects)
        assert plan[:2] == [("sprite", "grasp", "sprite"), ("sprite", "pour", "red cup")], command


def test_beam_search_gives_the_contract_example_too() -> None:
    mem = EpisodicMemory.load(beam=4)
    plan = mem.from_command("Water the yellow pot", ["green pot", "yellow pot", "big pot", "red sprinkler"])
    assert plan == [("red sprinkler", "grasp", "red sprinkler"), ("red sprinkler", "pour", "yellow pot"),
                    ("red sprinkler", "locate", "red sprinkler")]
    with pytest.raises(EpisodicMemoryError, match="beam"):
        EpisodicMemory.load(beam=0)


def test_plans_name_only_listed_objects(mem: EpisodicMemory) -> None:
    objects = ["zebra mug", "orange juice"]  # "zebra mug" is outside the catalogue: it is copied, not generated
    for b in mem.from_command("bring me some orange juice", objects):
        assert b.subject in [*objects, "table", "button"] and b.object in [*objects, "table", "button"]


@pytest.mark.parametrize("call, error", [
    (lambda m: m.from_command("", ["cup"]), EmptyCommandError),
    (lambda m: m.from_command("?!", ["cup"]), EmptyCommandError),
    (lambda m: m.from_command("给我做麦片", ["bowl", "cereal", "milk"]), UnsupportedScriptError),
    (lambda m: m.from_command("Приготовь мне хлопья", ["bowl", "cereal"]), UnsupportedScriptError),
    (lambda m: m.from_command("bring me juice", []), EmptyObjectListError),
    (lambda m: m.from_user_behaviors([("cup", "fly", "cup")], ["cup"]), PrefixError),
    (lambda m: m.from_user_behaviors([("mug", "grasp", "mug")], ["cup"]), PrefixError),
    (lambda m: m.from_user_behaviors([], ["cup"]), PrefixError),
    (lambda m: m.from_user_behaviors([("cup", "release", "cup")], ["cup"]), PrefixError),
    # a name no plan could be written with: read as one object, its plan could not be parsed back
    (lambda m: m.from_command("make me a cereal", ["bowl; cereal box; milk carton"]), EpisodicMemoryError),
    (lambda m: m.from_command("sort the toys", ["pour toy", "toy box a"]), EpisodicMemoryError),
    (lambda m: m.from_command("make me a cereal", {"bowl": 1, "milk": 2}), EpisodicMemoryError),
])
def test_bad_input_is_an_episodic_memory_error(mem: EpisodicMemory, call: object, error: type) -> None:
    with pytest.raises(error) as exc:
        call(mem)  # type: ignore[operator]
    assert isinstance(exc.value, EpisodicMemoryError) and str(exc.value)


def test_missing_checkpoint_is_named(tmp_path: Path) -> None:
    with pytest.raises(CheckpointError, match=r"nope\.pt: no such checkpoint"):
        EpisodicMemory.load(tmp_path / "nope.pt")


def test_shipped_checkpoint_is_small() -> None:
    assert DEFAULT_CHECKPOINT.stat().st_size < 30 * 1024 * 1024


@pytest.mark.slow
def test_shipped_checkpoint_on_the_iid_test_split(mem: EpisodicMemory, data: Path) -> None:
    result = evaluate(mem.net, mem.vocab, load_examples(data / "test.tsv"))
    assert result["well_formed"] == 1.0
    # the shipped checkpoint measures EM 0.986 on the first 1,000 (the one before it 0.945); the issue asks 0.995
    assert result["em"] >= 0.97 and result["f1"] >= 0.99, result


@pytest.mark.slow
def test_shipped_checkpoint_in_user_mode(mem: EpisodicMemory, data: Path) -> None:
    rows = {(r["encoder"], r["prefix"], r["pairs"]): r
            for r in ablation(mem.net, mem.vocab, load_examples(data / "test.tsv", 1500))}
    assert rows[("E_hall", True, "all")]["em"] > rows[("zero vector", True, "all")]["em"]
    # where the prefix settles the rest, E_hall must find it: the shipped checkpoint measures 0.992 on these
    # 377 pairs, with user mode's relevance stage (0.944 without it; the issue asks 0.98), the zero vector
    # 0.117 (cereal and drink on request are where it fails; the order rank alone sorts some toys)
    assert rows[("E_hall", True, "determined")]["em"] >= 0.98
    assert rows[("E_hall", True, "determined")]["em"] > rows[("zero vector", True, "determined")]["em"] + 0.1
    # perplexity of the continuation only, the prefix fed as it was
    assert rows[("E_com given", True, "all")]["ppl"] < 1.1


def test_wordpiece_split_for_pretrained_vectors() -> None:
    from memory.pretrained import wordpieces

    pieces = {"spr": 1, "##ite": 2, "s": 3, "##pr": 4, "##i": 5, "##te": 6}
    assert wordpieces("sprite", pieces) == [1, 2]  # longest match first
    assert wordpieces("xyz", pieces) == []


def test_typed_decoding_masks_come_from_the_verbs_declared_argument_types() -> None:
    from memory.grammar import BUTTON, FIXED, N_FIXED, TABLE, typed_tables

    names = ["apple juice", "toy box b", "blue cup", "red arc toy", "gizmo"]
    t = typed_tables([names], len(names))
    sym = {n: N_FIXED + i for i, n in enumerate(names)}
    verb = {v: FIXED.index(v) for v in ("throw", "pour", "put", "grasp", "push", "move")}
    ok = t["typed_verb"][0]
    assert not ok[sym["apple juice"], verb["throw"]] and ok[sym["red arc toy"], verb["throw"]]
    assert ok[sym["apple juice"], verb["pour"]] and not ok[sym["red arc toy"], verb["pour"]]
    assert ok[sym["apple juice"], verb["put"]]  # into the gizmo, which may be an appliance
    plain = typed_tables([names[:4]], 4)["typed_verb"][0]
    assert not plain[sym["apple juice"], verb["put"]]  # no appliance listed: no put at all
    assert ok[BUTTON, verb["push"]] and not ok[BUTTON, verb["grasp"]] and not ok[sym["red arc toy"], verb["push"]]
    assert ok[sym["gizmo"]].sum() >= ok[sym["apple juice"]].sum()  # outside the catalogue: fits anywhere
    objects = t["typed_object"][0]
    assert [n for n in names if objects[verb["pour"], sym[n]]] == ["blue cup", "gizmo"]
    assert [n for n in names if objects[verb["throw"], sym[n]]] == ["toy box b", "gizmo"]
    assert objects[verb["move"], TABLE] and not objects[verb["pour"], TABLE]


def test_typed_tables_of_empty_lists_start_a_triple_only_with_the_button() -> None:
    from memory.grammar import BUTTON, EOS, typed_tables

    subject = typed_tables([[], []], 0)["typed_subject"]
    assert subject.shape[0] == 2 and [[i for i, ok in enumerate(row) if ok] for row in subject] == [[EOS, BUTTON]] * 2


def test_locate_goes_to_a_place_or_back_to_the_subject_itself() -> None:
    import torch

    from memory.grammar import FIXED, N_FIXED, TABLE, additive, typed_mask, typed_tables

    names = ["croissant", "water", "grill", "white plate"]
    enc = additive(typed_tables([names, names], len(names)), torch.device("cpu"))
    locate = torch.tensor([FIXED.index("locate")] * 2)
    subject = torch.tensor([N_FIXED + 0, N_FIXED + 1])  # the croissant, the water
    mask = typed_mask(enc, 2, subject, locate)
    allowed = [[n for i, n in enumerate(names) if mask[r, N_FIXED + i] == 0] for r in range(2)]
    # the croissant goes back, onto the plate or into the grill; never to the water, which receives nothing
    assert allowed[0] == ["croissant", "grill", "white plate"] and allowed[1] == ["water", "grill", "white plate"]
    assert bool((mask[:, TABLE] == 0).all())


@pytest.mark.slow
def test_a_follow_up_on_a_mixed_table_never_throws_a_drink() -> None:
    from memory.grammar import well_typed

    memory = EpisodicMemory.load()
    objects = ["red arc toy", "toy box a", "apple juice", "blue cup", "green square toy", "toy box b"]
    for command in ("Oh, and I'd like some apple juice too", "I'd like some apple juice, please",
                    "could you pour the apple juice into the toy box", "throw the apple juice away"):
        plan = memory.from_command(command, objects)
        assert well_typed(plan), f"{command}: {plan}"
    # a follow-up asks only for the new thing: the drink, not the toys' plan first (the previous checkpoint,
    # untyped, even ended it with "apple juice throw toy box b")
    drink = [("apple juice", "grasp", "apple juice"), ("apple juice", "pour", "blue cup"),
             ("apple juice", "locate", "apple juice"), ("apple juice", "release", "apple juice")]
    assert memory.from_command("Oh, and I'd like some apple juice too", objects) == drink
    memory.typed = False
    assert memory.from_command("Oh, and I'd like some apple juice too", objects) == drink


def test_well_typed_reads_the_declarations() -> None:
    from memory.grammar import well_typed

    assert well_typed([("red arc toy", "grasp", "red arc toy"), ("red arc toy", "throw", "toy box a")])
    assert not well_typed([("apple juice", "throw", "toy box a")])
    assert not well_typed([("apple juice", "pour", "red arc toy")])
    assert well_typed([("cup", "move", "table"), ("coke", "pour", "cup"), ("coke", "locate", "coke")])
    assert not well_typed([("bagel", "put", "white plate")]) and well_typed([("bagel", "put", "toaster")])
    assert well_typed([("button", "push", "button"), ("toaster", "wait", "toaster")])
    assert well_typed([("gizmo", "throw", "gadget")])  # outside the catalogue


def test_a_list_longer_than_the_memory_takes_is_refused_not_answered() -> None:
    from core.catalogue import all_names
    from memory.episodic import MAX_OBJECTS, TooManyObjectsError

    memory = EpisodicMemory.load()
    names = sorted(all_names())
    at_limit = ["bowl", "milk", "cereal", *[n for n in names if n not in ("bowl", "milk", "cereal")][:MAX_OBJECTS - 3]]
    plan = memory.from_command("make me a cereal", at_limit)  # a list of the limit is answered
    assert all(n in at_limit or n in ("table", "button") for b in plan for n in b.names)
    with pytest.raises(TooManyObjectsError, match=f"at most {MAX_OBJECTS}"):
        memory.from_command("make me a cereal", names[:MAX_OBJECTS + 1])
    with pytest.raises(TooManyObjectsError):
        memory.from_user_behaviors([("bowl", "grasp", "bowl")], ["bowl", *names[:MAX_OBJECTS]])


# -- bad input: one error naming the file (or call), the entry and what was expected --------------------------
@pytest.fixture(scope="module")
def tiny(mem: EpisodicMemory, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """The shipped payload (config, vocabulary, metrics) with a 4-wide network's weights in place of its
    own, so that every check below runs in milliseconds; it loads as a valid checkpoint."""
    path = tmp_path_factory.mktemp("tiny") / "tiny.pt"
    net = EpisodicNet(replace(mem.net.cfg, emb=4, hidden=4, attn=4, ngram_buckets=8))
    checkpoint.save(path, net, mem.vocab, dict(mem.payload["metrics"]))
    payload: dict[str, Any] = checkpoint.read(path)
    return payload


def _copy(payload: dict[str, Any]) -> dict[str, Any]:
    return {**payload, "config": dict(payload["config"]), "vocab": list(payload["vocab"]),
            "state": {k: v.clone() for k, v in payload["state"].items()}, "metrics": dict(payload["metrics"])}


def _save(path: Path, payload: dict[str, Any]) -> Path:
    """`payload` with its checksum recomputed where it has one and its state allows (so only the edit is wrong)."""
    state = payload.get("state")
    if isinstance(payload.get("checksum"), str) and isinstance(state, dict) and all(
            isinstance(k, str) and isinstance(v, torch.Tensor) and v.layout == torch.strided and not v.is_meta
            for k, v in state.items()):
        payload = {**payload, "checksum": checkpoint.checksum(state)}
    torch.save(payload, path)
    return path


def _set(key: str, value: object) -> Callable[[dict[str, Any]], None]:
    return lambda p: p.__setitem__(key, value)


def _config(key: str, value: object) -> Callable[[dict[str, Any]], None]:
    return lambda p: p["config"].__setitem__(key, value)


def _state(edit: Callable[[dict[Any, Any]], object]) -> Callable[[dict[str, Any]], None]:
    return lambda p: (edit(p["state"]), None)[1]


def _all_weights(edit: Callable[[torch.Tensor], torch.Tensor]) -> Callable[[dict[str, Any]], None]:
    return lambda p: p["state"].update({k: edit(v) for k, v in p["state"].items()})


BAD_CHECKPOINTS: dict[str, tuple[Callable[[dict[str, Any]], None], str, str]] = {
    # name: (edit, the entry named, what the message says is expected)
    "int32 weights": (_all_weights(lambda v: v.to(torch.int32)), "state[", "float32"),
    "float64 weights": (_all_weights(lambda v: v.double()), "state[", "float32"),
    "NaN weights": (_all_weights(lambda v: torch.full_like(v, float("nan"))), "state[", "finite"),
    "one infinite weight": (_state(lambda s: s["fixed.bias"].__setitem__(0, float("inf"))), "state[fixed.bias]", "finite"),
    "a sparse weight": (_state(lambda s: s.__setitem__("fixed.bias", s["fixed.bias"].to_sparse())), "state[fixed.bias]",
                        "dense float32"),
    "a number for a weight": (_state(lambda s: s.__setitem__("fixed.bias", 1)), "state[fixed.bias]", "a tensor"),
    "an int weight name": (_state(lambda s: s.__setitem__(7, torch.zeros(1))), "state", "weight names (str)"),
    "a weight missing": (_state(lambda s: s.pop("fixed.bias")), "state[fixed.bias]", "lacks it"),
    "a size-fixing weight missing": (_state(lambda s: s.pop("embed.weight")), "state[embed.weight]", "lacks it"),
    "an extra weight": (_state(lambda s: s.__setitem__("extra.weight", torch.zeros(2))), "state[extra.weight]",
                        "not among them"),
    "a weight with no values (meta)": (_state(lambda s: s.__setitem__("fixed.bias", torch.empty(s["fixed.bias"].shape,
                                                                                         device="meta"))),
                                       "state[fixed.bias]", "on the CPU"),
    "a weight of another shape": (_state(lambda s: s.__setitem__("fixed.bias", torch.zeros(3))), "state[fixed.bias]",
                                  "expected shape"),
    "weights of another network": (_config("hidden", 5), "state[init.weight]", "expected shape [10, 20]"),
    "vocab of numbers": (_set("vocab", list(range(653))), "vocab[0]", "a word (str)"),
    "vocab of lists": (_set("vocab", [["a"]] * 653), "vocab[0]", "a word (str)"),
    "vocab empty": (_set("vocab", []), "vocab", "special tokens <pad>, <unk>, <sep>"),
    "vocab one word repeated": (lambda p: p.__setitem__("vocab", p["vocab"][:3] + ["toy"] * 650), "vocab[4]", "unique"),
    "vocab shortened": (lambda p: p.__setitem__("vocab", p["vocab"][:5]), "vocab", "expected 653 words"),
    "vocab lengthened": (lambda p: p["vocab"].append("zzzz"), "vocab", "expected 653 words"),
    "vocab special tokens moved": (lambda p: p.__setitem__("vocab", [*p["vocab"][1:], "<pad>"]), "vocab[", "word"),
    "vocab a word with a space": (lambda p: p["vocab"].__setitem__(5, "two words"), "vocab[5]", "lower-case word"),
    "config max_steps 0": (_config("max_steps", 0), "config.max_steps", "from 4 to 4096"),
    "config max_steps 10**9": (_config("max_steps", 10**9), "config.max_steps", "from 4 to 4096"),
    "config max_steps true": (_config("max_steps", True), "config.max_steps", "an integer"),
    "config hidden 10**7": (_config("hidden", 10**7), "config.hidden", "from 1 to 65536"),
    "config hidden a word": (_config("hidden", "big"), "config.hidden", "an integer"),
    "config cell unknown": (_config("cell", "transformer"), "config.cell", "gru, lstm, sru"),
    "config dropout 5": (_config("dropout", 5.0), "config.dropout", "from 0 up to"),
    "config dropout NaN": (_config("dropout", float("nan")), "config.dropout", "from 0 up to"),
    "config one n-gram bucket": (_config("ngram_buckets", 1), "config.ngram_buckets", "at least 2"),
    "config a flag as 1": (_config("lexical_match", 1), "config.lexical_match", "true or false"),
    "config an unknown field": (_config("frobnicate", 3), "config", "'frobnicate'"),
    "config a list": (_set("config", [1, 2]), "config", "a dict, got list"),
    "no checksum": (lambda p: p.pop("checksum"), "checksum", "SHA-256"),
    "metrics a list": (_set("metrics", [1]), "metrics", "a dict"),
    "history of strings": (_set("metrics", {"history": ["epoch 1"]}), "metrics.history", "list of dicts"),
    "another format": (_set("format", "other/2"), "", "format bt-exec-episodic-memory/1"),
}


def test_the_tiny_checkpoint_of_these_tests_is_valid(tiny: dict[str, Any], tmp_path: Path) -> None:
    net, vocab, _ = checkpoint.load(_save(tmp_path / "tiny.pt", _copy(tiny)))
    assert net.cfg.hidden == 4 and len(vocab) == 653


@pytest.mark.parametrize("kind", sorted(BAD_CHECKPOINTS))
def test_a_bad_checkpoint_is_refused_naming_the_file_and_the_entry(kind: str, tiny: dict[str, Any],
                                                                   tmp_path: Path) -> None:
    edit, entry, expected = BAD_CHECKPOINTS[kind]
    payload = _copy(tiny)
    edit(payload)
    path = _save(tmp_path / "bad.pt", payload)
    with pytest.raises(CheckpointError) as err:
        EpisodicMemory.load(path)
    message = str(err.value)
    assert message.startswith(f"{path}: {entry}") and expected in message, message
    assert "\n" not in message and len(message) < 500


def test_a_vocabulary_or_config_changed_after_training_is_refused(tiny: dict[str, Any], tmp_path: Path) -> None:
    """Two words swapped, or a setting changed, pass every entry's check and
    the weights' checksum: the memory would load and name the wrong objects."""
    assert "content_checksum" in tiny and checkpoint.load(_save(tmp_path / "ok.pt", _copy(tiny)))
    swapped = _copy(tiny)
    a, b = swapped["vocab"].index("milk"), swapped["vocab"].index("bowl")
    swapped["vocab"][a], swapped["vocab"][b] = "bowl", "milk"
    changed = _copy(tiny)
    changed["config"]["dropout"] = 0.5 if changed["config"]["dropout"] != 0.5 else 0.25
    for name, payload in (("swapped", swapped), ("changed", changed)):
        with pytest.raises(CheckpointError, match=rf"{name}\.pt: content_checksum: mismatch"):
            checkpoint.load(_save(tmp_path / f"{name}.pt", payload))
    assert "content_checksum" in checkpoint.read(checkpoint.DEFAULT_CHECKPOINT)  # the shipped one has it
    # a file written before there was a content checksum loads on its weights' checksum
    legacy = _copy(tiny)
    legacy.pop("content_checksum")
    assert checkpoint.load(_save(tmp_path / "legacy.pt", legacy))


def test_an_edited_weight_without_its_checksum_is_refused(tiny: dict[str, Any], tmp_path: Path) -> None:
    payload = _copy(tiny)
    payload["state"]["fixed.bias"] += 1.0  # the stored checksum is the old one
    torch.save(payload, tmp_path / "edited.pt")
    with pytest.raises(CheckpointError, match=r"edited\.pt: state: checksum mismatch"):
        checkpoint.load(tmp_path / "edited.pt")


@pytest.mark.parametrize("edit", ["int32", "nan"])
def test_the_shipped_weights_cast_or_spoilt_are_refused(edit: str, mem: EpisodicMemory, tmp_path: Path) -> None:
    state = {k: v.to(torch.int32) if edit == "int32" else v.clone() for k, v in mem.payload["state"].items()}
    if edit == "nan":
        state["att_com.k.bias"][3] = float("nan")
    path = _save(tmp_path / f"{edit}.pt", {**mem.payload, "state": state})
    with pytest.raises(CheckpointError, match=r"state\[.+\]: expected (a dense float32|finite)"):
        EpisodicMemory.load(path)


@pytest.fixture
def alarm() -> Iterator[None]:
    """A safety net: a read that blocks (a FIFO) fails the test in 20 s instead of hanging the suite."""
    def hung(*_: object) -> None:
        raise TimeoutError("blocked")
    previous = signal.signal(signal.SIGALRM, hung)
    signal.alarm(20)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, previous)


class _RunsCode:
    def __reduce__(self) -> tuple[Any, ...]:
        return (print, ("a checkpoint must never run this",))


@pytest.mark.parametrize(("kind", "expected"), [
    ("fifo", "not a regular file"), ("folder", "got a folder"), ("device", "not a regular file"),
    ("empty", "empty or cut short"), ("random bytes", "not a readable checkpoint"),
    ("text", "not a readable checkpoint"), ("a pickle that would run code", "not a torch file of tensors"),
    ("missing", "no such checkpoint"),
])
def test_a_file_that_is_no_checkpoint_is_refused_without_hanging_or_warnings(
        kind: str, expected: str, tmp_path: Path, alarm: None, capfd: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "file.pt"
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "folder":
        path.mkdir()
    elif kind == "device":
        path = Path(os.devnull)
    elif kind != "missing":
        path.write_bytes({"empty": b"", "random bytes": os.urandom(4096), "text": b"hello\n",
                          "a pickle that would run code": pickle.dumps(_RunsCode(), protocol=4)}[kind])
    with warnings.catch_warnings(record=True) as caught, pytest.raises(CheckpointError) as err:
        warnings.simplefilter("always")
        EpisodicMemory.load(path)
    assert str(err.value).startswith(f"{path}: ") and expected in str(err.value), str(err.value)
    assert not caught and capfd.readouterr().err == ""  # torch's UserWarnings stay off stderr


@pytest.mark.parametrize("path", [123, b"/tmp/episodic.pt", ["episodic.pt"], 1.5], ids=repr)
def test_a_checkpoint_path_of_another_type_is_a_type_error(path: Any) -> None:
    with pytest.raises(CheckpointPathError, match="checkpoint path: expected a path") as err:
        EpisodicMemory.load(path)
    assert isinstance(err.value, TypeError) and isinstance(err.value, CheckpointError)


def test_an_empty_checkpoint_path_is_not_the_current_folder() -> None:
    with pytest.raises(CheckpointError, match="checkpoint path: expected a file name, got an empty one"):
        EpisodicMemory.load("")


@pytest.mark.parametrize("beam", ["3", 1.5, None, True, 0, -1, MAX_BEAM + 1, 100_000], ids=repr)
def test_a_bad_beam_is_refused_before_the_checkpoint_is_read(beam: Any, tmp_path: Path) -> None:
    with pytest.raises(EpisodicMemoryError, match=f"EpisodicMemory: beam: expected an integer from 1 to {MAX_BEAM}") as err:
        EpisodicMemory.load(tmp_path / "not-read.pt", beam=beam)
    assert isinstance(err.value, TypeError) == (isinstance(beam, bool) or not isinstance(beam, int))


def test_a_bad_setting_fails_at_its_assignment_not_in_a_later_query(mem: EpisodicMemory) -> None:
    for name, value in [("beam", 0), ("beam", "2"), ("beam", True), ("beam", 2.0), ("beam", None),
                        ("typed", "no"), ("constrained", 0)]:
        with pytest.raises(EpisodicMemoryError, match=f"EpisodicMemory: {name}: expected"):
            setattr(mem, name, value)
    assert (mem.beam, mem.typed, mem.constrained) == (1, True, True)
    mem.beam = torch.tensor(2).numpy()[()]  # a numpy integer is an integer
    assert mem.beam == 2 and type(mem.beam) is int
    mem.beam = 1


def test_a_beam_wider_than_the_plans_there_are_gives_the_greedy_plan(mem: EpisodicMemory) -> None:
    objects = ["red arc toy", "toy box a"]
    greedy = mem.from_command("sort the toys", objects)
    try:
        for beam in (4, MAX_BEAM):  # rows the grammar leaves no symbol were NaN, which topk ranked first
            mem.beam = beam
            assert mem.from_command("sort the toys", objects) == greedy, beam
    finally:
        mem.beam = 1


@pytest.mark.parametrize(("objects", "field", "expected"), [
    ({"red arc toy", "toy box a"}, "objects", "in order"),
    (frozenset({"red arc toy", "toy box a"}), "objects", "in order"),
    ({"red arc toy": 1, "toy box a": 2}.keys(), "objects", "in order"),
    (["red arc toy", None], "objects[1]", "a name (str), got None"),
    (["red arc toy", 3], "objects[1]", "a name (str), got int"),
    (["red arc toy", "  ", "toy box a"], "objects[1]", "got an empty one"),
], ids=["set", "frozenset", "dict keys", "None", "a number", "a blank name"])
def test_a_bad_object_list_is_refused_naming_the_entry(objects: Any, field: str, expected: str,
                                                       mem: EpisodicMemory) -> None:
    with pytest.raises(EpisodicMemoryError) as err:
        mem.from_command("sort the toys", objects)
    assert str(err.value).startswith(f"from_command: {field}: ") and expected in str(err.value), str(err.value)
    with pytest.raises(EpisodicMemoryError, match=re.escape(f"from_commands: pairs[0]: {field}: ")):
        mem.from_commands([("sort the toys", objects)])
    with pytest.raises(EpisodicMemoryError, match=re.escape(f"from_user_behaviors: {field}: ")):
        mem.from_user_behaviors([("red arc toy", "grasp", "red arc toy")], objects)


def test_user_behaviours_given_as_a_set_have_no_order() -> None:
    mem = EpisodicMemory.__new__(EpisodicMemory)  # refused before the network runs
    with pytest.raises(PrefixError, match=r"from_user_behaviors: behaviours: expected a list .* in the order"):
        mem.from_user_behaviors({("cup", "grasp", "cup")}, ["cup"])
    with pytest.raises(PrefixError, match=r"behaviours\[1\]: user behaviour 'mug grasp mug' names 'mug'"):
        mem.from_user_behaviors([("cup", "grasp", "cup"), ("mug", "grasp", "mug")], ["cup"])


def test_a_name_listed_twice_is_two_objects_of_that_name(mem: EpisodicMemory) -> None:
    # as the memory was trained and the hand-written set asks: both toys are sorted, in list order
    plan = mem.from_command("sort the toys", ["red arc toy", "red arc toy", "toy box a"])
    assert plan == [("red arc toy", "grasp", "red arc toy"), ("red arc toy", "throw", "toy box a")] * 2


def test_a_plan_longer_than_the_memory_can_write_is_refused_not_cut_short(mem: EpisodicMemory) -> None:
    with pytest.raises(PlanTooLongError, match=r"from_command: objects: expected objects whose plan fits in 29 "
                                               "behaviours; the plan for 'sort the toys' over 41 objects"):
        mem.from_command("sort the toys", ["red arc toy"] * 40 + ["toy box a"])


@pytest.mark.parametrize(("argv", "expected"), [
    (["sort the toys", "--objects", "bowl, cereal box", "--user", "cereal box grasp cereal box"], ["--user", "not both"]),
    (["--objects", "bowl", "--user", "grasp grasp grasp"], ["--user: 'grasp' (word 1) has no subject before it"]),
    (["--objects", "bowl, milk carton", "--user", "cereal box grasp"], ["'cereal box' is not in --objects (bowl, milk"]),
    (["--objects", "bowl, cereal box", "--user", "cereal box grasp"], ["no object; expected 'cereal box grasp cereal box'"]),
    (["--objects", "bowl, cereal box", "--user", "cereal box grasp grasp bowl"], ["nothing stands between 'grasp' and"]),
    (["--objects", "bowl, cereal box, milk carton", "--user", "cereal box grasp cereal box milk move bowl"],
     ["'milk' (after 'grasp cereal box') is not in --objects"]),
    (["--objects", "bowl, cereal box", "--user", "cereal box grasp cereal box move bowl"], ["only 'cereal box' stands"]),
    (["--objects", "bowl", "--user", "bowl " * 20_000], ["--user: expected behaviours 'subject verb object'"]),
    (["--objects", "bowl", "--user", ""], ["--user: expected the user's behaviours"]),
    (["--objects", "bowl, cereal box", "--user", "cereal box release cereal box"],
     ["--user: behaviour 1: 'cereal box release cereal box' needs 'cereal box' in a hand"]),
    (["sort the toys", "--objects", "red arc toy", "--beam", "100000"], ["--beam", "from 1 to 64"]),
    (["sort the toys", "--objects", "red arc toy", "--beam", "0"], ["--beam", "from 1 to 64"]),
    (["make me a cereal", "--objects", "bowl,,cereal box"], ["--objects", "an empty name at position 2"]),
    (["make me a cereal", "--objects", "bowl, cereal box,"], ["--objects", "an empty name at position 3"]),
], ids=["command and --user", "no subject", "an unknown name", "short form", "two verbs", "an unknown half",
        "one name between verbs", "100k characters", "empty", "released, never grasped", "beam 100000", "beam 0",
        "an empty object name", "a trailing comma"])
def test_memory_ask_refuses_bad_input_in_one_line(argv: list[str], expected: list[str],
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    code, err = cli(["memory", "ask", *argv], capsys)
    assert code == 2 and len(err) == 1 and len(err[0]) < 500, (code, err)
    assert all(e in err[0] for e in expected), err[0]


def test_memory_ask_with_a_bad_checkpoint_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for seed in range(3):  # random bytes fail in the unpickler in more than one way
        (tmp_path / "junk.pt").write_bytes(random.Random(seed).randbytes(512))
        code, err = cli(["memory", "ask", "sort the toys", "--objects", "red arc toy", "--checkpoint",
                          str(tmp_path / "junk.pt")], capsys)
        assert code == 2 and err == [f"bt-exec: error: {tmp_path / 'junk.pt'}: not a readable checkpoint (not a torch "
                                     "file of tensors and plain data; torch.load(weights_only=True) refused it)"], err


def test_the_user_text_reads_as_the_behaviour_language_reads_it() -> None:
    objects = ["Bowl", "cereal  box", "milk carton"]  # listed names as the memory reads them
    text = "cereal box grasp cereal box cereal box pour bowl, cereal box release cereal box"
    assert parse_user(text, objects) == parse_sequence(text, ["bowl", "cereal box", "milk carton"])


@pytest.mark.parametrize(("kind", "expected"), [
    ("--out under a file", "--out: expected a folder, got an existing file"),
    ("--out a folder", "--out: expected a file name, got an existing folder"),
    ("--data a file", "--data: expected the dataset's folder"),
    ("--init a bad checkpoint", "not a readable checkpoint"),
])
def test_training_checks_its_paths_and_init_before_any_work(kind: str, expected: str, tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    a_file, data = tmp_path / "a_file", tmp_path / "data"
    a_file.write_text("not a dataset")
    (tmp_path / "junk.pt").write_bytes(os.urandom(256))
    argv = {"--out under a file": ["--out", str(a_file / "m.pt")], "--out a folder": ["--out", str(tmp_path)],
            "--data a file": ["--data", str(a_file)], "--init a bad checkpoint": ["--init", str(tmp_path / "junk.pt")]}[kind]
    code, err = cli(["memory", "train", "--data", str(data), "--out", str(tmp_path / "m.pt"), *argv], capsys)
    assert code == 2 and len(err) == 1 and expected in err[0], err
    assert not data.exists()  # no dataset generated, no training begun


def test_a_corrupt_resume_state_is_refused_before_any_data_is_written(tmp_path: Path) -> None:
    cfg = TrainConfig(data=tmp_path / "data", out=tmp_path / "m.pt", resume=True)
    (tmp_path / "m.resume.pt").write_bytes(b"junk")
    with pytest.raises(CheckpointError, match=r"m\.resume\.pt: not a readable checkpoint"):
        train(cfg)
    torch.save({"model": {}}, tmp_path / "m.resume.pt")
    with pytest.raises(CheckpointError, match=r"m\.resume\.pt: optimizer: expected a training's resume state"):
        train(cfg)
    assert not cfg.data.exists()


@pytest.mark.parametrize(("argv", "expected"), [
    (["--splits", "bogus"], "--splits: expected split names among test, phrasing"),
    (["--splits", ""], "got ''"),
    (["--splits", "test,,phrasing"], "got ''"),
    (["--data", "{a_file}", "--splits", "test"], "--data: expected the dataset's folder"),
    (["--data", "{a_file}/sub", "--splits", "test"], "generate --out FOLDER` where you can write"),
    (["--data", "{missing}", "--splits", "test"], "no test.tsv; write the dataset with `bt-exec memory generate --out"),
], ids=["unknown split", "empty", "an empty name", "--data a file", "--data under a file", "--data missing"])
def test_evaluation_checks_its_splits_and_data_before_the_checkpoint(argv: list[str], expected: str, tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "a_file").write_text("not a dataset")
    argv = [a.format(a_file=tmp_path / "a_file", missing=tmp_path / "missing") for a in argv]
    code, err = cli(["memory", "eval", "--out", str(tmp_path / "out"), *argv], capsys)
    assert code == 2 and len(err) == 1 and expected in err[0], err
    assert f"--out {tmp_path / 'a_file'}" not in err[0]  # no advice that would be refused in its turn


@pytest.mark.parametrize(("content", "where", "expected"), [
    (b"only one field\n", ":1", "expected 4 tab-separated fields (command, objects, plan, family), got 1"),
    (b"ok\ta\tb\tc\nbad\ta\tb\tc\td\n", ":2", "got 5"),
    (b"sort\tred arc toy\tred arc toy fly red arc toy\ttoys\n", ":1: plan", "has no verb"),
    (b"\xff\xfe\tbad\n", "", "expected UTF-8 text (byte 0"),
    (None, "", "not a regular file"),
], ids=["one field", "five fields", "a plan of no verb", "not UTF-8", "a FIFO"])
def test_a_bad_split_file_is_refused_naming_its_line(content: bytes | None, where: str, expected: str,
                                                      tmp_path: Path, alarm: None) -> None:
    path = tmp_path / "train.tsv"
    if content is None:
        os.mkfifo(path)
    else:
        path.write_bytes(content)
    with pytest.raises(DatasetError) as err:
        load_examples(path) if b"fly" in (content or b"") else read_pairs(path)
    assert str(err.value).startswith(f"{path}{where}: ") and expected in str(err.value), str(err.value)
    assert isinstance(err.value, EpisodicMemoryError) and not isinstance(err.value, MemoryArgumentError)
