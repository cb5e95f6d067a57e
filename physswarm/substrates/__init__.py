"""Where modules live: the hex lattice, Pymunk disks, and the published program as a
third backend. Each substrate is a registered record (`physswarm.core.registry`)."""
