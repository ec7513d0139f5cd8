"""WAV files of spoken commands, read and checked with the standard library
alone: the scenario schema checks an `audio:` file at validation time and
the recognizer (`memory.speech`) reads its samples, with one set of rules
and one message for what is wrong.

Accepted: uncompressed PCM, 16-bit, one or two channels, 8 to 48 kHz, at
least `MIN_SECONDS` and at most `MAX_SECONDS` long.  The recognizer wants
16 kHz mono and converts what else is accepted.
"""

from __future__ import annotations

import wave
from dataclasses import dataclass
from pathlib import Path

from core.errors import InputError

#: What the recognizer's acoustic model was trained on.
RATE = 16_000
MIN_RATE, MAX_RATE = 8_000, 48_000
#: Shorter holds no word; longer is no command (and would tie up the recognizer).
MIN_SECONDS, MAX_SECONDS = 0.1, 30.0
EXPECTED = f"expected a WAV file of 16-bit PCM, mono or stereo, {MIN_RATE // 1000} to {MAX_RATE // 1000} kHz (best 16 kHz mono)"


class AudioError(InputError):
    """An audio file that is missing, not a WAV, empty, or of a format the recognizer cannot take."""


@dataclass(frozen=True)
class Wav:
    """A WAV file's samples as read: little-endian 16-bit frames, channels interleaved."""

    rate: int
    channels: int
    frames: bytes

    @property
    def seconds(self) -> float:
        return len(self.frames) / (2 * self.channels * self.rate)


def read_wav(path: str | Path, field: str = "") -> Wav:
    """The samples of `path`, or an `AudioError` naming the file (and `field`)
    and what was expected."""
    source = str(path)
    file = Path(path)
    if not file.is_file():
        raise AudioError(source, field, "no such file; " + EXPECTED if not file.exists() else "not a file; " + EXPECTED)
    try:
        with wave.open(str(file), "rb") as w:
            rate, channels, width, n = w.getframerate(), w.getnchannels(), w.getsampwidth(), w.getnframes()
            frames = w.readframes(n)
    except (wave.Error, EOFError) as exc:
        raise AudioError(source, field, f"not a readable WAV file ({exc}); {EXPECTED}") from None
    except OSError as exc:
        raise AudioError(source, field, f"cannot be read ({exc.strerror or exc})") from None
    if width != 2:
        raise AudioError(source, field, f"{8 * width}-bit samples; {EXPECTED}")
    if channels not in (1, 2):
        raise AudioError(source, field, f"{channels} channels; {EXPECTED}")
    if not MIN_RATE <= rate <= MAX_RATE:
        raise AudioError(source, field, f"a sample rate of {rate} Hz; {EXPECTED}")
    wav = Wav(rate, channels, frames[: len(frames) - len(frames) % (2 * channels)])
    if wav.seconds < MIN_SECONDS:
        raise AudioError(source, field, f"{'empty' if not wav.frames else f'only {wav.seconds:.2f} s of'} audio; "
                                        f"expected a spoken command of {MIN_SECONDS:g} to {MAX_SECONDS:g} s")
    if wav.seconds > MAX_SECONDS:
        raise AudioError(source, field, f"{wav.seconds:.1f} s of audio; expected a spoken command of at most "
                                        f"{MAX_SECONDS:g} s")
    return wav
