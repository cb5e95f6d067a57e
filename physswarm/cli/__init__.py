"""The `physswarm` command."""
