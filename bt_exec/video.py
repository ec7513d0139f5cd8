"""A run as an MP4: the overview camera a few times per sim second, the
current behaviour as a caption, played back in sim time.  Encoded with the
ffmpeg binary that imageio-ffmpeg ships (the `video` extra), so nothing
else needs installing."""

from __future__ import annotations

from collections.abc import Callable, Generator
from pathlib import Path
from typing import Any

from core.errors import BtExecError
from core.paths import writable_file

#: Frames per sim second (and per second of the video: it plays in sim time).
FPS = 5
SIZE = (480, 360)  # even sides, as H.264 wants


class VideoError(BtExecError):
    """The video cannot be written (imageio-ffmpeg missing, ffmpeg failing)."""


class VideoRecorder:
    """Feed it every control step (`capture(t, ...)`); it takes a frame when one is due."""

    def __init__(self, path: str | Path, *, fps: int = FPS, size: tuple[int, int] = SIZE) -> None:
        self.path = writable_file(path, "--video")
        if self.path.suffix.lower() != ".mp4":
            raise VideoError(f"--video: {self.path}: expected a file name ending in .mp4")
        try:
            import imageio_ffmpeg
        except ImportError:
            raise VideoError("--video needs imageio-ffmpeg: pip install 'bt-exec[video]'") from None
        self.fps, self.size = fps, size
        self.frames = 0
        self._next = 0.0
        self._writer: Generator[Any, Any, None] | None = imageio_ffmpeg.write_frames(
            str(self.path), size, fps=fps, codec="libx264", pix_fmt_out="yuv420p", quality=6,
            macro_block_size=8, ffmpeg_log_level="error")
        self._writer.send(None)  # start ffmpeg

    def capture(self, t: float, frame: Callable[[tuple[int, int]], bytes], caption: str) -> None:
        if self._writer is None or t + 1e-9 < self._next:
            return
        self._next = (self.frames + 1) / self.fps
        self._writer.send(_captioned(frame(self.size), self.size, f"{t:6.1f} s   {caption}"))
        self.frames += 1

    def close(self) -> Path:
        if self._writer is not None:
            writer, self._writer = self._writer, None
            try:
                writer.close()
            except (OSError, RuntimeError) as exc:
                raise VideoError(f"--video: {self.path}: ffmpeg failed ({exc})") from None
        return self.path


def _captioned(rgb: bytes, size: tuple[int, int], text: str) -> bytes:
    from PIL import Image, ImageDraw, ImageFont

    img = Image.frombytes("RGB", size, rgb)
    draw = ImageDraw.Draw(img)
    font = ImageFont.load_default(size=14)
    draw.rectangle((0, size[1] - 24, size[0], size[1]), fill=(0, 0, 0))
    draw.text((6, size[1] - 20), text, fill=(255, 255, 255), font=font)
    return img.tobytes()
