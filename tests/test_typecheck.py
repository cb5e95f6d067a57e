"""A type checker can tell whether a controller or substrate meets the written contracts."""

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("mypy", reason="mypy is in the test extras: pip install '.[test]'")
HERE = Path(__file__).parent / "typecheck"


def _mypy(path: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mypy", "--follow-imports=silent",
                           "--ignore-missing-imports", "--no-incremental", str(path)],
                          capture_output=True, text=True, cwd=HERE.parent.parent)


def test_the_bundled_controllers_substrates_and_channel_meet_the_protocols():
    result = _mypy(HERE / "conforming.py")
    assert result.returncode == 0, result.stdout


def test_a_controller_missing_a_phase_is_caught_by_the_type_checker():
    result = _mypy(HERE / "broken.py")
    assert result.returncode == 1 and 'missing following "Controller" protocol member' in \
        result.stdout and "moves" in result.stdout
