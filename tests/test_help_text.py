"""The command's help texts and `physswarm worlds --keys` are what a user reads: they change only
on purpose. Each is compared with its copy in tests/outputs/help/; after an intended change,
record them anew with ``PHYSSWARM_WRITE_HELP=1 pytest tests/test_help_text.py``."""

import os
from pathlib import Path

import pytest

from physswarm.cli.main import main

HELP = Path(__file__).parent / "outputs" / "help"
COMMANDS = ["", "run", "sweep", "compare", "new-controller", "worlds", "plot", "panel", "validate", "robustness",
            "robustness-compare", "report",
            "regress", "regress record", "regress check", "program", "twin", "store",
            "store prune"]


def _text(argv: list[str], capsys, monkeypatch) -> str:
    monkeypatch.setenv("COLUMNS", "100")
    with pytest.raises(SystemExit) if "--help" in argv else _nothing():
        main(argv)
    return capsys.readouterr().out


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


@pytest.mark.parametrize("argv", [[*c.split(), "--help"] for c in COMMANDS]
                         + [["worlds", "--keys"], ["worlds"]], ids=" ".join)
def test_the_text_a_user_reads_is_as_recorded(argv, capsys, monkeypatch):
    text = _text(argv, capsys, monkeypatch)
    path = HELP / ("_".join(a.lstrip("-") for a in argv) + ".txt")
    if os.environ.get("PHYSSWARM_WRITE_HELP"):
        path.write_text(text)
    assert text == path.read_text()
