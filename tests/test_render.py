"""The off-screen renderer: what is drawn where, for hand-made and real snapshots."""

from __future__ import annotations

import functools
import hashlib

import numpy as np
import pytest

from physswarm.media import render
from physswarm.scenario import world as worlds
from physswarm.media.render import FOLLOW, FOLLOW_MIN_PX_PER_DIAMETER, LEVELS, Renderer, potential_colours
from physswarm.runner.run import make_substrate, run
from physswarm.core.snapshot import Scene, Snapshot
from physswarm.core.view import LIGHT_LIT, LIGHT_SHADOWED

SIZE = (320, 240)


def small_case(step=42):
    """A 20 x 17 world: a wall, the light, three lit active modules, one shadowed, one dormant."""
    scene = Scene(size=(20.0, 17.0), walls=np.array([[9.0, -0.5, 11.0, 6.0]]), light=(3.0, 8.5),
                  reach_radius=1.0)
    positions = np.array([[14.0, 12.0], [15.0, 12.0], [14.5, 12.866], [17.0, 4.0], [5.0, 3.0]])
    snap = Snapshot(step=step, positions=positions, angles=np.zeros(5),
                    active=np.array([True, True, True, True, False]),
                    potential=np.array([100.0, 50.0, 0.0, 80.0, 0.0]),
                    light=np.array([LIGHT_LIT, LIGHT_LIT, LIGHT_LIT, LIGHT_SHADOWED, 0], np.int8),
                    contacts=np.array([[0, 1], [0, 2], [1, 2]]))
    return scene, snap


def pixel(frame, renderer, scene, point):
    x, y = np.floor(renderer.to_pixels(scene, point)[0]).astype(int)
    return frame[y, x].astype(int)


def close_to(actual, expected, tol=3):
    return np.abs(np.asarray(actual, int) - np.asarray(expected, int)).max() <= tol


def test_frame_has_the_requested_size_and_type():
    scene, snap = small_case()
    frame = Renderer(SIZE).render(snap, scene)
    assert frame.shape == (SIZE[1], SIZE[0], 3) and frame.dtype == np.uint8


def test_modules_wall_and_light_have_their_colours_where_they_are():
    scene, snap = small_case()
    r = Renderer(SIZE)
    frame = r.render(snap, scene)
    levels = potential_colours()
    # potentials 100, 50, 0 of a frame maximum of 100: top, middle and bottom of the scale
    assert close_to(pixel(frame, r, scene, snap.positions[0]), levels[LEVELS - 1])
    assert close_to(pixel(frame, r, scene, snap.positions[1]), levels[round(0.5 * (LEVELS - 1))])
    assert close_to(pixel(frame, r, scene, snap.positions[2]), levels[0])
    assert close_to(pixel(frame, r, scene, snap.positions[4]), render.DORMANT)
    assert close_to(pixel(frame, r, scene, scene.light), render.LIGHT)
    assert close_to(pixel(frame, r, scene, (10.0, 2.0)), render.WALL)
    assert close_to(pixel(frame, r, scene, (6.0, 14.0)), render.BACKGROUND, tol=0)


def test_colour_follows_the_potential_not_the_module():
    scene, snap = small_case()
    swapped = Snapshot(**{**snap.__dict__, "potential": snap.potential[[2, 1, 0, 3, 4]]})
    r = Renderer(SIZE)
    a, b = r.render(snap, scene), r.render(swapped, scene)
    assert close_to(pixel(a, r, scene, snap.positions[0]), pixel(b, r, scene, snap.positions[2]))
    assert close_to(pixel(a, r, scene, snap.positions[2]), pixel(b, r, scene, snap.positions[0]))
    assert not close_to(pixel(a, r, scene, snap.positions[0]), pixel(b, r, scene, snap.positions[0]))


def test_shadowed_module_is_marked():
    scene, snap = small_case()
    r = Renderer(SIZE)
    frame = r.render(snap, scene)
    assert close_to(pixel(frame, r, scene, snap.positions[3]), render.MODULE_SHADOW_MARK, tol=40)
    lit = Snapshot(**{**snap.__dict__, "light": np.full(5, LIGHT_LIT, np.int8)})
    unmarked = r.render(lit, scene)
    assert not close_to(pixel(unmarked, r, scene, snap.positions[3]), render.MODULE_SHADOW_MARK, tol=40)


def test_step_number_changes_only_the_text_corner():
    scene, snap = small_case(step=42)
    r = Renderer(SIZE)
    a = r.render(snap, scene)
    b = r.render(small_case(step=9999)[1], scene)
    assert np.array_equal(a, r.render(snap, scene))  # same input, same frame
    ys, xs = np.nonzero((a != b).any(axis=2))
    assert ys.size > 0
    assert xs.max() < SIZE[0] / 2 and ys.max() < SIZE[1] / 4


def test_bonds_are_drawn_on_request():
    scene, snap = small_case()
    midpoint = snap.positions[[0, 1]].mean(axis=0)
    plain = Renderer(SIZE)
    bonded = Renderer(SIZE, bonds=True)
    assert not close_to(pixel(plain.render(snap, scene), plain, scene, midpoint), render.BOND)
    assert close_to(pixel(bonded.render(snap, scene), bonded, scene, midpoint), render.BOND)


def test_a_view_zooms_in_and_clips_what_is_outside():
    scene, snap = small_case()
    whole, zoomed = Renderer(SIZE), Renderer(SIZE, view=(12.0, 10.0, 18.0, 15.0))
    top_colour = potential_colours()[LEVELS - 1]

    def disk_area(r):
        frame = r.render(snap, scene)
        return (np.abs(frame.astype(int) - top_colour).max(axis=2) <= 3).sum()

    assert disk_area(zoomed) > 4 * disk_area(whole)
    # a module just right of the view, where the legend is drawn, leaves no trace
    moved = Snapshot(**{**snap.__dict__, "positions": np.vstack([snap.positions[:4], [[19.5, 12.0]]])})
    assert np.array_equal(zoomed.render(snap, scene), zoomed.render(moved, scene))
    with pytest.raises(ValueError, match="view"):
        Renderer(SIZE, view=(5.0, 0.0, 1.0, 3.0))


def test_too_small_a_frame_is_refused():
    with pytest.raises(ValueError, match="too small"):
        Renderer((16, 240))


def module_pixels_are_drawn(substrate_name, world_name, steps):
    world = worlds.load(world_name)
    rng = np.random.default_rng(3)
    sub = make_substrate(substrate_name, world, rng)
    for _ in range(steps):
        sub.step(rng)
    snap = sub.snapshot(steps)
    r = Renderer(render.DEFAULT_SIZE)
    frame = r.render(snap, sub.scene)
    nothing = Snapshot(step=snap.step, positions=np.zeros((0, 2)), angles=np.zeros(0),
                       active=np.zeros(0, bool), potential=np.zeros(0), light=np.zeros(0, np.int8),
                       contacts=np.zeros((0, 2), int))
    drawn = (frame != r.render(nothing, sub.scene)).any(axis=2)
    scale = np.diff(r.to_pixels(sub.scene, [(0.0, 0.0), (1.0, 0.0)])[:, 0])[0]  # px per diameter
    half = max(1, int(0.6 * sub.scene.radius * scale))  # a square inside each disk
    for x, y in np.floor(r.to_pixels(sub.scene, snap.positions)).astype(int):
        assert drawn[y - half : y + half + 1, x - half : x + half + 1].mean() > 0.5
    assert close_to(pixel(frame, r, sub.scene, sub.scene.light), render.LIGHT)


def test_a_lattice_snapshot_is_drawn():
    module_pixels_are_drawn("lattice", "wall_gap3", 5)


def test_a_physics_snapshot_is_drawn():
    module_pixels_are_drawn("physics", "light", 3)


# --- the follow view ------------------------------------------------------------------------

FOLLOW_SIZE = render.DEFAULT_SIZE
#: Frames of the follow-view runs are taken every this many steps, as videos are by default.
EVERY = 10
#: The follow-view runs: the standard light case (the light comes within reach on the way, about
#: step 150 on the lattice, 200 on disks).
FOLLOW_RUNS = [("lattice", seed, ()) for seed in (0, 1, 2)] + [
    ("physics", seed, ("steps=500",)) for seed in (0, 1)]


def without(snap: Snapshot, i: int) -> Snapshot:
    """`snap` with module i left out (contacts dropped: bonds are not drawn here)."""
    return Snapshot(step=snap.step, positions=np.delete(snap.positions, i, axis=0),
                    angles=np.delete(snap.angles, i), active=np.delete(snap.active, i),
                    potential=np.delete(snap.potential, i), light=np.delete(snap.light, i),
                    contacts=np.zeros((0, 2), int))


@functools.lru_cache(maxsize=None)
def follow_run(substrate: str, seed: int, overrides: tuple[str, ...]):
    """A run's scene, its snapshots every EVERY steps, and each frame's window and scale in
    the follow view."""
    snaps = []

    class Keep:
        def on_step(self, snap, scene):
            if snap.step % EVERY == 0:
                snaps.append((snap, scene))

        def close(self):
            pass

    run(worlds.load("light", list(overrides)), substrate=substrate, seed=seed,
        observers=[Keep()], progress=False)
    scene = snaps[0][1]
    renderer = Renderer(FOLLOW_SIZE, view=FOLLOW)
    windows, scales = [], []
    for snap, _ in snaps:
        renderer.render(snap, scene)
        windows.append(renderer.window)
        scales.append(renderer.px_per_diameter)
    return scene, [snap for snap, _ in snaps], np.array(windows), np.array(scales)


def group_extent(snap: Snapshot, scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Lower-left and upper-right corners of the active modules' disks."""
    p = snap.positions[snap.active]
    return p.min(axis=0) - scene.radius, p.max(axis=0) + scene.radius


@pytest.mark.parametrize("substrate, seed, overrides", FOLLOW_RUNS)
def test_follow_view_draws_every_module_of_the_group_at_12_px_or_more(substrate, seed, overrides):
    scene, snaps, windows, scales = follow_run(substrate, seed, overrides)
    assert len(snaps) > 30
    assert scales.min() >= FOLLOW_MIN_PX_PER_DIAMETER
    for snap, window in zip(snaps, windows):
        lo, hi = group_extent(snap, scene)
        assert (lo >= window[:2]).all() and (hi <= window[2:]).all(), snap.step
    # Every window fills the same box, the frame's width less the legend's: the frame's shape.
    r = Renderer(FOLLOW_SIZE, view=FOLLOW)
    corners = []
    for snap in snaps[::5]:
        r.render(snap, scene)
        corners.append(r.to_pixels(scene, [r.window[:2], r.window[2:]]).ravel())
    assert np.ptp(corners, axis=0).max() < 1e-6
    x0, y1, x1, y0 = corners[0]
    assert x1 - x0 > 0.8 * FOLLOW_SIZE[0] and y1 - y0 > 0.95 * FOLLOW_SIZE[1]


@pytest.mark.parametrize("substrate, seed, overrides", FOLLOW_RUNS[::2])
def test_follow_view_disks_in_the_frame_are_as_large_as_its_scale(substrate, seed, overrides):
    """Measured on the frame: the pixels that change when one module inside the group is left
    out of the last frame of a run (the window stays, as the group's extent does)."""
    scene, snaps, _, scales = follow_run(substrate, seed, overrides)
    for last in (10, len(snaps) // 2, len(snaps)):
        history, snap = snaps[: last - 1], snaps[last - 1]
        p, active = snap.positions, snap.active
        lo, hi = group_extent(snap, scene)
        inner = active & (p - scene.radius > lo).all(axis=1) & (p + scene.radius < hi).all(axis=1)
        inner &= snap.potential < snap.potential[active].max()
        i = int(np.flatnonzero(inner)[0])
        whole, less = Renderer(FOLLOW_SIZE, view=FOLLOW), Renderer(FOLLOW_SIZE, view=FOLLOW)
        for earlier in history:
            whole.render(earlier, scene)
            less.render(earlier, scene)
        a, b = whole.render(snap, scene), less.render(without(snap, i), scene)
        assert whole.window == less.window
        changed = (a != b).any(axis=2).sum()
        diameter = 2 * np.sqrt(changed / np.pi)
        assert scales[last - 1] <= diameter <= scales[last - 1] + 2
        assert diameter >= FOLLOW_MIN_PX_PER_DIAMETER


@pytest.mark.parametrize("substrate, seed, overrides", FOLLOW_RUNS)
def test_follow_view_moves_smoothly(substrate, seed, overrides):
    scene, snaps, windows, scales = follow_run(substrate, seed, overrides)
    width = windows[:, 2] - windows[:, 0]
    centres = (windows[:, :2] + windows[:, 2:]) / 2
    pan = np.hypot(*np.diff(centres, axis=0).T) / width[1:]
    zoom = np.abs(np.diff(np.log(scales)))
    # At most 5 % of the frame per frame: a pan across it takes a second at 20 frames per second.
    assert pan.max() <= 0.05 + 1e-9 and zoom.max() <= 0.05 + 1e-9
    assert zoom.max() > 0.01  # it does zoom out when the light comes within reach


@pytest.mark.parametrize("substrate, seed, overrides", FOLLOW_RUNS)
def test_follow_view_shows_the_light_once_it_fits(substrate, seed, overrides):
    """Once group and light have fitted at the minimum scale, with 15 % to spare, for 200 steps
    (time for the window to get there), the light is in every frame."""
    scene, snaps, windows, scales = follow_run(substrate, seed, overrides)
    light = np.asarray(scene.light)
    # What a window holds at the minimum scale, in world units, less 15 %.
    room = 0.85 * (windows[0, 2:] - windows[0, :2]) * scales[0] / FOLLOW_MIN_PX_PER_DIAMETER
    fits = []
    for snap in snaps:
        lo, hi = group_extent(snap, scene)
        extent = np.maximum(hi, light + scene.reach_radius) - np.minimum(lo, light - scene.reach_radius)
        fits.append(bool((extent <= room).all()))
    settle = 200 // EVERY
    checked = 0
    for k in range(settle, len(snaps)):
        if all(fits[k - settle : k + 1]):
            x0, y0, x1, y1 = windows[k]
            assert x0 <= light[0] <= x1 and y0 <= light[1] <= y1, snaps[k].step
            checked += 1
    assert checked >= 5
    assert not fits[0]  # the light starts out of reach: the view follows the group alone


def test_follow_view_gives_the_same_frames_for_the_same_run():
    scene, snaps, _, _ = follow_run(*FOLLOW_RUNS[0])

    def frames():
        r = Renderer(FOLLOW_SIZE, view=FOLLOW)
        return [hashlib.sha256(r.render(snap, scene).tobytes()).hexdigest() for snap in snaps]

    first = frames()
    assert frames() == first
    assert len(set(first)) == len(first)


def blob(centre, rings: int = 1):
    """Positions of a hexagonal patch of 1 + 3 rings (rings + 1) modules round `centre`."""
    pts = [(q + r / 2, r * np.sqrt(3) / 2) for q in range(-rings, rings + 1)
           for r in range(-rings, rings + 1) if abs(q + r) <= rings]
    return np.asarray(pts) + np.asarray(centre, float)


def still(positions, step: int) -> Snapshot:
    """Active modules at `positions`, each with a potential of its own."""
    n = len(positions)
    return Snapshot(step=step, positions=np.asarray(positions, float), angles=np.zeros(n),
                    active=np.ones(n, bool),
                    potential=np.arange(n, dtype=float), light=np.zeros(n, np.int8),
                    contacts=np.zeros((0, 2), int))


def open_world(light):
    """The lattice's 100 x 86.6 diameters, no walls, the light at `light` (or none)."""
    return Scene(size=(100.0, 86.6), walls=np.zeros((0, 4)), light=light, reach_radius=1.0)


@pytest.mark.parametrize("light_x, in_view", [(30.0, True), (8.0, False)])
def test_follow_view_takes_in_the_light_only_when_both_fit_at_12_px(light_x, in_view):
    """A group of seven at x = 70 (on its own it is zoomed in, past the light at x = 30), with
    the light 40 diameters away (both fit at 12 px) or 62 (they do not)."""
    scene = open_world((light_x, 43.0))
    r = Renderer(FOLLOW_SIZE, view=FOLLOW)
    for step in range(0, 200, EVERY):
        snap = still(blob((70.0, 43.0)), step)
        r.render(snap, scene)
        lo, hi = group_extent(snap, scene)
        assert (lo >= r.window[:2]).all() and (hi <= r.window[2:]).all()
        assert (r.window[0] <= light_x <= r.window[2]) == in_view
        assert r.px_per_diameter >= FOLLOW_MIN_PX_PER_DIAMETER
    assert (r.px_per_diameter < 1.5 * FOLLOW_MIN_PX_PER_DIAMETER) == in_view


def test_follow_view_does_not_jitter_with_a_module_going_back_and_forth():
    """A module at the group's edge steps out and back every frame: the window should move
    much less than the group's extent does."""
    scene = open_world(None)
    group = blob((50.0, 43.0), rings=2)
    edge = int(np.argmax(group[:, 0]))
    r = Renderer(FOLLOW_SIZE, view=FOLLOW)
    centres, extents = [], []
    for k in range(60):
        p = group.copy()
        p[edge, 0] += 2.0 * (k % 2)
        r.render(still(p, k * EVERY), scene)
        centres.append((r.window[0] + r.window[2]) / 2)
        extents.append((p[:, 0].min() + p[:, 0].max()) / 2)
    settled = slice(20, None)
    swing = np.ptp(np.asarray(centres)[settled])
    assert swing < 0.25 * np.ptp(np.asarray(extents)[settled])
    assert swing > 0  # it does follow


def test_follow_view_keeps_a_group_that_jumps_in_view_and_a_huge_one_at_12_px():
    scene = open_world(None)
    r = Renderer(FOLLOW_SIZE, view=FOLLOW)
    r.render(still(blob((20.0, 20.0)), 0), scene)
    jumped = still(blob((80.0, 60.0)), EVERY)  # far beyond a pan of one frame
    r.render(jumped, scene)
    lo, hi = group_extent(jumped, scene)
    assert (lo >= r.window[:2]).all() and (hi <= r.window[2:]).all()
    huge = np.stack(np.meshgrid(np.arange(100.0), np.arange(80.0)), axis=-1).reshape(-1, 2)
    r.render(still(huge, 2 * EVERY), scene)
    assert r.px_per_diameter == pytest.approx(FOLLOW_MIN_PX_PER_DIAMETER)
    centre = np.add(r.window[:2], r.window[2:]) / 2
    assert np.allclose(centre, [49.5, 39.5])  # centred on it, its edges cut off


def test_an_unknown_view_name_is_refused():
    with pytest.raises(ValueError, match="folow"):
        Renderer(SIZE, view="folow")
