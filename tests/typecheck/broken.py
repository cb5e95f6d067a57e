"""Checked by mypy (tests/test_typecheck.py): a controller without `moves` is caught."""

from physswarm.core.contract import Controller
from physswarm.controllers.turing import TuringController


class NoMoves:
    name = "no-moves"
    KEYS = TuringController.KEYS

    def __init__(self, params: dict) -> None: ...

    dormant_steps = TuringController.dormant_steps
    potentials = TuringController.potentials
    revives = TuringController.revives
    goes_dormant = TuringController.goes_dormant
    draw_uniform = TuringController.draw_uniform
    draw_move_noise = TuringController.draw_move_noise


controller: Controller = NoMoves({})
