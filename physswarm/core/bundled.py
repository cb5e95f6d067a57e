"""The TOML files shipped with physswarm in its `worlds` package: the worlds at its top, and
the claims files, regression suites and the twin's rows in its folders ``claims``,
``regress`` and ``twin``."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

#: The kinds of bundled file, by the folder each is in ("" for the top).
FOLDERS = {"worlds": "", "claims": "claims", "regress": "regress", "twin": "twin"}


def bundled(kind: str) -> dict[str, Path]:
    """Name -> path of the bundled files of `kind` (a key of `FOLDERS`)."""
    folder = resources.files("physswarm.worlds")
    if FOLDERS[kind]:
        folder = folder / FOLDERS[kind]
    return {Path(str(p)).stem: Path(str(p)) for p in folder.iterdir() if str(p).endswith(".toml")}
