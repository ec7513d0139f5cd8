"""Spoken commands: how well the recognizer (memory.speech) hears the
memory's commands, and whether the memory's plan from speech is the plan
from the same command as text.

    python -m bench.speech [--n 100] [--setups grammar,ngram,keywords,generic] [--checkpoint PATH]
                           [--out bench/results/speech.json]

Commands: half from the training generator (`memory.dataset.generate`),
half from the held-out phrasing split's (wrappers and phrases the grammar
never saw), seed 0; commands with a typo are skipped (nobody speaks a
typo).  Each is spoken by espeak-ng (Debian's `espeak-ng`) in two voices at
two speeds into a temporary folder, recognized by each setup, and given
to the shipped memory with its object list.  Reported per setup: word
error rate, plan exact match from speech and from text (its ratio is the
target: at least 0.9), and recognition time per command (p50, p95; the
target: under 0.5 s).
"""

from __future__ import annotations

import argparse
import json
import platform
import shutil
import statistics
import subprocess
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

VOICES = ("en-us", "en+f3")
SPEEDS = (150, 190)
OUT = Path(__file__).resolve().parent / "results" / "speech.json"


def commands(n: int, seed: int = 0) -> list[tuple[str, tuple[str, ...], tuple[tuple[str, str, str], ...], str]]:
    """(command, objects, plan, split) for `n` speakable commands, half iid, half held-out phrasing."""
    import pocketsphinx

    from core.words import tokenize
    from memory.dataset import generate

    lookup = pocketsphinx.Decoder(lm=None, loglevel="FATAL")
    out: list[tuple[str, tuple[str, ...], tuple[tuple[str, str, str], ...], str]] = []
    for split, held_out, share in (("iid", None, n - n // 2), ("phrasing", "phrasing", n // 2)):
        seen: set[str] = set()
        picked = 0
        for pair in generate(50 * share, seed, held_out):
            words = tokenize(pair.command)
            text = " ".join(words)
            if text in seen or not all(lookup.lookup_word(w) or w in ("chex", "cocacola") for w in words):
                continue
            seen.add(text)
            out.append((pair.command, pair.objects, tuple(tuple(b) for b in pair.plan), split))  # type: ignore[misc]
            picked += 1
            if picked == share:
                break
    return out


def speak(text: str, voice: str, speed: int, path: Path) -> None:
    subprocess.run(["espeak-ng", "-v", voice, "-s", str(speed), "-w", str(path), text], check=True,
                   capture_output=True, timeout=30)


def wer(ref: Sequence[str], hyp: Sequence[str]) -> tuple[int, int]:
    """(word edits, reference words): Levenshtein distance over words."""
    row = list(range(len(hyp) + 1))
    for i, r in enumerate(ref, 1):
        prev, row[0] = row[0], i
        for j, h in enumerate(hyp, 1):
            prev, row[j] = row[j], min(row[j] + 1, row[j - 1] + 1, prev + (r != h))
    return row[-1], len(ref)


def _pct(xs: Sequence[float], p: float) -> float:
    s = sorted(xs)
    return round(s[min(len(s) - 1, round(p / 100 * (len(s) - 1)))], 3)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--setups", default="grammar,ngram,keywords,generic")
    ap.add_argument("--agreed", default="ngram,grammar",
                    help="setups also measured choosing among their n-best by the memory's plans (core.hearing)")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--checkpoint", type=Path, help="the memory to read the hearings with (default: the shipped one)")
    args = ap.parse_args(argv)
    if shutil.which("espeak-ng") is None:
        raise SystemExit("bench/speech.py needs espeak-ng: apt-get install espeak-ng")
    import torch

    from core.hearing import agreed, memory_reader
    from core.words import tokenize
    from memory import EpisodicMemory
    from memory.speech import NBEST, Recognizer

    torch.set_num_threads(1)
    mem = EpisodicMemory.load(args.checkpoint)
    cmds = commands(args.n)
    gold = [[tuple(b) for b in p] for _, _, p, _ in cmds]
    text_plans = mem.from_commands([(c, o) for c, o, _, _ in cmds])
    text_ok = [[tuple(b) for b in plan] == g for plan, g in zip(text_plans, gold, strict=True)]
    results: dict[str, Any] = {"checkpoint": str(args.checkpoint or "shipped"),
                               "commands": len(cmds), "voices": list(VOICES), "speeds_wpm": list(SPEEDS),
                               "text_plan_em": round(sum(text_ok) / len(cmds), 3),
                               "text_plan_em_by_split": _by_split(cmds, text_ok), "setups": {}}
    with tempfile.TemporaryDirectory() as tmp:
        wavs: list[tuple[int, str, int, Path]] = []
        for i, (c, _, _, _) in enumerate(cmds):
            for voice in VOICES:
                for speed in SPEEDS:
                    path = Path(tmp) / f"{i}_{voice}_{speed}.wav"
                    speak(" ".join(tokenize(c)), voice, speed, path)
                    wavs.append((i, voice, speed, path))
        for setup in args.setups.split(","):
            t0 = time.perf_counter()
            rec = Recognizer(mem.vocab.words, setup)  # type: ignore[arg-type]
            rec.decoder()
            build_s = time.perf_counter() - t0
            agree = setup in args.agreed.split(",")
            times, heard, agreed_times, agreed_heard = [], [], [], []
            for i, _, _, path in wavs:
                t = time.perf_counter()
                hyps = rec.hypotheses(path, NBEST if agree else 1)  # the decoder's best is the first
                times.append(time.perf_counter() - t)
                heard.append(hyps[0])
                if agree:
                    reader = memory_reader(mem, cmds[i][1])
                    agreed_heard.append(agreed(hyps, reader(hyps), reader.objects))
                    agreed_times.append(time.perf_counter() - t)
            for name, said, took in ((setup, heard, times), (f"{setup} agreed", agreed_heard, agreed_times)):
                if said:
                    results["setups"][name] = _scored(mem, cmds, gold, wavs, said, took, build_s, results["text_plan_em"])
                    _print_row(name, results["setups"][name])
    results["machine"] = f"{platform.machine()}, {platform.python_version()}"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    print(f"text plan EM {results['text_plan_em']:.3f} on {len(cmds)} commands; {len(cmds) * len(VOICES) * len(SPEEDS)} "
          f"utterances per setup; -> {args.out}")
    return 0


def _scored(mem: Any, cmds: Sequence[tuple[Any, ...]], gold: Sequence[Any], wavs: Sequence[tuple[int, str, int, Path]],
            heard: Sequence[str], times: Sequence[float], build_s: float, text_em: float) -> dict[str, Any]:
    """One setup's row: WER, plan EM (overall, by split, by voice and speed), recognition times, examples."""
    from core.words import tokenize

    edits = [wer(tokenize(cmds[i][0]), h.split()) for (i, _, _, _), h in zip(wavs, heard, strict=True)]
    plans = mem.from_commands([(h or "nothing", cmds[i][1]) for (i, _, _, _), h in zip(wavs, heard, strict=True)])
    ok = [[tuple(b) for b in plan] == gold[i] for (i, _, _, _), plan in zip(wavs, plans, strict=True)]
    by_condition = {}
    for voice in VOICES:
        for speed in SPEEDS:
            sel = [k for k, (_, v, s, _) in enumerate(wavs) if v == voice and s == speed]
            by_condition[f"{voice}@{speed}"] = {
                "wer": round(sum(edits[k][0] for k in sel) / sum(edits[k][1] for k in sel), 3),
                "plan_em": round(sum(ok[k] for k in sel) / len(sel), 3)}
    em = sum(ok) / len(ok)
    return {"wer": round(sum(e for e, _ in edits) / sum(n for _, n in edits), 3), "plan_em": round(em, 3),
            "plan_em_vs_text": round(em / max(text_em, 1e-9), 3),
            "plan_em_by_split": _by_split([cmds[i] for i, _, _, _ in wavs], ok),
            "recognition_s": {"p50": _pct(times, 50), "p95": _pct(times, 95), "mean": round(statistics.mean(times), 3)},
            "build_s": round(build_s, 3), "by_condition": by_condition,
            "examples": [{"said": cmds[i][0], "heard": h, "voice": f"{v}@{s}"}
                         for (i, v, s, _), h in list(zip(wavs, heard, strict=True))[:: max(1, len(wavs) // 12)]]}


def _by_split(rows: Sequence[tuple[Any, ...]], ok: Sequence[bool]) -> dict[str, float]:
    splits = sorted({r[3] for r in rows})
    return {s: round(sum(o for r, o in zip(rows, ok, strict=True) if r[3] == s) / sum(r[3] == s for r in rows), 3)
            for s in splits}


_HEADER = False


def _print_row(setup: str, r: dict[str, Any]) -> None:
    global _HEADER
    if not _HEADER:
        print(f"{'setup':<10} {'WER':>6} {'plan EM':>8} {'vs text':>8} {'iid':>6} {'phrasing':>9} {'p50 s':>6} {'p95 s':>6}")
        _HEADER = True
    s = r["plan_em_by_split"]
    print(f"{setup:<10} {r['wer']:>6.3f} {r['plan_em']:>8.3f} {r['plan_em_vs_text']:>8.3f} {s.get('iid', 0):>6.3f} "
          f"{s.get('phrasing', 0):>9.3f} {r['recognition_s']['p50']:>6.3f} {r['recognition_s']['p95']:>6.3f}", flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
