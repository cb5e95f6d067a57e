"""Worlds: the schema every world file is checked against (assembled from the keys each
part declares), loading and validating a world, and where its modules start."""
