"""Spoken commands: the recognizer (memory.speech) hears commands that
espeak-ng speaks at test time as the words the memory knows, so their plans
are the plans of their text; bad audio is one line naming the file, in the
CLI and in a scenario's `command: {audio: ...}`.

The tests that speak need Debian's espeak-ng and skip without it, unless
BT_EXEC_REQUIRE_ESPEAK=1 (set by .ci/run) says it must be there."""

from __future__ import annotations

import itertools
import json
import math
import os
import shutil
import struct
import subprocess
import wave
from pathlib import Path

import pytest

from bt_exec.cli import main
from bt_exec.scenario import ScenarioError, SpokenCommand, load_scenario
from core.audio import AudioError, Wav, read_wav
from core.hearing import memory_reader

pytest.importorskip("pocketsphinx")

from memory.episodic import EpisodicMemory
from memory.speech import SETUPS, Recognizer, Setup, pcm16k

ROOT = Path(__file__).resolve().parents[1]
ESPEAK = shutil.which("espeak-ng")
#: Clear commands, with objects the memory reads them against.
CLEAR = [
    ("could you please water the yellow pot", ["green pot", "yellow pot", "big flowerpot", "red sprinkler"]),
    ("bring me a cup of cocacola", ["red cup", "cocacola", "pepper"]),
    ("make me a cereal", ["bowl", "cereal box", "milk carton"]),
]

#: Commands whose single best hearing (en-us, 150 words a minute) reads as another plan, and
#: whose likeliest hearings mostly agree on the right one (found by bench/speech.py)
MISHEARD = [
    ("Leave the milk on the tray right away", ["tray", "milk"]),
    ("excuse me, i want some fanta", ["blue cylinder toy", "flower", "fanta", "pink bottle", "croissant", "grape juice"]),
    ("i was hoping you could pour me a bowl of cereal",
     ["sugar", "flower", "red sprinkler", "chocolate chex cereal", "pink cup", "milk", "yellow bowl", "toy box c"]),
]


def _need_espeak() -> str:
    if ESPEAK is None:
        if os.environ.get("BT_EXEC_REQUIRE_ESPEAK") == "1":
            pytest.fail("no espeak-ng on this machine (apt-get install espeak-ng)")
        pytest.skip("no espeak-ng on this machine (apt-get install espeak-ng)")
    return ESPEAK


def speak(text: str, path: Path, voice: str = "en-us", speed: int = 150) -> Path:
    subprocess.run([_need_espeak(), "-v", voice, "-s", str(speed), "-w", str(path), text], check=True,
                   capture_output=True, timeout=30)
    return path


def write_wav(path: Path, samples: list[int], rate: int = 16_000, channels: int = 1, width: int = 2) -> Path:
    with wave.open(str(path), "wb") as w:
        w.setnchannels(channels)
        w.setsampwidth(width)
        w.setframerate(rate)
        w.writeframes(struct.pack(f"<{len(samples)}h", *samples) if width == 2 else bytes(len(samples)))
    return path


def tone(seconds: float, rate: int = 16_000, hz: float = 440.0) -> list[int]:
    return [round(8000 * math.sin(2 * math.pi * hz * i / rate)) for i in range(int(seconds * rate))]


@pytest.fixture(scope="module")
def memory() -> EpisodicMemory:
    return EpisodicMemory.load()


@pytest.fixture(scope="module")
def recognizer(memory: EpisodicMemory) -> Recognizer:
    return Recognizer(memory.vocab.words)


# -- from speech to the plan ----------------------------------------------------------
def test_spoken_commands_get_the_plans_of_their_text(tmp_path: Path, memory: EpisodicMemory,
                                                     recognizer: Recognizer) -> None:
    for i, (command, objects) in enumerate(CLEAR):
        heard = recognizer.transcribe(speak(command, tmp_path / f"{i}.wav"))  # 22.05 kHz: resampled
        assert memory.from_command(heard, objects) == memory.from_command(command, objects), (command, heard)


def test_the_transcript_is_words_the_memory_knows(tmp_path: Path, memory: EpisodicMemory,
                                                  recognizer: Recognizer) -> None:
    heard = recognizer.transcribe(speak("could you please water the yellow pot", tmp_path / "w.wav"))
    assert heard == "could you please water the yellow pot"
    assert set(heard.split()) <= set(memory.vocab.words)


def test_the_memory_chooses_among_the_likeliest_hearings(tmp_path: Path, memory: EpisodicMemory,
                                                          recognizer: Recognizer) -> None:
    """Given what the memory makes of a transcript over the table's objects,
    the recognizer keeps the hearing whose plan most of its likeliest
    hearings share: a misheard word in the best one is outvoted."""
    for i, (command, objects) in enumerate(MISHEARD):
        wav = speak(command, tmp_path / f"m{i}.wav")
        best, heard = recognizer.transcribe(wav), recognizer.transcribe(wav, memory_reader(memory, objects))
        hearings = recognizer.hypotheses(wav)
        assert hearings[0] == best and heard in hearings and len(set(hearings)) == len(hearings) > 1
        want = memory.from_command(command, objects)
        assert memory.from_command(best, objects) != want, (command, best)  # the case: the best one misleads
        assert memory.from_command(heard, objects) == want, (command, best, heard)


@pytest.mark.parametrize("setup", SETUPS)
def test_every_setup_builds_its_search(setup: Setup, memory: EpisodicMemory) -> None:
    """Each search of bench/speech.py loads from the grammar and names as they are now (a phrase that
    starts with its slot once left the JSGF grammar with an empty alternative, and a comma in it)."""
    rec = Recognizer(memory.vocab.words, setup)
    rec.decoder()
    assert rec.search is not None and rec.search.setup == setup


def test_raw_pcm_and_a_wav_are_heard_alike(tmp_path: Path, recognizer: Recognizer) -> None:
    wav = read_wav(speak("make me a cereal", tmp_path / "c.wav"))
    assert recognizer.transcribe(pcm16k(wav)) == recognizer.transcribe(wav) == recognizer.transcribe(tmp_path / "c.wav")


@pytest.mark.slow
def test_the_cli_hears_a_wav_and_prints_transcript_and_plan(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                            memory: EpisodicMemory) -> None:
    command, objects = CLEAR[0]
    path = speak(command, tmp_path / "pot.wav")
    assert main(["memory", "ask", "--audio", str(path), "--objects", ", ".join(objects), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["transcript"] == command
    assert out["plan"] == [list(b) for b in memory.from_command(command, objects)]
    assert main(["memory", "ask", "--audio", str(path), "--objects", ", ".join(objects)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f'heard: "{command}"' and lines[1] == "red sprinkler grasp red sprinkler"


# -- audio handling, no espeak needed -------------------------------------------------------
def test_other_rates_and_stereo_become_16_khz_mono() -> None:
    samples = tone(0.5, 22_050)
    stereo = Wav(22_050, 2, struct.pack(f"<{2 * len(samples)}h", *(s for x in samples for s in (x, x))))
    out = pcm16k(stereo)
    assert len(out) == 2 * int(len(samples) * 16_000 / 22_050)
    back = struct.unpack(f"<{len(out) // 2}h", out)
    crossings = sum(1 for a, b in itertools.pairwise(back) if a < 0 <= b)
    assert abs(crossings - 220) <= 2  # still 440 Hz
    assert max(back) == pytest.approx(8000, rel=0.02)


BAD_AUDIO = {
    "missing": (lambda p: p, "no such file"),
    "not a WAV": (lambda p: (p.write_text("RIFF? no"), p)[1], "not a readable WAV file"),
    "empty": (lambda p: write_wav(p, []), "empty audio"),
    "wrong rate": (lambda p: write_wav(p, tone(0.5, 4000), rate=4000), "sample rate of 4000 Hz"),
    "8-bit": (lambda p: write_wav(p, [0] * 8000, width=1), "8-bit samples"),
}


@pytest.mark.parametrize("case", sorted(BAD_AUDIO))
def test_bad_audio_is_one_line_naming_the_file(case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    make, words = BAD_AUDIO[case]
    path = make(tmp_path / "said.wav")
    with pytest.raises(AudioError, match=words):
        read_wav(path)
    assert main(["memory", "ask", "--audio", str(path), "--objects", "bowl"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and words in err and "--audio" in err and "Traceback" not in err


def test_audio_and_text_together_is_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write_wav(tmp_path / "t.wav", tone(0.5))
    assert main(["memory", "ask", "make me a cereal", "--audio", str(path), "--objects", "bowl"]) == 2
    assert "not both" in capsys.readouterr().err


def test_raw_pcm_must_be_whole_samples(recognizer: Recognizer) -> None:
    with pytest.raises(AudioError, match="odd"):
        recognizer.transcribe(b"\x00" * 4001)
    with pytest.raises(AudioError, match=r"less than 0\.1 s"):
        recognizer.transcribe(b"\x00" * 100)


# -- the scenario field -------------------------------------------------------------------
SCENARIO = """\
name: spoken
world:
  tables: [table]
  robot: {at: table}
  objects:
    - {name: salt, category: shaker, on: table, position: [0.5, 0.0, 0.78]}
timeline:
  - {at: 0.5, command: COMMAND}
expect:
  end: [hands empty]
time_limit: 30
"""


def _scenario(tmp_path: Path, command: str) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(SCENARIO.replace("COMMAND", command))
    return path


def test_a_spoken_command_is_found_next_to_the_scenario_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "audio").mkdir()
    write_wav(tmp_path / "audio" / "salt.wav", tone(0.5))
    monkeypatch.chdir(ROOT)  # not the scenario's folder
    s = load_scenario(_scenario(tmp_path, "{audio: audio/salt.wav}"))
    command = s.timeline[0].command
    assert isinstance(command, SpokenCommand) and command.audio == (tmp_path / "audio" / "salt.wav").absolute()
    assert load_scenario(_scenario(tmp_path, "salt please")).timeline[0].command == "salt please"  # text as before


@pytest.mark.parametrize("command, words", [
    ("{audio: gone.wav}", "no such file"),
    ("{audio: s.yaml}", "not a readable WAV file"),
    ("{audio: ''}", "expected the path of a WAV file"),
    ("{audio: a.wav, text: salt}", "audio: FILE.wav only"),
], ids=["missing", "not-a-wav", "empty-path", "extra-key"])
def test_a_bad_spoken_command_names_the_file_and_field(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                       command: str, words: str) -> None:
    path = _scenario(tmp_path, command)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    message = str(err.value)
    assert str(path) in message and "timeline[0].command" in message and words in message and "\n" not in message
    assert main(["validate", str(path)]) == 2
    assert words in capsys.readouterr().err


def test_a_wav_of_the_wrong_rate_is_refused_at_validation(tmp_path: Path) -> None:
    write_wav(tmp_path / "low.wav", tone(0.5, 4000), rate=4000)
    with pytest.raises(ScenarioError, match=r"timeline\[0\]\.command\.audio: .*low\.wav: a sample rate of 4000 Hz"):
        load_scenario(_scenario(tmp_path, "{audio: low.wav}"))


def test_the_shipped_spoken_scenario_is_its_text_twin() -> None:
    spoken = load_scenario(ROOT / "scenarios" / "spoken_missing_object.yaml")
    text = load_scenario(ROOT / "scenarios" / "missing_object.yaml")
    command = spoken.timeline[0].command
    assert isinstance(command, SpokenCommand) and command.audio.stat().st_size < 100_000
    assert spoken.world == text.world and spoken.expect == text.expect and spoken.timeline[1:] == text.timeline[1:]
