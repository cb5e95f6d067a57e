"""Many runs: the content-addressed run store, the executor (here, local processes or Dask)
and sweeps over a grid of keys, substrates and seeds."""
