"""``physswarm run``'s video and snapshot options: checked, and the codec found, before the
run starts."""

from __future__ import annotations

import argparse
from pathlib import Path

from physswarm.cli.common import UsageError, option_int, option_size, os_error_text
from physswarm.core import registry


def add_options(p_run: argparse.ArgumentParser) -> None:
    from physswarm.media.recording import DEFAULT_EVERY, DEFAULT_FPS
    from physswarm.media.render import DEFAULT_SIZE, FOLLOW, FOLLOW_MIN_PX_PER_DIAMETER

    p_run.add_argument("--video", nargs="?", const="", metavar="PATH",
                       help="write an MP4 video; a bare file name goes into videos/, a path with a "
                            "folder is taken as is (default videos/<output folder name>.mp4)")
    p_run.add_argument("--video-every", metavar="K",
                       help=f"a video frame every K steps (default {DEFAULT_EVERY})")
    p_run.add_argument("--fps", metavar="F", help=f"video frames per second (default {DEFAULT_FPS:g})")
    p_run.add_argument("--size", metavar="WxH",
                       help=f"frame size in pixels, even (default {DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]})")
    p_run.add_argument("--codec", metavar="auto|h264|mp4v",
                       help="h264 (needs imageio-ffmpeg), mp4v (OpenCV), or auto (default)")
    p_run.add_argument("--snapshots", metavar="S1,S2,...",
                       help="write PNG frames of these steps into the output folder")
    p_run.add_argument("--bonds", action="store_true", help="draw the bonds between modules")
    p_run.add_argument("--view", metavar=f"X0,Y0,X1,Y1|{FOLLOW}",
                       help="show only this part of the world, in module diameters from the "
                            f"centre of cell (1, 1), y up, or '{FOLLOW}': a window that follows "
                            "the group (and the light when both fit), at least "
                            f"{FOLLOW_MIN_PX_PER_DIAMETER} pixels per module (default: all of it)")


def _option_view(text: str) -> tuple[float, float, float, float] | str:
    from physswarm.media.render import FOLLOW

    if text == FOLLOW:
        return FOLLOW
    try:
        view = tuple(float(v) for v in text.split(","))
    except ValueError:
        view = ()
    if len(view) != 4 or not (view[0] < view[2] and view[1] < view[3]):
        raise UsageError(f"--view '{text}' is not X0,Y0,X1,Y1 with X0 < X1 and Y0 < Y1, "
                         f"nor '{FOLLOW}'")
    return view


def _option_fps(text: str | None) -> float:
    from physswarm.media.recording import DEFAULT_FPS

    if text is None:
        return DEFAULT_FPS
    try:
        fps = float(text)
    except ValueError:
        raise UsageError(f"--fps '{text}' is not a number") from None
    if not 1 <= fps <= 240:
        raise UsageError(f"--fps '{text}' must be 1..240")
    return fps


def video_path(text: str, out: Path) -> Path:
    """--video's file: bare names go into videos/, ".mp4" is added when there is no suffix."""
    if text == "":
        return Path("videos") / f"{out.name}.mp4"
    path = Path(text)
    if path.suffix == "":
        path = path.with_suffix(".mp4")
    if path.suffix.lower() != ".mp4":
        raise UsageError(f"--video '{text}' must be an .mp4 file")
    return path if "/" in text or path.is_absolute() else Path("videos") / path


def _video(args, out: Path) -> tuple[Path | None, str | None]:
    """--video's file and codec (None, None without --video)."""
    from physswarm.media.video import CodecError, resolve_codec

    if args.video is None:
        return None, None
    path = video_path(args.video, out)
    if path.is_dir():
        raise UsageError(f"--video '{path}' is a folder")
    try:
        return path, resolve_codec(args.codec or "auto")
    except CodecError as exc:
        raise UsageError(f"--codec '{args.codec or 'auto'}': {exc}") from None


def opener(args, world, out: Path):
    """A function that opens the Recording asked for by --video / --snapshots (None if
    neither); every option is checked, and the codec found, here, before anything is made."""
    from physswarm.media.recording import DEFAULT_EVERY, Recording
    from physswarm.media.render import DEFAULT_SIZE, Renderer
    from physswarm.media.video import VideoWriter

    steps = []
    for item in (args.snapshots.split(",") if args.snapshots is not None else []):
        steps.append(option_int(item.strip(), "--snapshots step", 0))
    if args.video is None:
        for option, value in (("--video-every", args.video_every), ("--fps", args.fps),
                              ("--codec", args.codec)):
            if value is not None:
                raise UsageError(f"{option} '{value}' needs --video")
        if not steps:
            if args.size is not None or args.bonds or args.view is not None:
                raise UsageError("--size, --bonds and --view need --video or --snapshots")
            return None
    size = DEFAULT_SIZE if args.size is None else option_size(args.size, "--size", even=True)
    every = (DEFAULT_EVERY if args.video_every is None
             else option_int(args.video_every, "--video-every", 1))
    fps = _option_fps(args.fps)
    view = None if args.view is None else _option_view(args.view)
    if any(s > world.steps for s in steps):
        raise UsageError(f"--snapshots step {max(steps)} is beyond the run's {world.steps} steps")
    path, codec = _video(args, out)
    overrides = f" ({', '.join(args.overrides)})" if args.overrides else ""
    caption = (f"{world.name}{overrides} · {args.substrate} · "
               f"{registry.controller_label(world.controller)} · seed {args.seed}")

    def open_recording():
        video = None
        if path is not None:
            try:
                video = VideoWriter(path, size, fps, codec)
            except OSError as exc:
                raise UsageError(f"--video '{path}': {os_error_text(exc)}") from None
        return Recording(Renderer(size, bonds=args.bonds, caption=caption, view=view), video,
                         every, steps, out)

    return open_recording


def report(recording) -> str:
    """What the recording wrote, a line per file kind."""
    lines = []
    if recording.video is not None and recording.video.written:
        v = recording.video
        lines.append(f"  wrote {v.path} ({v.frames} frames, {v.codec}, {v.fps:g} fps)")
    if recording.written:
        lines.append(f"  wrote {len(recording.written)} snapshot(s): "
                     + ", ".join(str(p) for p in recording.written))
    return "\n".join(lines)
