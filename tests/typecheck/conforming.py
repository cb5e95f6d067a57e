"""Checked by mypy (tests/test_typecheck.py): the bundled parts meet the written contracts."""

from physswarm.core.contract import Controller, MessageChannel, PerfectChannel, Substrate
from physswarm.controllers.baseline import LightBaseline
from physswarm.controllers.turing import TuringController
from physswarm.substrates.lattice.substrate import LatticeSubstrate
from physswarm.substrates.physics.substrate import PhysicsSubstrate
from physswarm.scenario.world import World


def controllers(params: dict) -> list[Controller]:
    return [TuringController(params), LightBaseline(params)]


def substrates(world: World, controller: Controller, rng) -> list[Substrate]:
    return [LatticeSubstrate(world, controller, rng), PhysicsSubstrate(world, controller, rng)]


channel: MessageChannel = PerfectChannel()
