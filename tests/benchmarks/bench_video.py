"""Cost of recording a video: a run with video at the default frame stride vs the same without.

    python tests/benchmarks/bench_video.py [--substrate lattice|physics|both] [--steps N]
                                           [--repeats K] [--codec auto|h264|mp4v]

Runs the standard light case through `physswarm.runner.run.run` (same seed, so both runs take the same
steps), with and without a `Recording` at the defaults (frame every DEFAULT_EVERY steps,
DEFAULT_SIZE, DEFAULT_FPS). Prints the wall time and the CPU time (this process plus the
ffmpeg encoder, which runs in its own process) of each, the median of K alternating repeats,
and their ratios beside the target of 1.5x.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from physswarm.scenario import world as worlds
from physswarm.media.recording import DEFAULT_EVERY, DEFAULT_FPS, Recording
from physswarm.media.render import DEFAULT_SIZE, Renderer
from physswarm.runner.run import run
from physswarm.media.video import VideoWriter, resolve_codec

TARGET = 1.5


def cpu_seconds() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def timed_run(world, substrate: str, steps: int | None, video: Path | None, codec: str):
    """(wall s, cpu s, steps run, frames) of one run, with a video at `video` if given."""
    wall, cpu = time.perf_counter(), cpu_seconds()
    observers = []
    if video is not None:
        observers = [Recording(Renderer(DEFAULT_SIZE, caption="bench"),
                               VideoWriter(video, DEFAULT_SIZE, DEFAULT_FPS, codec), DEFAULT_EVERY)]
    result = run(world, substrate=substrate, seed=0, steps=steps, observers=observers, progress=False)
    frames = observers[0].video.frames if observers else 0
    return time.perf_counter() - wall, cpu_seconds() - cpu, result.summary["steps_run"], frames


def bench(substrate: str, steps: int | None, repeats: int, codec: str) -> None:
    world = worlds.load("light")
    timed_run(world, substrate, 20, None, codec)  # warm-up: imports, caches
    plain, video = [], []
    with tempfile.TemporaryDirectory() as folder:
        for rep in range(repeats):
            plain.append(timed_run(world, substrate, steps, None, codec))
            video.append(timed_run(world, substrate, steps, Path(folder) / f"{rep}.mp4", codec))
            size_kb = (Path(folder) / f"{rep}.mp4").stat().st_size / 1024
    wall0, cpu0 = (statistics.median(r[i] for r in plain) for i in (0, 1))
    wall1, cpu1 = (statistics.median(r[i] for r in video) for i in (0, 1))
    steps_run, frames = video[-1][2], video[-1][3]
    verdict = "met" if wall1 / wall0 <= TARGET else "MISSED"
    print(f"{substrate}: standard light case, {steps_run} steps, {frames} frames "
          f"({DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]}, every {DEFAULT_EVERY} steps, {codec}, "
          f"{size_kb:.0f} KB)")
    for label, wall, cpu in (("without video", wall0, cpu0), ("with video", wall1, cpu1)):
        print(f"  {label + ':':14s} wall {wall:6.2f} s ({wall / steps_run * 1e3:.2f} ms/step), "
              f"cpu {cpu:6.2f} s")
    print(f"  ratio: wall {wall1 / wall0:.2f}x, cpu {cpu1 / cpu0:.2f}x "
          f"(target <= {TARGET}x on wall: {verdict})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--substrate", choices=("lattice", "physics", "both"), default="lattice")
    parser.add_argument("--steps", type=int, help="at most this many steps (default: to the light)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--codec", default="auto")
    args = parser.parse_args()
    codec = resolve_codec(args.codec)
    for substrate in ("lattice", "physics") if args.substrate == "both" else (args.substrate,):
        bench(substrate, args.steps, args.repeats, codec)


if __name__ == "__main__":
    main()
