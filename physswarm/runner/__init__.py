"""One run: a world on a substrate from a seed, its metrics rows, observers and outputs."""
