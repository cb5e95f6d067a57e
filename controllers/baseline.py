"""A baseline without tokens or potential: towards the light under the connectivity guard.

Each step a module tries a move with probability `move_probability`. Of the faces the Turing
controller's connectivity guard allows (`controllers.turing.allowed_targets`, the same guard),
a module that senses the light picks the one facing it most closely, any other picks one at
random. It never goes dormant; a dormant module revives on touching an active one and walks
like the Turing controller's. Reports set it beside the Turing controller to show what the
potential adds: the guard and the light alone, with nothing that holds the group round.
"""

from __future__ import annotations

import numpy as np

from physswarm.core.contract import MessageChannel
from physswarm.controllers import turing
from physswarm.core.keys import Key
from physswarm.core.view import FACE_DIRECTIONS, LIGHT_NONE, FaceView

KEYS: dict[str, Key] = {
    "move_probability": Key((int, float), 0.5, "0 <= value <= 1", lambda v: 0 <= v <= 1,
                            "baseline: probability that a module tries a move in a step"),
}


class LightBaseline:
    """Move towards the light under the guard, randomly where there is none; no potential."""

    name = "baseline"
    KEYS = KEYS

    def __init__(self, params: dict):
        self.move_probability = params["move_probability"]

    revives = staticmethod(turing.revives)
    dormant_steps = staticmethod(turing.dormant_steps)
    draw_uniform = staticmethod(turing.draw_uniform)

    @staticmethod
    def draw_move_noise(rng: np.random.Generator, n: int) -> np.ndarray:
        """Per module: [uniform draw for a face without light, uniform draw to try a move]."""
        return rng.random((n, 2))

    def potentials(self, view: FaceView, channel: MessageChannel, rng: np.random.Generator
                   ) -> np.ndarray:
        """Nothing is computed or broadcast."""
        return np.zeros(len(view))

    def moves(self, view: FaceView, channel: MessageChannel, own_potential: np.ndarray,
              noise: np.ndarray) -> np.ndarray:
        allowed = turing.allowed_targets(view)
        faces = (allowed[:, None] >> np.arange(6)) & 1 == 1  # (n, 6)
        facing = np.where(faces, view.light_dir @ FACE_DIRECTIONS.T, -np.inf)
        towards_light = facing.argmax(axis=1)
        at_random = turing.choose_face(allowed, noise[:, 0])
        target = np.where(view.light != LIGHT_NONE, towards_light, at_random)
        tries = noise[:, 1] < self.move_probability
        return np.where(tries & faces.any(axis=1), target, -1)

    def goes_dormant(self, own_potential: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return np.zeros(own_potential.size, dtype=bool)


#: The class the registry finds this module's controller by.
CONTROLLER = LightBaseline
