"""Video writers, codec choice, the recording observer, and the video options of `physswarm run`."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest
from conftest import read_video

from physswarm.cli import main as cli
from physswarm.cli.recording import video_path
from physswarm.media import video
from physswarm.scenario import world as worlds
from physswarm.media.recording import DEFAULT_EVERY, Recording, snapshot_path
from physswarm.media.render import Renderer
from physswarm.runner.run import run
from physswarm.core.snapshot import Scene, Snapshot
from physswarm.media.video import CodecError, VideoWriter, resolve_codec

SIZE = (96, 64)
RED, BLUE = (230, 20, 20), (20, 20, 230)
needs_h264 = pytest.mark.skipif(video.ffmpeg_with_x264() is None,
                                reason="imageio-ffmpeg with libx264 not installed")


def two_colour_frame(i: int) -> np.ndarray:
    """Red left half, blue right half, and a white bar that moves with the frame number."""
    frame = np.empty((SIZE[1], SIZE[0], 3), np.uint8)
    frame[:, : SIZE[0] // 2] = RED
    frame[:, SIZE[0] // 2 :] = BLUE
    frame[:8, 8 * i : 8 * i + 8] = 255
    return frame


def top_level_boxes(path: Path) -> list[str]:
    """Types of the top-level MP4 boxes, in file order."""
    boxes, data = [], Path(path).read_bytes()
    at = 0
    while at + 8 <= len(data):
        size = int.from_bytes(data[at : at + 4], "big")
        boxes.append(data[at + 4 : at + 8].decode("latin-1"))
        if size == 1:
            size = int.from_bytes(data[at + 8 : at + 16], "big")
        if size < 8:
            break
        at += size
    return boxes


def write_clip(path: Path, codec: str, n: int = 7) -> VideoWriter:
    writer = VideoWriter(path, SIZE, 10.0, codec)
    for i in range(n):
        writer.write(two_colour_frame(i))
    return writer


@pytest.mark.parametrize("codec", [pytest.param("h264", marks=needs_h264), "mp4v"])
def test_video_has_every_frame_at_its_size_and_colours(tmp_path, codec):
    path = tmp_path / "clip.mp4"
    writer = write_clip(path, codec)
    assert not path.exists()  # written under a .part name until closed
    writer.close()
    assert path.is_file() and not list(tmp_path.glob("*.part.mp4"))
    frames, props = read_video(path)
    assert len(frames) == props["count"] == 7
    assert (props["width"], props["height"]) == SIZE and props["fps"] == pytest.approx(10.0)
    middle = frames[3]
    assert np.abs(middle[40, 10].astype(int) - RED).max() < 20  # RGB order kept
    assert np.abs(middle[40, 80].astype(int) - BLUE).max() < 20
    assert middle[3, 28].min() > 200 and middle[3, 4].min() < 200  # frame 3's bar, not frame 0's


@needs_h264
def test_h264_path_gives_an_h264_yuv420p_faststart_file(tmp_path):
    path = tmp_path / "clip.mp4"
    write_clip(path, "h264").close()
    _, props = read_video(path)
    assert props["fourcc"] in ("avc1", "h264")
    probe = subprocess.run([video.ffmpeg_with_x264(), "-hide_banner", "-i", str(path)],
                           capture_output=True, text=True).stderr
    stream = next(line for line in probe.splitlines() if "Video:" in line)
    assert "Video: h264" in stream and "yuv420p" in stream
    boxes = top_level_boxes(path)
    assert boxes.index("moov") < boxes.index("mdat")  # +faststart: playable while downloading


def test_mp4v_path_gives_an_mp4v_stream(tmp_path):
    path = tmp_path / "clip.mp4"
    write_clip(path, "mp4v").close()
    assert read_video(path)[1]["fourcc"].lower() in ("mp4v", "fmp4")


class HalfwaySigint:
    """Stands in for ffmpeg's stdin: Ctrl-C arrives when half of a frame is written."""

    def __init__(self):
        self.received = b""

    def write(self, data):
        data = bytes(data)
        self.received += data[: len(data) // 2]
        signal.raise_signal(signal.SIGINT)
        self.received += data[len(data) // 2 :]


@needs_h264
def test_ctrl_c_while_ffmpeg_takes_a_frame_does_not_cut_it(tmp_path):
    # the frame goes to ffmpeg from the writer's feed thread, which signals never reach: the
    # run is told in the main thread, and the frame goes on to the end
    writer = VideoWriter(tmp_path / "v.mp4", SIZE, 10.0, "h264")
    real, fake = writer._proc.stdin, HalfwaySigint()
    frame = two_colour_frame(0)
    handler = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        writer._proc.stdin = fake
        with pytest.raises(KeyboardInterrupt):
            writer.write(frame)
            time.sleep(10)  # the signal comes from the feed thread, meanwhile
    finally:
        signal.signal(signal.SIGINT, handler)
    writer._frames.join()  # the feed thread is done with the frame
    writer._proc.stdin = real
    assert fake.received == frame.tobytes() and writer.frames == 1
    writer.write(frame)
    writer.close()
    assert read_video(tmp_path / "v.mp4")[1]["count"] == 1


@needs_h264
def test_ffmpeg_gone_is_an_error_naming_the_video(tmp_path):
    writer = VideoWriter(tmp_path / "v.mp4", SIZE, 10.0, "h264")
    writer.write(two_colour_frame(0))
    writer._proc.kill()
    with pytest.raises(OSError, match="ffmpeg .*v.mp4"):
        for i in range(50):  # the feed thread finds the pipe broken within a frame or two
            writer.write(two_colour_frame(i))
            time.sleep(0.02)
        writer.close()
    writer.abort()
    assert not list(tmp_path.iterdir())


def test_bad_frames_and_sizes_are_refused(tmp_path):
    with pytest.raises(ValueError, match="even"):
        VideoWriter(tmp_path / "odd.mp4", (97, 64), 10.0, "mp4v")
    writer = VideoWriter(tmp_path / "v.mp4", SIZE, 10.0, "mp4v")
    with pytest.raises(ValueError, match="expected"):
        writer.write(np.zeros((SIZE[0], SIZE[1], 3), np.uint8))
    writer.write(two_colour_frame(0))
    writer.close()


def test_codec_resolution(monkeypatch, capsys):
    with pytest.raises(CodecError, match="unknown codec 'h265'"):
        resolve_codec("h265")
    monkeypatch.setattr(video, "ffmpeg_with_x264", lambda: None)
    with pytest.raises(CodecError, match="imageio-ffmpeg"):
        resolve_codec("h264")
    assert resolve_codec("mp4v") == "mp4v" and capsys.readouterr().err == ""
    assert resolve_codec("auto") == "mp4v"
    notice = capsys.readouterr().err
    assert notice.count("\n") == 1 and "browsers may not play" in notice


@needs_h264
def test_auto_prefers_h264():
    assert resolve_codec("auto") == "h264"


# --- the recording observer ------------------------------------------------------------------


def test_recording_takes_every_kth_step_and_the_last(tmp_path):
    world = worlds.load("aggregate")
    rec = Recording(Renderer(SIZE), VideoWriter(tmp_path / "v.mp4", SIZE, 10.0, "mp4v"), every=3,
                    snapshot_steps=[0, 4, 50], snapshot_dir=tmp_path / "run")
    result = run(world, steps=10, observers=[rec], progress=False)
    assert result.summary["steps_run"] == 10
    frames, props = read_video(tmp_path / "v.mp4")
    assert props["count"] == len(frames) == 5  # steps 0, 3, 6, 9 and the last, 10
    assert rec.written == [snapshot_path(tmp_path / "run", 0), snapshot_path(tmp_path / "run", 4)]
    for path in rec.written:
        assert cv2.imread(str(path)).shape == (SIZE[1], SIZE[0], 3)
    assert rec.pending == {50}


class FakeVideo:
    """Counts frames like VideoWriter; Ctrl-C can hit its first write just after the frame is out."""

    def __init__(self, interrupt_first_write):
        self.frames, self.closed, self.interrupt = 0, False, interrupt_first_write

    def write(self, frame):
        self.frames += 1
        if self.interrupt:
            self.interrupt = False
            raise KeyboardInterrupt

    def close(self):
        self.closed = True


class FlakyRenderer(Renderer):
    """Ctrl-C hits the first frame while it is being drawn."""

    hit = False

    def render(self, snapshot, scene):
        if not self.hit:
            self.hit = True
            raise KeyboardInterrupt
        return super().render(snapshot, scene)


@pytest.mark.parametrize("renderer, video, frames", [
    (Renderer(SIZE), FakeVideo(interrupt_first_write=True), 1),  # written: not again
    (FlakyRenderer(SIZE), FakeVideo(interrupt_first_write=False), 1),  # not written: added
])
def test_ctrl_c_in_a_frame_leaves_it_in_the_video_once(renderer, video, frames):
    scene = Scene(size=(10.0, 8.0), walls=np.zeros((0, 4)), light=None, reach_radius=1.0)
    snap = Snapshot(step=0, positions=np.array([[5.0, 4.0]]), angles=np.zeros(1),
                    active=np.ones(1, bool), potential=np.ones(1), light=np.zeros(1, np.int8),
                    contacts=np.zeros((0, 2), int))
    rec = Recording(renderer, video, every=1)
    with pytest.raises(KeyboardInterrupt):
        rec.on_step(snap, scene)
    rec.close()
    assert video.frames == frames and video.closed


# --- `physswarm run` with video options -----------------------------------------------------


@pytest.mark.parametrize("argv, bad", [
    (["--video", "v.mp4", "--size", "0x5"], "0x5"),
    (["--video", "v.mp4", "--size", "321x240"], "321x240"),
    (["--video", "v.mp4", "--size", "big"], "big"),
    (["--snapshots", "a,b"], "'a'"),
    (["--snapshots", "5,-1"], "'-1'"),
    (["--snapshots", "999"], "999"),
    (["--video", "v.mp4", "--codec", "h265"], "h265"),
    (["--video", "v.mp4", "--fps", "0"], "'0'"),
    (["--video", "v.mp4", "--video-every", "x"], "'x'"),
    (["--video", "v.avi"], "v.avi"),
    (["--fps", "30"], "--fps"),
    (["--snapshots", "0", "--view", "1,2,0,5"], "1,2,0,5"),
    (["--snapshots", "0", "--view", "a,b,c,d"], "a,b,c,d"),
    (["--snapshots", "0", "--view", "folow"], "folow"),
])
def test_bad_video_options_are_one_line_and_write_nothing(tmp_path, monkeypatch, capsys, argv, bad):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["run", "aggregate", "--steps", "20", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and bad in err
    assert list(tmp_path.iterdir()) == []


def test_unavailable_codec_is_an_error_before_the_run(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(video, "ffmpeg_with_x264", lambda: None)
    assert cli.main(["run", "aggregate", "--steps", "20", "--video", "v.mp4", "--codec", "h264"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "h264" in err and "imageio-ffmpeg" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("given, expected", [
    ("", "videos/agg.mp4"), ("light.mp4", "videos/light.mp4"), ("light", "videos/light.mp4"),
    ("out/light.mp4", "out/light.mp4"), ("./light.mp4", "./light.mp4"),
])
def test_video_path_rule(given, expected):
    assert video_path(given, Path("runs/agg")) == Path(expected)


def test_run_with_video_and_snapshots(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = cli.main(["run", "aggregate", "--steps", "25", "--video", "v.mp4", "--codec", "mp4v",
                     "--video-every", "10", "--size", "320x240", "--snapshots", "0,25",
                     "--out", "run"])
    assert code == 0
    frames, props = read_video(tmp_path / "videos" / "v.mp4")
    assert len(frames) == 4 and (props["width"], props["height"]) == (320, 240)  # 0, 10, 20, 25
    for step in (0, 25):
        assert cv2.imread(str(snapshot_path(tmp_path / "run", step))).shape == (240, 320, 3)
    assert "wrote videos/v.mp4 (4 frames" in capsys.readouterr().out


def test_run_with_the_follow_view_zooms_in_and_gives_the_same_snapshots_again(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    common = ["run", "aggregate", "--substrate", "lattice", "--steps", "30", "--size", "320x240",
              "--snapshots", "0,30"]
    for out, view in (("a", ["--view", "follow"]), ("b", ["--view", "follow"]), ("whole", [])):
        assert cli.main([*common, *view, "--out", out, "--quiet"]) == 0
    for step in (0, 30):
        a, b, whole = (snapshot_path(tmp_path / out, step).read_bytes() for out in ("a", "b", "whole"))
        assert a == b
        drawn = [(cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR) < 250).any(axis=2).sum()
                 for png in (a, whole)]
        assert drawn[0] > 2 * drawn[1]  # the group drawn larger: more of the frame is not white


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_stop_signal_leaves_a_playable_video_and_the_outputs(tmp_path, signum):
    """A real Ctrl-C, `timeout` / `docker stop` or closed terminal: SIGINT, SIGTERM or SIGHUP
    to a running `physswarm run` with a video, all handled alike."""
    part = tmp_path / "v" / "long.part.mp4"

    def default_signals():  # a shell's background job ignores SIGINT, nohup SIGHUP
        for each in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            signal.signal(each, signal.SIG_DFL)

    proc = subprocess.Popen(
        [sys.executable, "-m", "physswarm.cli.main", "run", "light", "--steps", "100000",
         "--no-stop-at-light", "--video", "v/long.mp4", "--out", "run", "--quiet"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=default_signals)
    deadline = time.monotonic() + 30
    while not (part.exists() and part.stat().st_size > 0) and time.monotonic() < deadline:
        time.sleep(0.1)  # ffmpeg has written frames: the run is well under way
    time.sleep(1.5)
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signum, err
    assert b"Traceback" not in err
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["interrupted"] is True and 0 < summary["steps_run"] < 100000
    assert summary["signal"] == signal.Signals(signum).name
    rows = (tmp_path / "run" / "metrics.csv").read_text().splitlines()
    assert len(rows) == 1 + summary["steps_run"] + 1  # header, steps 0..steps_run
    frames, props = read_video(tmp_path / "v" / "long.mp4")
    # a frame every DEFAULT_EVERY steps from 0, plus the last step's
    done = summary["steps_run"]
    assert len(frames) == props["count"] == done // DEFAULT_EVERY + 1 + (done % DEFAULT_EVERY != 0)
    assert not part.exists() and not (tmp_path / "run" / ".lock").exists()
