"""A plug-in controller's mistakes read as what to do: which method, which step, what it
returned and what it must return."""

from __future__ import annotations

import numpy as np
import pytest

from physswarm.controllers.turing import TuringController
from physswarm.core.contract import ControllerError
from physswarm.runner.run import run
from physswarm.scenario import world as worlds


class FloatFaces(TuringController):
    """Its moves as floats from step 3 on (np.where with a float fill)."""

    def __init__(self, params):
        super().__init__(params)
        self.step = 0

    def draw_move_noise(self, rng, n):
        self.step += 1  # once a control step
        return super().draw_move_noise(rng, n)

    def moves(self, view, channel, own_potential, noise):
        faces = super().moves(view, channel, own_potential, noise)
        return np.where(faces >= 0, faces, -1.0) if self.step >= 3 else faces


class IntegerDormancy(TuringController):
    def goes_dormant(self, own_potential, rng):
        return super().goes_dormant(own_potential, rng).astype(int)


@pytest.mark.parametrize("substrate", ["lattice", "physics"])
def test_a_move_of_the_wrong_dtype_says_what_a_face_must_be_and_in_which_step(substrate):
    world = worlds.load("light", ["R=2", 'controller="test_controller_messages:FloatFaces"'])
    with pytest.raises(ControllerError) as info:
        run(world, substrate=substrate, steps=5, progress=False)
    message = str(info.value)
    assert message.startswith("controller 'test_controller_messages:FloatFaces': moves "
                              "returned float64 values (")
    assert "for the view's first module): it must return integer faces, 0..5 or -1 to stay " \
           "(convert with .astype(int)), one per module of the view (in control step 3)" in message
    assert "expected kind" not in message and "\n" not in message


def test_a_yes_no_answer_of_the_wrong_dtype_says_it_must_be_booleans():
    world = worlds.load("light", ["R=2", 'controller="test_controller_messages:IntegerDormancy"'])
    with pytest.raises(ControllerError) as info:
        run(world, substrate="lattice", steps=2, progress=False)
    assert str(info.value) == ("controller 'test_controller_messages:IntegerDormancy': "
                               "goes_dormant returned int64 values (0 for the view's first "
                               "module): it must return booleans, one per module of the view "
                               "(in control step 1)")
