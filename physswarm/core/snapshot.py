"""What a substrate shows the outside world: the static scene and a per-step snapshot.

Metrics, rendering and video read only these two, so they serve every substrate unchanged.
World coordinates are in module diameters, x to the right, y up (lattice cell (x, y), 1-based,
sits at ``physswarm.core.geometry.hex_centre(x-1, y-1)``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Scene:
    """Geometry that does not change during a run.

    size:         (width, height) of the drawn area in diameters.
    walls:        (k, 4) axis-aligned wall rectangles, rows of (x0, y0, x1, y1).
    light:        (x, y) of the light source, or None.
    reach_radius: a run has reached the light when an active module centre is this close to it.
    radius:       module radius (0.5 = cells/disks of one diameter).
    goal_points:  (k, 2) or None: when given, the light is reached only with an active module
                  centre on one of these points (the lattice's program goal cells), not
                  anywhere within reach_radius.
    """

    size: tuple[float, float]
    walls: np.ndarray
    light: tuple[float, float] | None
    reach_radius: float
    radius: float = 0.5
    goal_points: np.ndarray | None = None


@dataclass(frozen=True)
class Snapshot:
    """The state of all modules at the end of a control step (index i = module i).

    positions: (M, 2) centres.
    angles:    (M,) body orientation in radians (0 on the lattice).
    active:    (M,) True for active, False for dormant (and failed) modules.
    potential: (M,) potential of this step (0 for dormant and just-revived modules).
    light:     (M,) exposure code (physswarm.core.view.LIGHT_*) as last sensed.
    contacts:  (E, 2) pairs of active modules that are neighbours (lattice faces / physics bonds).
    moves_started:   moves begun during this step.
    moves_completed: moves that arrived during this step (on the lattice every move started
                     arrives; on disks a move can be abandoned and drive back).
    failed:    (M,) True for failed modules (`physswarm.hardware.imperfect`), which are not active and
               not dormant either (None: none has).
    """

    step: int
    positions: np.ndarray
    angles: np.ndarray
    active: np.ndarray
    potential: np.ndarray
    light: np.ndarray
    contacts: np.ndarray
    moves_started: int = 0
    moves_completed: int = 0
    failed: np.ndarray | None = None
    extra: dict = field(default_factory=dict)

    @property
    def failed_mask(self) -> np.ndarray:
        """(M,) True for the failed modules (all False when `failed` is None)."""
        return np.zeros(len(self.active), bool) if self.failed is None else self.failed
