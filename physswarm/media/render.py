"""Off-screen drawing of a run: Scene + Snapshot -> RGB frame, for both substrates.

A frame is a white research-figure canvas: the world (walls, the light source and its reach
circle, modules as disks at their centres; lattice cells are disks at their hex centres) and, on
the right, a legend with the potential colour scale. Active modules are shaded by potential with
the "turbo" map (blue low, red high, as in the paper's Fig. 5), scaled 0 .. the frame's highest
potential, because potentials grow as ~2^rounds and no fixed range suits every world; the legend
prints that maximum. Dormant modules are light grey. A black dot marks a module in another
module's shadow, a white dot one in a wall's shadow. Joints/bonds (snapshot contacts) are drawn
on request.

Disks are pre-drawn sprites (one per colour level) placed with one `Surface.fblits` call: a
frame costs about 1 ms for a hundred modules, 4 ms for three thousand.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

# Never open a window or an audio device: frames are drawn into plain Surfaces.
os.environ["SDL_VIDEODRIVER"] = "dummy"
os.environ["SDL_AUDIODRIVER"] = "dummy"
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import cv2  # noqa: E402
import numpy as np  # noqa: E402
import pygame  # noqa: E402

from physswarm.core.files import replacing  # noqa: E402
from physswarm.core.snapshot import Scene, Snapshot  # noqa: E402
from physswarm.core.view import LIGHT_NONE, LIGHT_SHADOWED  # noqa: E402

#: Default frame size in pixels (multiples of 16, as video codecs like): the 100 x 86.6 world at
#: ~8 px per module diameter, plus the legend.
DEFAULT_SIZE = (960, 704)

BACKGROUND = (255, 255, 255)
FRAME_LINE = (190, 190, 190)
TEXT = (20, 20, 20)
WALL = (72, 80, 92)
DORMANT = (205, 205, 205)
DORMANT_EDGE = (150, 150, 150)
# magenta: a hue the potential scale (turbo) never takes, unlike a dark or a grey one
FAILED = (225, 40, 205)
FAILED_EDGE = (120, 10, 110)
LIGHT = (255, 185, 0)
LIGHT_EDGE = (120, 80, 0)
BOND = (40, 40, 40)
MODULE_SHADOW_MARK = (0, 0, 0)
WALL_SHADOW_MARK = (255, 255, 255)
#: Colour levels of the potential scale (sprites are drawn once per level).
LEVELS = 64
#: Longest contact drawn as a bond, in diameters: longer ones wrap round the periodic lattice.
MAX_BOND = 1.5

#: The view that follows the group (Renderer(view=FOLLOW), `physswarm run --view follow`).
FOLLOW = "follow"
#: The follow view never draws a module smaller than this, in pixels per module diameter: enough
#: to tell the modules of a group apart.
FOLLOW_MIN_PX_PER_DIAMETER = 12
#: ... and zooms in to at most this many times that, so that a small group keeps some surroundings.
FOLLOW_MAX_ZOOM = 2.0
#: Room it leaves round the group and the light, in module diameters: more than the window lags
#: behind a group on the move, so that the group does not push the window's edge.
FOLLOW_MARGIN = 4.0
#: Part of the way to its target that the follow window goes per control step (a time constant
#: of 40 steps, 4 frames at the default stride): it glides instead of jumping each time a module
#: at the group's edge moves.
FOLLOW_EASE = 0.025
#: Fastest pan of the follow window per control step, as a fraction of its width, and fastest
#: zoom, as a relative change of scale: a change of target (the light coming into reach) is a
#: pan and zoom over several frames, not a cut.
FOLLOW_MAX_RATE = 0.005


def potential_colours(levels: int = LEVELS) -> np.ndarray:
    """(levels, 3) uint8 colours of the potential scale, low to high."""
    import matplotlib

    rgba = matplotlib.colormaps["turbo"](np.linspace(0.0, 1.0, levels))
    return np.round(rgba[:, :3] * 255).astype(np.uint8)


def font(px: int) -> pygame.font.Font:
    """pygame's default font at `px` pixels."""
    if not pygame.font.get_init():
        pygame.font.init()
    return pygame.font.Font(None, px)


def _disk_sprites(radius: float, colours) -> tuple[list[pygame.Surface], float]:
    """Anti-aliased disks of `radius` pixels, one per (fill, edge) pair of `colours` (the edge
    one pixel wide), as alpha sprites.

    Returns (sprites, offset of their centre from their corner). Coverage is found by 4 x 4
    supersampling, because pygame's own circles round the radius down to whole pixels; it is
    found once for all the colours, as the follow view redraws every level when it zooms.
    """
    side = 2 * int(np.ceil(radius)) + 2
    centre = side / 2
    sub = (np.arange(side * 4) + 0.5) / 4 - centre
    d = np.hypot(sub[:, None], sub[None, :])  # [x, y] like pygame's surfarray
    inside = (d <= radius).reshape(side, 4, side, 4)
    filled = (d <= radius - 1.0).reshape(side, 4, side, 4)
    cover = inside.mean(axis=(1, 3))
    # Share of a pixel's covered samples that are fill rather than edge.
    fill_share = (filled.sum(axis=(1, 3)) / np.maximum(inside.sum(axis=(1, 3)), 1))[..., None]
    alpha = np.round(cover * 255).astype(np.uint8)
    sprites = []
    for fill, edge in colours:
        rgb = fill_share * np.asarray(fill, float) + (1 - fill_share) * np.asarray(edge, float)
        sprite = pygame.Surface((side, side), pygame.SRCALPHA)
        pygame.surfarray.pixels3d(sprite)[...] = np.round(rgb).astype(np.uint8)
        pygame.surfarray.pixels_alpha(sprite)[...] = alpha
        sprites.append(sprite)
    return sprites, centre


def _disk_sprite(radius: float, fill, edge) -> tuple[pygame.Surface, float]:
    """One disk of `_disk_sprites`: (sprite, offset of its centre from its corner)."""
    sprites, centre = _disk_sprites(radius, [(fill, edge)])
    return sprites[0], centre


def _mark_radius(module_radius: float) -> float:
    """Radius of the shadow dot on a module of `module_radius` pixels."""
    return max(1.5, 0.35 * module_radius)


def _darker(colour, factor: float = 0.6) -> tuple[int, int, int]:
    return tuple(int(c * factor) for c in colour)


class FollowWindow:
    """The part of the world the follow view shows, chosen frame by frame from the snapshot.

    Its target is the group (the active modules; every module if none is active) with
    FOLLOW_MARGIN round it, joined by the light source and its reach circle when group and light
    fit at the minimum scale of FOLLOW_MIN_PX_PER_DIAMETER (the light joins once they fit with
    the margin, and stays while they fit without it, so that it does not flicker in and out),
    at the scale that fills the box with it, between that minimum and FOLLOW_MAX_ZOOM times it.
    The window eases towards the target, per control step since the previous frame FOLLOW_EASE
    of the way and no faster than FOLLOW_MAX_RATE, so that it glides instead of jittering; it
    depends only on the snapshots given, in order, so the same run gives the same windows.
    A module of the group is never left out while the group fits at the minimum scale (the
    window then shifts or zooms out at once); the scale never falls below the minimum: a group
    too large for it is centred with its edges cut off.

    box:    (width, height) in pixels that the window fills (a window has the box's shape).
    radius: module radius in world units.
    """

    def __init__(self, box: tuple[float, float], radius: float):
        self.box = np.asarray(box, dtype=float)
        self.radius = radius
        #: Pixels per world unit at FOLLOW_MIN_PX_PER_DIAMETER.
        self.min_scale = FOLLOW_MIN_PX_PER_DIAMETER / (2 * radius)
        # (step, centre, scale, light joined) of the previous frame; None before the first one.
        self._last: tuple[int, np.ndarray, float, bool] | None = None

    def fit(self, lo: np.ndarray, hi: np.ndarray) -> float:
        """Pixels per world unit at which the extent lo .. hi just fills the box."""
        return float(np.min(self.box / np.maximum(hi - lo, 1e-9)))

    def window(self, centre: np.ndarray, scale: float) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) of the box's shape round `centre` at `scale` pixels per unit."""
        half = self.box / (2 * scale)
        return (*(centre - half).tolist(), *(centre + half).tolist())

    def update(self, snapshot: Snapshot, scene: Scene) -> tuple[float, float, float, float]:
        """The window of `snapshot`'s frame; a step before the previous frame's starts afresh."""
        r = self.radius
        positions = np.asarray(snapshot.positions, dtype=float).reshape(-1, 2)
        active = np.asarray(snapshot.active, dtype=bool)
        group = positions[active] if active.any() else positions
        if len(group):
            lo, hi = group.min(axis=0) - r, group.max(axis=0) + r
        else:
            lo, hi = np.array([-r, -r]), np.asarray(scene.size, dtype=float)
        last = self._last if self._last is not None and snapshot.step >= self._last[0] else None
        target_lo, target_hi, joined = lo, hi, False
        if scene.light is not None:
            light = np.asarray(scene.light, dtype=float)
            both_lo = np.minimum(lo, light - scene.reach_radius)
            both_hi = np.maximum(hi, light + scene.reach_radius)
            slack = 0.0 if last is not None and last[3] else FOLLOW_MARGIN
            joined = self.fit(both_lo - slack, both_hi + slack) >= self.min_scale
            if joined:
                target_lo, target_hi = both_lo, both_hi
        target_lo, target_hi = target_lo - FOLLOW_MARGIN, target_hi + FOLLOW_MARGIN
        target_scale = float(np.clip(self.fit(target_lo, target_hi), self.min_scale,
                                     FOLLOW_MAX_ZOOM * self.min_scale))
        target_centre = (target_lo + target_hi) / 2
        if last is None:
            centre, scale = target_centre, target_scale
        else:
            steps, centre, scale = snapshot.step - last[0], last[1], last[2]
            part = 1.0 - (1.0 - FOLLOW_EASE) ** steps
            rate = FOLLOW_MAX_RATE * steps
            pan = part * (target_centre - centre)
            pan_limit = rate * self.box[0] / scale
            length = float(np.hypot(*pan))
            if length > pan_limit:
                pan *= pan_limit / length
            centre = centre + pan
            scale *= float(np.exp(np.clip(part * np.log(target_scale / scale), -rate, rate)))
        # The whole group in view, if it fits at the minimum scale.
        scale = min(scale, max(self.fit(lo, hi), self.min_scale))
        half = self.box / (2 * scale)
        centre = np.where(hi - lo > 2 * half, (lo + hi) / 2, np.clip(centre, hi - half, lo + half))
        self._last = (snapshot.step, centre, scale, joined)
        return self.window(centre, scale)


class Renderer:
    """Draws snapshots of one scene into RGB frames of `size` (width, height) pixels.

    bonds:   also draw the snapshot's contacts (lattice faces / physics joints) as lines.
    caption: text shown under the step number (e.g. world, substrate, seed).
    view:    (x0, y0, x1, y1) part of the world to show, in diameters (default: all of it), or
             FOLLOW ("follow"): a window that follows the group and the light (FollowWindow),
             its modules drawn at FOLLOW_MIN_PX_PER_DIAMETER or more. A follow renderer keeps
             the window of its previous frame: use one per run, frames in step order.
    """

    def __init__(self, size: tuple[int, int] = DEFAULT_SIZE, bonds: bool = False, caption: str = "",
                 view: tuple[float, float, float, float] | str | None = None):
        width, height = size
        if width < 32 or height < 32:
            raise ValueError(f"frame size {width}x{height} is too small (at least 32x32)")
        self.size = (int(width), int(height))
        self.bonds = bonds
        self.caption = caption
        if isinstance(view, str):
            if view != FOLLOW:
                raise ValueError(f"view '{view}' must be '{FOLLOW}' or (x0, y0, x1, y1)")
        elif view is not None and not (view[0] < view[2] and view[1] < view[3]):
            raise ValueError(f"view {view} must be (x0, y0, x1, y1) with x0 < x1 and y0 < y1")
        self.view = view
        self._scene: Scene | None = None
        self._follow: FollowWindow | None = None
        # Byte order B, G, R, X on any machine, so a frame is one fast colour conversion away.
        masks = ((0xFF0000, 0xFF00, 0xFF, 0) if sys.byteorder == "little"
                 else (0xFF00, 0xFF0000, 0xFF000000, 0))
        self._surface = pygame.Surface(self.size, 0, 32, masks)

    # --- geometry ---------------------------------------------------------------------------

    def _layout(self, scene: Scene) -> None:
        """Place the world box and the legend strip; fix the world -> pixel transform (until the
        first frame, for a follow view)."""
        width, height = self.size
        self._pad = max(4, height // 60)
        self._legend_w = max(60, width // 7)
        self._box_size = (width - self._legend_w - 3 * self._pad, height - 2 * self._pad)
        # The whole world by default: every module disk and wall fits (lattice centres start at 0).
        r = scene.radius
        world = (-r, -r, scene.size[0], scene.size[1])
        if isinstance(self.view, str):  # FOLLOW, as __init__ checked
            self._follow = FollowWindow(self._box_size, r)
            lo, hi = np.array(world[:2]), np.array(world[2:])
            self._set_window(self._follow.window((lo + hi) / 2, self._follow.fit(lo, hi)))
        else:
            self._follow = None
            self._set_window(self.view or world)

    def _set_window(self, view: tuple[float, float, float, float]) -> None:
        """Show the `view` part of the world, as large as the box allows, centred in it."""
        box_w, box_h = self._box_size
        self._view = view
        view_w, view_h = self._view[2] - self._view[0], self._view[3] - self._view[1]
        self._scale = min(box_w / view_w, box_h / view_h)
        self._origin = (self._pad + (box_w - view_w * self._scale) / 2,
                        self._pad + (box_h - view_h * self._scale) / 2)
        # Everything of the world is drawn clipped to its box, off the legend.
        self._box = pygame.Rect(round(self._origin[0]), round(self._origin[1]),
                                round(view_w * self._scale), round(view_h * self._scale))

    @property
    def window(self) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1) part of the world shown, in diameters (a follow view's changes with
        each frame)."""
        return self._view

    @property
    def px_per_diameter(self) -> float:
        """Pixels per module diameter in the last frame drawn."""
        return self._diameter * self._scale

    def to_pixels(self, scene: Scene, points) -> np.ndarray:
        """(n, 2) pixel coordinates (x right, y down; pixel (i, j) covers [i, i+1) x [j, j+1))
        of world points (x right, y up), in the window of the last frame drawn."""
        if scene is not self._scene:
            self._prepare(scene)
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        x = self._origin[0] + (pts[:, 0] - self._view[0]) * self._scale
        y = self._origin[1] + (self._view[3] - pts[:, 1]) * self._scale
        return np.stack([x, y], axis=1)

    # --- what does not change during a run ----------------------------------------------------

    def _prepare(self, scene: Scene) -> None:
        self._scene = scene
        self._diameter = 2 * scene.radius
        self._layout(scene)
        self._levels = potential_colours()
        self._sprite_radius: float | None = None
        self._size_sprites(scene.radius * self._scale)
        self._font = font(max(12, self.size[1] // 34))
        self._small = font(max(11, self.size[1] // 44))
        self._base = self._draw_base(scene)

    def _size_sprites(self, rpx: float) -> None:
        """Module disks and shadow marks for a module radius of `rpx` pixels (unless they are
        of that radius already)."""
        if rpx == self._sprite_radius:
            return
        self._sprite_radius = rpx
        colours = [(tuple(int(v) for v in c), _darker(c)) for c in self._levels]
        sprites, self._sprite_centre = _disk_sprites(
            rpx, colours + [(DORMANT, DORMANT_EDGE), (FAILED, FAILED_EDGE)])
        self._active_sprites, self._dormant_sprite, self._failed_sprite = (
            sprites[:-2], sprites[-2], sprites[-1])
        marks = ((LIGHT_SHADOWED, MODULE_SHADOW_MARK), (LIGHT_NONE, WALL_SHADOW_MARK))
        dots = _disk_sprites(_mark_radius(rpx), [(colour, colour) for _, colour in marks])[0]
        self._marks = {code: dot for (code, _), dot in zip(marks, dots)}

    def _draw_base(self, scene: Scene) -> pygame.Surface:
        """Background, world frame and the static part of the legend."""
        base = pygame.Surface(self.size)
        base.fill(BACKGROUND)
        pygame.draw.rect(base, FRAME_LINE, self._box.inflate(2, 2), 1)
        self._draw_legend(base, scene)
        return base

    def _draw_walls(self, surf: pygame.Surface, scene: Scene) -> None:
        for wx0, wy0, wx1, wy1 in np.asarray(scene.walls, dtype=float).reshape(-1, 4):
            (px0, py1), (px1, py0) = self.to_pixels(scene, [(wx0, wy0), (wx1, wy1)])
            pygame.draw.rect(surf, WALL, pygame.Rect(round(px0), round(py0),
                                                     round(px1 - px0), round(py1 - py0)))

    def _draw_legend(self, surf: pygame.Surface, scene: Scene) -> None:
        width, height = self.size
        left = width - self._legend_w - self._pad
        line = self._small.get_linesize()
        y = self._pad
        surf.blit(self._small.render("potential", True, TEXT), (left, y))
        y += line + 2
        # Colour bar, high at the top; the "frame max" label is written per frame above it.
        bar_w = max(8, self._legend_w // 5)
        self._bar_top = y + line
        bar_h = max(20, int(0.45 * height) - self._bar_top)
        column = self._levels[LEVELS - 1 - np.arange(bar_h) * LEVELS // bar_h]
        bar = pygame.surfarray.make_surface(np.broadcast_to(column[None], (bar_w, bar_h, 3)).copy())
        surf.blit(bar, (left, self._bar_top))
        pygame.draw.rect(surf, TEXT, (left, self._bar_top, bar_w, bar_h), 1)
        self._bar_label_x = left
        surf.blit(self._small.render("0", True, TEXT), (left + bar_w + 4, self._bar_top + bar_h - line))
        y = self._bar_top + bar_h + line
        # Swatches are drawn like the modules (in a follow view, at its smallest), but no taller
        # than a line of text.
        scale = self._scale if self._follow is None else self._follow.min_scale
        r = min(scene.radius * scale, 0.4 * line)
        example = tuple(int(v) for v in self._levels[LEVELS * 3 // 4])
        active, centre = _disk_sprite(r, example, _darker(example))
        swatches = [(active, "active"), (_disk_sprite(r, DORMANT, DORMANT_EDGE)[0], "dormant"),
                    (_disk_sprite(r, FAILED, FAILED_EDGE)[0], "failed")]
        if scene.light is not None:
            marks = [(MODULE_SHADOW_MARK, "module shadow")]
            marks += [(WALL_SHADOW_MARK, "wall shadow")] if len(scene.walls) else []
            for colour, label in marks:
                sprite, mark = active.copy(), _disk_sprite(_mark_radius(r), colour, colour)[0]
                sprite.blit(mark, (round(centre - mark.get_width() / 2),) * 2)
                swatches.append((sprite, label))
        row = max(line, 2 * centre) + 4
        text_x = left + 2 * centre + 4
        for sprite, label in swatches:
            surf.blit(sprite, (left, y + (row - sprite.get_height()) // 2))
            surf.blit(self._small.render(label, True, TEXT), (text_x, y + (row - line) // 2))
            y += row
        if len(scene.walls):
            side = round(2 * r)
            pygame.draw.rect(surf, WALL, (left + centre - r, y + (row - side) // 2, side, side))
            surf.blit(self._small.render("wall", True, TEXT), (text_x, y + (row - line) // 2))
            y += row
        if scene.light is not None:
            sun = 0.25 * line  # rays reach 1.7 x this
            self._draw_light(surf, (left + centre, y + row / 2), sun)
            surf.blit(self._small.render("light", True, TEXT), (text_x, y + (row - line) // 2))

    @staticmethod
    def _draw_light(surf: pygame.Surface, centre, radius: float) -> None:
        """The light source: a gold disk with eight rays."""
        cx, cy = centre
        for a in np.arange(8) * np.pi / 4:
            c, s = np.cos(a), np.sin(a)
            pygame.draw.line(surf, LIGHT_EDGE, (cx + c * radius, cy + s * radius),
                             (cx + 1.7 * c * radius, cy + 1.7 * s * radius), max(1, round(radius / 4)))
        pygame.draw.circle(surf, LIGHT_EDGE, (cx, cy), radius)
        pygame.draw.circle(surf, LIGHT, (cx, cy), max(1.0, radius - 1.5))

    # --- one frame ----------------------------------------------------------------------------

    def render(self, snapshot: Snapshot, scene: Scene) -> np.ndarray:
        """The frame of `snapshot`: (height, width, 3) uint8 RGB."""
        if scene is not self._scene:
            self._prepare(scene)
        if self._follow is not None:
            self._set_window(self._follow.update(snapshot, scene))
            # In whole eighths of a pixel, so that no new sprites are drawn once the scale settles.
            self._size_sprites(round(scene.radius * self._scale * 8) / 8)
        surf = self._surface
        surf.blit(self._base, (0, 0))
        corner = self.to_pixels(scene, snapshot.positions) - self._sprite_centre
        corner = np.round(corner).astype(int).tolist()
        active = np.asarray(snapshot.active, dtype=bool)
        potential = np.asarray(snapshot.potential, dtype=float)
        top = float(potential[active].max()) if active.any() else 0.0
        level = np.zeros(len(active), dtype=int)
        if top > 0:
            level = np.clip((potential / top * (LEVELS - 1)).round().astype(int), 0, LEVELS - 1)
        failed = snapshot.failed_mask
        dormant_rows = np.flatnonzero(~active & ~failed).tolist()
        failed_rows = np.flatnonzero(failed).tolist()
        active_rows = np.flatnonzero(active).tolist()
        sprites = self._active_sprites
        surf.set_clip(self._box)
        self._draw_walls(surf, scene)
        surf.fblits([(self._dormant_sprite, corner[i]) for i in dormant_rows]
                    + [(self._failed_sprite, corner[i]) for i in failed_rows]
                    + [(sprites[lv], corner[i]) for i, lv in zip(active_rows, level[active].tolist())])
        if self.bonds and len(snapshot.contacts):
            self._draw_bonds(surf, scene, snapshot)
        if scene.light is not None:
            self._draw_marks(surf, scene, snapshot, active)
            centre = self.to_pixels(scene, scene.light)[0]
            pygame.draw.circle(surf, LIGHT_EDGE, centre, scene.reach_radius * self._scale, 1)
            self._draw_light(surf, centre, max(4.0, 0.7 * self._scale))
        surf.set_clip(None)
        self._draw_text(surf, snapshot.step, top)
        return self._rgb()

    def _rgb(self) -> np.ndarray:
        """The surface as a new RGB array: its pixels are B, G, R, X bytes (see __init__)."""
        width, height = self.size
        raw = np.frombuffer(self._surface.get_buffer(), dtype=np.uint8)
        bgrx = raw.reshape(height, self._surface.get_pitch() // 4, 4)[:, :width]
        return cv2.cvtColor(bgrx, cv2.COLOR_BGRA2RGB)

    def _draw_marks(self, surf, scene: Scene, snapshot: Snapshot, active: np.ndarray) -> None:
        code = np.asarray(snapshot.light)
        marks = []
        for value, sprite in self._marks.items():
            if value == LIGHT_NONE and not len(scene.walls):
                continue  # no wall, no wall shadow (LIGHT_NONE then only means "not sensed yet")
            rows = np.flatnonzero(active & (code == value))
            if rows.size:
                at = np.round(self.to_pixels(scene, snapshot.positions[rows]) - sprite.get_width() / 2)
                marks += [(sprite, p) for p in at.astype(int).tolist()]
        surf.fblits(marks)

    def _draw_bonds(self, surf, scene: Scene, snapshot: Snapshot) -> None:
        """Contacts as one-pixel lines, rasterised with numpy (thousands per frame)."""
        pairs = np.asarray(snapshot.contacts, dtype=int).reshape(-1, 2)
        a, b = snapshot.positions[pairs[:, 0]], snapshot.positions[pairs[:, 1]]
        keep = np.linalg.norm(a - b, axis=1) <= MAX_BOND
        pa, pb = self.to_pixels(scene, a[keep]), self.to_pixels(scene, b[keep])
        samples = max(2, int(np.ceil(MAX_BOND * self._scale)) + 1)
        t = np.linspace(0.0, 1.0, samples)[None, :, None]
        pts = np.floor(pa[:, None] + (pb - pa)[:, None] * t).reshape(-1, 2).astype(int)
        box = self._box
        pts = pts[(pts[:, 0] >= box.left) & (pts[:, 0] < box.right)
                  & (pts[:, 1] >= box.top) & (pts[:, 1] < box.bottom)]
        pixels = pygame.surfarray.pixels3d(surf)
        pixels[pts[:, 0], pts[:, 1]] = BOND
        del pixels  # unlocks the surface

    def _draw_text(self, surf, step: int, top: float) -> None:
        x = self._origin[0] + self._pad
        y = self._origin[1] + self._pad
        surf.blit(self._font.render(f"step {step}", True, TEXT), (x, y))
        if self.caption:
            surf.blit(self._small.render(self.caption, True, TEXT), (x, y + self._font.get_linesize()))
        label = f"{top:,.0f}" if top >= 1 else f"{top:.2g}"
        surf.blit(self._small.render(f"max {label}", True, TEXT),
                  (self._bar_label_x, self._bar_top - self._small.get_linesize()))


def save_png(path, frame: np.ndarray) -> None:
    """Write an RGB (height, width, 3) uint8 image as PNG, whole or not at all."""
    with replacing(Path(path), ".tmp.png") as tmp:
        if not cv2.imwrite(str(tmp), np.ascontiguousarray(frame[..., ::-1])):
            raise OSError(f"could not write '{path}'")
