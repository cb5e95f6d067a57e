"""physswarm: Ishida's Turing-pattern swarm controller on a hex lattice and on Pymunk disks."""

__version__ = "0.1.0"
