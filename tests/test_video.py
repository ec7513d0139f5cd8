"""`bt-exec run --video`: an MP4 of the overview camera in sim time with the
behaviour as a caption; `--gui` needs a display and says so."""

from __future__ import annotations

from pathlib import Path

import pytest

from bt_exec.cli import main

ROOT = Path(__file__).resolve().parents[1]
SHORT = ROOT / "scenarios" / "unreachable.yaml"


@pytest.mark.parametrize(("name", "expected"), [("run.avi", "ending in .mp4"), ("folder", "expected a file name")])
def test_a_bad_video_path_is_one_line_before_the_run(tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str,
                                                     expected: str) -> None:
    (tmp_path / "folder").mkdir()
    assert main(["run", str(SHORT), "--quiet", "--video", str(tmp_path / name)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0] and "--video" in err[0]


def test_gui_without_a_display_is_one_line(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["run", str(SHORT), "--quiet", "--gui"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--gui" in err[0] and "display" in err[0]


@pytest.mark.slow
def test_the_video_holds_a_captioned_frame_per_fifth_of_a_sim_second(tmp_path: Path) -> None:
    import imageio_ffmpeg
    from PIL import Image, ImageStat

    from bt_exec.runner import ScenarioRunner
    from bt_exec.scenario import load_scenario
    from bt_exec.video import FPS, SIZE

    path = ROOT / "scenarios" / "missing_object.yaml"
    video = tmp_path / "run.mp4"
    runner = ScenarioRunner(load_scenario(path), str(path), video=video)
    try:
        report = runner.run()
    finally:
        runner.close()
    reader = imageio_ffmpeg.read_frames(str(video))
    meta = next(reader)
    frames = list(reader)
    assert meta["size"] == SIZE and meta["fps"] == FPS
    assert abs(len(frames) - report.sim_time_s * FPS) <= 2
    first, middle = (Image.frombytes("RGB", SIZE, frames[i]) for i in (0, len(frames) // 2))
    assert ImageStat.Stat(middle.convert("L")).stddev[0] > 20  # a scene, not a blank frame
    caption = middle.crop((0, SIZE[1] - 24, SIZE[0], SIZE[1])).convert("L")
    low, high = ImageStat.Stat(caption).extrema[0]
    assert low < 30 and high > 200  # white text on the black strip
    assert first.tobytes() != middle.tobytes()  # the scene moves


@pytest.mark.slow
def test_gui_opens_pybullets_window_on_a_virtual_display() -> None:
    import shutil
    import subprocess
    import sys

    xvfb = shutil.which("xvfb-run")
    if xvfb is None:
        pytest.skip("no xvfb-run on this machine (apt-get install xvfb)")
    cli = Path(sys.executable).parent / "bt-exec"
    done = subprocess.run([xvfb, "-a", "-s", "-screen 0 1280x800x24", str(cli), "run", str(SHORT), "--quiet", "--gui"],
                          capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Out of reach: success" in done.stdout
