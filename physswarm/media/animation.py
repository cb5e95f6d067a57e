"""Animated pictures of a run: an Observer that keeps every K-th frame, and a writer of animated
WebP or GIF files (Pillow), for the README's moving picture: a repository page plays no MP4,
and an animated WebP of a few hundred small frames stays under a megabyte where a GIF's 256
colours and no inter-frame compression would not."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from physswarm.core.snapshot import Scene, Snapshot
from physswarm.media.render import Renderer

#: The suffixes an animation may be written as, with Pillow's format name.
FORMATS = {".webp": "WEBP", ".gif": "GIF"}


class Frames:
    """Keeps a rendered frame every `every` steps from step 0, and the last step's."""

    def __init__(self, renderer: Renderer, every: int):
        if every < 1:
            raise ValueError(f"frame stride {every} must be >= 1")
        self.renderer, self.every = renderer, every
        self.frames: list[np.ndarray] = []
        self._last: tuple[Snapshot, Scene] | None = None
        self._kept_last = False

    def on_step(self, snapshot: Snapshot, scene: Scene) -> None:
        self._last = (snapshot, scene)
        self._kept_last = snapshot.step % self.every == 0
        if self._kept_last:
            self.frames.append(self.renderer.render(snapshot, scene))

    def close(self) -> None:
        if self._last is not None and not self._kept_last:
            self.frames.append(self.renderer.render(*self._last))
            self._kept_last = True


def save_animation(path: Path, frames: list[np.ndarray], fps: float, quality: int = 60) -> int:
    """Write `frames` as an animated WebP or GIF (by `path`'s suffix), looping, whole or not at
    all; the bytes written."""
    from PIL import Image

    path = Path(path)
    kind = FORMATS.get(path.suffix.lower())
    if kind is None:
        raise ValueError(f"animation '{path}' must end in {' or '.join(FORMATS)}")
    if not frames:
        raise ValueError(f"animation '{path}': no frames")
    images = [Image.fromarray(frame) for frame in frames]
    options = {"quality": quality, "method": 6} if kind == "WEBP" else {"optimize": True}
    part = path.with_name(f".{path.name}.part")
    try:
        images[0].save(part, format=kind, save_all=True, append_images=images[1:], loop=0,
                       duration=round(1000 / fps), **options)
        os.replace(part, path)
    finally:
        part.unlink(missing_ok=True)
    return path.stat().st_size
