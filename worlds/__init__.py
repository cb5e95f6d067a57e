"""The bundled world files (TOML), found by name: ``physswarm run light``."""
