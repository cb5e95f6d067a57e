"""`physswarm panel`: a labelled grid of snapshot PNGs across runs, as one PNG.

For example the paper's Fig. 6 (the group at step 200 for p = 0, 4, 8, 16) from four runs made
with ``--snapshots 200``. Inputs are PNG files or run folders (with a step: their
``snapshot-NNNNNN.png``); labels default to the world keys in which the runs differ.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from physswarm.media.plots import run_labels
from physswarm.media.recording import snapshot_path
# pygame through render, which sets SDL's dummy drivers before importing it
from physswarm.media.render import BACKGROUND, TEXT, font, pygame, save_png


class PanelError(ValueError):
    """Inputs that cannot be composed; the message names the offending one."""


def resolve_images(inputs: list[Path], step: int | None) -> list[Path]:
    """PNG paths for `inputs`: files as given, run folders through their snapshot of `step`."""
    images = []
    for item in map(Path, inputs):
        if item.is_dir():
            if step is None:
                raise PanelError(f"'{item}' is a folder: give --step to pick its snapshot")
            item = snapshot_path(item, step)
        if not item.is_file():
            raise PanelError(f"no image '{item}'")
        images.append(item)
    return images


def compose(images: list[Path], out: Path, labels: list[str] | None = None, cols: int | None = None,
            title: str = "") -> Path:
    """Lay `images` (all of one size) out in a grid, each under its label, into the PNG `out`.

    Labels default to `run_labels` of the folders the images are in.
    """
    if labels is not None and len(labels) != len(images):
        raise PanelError(f"{len(labels)} label(s) for {len(images)} image(s)")
    labels = run_labels([p.parent for p in images]) if labels is None else labels
    tiles = []
    for path in images:
        try:
            tiles.append(pygame.image.load(str(path)))
        except pygame.error:
            raise PanelError(f"'{path}' is not a readable image") from None
    size = tiles[0].get_size()
    for path, tile in zip(images, tiles):
        if tile.get_size() != size:
            raise PanelError(f"'{path}' is {tile.get_width()}x{tile.get_height()}, "
                             f"the first image is {size[0]}x{size[1]}: snapshots must be of one size")
    cols = min(len(tiles), 4) if cols is None else cols
    rows = -(-len(tiles) // cols)
    label_font = font(max(14, size[1] // 24))
    gap = max(6, size[1] // 60)
    band = label_font.get_linesize() + gap
    top = band + gap if title else 0
    width = cols * size[0] + (cols + 1) * gap
    height = top + rows * (band + size[1]) + (rows + 1) * gap
    canvas = pygame.Surface((width, height))
    canvas.fill(BACKGROUND)
    if title:
        text = label_font.render(title, True, TEXT)
        canvas.blit(text, ((width - text.get_width()) // 2, gap))
    for i, (tile, label) in enumerate(zip(tiles, labels)):
        r, c = divmod(i, cols)
        x = gap + c * (size[0] + gap)
        y = top + gap + r * (band + size[1] + gap)
        text = label_font.render(label, True, TEXT)
        canvas.blit(text, (x + (size[0] - text.get_width()) // 2, y))
        canvas.blit(tile, (x, y + band))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    save_png(out, np.ascontiguousarray(pygame.surfarray.array3d(canvas).transpose(1, 0, 2)))
    return out
