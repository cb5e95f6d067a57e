"""The documentation's moving pictures: the README's animated picture (the light case on disks,
bonds drawn, the view following the group) and the gallery (each bundled world on disks, a
short H.264 clip each, written into a built site)."""

from __future__ import annotations

import sys
from pathlib import Path

from physswarm.cli.common import UsageError
from physswarm.core import registry
from physswarm.core.bundled import bundled

#: Every picture and clip is of the disks: the substrate the lattice cannot show.
SUBSTRATE = "physics"


def _caption(world, seed: int) -> str:
    return (f"{world.name} · {SUBSTRATE} · {registry.controller_label(world.controller)} · "
            f"seed {seed}")


def picture(out: Path, world_name: str, seed: int, steps: int | None, every: int,
            size: tuple[int, int], fps: float) -> None:
    """Run `world_name` on disks and write it as an animated WebP or GIF at `out`."""
    from physswarm.media.animation import FORMATS, Frames, save_animation
    from physswarm.media.render import FOLLOW, Renderer
    from physswarm.runner.run import run
    from physswarm.scenario import world as worlds

    if out.suffix.lower() not in FORMATS:
        raise UsageError(f"--out '{out}' must end in {' or '.join(FORMATS)}")
    if not out.parent.is_dir():
        raise UsageError(f"--out '{out}': folder '{out.parent}' does not exist")
    world = worlds.load(world_name)
    frames = Frames(Renderer(size, bonds=True, caption=_caption(world, seed), view=FOLLOW), every)
    result = run(world, substrate=SUBSTRATE, seed=seed, steps=steps, observers=[frames])
    frames.close()
    size_bytes = save_animation(out, frames.frames, fps)
    light = result.summary["steps_to_light"]
    print(f"wrote {out}: {len(frames.frames)} frames of {result.summary['steps_run']} steps "
          f"(light {'not reached' if light is None else f'reached at step {light}'}), "
          f"{size_bytes / 1e6:.2f} MB")


def gallery(site: Path, names: list[str] | None, steps: int, every: int,
            size: tuple[int, int]) -> None:
    """Film each bundled world (or those `names`) on disks into SITE/gallery/NAME.mp4."""
    from physswarm.media.recording import DEFAULT_FPS, Recording
    from physswarm.media.render import FOLLOW, Renderer
    from physswarm.media.video import CodecError, VideoWriter, resolve_codec
    from physswarm.runner.run import run
    from physswarm.scenario import world as worlds

    folder = site / "gallery"
    if not (folder / "index.html").is_file():
        raise UsageError(f"--site '{site}' has no gallery page (gallery/index.html): build the "
                         f"site first (mkdocs build)")
    shipped = sorted(bundled("worlds"))
    for name in names or ():
        if name not in shipped:
            raise UsageError(f"--worlds '{name}' is not a bundled world ({', '.join(shipped)})")
    try:
        codec = resolve_codec("h264")  # a browser plays H.264 only
    except CodecError as exc:
        raise UsageError(f"the gallery needs H.264: {exc}") from None
    for name in names or shipped:
        world = worlds.load(name)
        renderer = Renderer(size, bonds=True, caption=_caption(world, 0), view=FOLLOW)
        recording = Recording(renderer, VideoWriter(folder / f"{name}.mp4", size, DEFAULT_FPS,
                                                    codec), every)
        try:
            result = run(world, substrate=SUBSTRATE, seed=0, steps=min(steps, world.steps),
                         observers=[recording])
        finally:
            recording.close()
        for line in recording.errors:
            raise UsageError(line)
        print(f"wrote {folder / name}.mp4: {result.summary['steps_run']} steps",
              file=sys.stdout, flush=True)
