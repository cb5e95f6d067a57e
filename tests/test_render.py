"""The off-screen renderer: what is drawn where, for hand-made and real snapshots."""

from __future__ import annotations

import numpy as np
import pytest

from physswarm import render
from physswarm import world as worlds
from physswarm.render import LEVELS, Renderer, potential_colours
from physswarm.run import make_substrate
from physswarm.snapshot import Scene, Snapshot
from physswarm.view import LIGHT_LIT, LIGHT_SHADOWED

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
    pytest.importorskip("physswarm.physics.substrate", reason="physics substrate not built yet")
    module_pixels_are_drawn("physics", "light", 3)
