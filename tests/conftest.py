"""Shared helpers: hand-built lattice views, a scripted random source, reading a video."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from physswarm.core.geometry import HexGrid
from physswarm.core.view import LIGHT_NONE, FaceView, routed_view


def lattice_view(cells, width=20, height=20, walls=(), dormant=(), rows=None,
                 light_dir=None, light=None, broadcast=None) -> FaceView:
    """Exact lattice view of active modules on `cells` ((col, row), 0-based); module i = cells[i].

    `walls` and `dormant` are further (col, row) cells that block faces without being neighbours;
    `broadcast` is what each module broadcasts (by module), for the channel's reads.
    """
    grid = HexGrid(width, height)
    flat = np.array([grid.cell(c, r) for c, r in cells], dtype=np.int64)
    occupant = np.full(grid.size, -1)
    occupant[flat] = np.arange(flat.size)
    blocked_cells = np.zeros(grid.size, dtype=bool)
    wall_cells = np.zeros(grid.size, dtype=bool)
    for c, r in walls:
        wall_cells[grid.cell(c, r)] = True
    for c, r in list(walls) + list(dormant):
        blocked_cells[grid.cell(c, r)] = True
    rows = np.arange(flat.size) if rows is None else np.asarray(rows)
    around = grid.neighbours[flat[rows]]
    neighbour = occupant[around]
    n = rows.size
    occ = neighbour >= 0
    return routed_view(
        rows, neighbour, flat[rows], None if broadcast is None else np.asarray(broadcast, float),
        blocked=blocked_cells[around], wall=wall_cells[around],
        linked=occ & np.roll(occ, -1, axis=1),
        light_dir=np.zeros((n, 2)) if light_dir is None else np.asarray(light_dir, float),
        light=np.full(n, LIGHT_NONE, np.int8) if light is None else np.asarray(light, np.int8),
    )


def face_view(neighbour, blocked=None, linked=None, light_dir=None, light=None,
              broadcast=None) -> FaceView:
    """A view written out face by face: `neighbour` is (n, 6), the module on each face (row i
    is module i), -1 for no module; `broadcast` is what each module broadcasts."""
    neighbour = np.asarray(neighbour)
    n = len(neighbour)
    occ = neighbour >= 0
    return routed_view(
        np.arange(n), neighbour, np.arange(n),
        None if broadcast is None else np.asarray(broadcast, float),
        blocked=np.zeros((n, 6), bool) if blocked is None else np.asarray(blocked, bool),
        wall=np.zeros((n, 6), bool),
        linked=(occ & np.roll(occ, -1, axis=1)) if linked is None else np.asarray(linked, bool),
        light_dir=np.zeros((n, 2)) if light_dir is None else np.asarray(light_dir, float),
        light=np.full(n, LIGHT_NONE, np.int8) if light is None else np.asarray(light, np.int8),
    )


class ScriptedRng:
    """Stands in for a Generator in the token exchange: hands out prescribed face picks."""

    def __init__(self, picks):
        self.picks = np.asarray(picks)

    def integers(self, low, high, size):
        assert (low, high) == (0, 6) and tuple(size) == self.picks.shape
        return self.picks


class ScriptedUniform:
    """Stands in for a Generator's `random`: hands out prescribed draws, one row per module."""

    def __init__(self, draws):
        self.draws = np.asarray(draws)

    def random(self, size):
        assert tuple(size) == self.draws.shape
        return self.draws


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def read_video(path: Path) -> tuple[list[np.ndarray], dict]:
    """All frames (RGB) and the properties OpenCV reports."""
    cap = cv2.VideoCapture(str(path))
    assert cap.isOpened(), f"{path} does not open"
    fourcc = int(cap.get(cv2.CAP_PROP_FOURCC)).to_bytes(4, "little").decode(errors="replace")
    props = dict(count=int(cap.get(cv2.CAP_PROP_FRAME_COUNT)), fourcc=fourcc,
                 width=int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)),
                 height=int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT)), fps=cap.get(cv2.CAP_PROP_FPS))
    frames = []
    while True:
        ok, bgr = cap.read()
        if not ok:
            break
        frames.append(bgr[..., ::-1])
    cap.release()
    return frames, props
