"""A substrate from outside physswarm, registered as ``toy_substrate:BACKEND``: the lattice under
another name, enough to show that a foreign backend is found, keyed, run and swept."""

from physswarm.core.registry import Backend
from physswarm.substrates.lattice.substrate import LatticeSubstrate


class ToySubstrate(LatticeSubstrate):
    name = "toy"


BACKEND = Backend(name="toy", build=ToySubstrate, films=True)
