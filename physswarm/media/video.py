"""Video writers: H.264 MP4 through imageio-ffmpeg's ffmpeg, or OpenCV's mp4v MP4.

`resolve_codec` picks and checks the codec before a run starts, so an unavailable one is an
error up front. Writers take RGB uint8 frames (H.264 frames go to ffmpeg from a thread of their
own, so that the run goes on while ffmpeg encodes on another core), write to ``NAME.part.mp4``
and rename it to the final path on `close()`; closing after Ctrl-C gives a complete, playable file of the frames
written so far. The part file is claimed (`physswarm.core.files.Claim`) while it is written, so a
second run given the same video refuses at once; a video that fails, or got no frame, is
removed, never left as a file that cannot be opened.
"""

from __future__ import annotations

import os
import queue
import subprocess
import sys
import tempfile
import threading
from functools import lru_cache
from pathlib import Path

import numpy as np

from physswarm.core.files import Claim, make_folders, remove_empty
from physswarm.core.interrupt import signals_deferred

#: "auto" is H.264 when imageio-ffmpeg (with libx264) is installed, else mp4v.
CODECS = ("auto", "h264", "mp4v")


class CodecError(ValueError):
    """The requested codec cannot be used here; the message says why and what to install."""


_NO_H264 = "codec 'h264' needs imageio-ffmpeg with libx264: pip install 'physswarm[video]'"
#: Frames waiting for ffmpeg before `VideoWriter.write` waits too (2 MB each at the default size).
PIPE_FRAMES = 8


@lru_cache(maxsize=None)
def ffmpeg_with_x264() -> str | None:
    """Path of imageio-ffmpeg's ffmpeg if it can encode with libx264, else None: whether H.264
    can be written here, as `resolve_codec` and the H.264 writer ask it (and what a test
    replaces to stand in for a machine without it)."""
    try:
        import imageio_ffmpeg

        exe = imageio_ffmpeg.get_ffmpeg_exe()
        encoders = subprocess.run([exe, "-hide_banner", "-encoders"], capture_output=True,
                                  text=True, timeout=30).stdout
    except (ImportError, RuntimeError, OSError, subprocess.SubprocessError):
        return None
    return exe if " libx264 " in encoders else None


@lru_cache(maxsize=None)
def _mp4v_works() -> bool:
    """True when this OpenCV build can write mp4v MP4 files (tried on a scratch file)."""
    import cv2

    with tempfile.TemporaryDirectory() as folder:
        writer = cv2.VideoWriter(os.path.join(folder, "probe.mp4"), cv2.VideoWriter_fourcc(*"mp4v"),
                                 10.0, (32, 32))
        ok = writer.isOpened()
        writer.release()
    return ok


def resolve_codec(name: str = "auto") -> str:
    """The codec to use, "h264" or "mp4v", for the request `name` (one of `CODECS`).

    Raises CodecError when the requested codec is not available. "auto" falling back to mp4v
    prints a one-line notice on stderr.
    """
    if name not in CODECS:
        raise CodecError(f"unknown codec '{name}': choose one of {', '.join(CODECS)}")
    if name in ("auto", "h264") and ffmpeg_with_x264():
        return "h264"
    if name == "h264":
        raise CodecError(_NO_H264)
    if not _mp4v_works():
        raise CodecError("codec 'mp4v' is not available in this OpenCV build"
                         + (" and imageio-ffmpeg is not installed" if name == "auto" else ""))
    if name == "auto":
        print("physswarm: notice: imageio-ffmpeg not installed, writing OpenCV mp4v MP4, which "
              "browsers may not play (pip install 'physswarm[video]' for H.264)", file=sys.stderr)
    return "mp4v"


class VideoWriter:
    """Writes RGB frames of `size` (width, height) at `fps` to an MP4 file with `codec`."""

    def __init__(self, path: Path, size: tuple[int, int], fps: float, codec: str = "h264"):
        width, height = size
        if width % 2 or height % 2:
            raise ValueError(f"video size {width}x{height} must be even (yuv420p)")
        if codec not in ("h264", "mp4v"):
            raise CodecError(f"unknown codec '{codec}': choose h264 or mp4v")
        self.path, self.size, self.fps, self.codec = Path(path), (width, height), fps, codec
        if self.path.is_dir():
            raise IsADirectoryError(f"'{self.path}' is a folder")
        self.frames = 0
        self.written = False  # the file is complete at `path`
        self._part = self.path.with_name(self.path.stem + ".part.mp4")
        self._proc = self._cv = self._pump = None
        self._made = make_folders(self.path.parent)
        try:
            self._claim = Claim(self._part, f"video '{self.path}'", lock_file=False)
        except BaseException:
            remove_empty(self._made)
            raise
        try:
            if codec == "h264":
                self._open_ffmpeg()
            else:
                self._open_opencv()
        except BaseException:
            self._discard()
            raise
        self._closed = False

    def _open_opencv(self) -> None:
        import cv2

        self._cv = cv2.VideoWriter(str(self._part), cv2.VideoWriter_fourcc(*"mp4v"),
                                   float(self.fps), self.size)
        if not self._cv.isOpened():
            raise OSError(f"OpenCV could not open '{self._part}' for writing")

    def _open_ffmpeg(self) -> None:
        exe = ffmpeg_with_x264()
        if exe is None:
            raise CodecError(_NO_H264)
        width, height = self.size
        cmd = [exe, "-hide_banner", "-loglevel", "error", "-y",
               "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}", "-r", f"{self.fps:g}",
               "-i", "-", "-an",
               # ultrafast: encoding must cost less than the (fast) simulation; the flat figure
               # frames still come out at a few KB each. zerolatency: no frame lookahead, so
               # ffmpeg takes each frame off the pipe at once (~0.1x less video cost, measured).
               "-c:v", "libx264", "-preset", "ultrafast", "-tune", "zerolatency", "-crf", "20", "-pix_fmt", "yuv420p",
               "-movflags", "+faststart", str(self._part)]
        self._log = tempfile.TemporaryFile()
        # A session of its own: Ctrl-C in the terminal reaches Python only, which then closes
        # the pipe so that ffmpeg finishes the file properly.
        self._proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                      stderr=self._log, start_new_session=True)
        # A write to the pipe waits while ffmpeg encodes the frame before: a thread does the
        # waiting (signals reach only the main thread, so no frame is cut off half-written).
        self._frames: queue.Queue[bytes | None] = queue.Queue(PIPE_FRAMES)
        self._pipe_broken = False
        self._pump = threading.Thread(target=self._feed_ffmpeg, name="ffmpeg feed", daemon=True)
        self._pump.start()

    def _feed_ffmpeg(self) -> None:
        """The feed thread: frames from the queue to ffmpeg's stdin, until None; after a broken
        pipe, the rest are dropped (`write` and `close` then report ffmpeg's failure)."""
        while True:
            data = self._frames.get()
            try:
                if data is None:
                    return
                if not self._pipe_broken:
                    self._proc.stdin.write(data)
            except (BrokenPipeError, ValueError):
                self._pipe_broken = True  # ffmpeg is gone (ValueError: stdin closed)
            finally:
                self._frames.task_done()

    def _stop_feed(self) -> None:
        if self._pump is not None:
            self._frames.put(None)
            self._pump.join()
            self._pump = None

    def write(self, frame: np.ndarray) -> None:
        """Append one (height, width, 3) uint8 RGB frame."""
        if frame.shape != (self.size[1], self.size[0], 3) or frame.dtype != np.uint8:
            raise ValueError(f"frame of shape {frame.shape} {frame.dtype}, expected "
                             f"({self.size[1]}, {self.size[0]}, 3) uint8")
        with signals_deferred():
            if self.codec == "h264":
                if self._pipe_broken:
                    raise OSError(f"ffmpeg stopped while writing '{self.path}': "
                                  f"{self._ffmpeg_log()}")
                self._frames.put(frame.tobytes())  # a copy: the renderer reuses its buffer
            else:
                self._cv.write(np.ascontiguousarray(frame[..., ::-1]))
            self.frames += 1

    def _ffmpeg_log(self) -> str:
        """The first line ffmpeg wrote (the cause; what follows is its consequences)."""
        self._log.seek(0)
        lines = self._log.read().decode(errors="replace").strip().splitlines()
        return lines[0] if lines else "no message"

    def close(self) -> None:
        """Finish the file and move it to `path` (idempotent). A video with no frame, or one
        the encoder failed on, is removed (the latter raising OSError)."""
        if self._closed:
            return
        self._closed = True
        try:
            self._finish_encoder()
            if self.frames:
                os.replace(self._part, self.path)
                self.written = True
        finally:
            self._discard()

    def abort(self) -> None:
        """Stop writing and remove what was written (idempotent)."""
        if self._closed:
            return
        self._closed = True
        if self._proc is not None:
            self._proc.kill()
            self._stop_feed()
        try:
            self._finish_encoder()
        except OSError:
            pass  # a killed encoder fails: its file goes anyway
        finally:
            self._discard()

    def _finish_encoder(self) -> None:
        if self._proc is not None:
            self._stop_feed()
            try:
                self._proc.stdin.close()
            except BrokenPipeError:
                pass  # ffmpeg already gone: its exit status below says why
            status = self._proc.wait()
            message = self._ffmpeg_log()
            self._log.close()
            self._proc = None
            if status != 0:
                raise OSError(f"ffmpeg failed writing '{self.path}' (status {status}): {message}")
        elif self._cv is not None:
            self._cv.release()
            self._cv = None

    def _discard(self) -> None:
        """Remove the part file (and the folders made for it) unless it became the video;
        release its claim."""
        if not self.written:
            self._part.unlink(missing_ok=True)
            remove_empty(self._made)
        self._claim.release()
