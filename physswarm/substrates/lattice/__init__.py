"""The paper's discrete model: one module per cell of a hex lattice."""
