"""Spoken commands: offline speech recognition with pocketsphinx (its wheel
ships an English acoustic model and dictionary; nothing is downloaded),
biased toward what the episodic memory understands.

    rec = Recognizer(EpisodicMemory.load().vocab.words)
    rec.transcribe("scenarios/audio/make_me_a_cereal.wav")   # -> "like me a cereal": the memory reads it right

A general English language model hears "make me a cereal" as "make me a
serial": the memory needs its own words back.  So the decoder's search is
built at run time from what the memory is trained on: the dataset's phrase
grammar (`memory.phrases`: `PHRASES` inside `WRAPPERS`), the catalogue's object
names in its slots, and every word of the memory's vocabulary for anything
else (those are read each time, never copied, as they grow).  `SETUPS`
holds the searches compared in bench/speech.py; `DEFAULT_SETUP` is the one
that measured best there.
"""

from __future__ import annotations

import itertools
import re
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from io import StringIO
from pathlib import Path
from typing import Any, Literal, get_args

import numpy as np

from core.audio import RATE, AudioError, Wav, read_wav
from core.catalogue import catalogue
from core.hearing import agreed
from core.ports import Reader
from memory.errors import EpisodicMemoryError

#: grammar: a JSGF grammar of wrappers x phrases x object names; ngram: a
#: trigram model of the same commands, with every known word as a unigram;
#: keywords: spotting the phrases and names; generic: the wheel's own
#: English model (the baseline).
Setup = Literal["grammar", "ngram", "keywords", "generic"]
SETUPS: tuple[Setup, ...] = get_args(Setup)
DEFAULT_SETUP: Setup = "ngram"
_WORD = re.compile(r"[a-z']+")
_SLOT = re.compile(r"\{[a-z]*\}")
#: Silence put around every utterance (s): a clip cut right at the speech's
#: ends otherwise loses its first and last words.
PAD_S = 0.25
#: Noise added to every sample (standard deviation, of 32768; about -70 dB):
#: the acoustic model never heard digital silence, and synthetic speech is
#: full of it ("make me a cereal" was heard as "the all" without it).
DITHER = 10.0
#: The n-gram model's fixed back-off mass (pocketsphinx.lm's builder).
DISCOUNT = 0.5
#: pocketsphinx options of the biased setups' decoders (the generic one keeps
#: the wheel's): a language weight of 10 (6.5 by default) and no lattice
#: best-path pass, which tuned on 160 utterances of other commands than
#: bench/speech.py's raised plan EM from 0.81 to 0.86.
DECODER_OPTIONS: dict[str, Any] = {"lw": 10.0, "bestpath": False}
#: Spellings the dictionary lacks, rewritten to ones it has that sound alike.
_RESPELL = (("x", "cks"), ("ph", "f"), ("ae", "ay"))
#: How many of the decoder's distinct best hypotheses a reader weighs
#: (`Recognizer.transcribe`); bench/speech.py measured 10 to 30 alike.
NBEST = 20


class SpeechError(EpisodicMemoryError):
    """Speech recognition cannot run: pocketsphinx is missing (the `speech`
    extra), or its decoder refused the search built for it."""


def _words(text: str) -> list[str]:
    return _WORD.findall(text.lower())


def object_names() -> list[str]:
    """Every name of the catalogue (what a slot of a phrase can say)."""
    return sorted({n for names in catalogue().values() for n in names})


def phrase_grammar() -> tuple[list[str], list[str]]:
    """The command grammar's wrappers (orders and statements) and verb
    phrases (`memory.phrases`), every slot written `{}`."""
    from memory import phrases as grammar

    phrases = sorted({_SLOT.sub("{}", p) for ps in grammar.PHRASES.values() for p in ps})
    return list(dict.fromkeys([*grammar.WRAPPERS, *grammar.STATEMENT_WRAPPERS])), phrases


def templates() -> list[str]:
    """The dataset's commands as templates: each wrapper around each verb phrase."""
    wrappers, phrases = phrase_grammar()
    return [w.replace("{}", p) for w in wrappers for p in phrases]


def slot_fillers(names: Sequence[str]) -> list[str]:
    """What a slot says: a name, a name's first word ("the yellow pot" names
    it so), `the`-joined pairs are built by the grammar, "what is in the" a bottle."""
    return sorted(set(names) | {n.split()[0] for n in names})


class _Lexicon:
    """Pronunciations from the wheel's dictionary, for words it lacks too:
    a respelling ("chex" as "checks") or a compound ("cocacola" as "coca cola")."""

    def __init__(self, decoder: Any) -> None:
        self.decoder = decoder
        self.added: dict[str, str] = {}

    def lookup(self, word: str) -> str | None:
        found = self.decoder.lookup_word(word)
        return str(found) if found else None

    def phones(self, word: str, sound_out: bool = True) -> str | None:
        found = self.lookup(word)
        if found or not sound_out:
            return found
        for a, b in _RESPELL:
            if a in word and (found := self.lookup(word.replace(a, b))):
                return found
        for i in range(2, len(word) - 1):
            head, tail = self.lookup(word[:i]), self.lookup(word[i:])
            if head and tail:
                return f"{head} {tail}"
        return None

    def known(self, words: Iterable[str], sound_out: bool = True) -> set[str]:
        """The words that can be spoken, added to the dictionary where
        missing.  `sound_out=False`: the dictionary's words only (the
        vocabulary holds the training data's typos, and "ahed" would sound
        out as "ah ed")."""
        out = set()
        for w in sorted(set(words)):
            phones = self.phones(w, sound_out)
            if phones is None:
                continue
            if not self.lookup(w):
                self.decoder.add_word(w, phones, True)  # a handful of words: each applied at once
                self.added[w] = phones
            out.add(w)
        return out


def _alternatives(items: Iterable[str]) -> str:
    return " | ".join(sorted(set(items)))


def _spoken(template: str) -> str:
    """A template's words, lower case, its slots `{}` kept: what can be said of it."""
    return " {} ".join(" ".join(_words(piece)) for piece in template.split("{}")).strip()


def grammar(wrappers: Sequence[str], phrases: Sequence[str], fillers: Sequence[str]) -> str:
    """A JSGF grammar: a wrapper's words around a phrase with its slots
    filled.  (A branch for any string of known words made pocketsphinx's
    search take minutes an utterance: it is left out.)  Factored (prefix, phrase head,
    slot, tail, suffix) rather than spelled out in full: pocketsphinx copies
    a rule at each reference, and the full product took 50 s to load and
    minutes to search."""
    wrappers, phrases = [_spoken(w) for w in wrappers], [_spoken(p) for p in phrases]  # words only: no commas
    prefixes = {w.split("{}")[0].strip() for w in wrappers} - {""}
    suffixes = {w.split("{}")[1].strip() for w in wrappers} - {""}
    plain = [p for p in phrases if "{}" not in p]
    heads, tails = set(), set()
    for p in phrases:
        head, _, tail = p.partition("{}")
        if _:
            heads.add(head.strip())
            tails.add(" ".join(tail.replace("{}", "<one>").split()))
    opt_head = "[<head>]" if "" in heads else "<head>"  # a phrase that starts with its slot ("{} needs water")
    opt_tail = "[<tail>]" if "" in tails else "<tail>"
    return "\n".join([
        "#JSGF V1.0;", "grammar command;",
        "public <command> = [<prefix>] <phrase> [<suffix>] [please];",
        f"<prefix> = {_alternatives(prefixes)};", f"<suffix> = {_alternatives(suffixes)};",
        f"<phrase> = {_alternatives(plain)} | {opt_head} <thing> {opt_tail};",
        f"<head> = {_alternatives(heads - {''})};", f"<tail> = {_alternatives(tails - {''})};",
        "<thing> = <one> [and the <one>] | what is in the <one>;",
        f"<one> = {_alternatives(fillers)};",
        ""])


def corpus(templates_: Sequence[str], fillers: Sequence[str], passes: int = 2) -> list[str]:
    """Sentences for the n-gram model: each template `passes` times, its
    slots filled by the fillers in turn (so each name is seen in every kind
    of slot), now and then two names ("the milk and the cereal")."""
    names = itertools.cycle(fillers)
    out = []
    for k, t in enumerate(t for _ in range(passes) for t in templates_):
        parts = t.split("{}")
        slots = [f"{next(names)} and the {next(names)}" if (k + i) % 7 == 0 else next(names) for i in range(len(parts) - 1)]
        out.append(" ".join(" ".join(p for pair in zip(parts, [*slots, ""], strict=True) for p in pair).split()))
    return out


def ngram_arpa(sentences: Sequence[str], words: Iterable[str]) -> str:
    """A trigram back-off model (ARPA text) of `sentences`, with every word
    of `words` as a unigram too, built with pocketsphinx's own builder."""
    from pocketsphinx.lm import ArpaBoLM

    lm = ArpaBoLM(text="\n".join(sentences), add_start=True, discount_mass=DISCOUNT)
    for w in words:
        lm.grams_1[w] += 1
    lm.compute()
    out = StringIO()
    lm.write(out)
    return out.getvalue()


def keyphrases(templates_: Sequence[str], names: Sequence[str]) -> list[str]:
    """The pieces of the templates between slots, and the names, as keyphrases."""
    pieces = {" ".join(p.split()) for t in templates_ for p in t.split("{}")}
    return sorted((pieces | set(names)) - {""})


def pcm16k(wav: Wav) -> bytes:
    """`wav`'s samples as 16 kHz mono 16-bit PCM: channels averaged, then
    resampled with a windowed sinc (low-passed below the new Nyquist when
    the rate goes down, so nothing folds back into the speech band)."""
    x = np.frombuffer(wav.frames, dtype="<i2").astype(np.float64)
    if wav.channels > 1:
        x = x.reshape(-1, wav.channels).mean(axis=1)
    if wav.rate != RATE:
        x = _resample(x, wav.rate)
    return bytes(np.clip(np.round(x), -32768, 32767).astype("<i2").tobytes())


def _dithered(pcm: bytes) -> bytes:
    """`pcm` with `PAD_S` of silence each side and `DITHER` noise over all of
    it, from a fixed seed (the same audio is always heard the same way)."""
    pad = np.zeros(int(RATE * PAD_S))
    x = np.concatenate([pad, np.frombuffer(pcm, dtype="<i2").astype(np.float64), pad])
    x += np.random.default_rng(0).normal(0.0, DITHER, len(x))
    return bytes(np.clip(np.round(x), -32768, 32767).astype("<i2").tobytes())


def _resample(x: np.ndarray[Any, np.dtype[np.float64]], rate: int, half: int = 16) -> np.ndarray[Any, np.dtype[np.float64]]:
    ratio = RATE / rate
    cutoff = min(1.0, ratio)
    t = np.arange(int(len(x) * ratio)) / ratio  # each output sample's position in input samples
    taps = np.arange(-half + 1, half + 1)
    out = np.empty(len(t))
    for start in range(0, len(t), 8192):  # in blocks: a 30 s file would need 100 MB at once
        tt = t[start:start + 8192]
        idx = np.floor(tt).astype(np.int64)[:, None] + taps[None, :]
        d = tt[:, None] - idx
        w = cutoff * np.sinc(cutoff * d) * 0.5 * (1 + np.cos(np.pi * np.clip(d / half, -1, 1)))
        inside = (idx >= 0) & (idx < len(x))
        out[start:start + len(tt)] = (np.where(inside, x[np.clip(idx, 0, len(x) - 1)], 0.0) * w).sum(axis=1)
    return out


@dataclass(frozen=True)
class Search:
    """What a setup gives the decoder: its kind and its text (grammar, ARPA model or keyphrase list)."""

    setup: Setup
    text: str
    #: The words the search can say.
    words: frozenset[str]


class Recognizer:
    """Spoken commands to text.  The decoder loads on the first
    `transcribe` and is configured once; one thread at a time.

    `vocabulary`: the memory's words (`EpisodicMemory.vocab.words`); every
    one the dictionary can sound out may be heard.  `setup`: one of `SETUPS`."""

    def __init__(self, vocabulary: Iterable[str] = (), setup: Setup = DEFAULT_SETUP) -> None:
        if setup not in SETUPS:
            raise SpeechError(f"unknown speech setup {setup!r}; expected one of {', '.join(SETUPS)}")
        self.setup: Setup = setup
        self.vocabulary = tuple(w for w in vocabulary if _WORD.fullmatch(w))
        self._decoder: Any = None
        self.search: Search | None = None

    def transcribe(self, audio: str | Path | bytes | Wav, reader: Reader | None = None) -> str:
        """The words heard, lower case, one space apart ("" for none).

        `audio`: a WAV file (see `core.audio`: other rates and stereo are
        converted), its `Wav`, or raw 16 kHz mono 16-bit little-endian PCM.
        `reader`: what the memory makes of a transcript on the table at hand
        (`core.hearing.memory_reader`); with one, the transcript is the one of
        the decoder's `NBEST` hypotheses that names the most of the table
        and whose plan the most of them agree on (`agreed`), rather than its
        single best.  Raises
        `core.audio.AudioError` for bad audio, `SpeechError` when
        recognition cannot run."""
        heard = self.hypotheses(audio, NBEST if reader is not None else 1)
        return heard[0] if reader is None else agreed(heard, reader(heard), reader.objects)

    def hypotheses(self, audio: str | Path | bytes | Wav, n: int = NBEST) -> list[str]:
        """Up to `n` distinct transcripts, the decoder's best first, then its
        n-best list (`transcribe` for the arguments and errors)."""
        pcm = _dithered(self._pcm(audio))
        decoder = self.decoder()
        try:
            decoder.start_utt()
            decoder.process_raw(pcm, full_utt=True)
            decoder.end_utt()
        except RuntimeError as exc:
            raise SpeechError(f"the speech decoder failed ({exc})") from None
        if self.setup == "keywords":  # the spotted phrases, in the order they were said
            words = " ".join(s.word for s in sorted(decoder.seg() or [], key=lambda s: s.start_frame))
        else:
            hyp = decoder.hyp()
            words = hyp.hypstr if hyp is not None else ""
        out = [" ".join(_words(words))]
        if n > 1 and self.setup != "keywords" and out[0]:
            for h in itertools.islice(decoder.nbest(), 4 * n):  # the list repeats itself: look a little further
                text = " ".join(_words(h.hypstr))
                if text and text not in out:
                    out.append(text)
                if len(out) == n:
                    break
        return out

    @staticmethod
    def _pcm(audio: str | Path | bytes | Wav) -> bytes:
        if isinstance(audio, str | Path):
            return pcm16k(read_wav(audio))
        if isinstance(audio, Wav):
            return pcm16k(audio)
        if isinstance(audio, bytes | bytearray | memoryview):
            data = bytes(audio)
            if len(data) % 2:
                raise AudioError("<pcm>", "", f"{len(data)} bytes, an odd count; expected 16-bit samples")
            if len(data) < 2 * RATE * 0.1:
                raise AudioError("<pcm>", "", "less than 0.1 s of audio; expected a spoken command as 16 kHz mono 16-bit PCM")
            return data
        raise AudioError("<audio>", "", f"expected a WAV file path or 16 kHz mono 16-bit PCM bytes, got {type(audio).__name__}")

    def decoder(self) -> Any:
        """The pocketsphinx decoder, built on first use."""
        if self._decoder is None:
            self._decoder = self._build()
        return self._decoder

    def _build(self) -> Any:
        try:
            import pocketsphinx
        except ImportError as exc:
            raise SpeechError(f"speech recognition needs pocketsphinx: pip install 'bt-exec[speech]' ({exc})") from None
        generic = self.setup == "generic"
        decoder = (pocketsphinx.Decoder(loglevel="FATAL") if generic
                   else pocketsphinx.Decoder(lm=None, loglevel="FATAL", **DECODER_OPTIONS))
        if generic:
            self.search = Search("generic", "", frozenset())
            return decoder
        lexicon = _Lexicon(decoder)
        names = [n for n in object_names() if lexicon.known(_words(n)) == set(_words(n))]
        tmpl = [t for t in templates() if lexicon.known(_words(t)) == set(_words(t))]
        free = lexicon.known(self.vocabulary, sound_out=False) | {w for t in [*tmpl, *names] for w in _words(t)}
        try:
            if self.setup == "grammar":
                wrappers, phrases = phrase_grammar()
                wrappers, phrases = ([t for t in ts if lexicon.known(_words(t)) == set(_words(t))] for ts in (wrappers, phrases))
                text = grammar(wrappers, phrases, slot_fillers(names))
                decoder.add_jsgf_string("command", text)
            elif self.setup == "ngram":
                text = ngram_arpa(corpus(tmpl, slot_fillers(names)), free)
                decoder.add_lm("command", self._ngram(pocketsphinx, decoder, text))
            else:
                phrases = keyphrases(tmpl, names)
                text = "".join(f"{p} /1e-{10 + 2 * len(p.split())}/\n" for p in phrases)
                with tempfile.NamedTemporaryFile("w", suffix=".kws", encoding="utf-8", delete=False) as f:
                    f.write(text)
                try:
                    decoder.add_kws("command", f.name)
                finally:
                    Path(f.name).unlink()
            decoder.activate_search("command")
        except (RuntimeError, ValueError) as exc:
            raise SpeechError(f"pocketsphinx refused the {self.setup} search ({exc})") from None
        self.search = Search(self.setup, text, frozenset(free))
        return decoder

    @staticmethod
    def _ngram(pocketsphinx: Any, decoder: Any, arpa: str) -> Any:
        with tempfile.NamedTemporaryFile("w", suffix=".arpa", encoding="utf-8", delete=False) as f:
            f.write(arpa)
        try:
            return pocketsphinx.NGramModel(decoder.config, decoder.logmath, f.name)
        finally:
            Path(f.name).unlink()


def load_recognizer(vocabulary: Iterable[str] = (), setup: Setup = DEFAULT_SETUP) -> Recognizer:
    """A `Recognizer` with its decoder loaded now (a missing pocketsphinx is
    a `SpeechError` here, not at the first command)."""
    recognizer = Recognizer(vocabulary, setup)
    recognizer.decoder()
    return recognizer
