"""The face view: everything a module may know, and the contract between substrates and controllers.

Each module has six faces, numbered 0..5 counter-clockwise in its own body frame; face k points
at angle 60k degrees, so faces k and k+1 (mod 6) are side by side. A substrate (the hex lattice,
or Pymunk disks) builds a `FaceView` for some of its modules; a controller reads nothing else.

`neighbour` holds routing indices: which module's broadcast sits on face k. A message reaches
a controller through the substrate's `physswarm.core.contract.MessageChannel`, which gathers by
these indices; a controller never uses them as an identity. `rows` tells which modules the view's rows describe, so a controller can
read and write its own state in arrays indexed like the substrate's modules.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FACES = 6
FACE_ANGLES = np.arange(FACES) * (np.pi / 3.0)
#: Unit vectors of the six faces in a module's own frame, shape (6, 2).
FACE_DIRECTIONS = np.stack([np.cos(FACE_ANGLES), np.sin(FACE_ANGLES)], axis=1)

#: Light exposure codes in `FaceView.light`.
LIGHT_NONE = 0  # no light source in the world, or in a wall's shadow
LIGHT_SHADOWED = 1  # in another module's shadow (reached by diffraction / reflection)
LIGHT_LIT = 2


@dataclass(frozen=True)
class FaceView:
    """Per-face local view of `rows.size` modules.

    rows:      (n,) module indices described by each row (own-state handle).
    neighbour: (n, 6) index of the *active* module on each face, -1 if none.
    blocked:   (n, 6) True where the face holds something that is not an active module
               (a wall, a dormant module, or, in continuous space, a slot that does not fit):
               it is neither a neighbour nor a place to move into.
    wall:      (n, 6) True where the face touches a wall.
    linked:    (n, 6) True where the neighbours on faces k and k+1 touch each other
               (always so on the lattice; not always between disks).
    light_dir: (n, 2) unit vector towards the light in the module's own frame (zeros if none).
    light:     (n,) exposure code, LIGHT_NONE / LIGHT_SHADOWED / LIGHT_LIT.
    scan_rank: (n,) order in which the published program's sweep would visit these modules;
               used only by its token-exchange variant, which depends on that order.
    light_dots: (n, 6) or None: the light direction's dot product with each face as the
               module's own sensors give it, when a substrate models sensors that are not
               exact (the program's lattice); None: computed from light_dir.
    """

    rows: np.ndarray
    neighbour: np.ndarray
    blocked: np.ndarray
    wall: np.ndarray
    linked: np.ndarray
    light_dir: np.ndarray
    light: np.ndarray
    scan_rank: np.ndarray
    light_dots: np.ndarray | None = None

    @property
    def occupied(self) -> np.ndarray:
        """(n, 6) True where an active module sits on the face."""
        return self.neighbour >= 0

    @property
    def empty(self) -> np.ndarray:
        """(n, 6) True where nothing at all is on the face: a place a module could move into."""
        return (self.neighbour < 0) & ~self.blocked

    def __len__(self) -> int:
        return int(self.rows.size)
