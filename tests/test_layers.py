"""The layers of physswarm (pyproject.toml, [tool.importlinter]) hold: imports go downward only,
and the bundled controllers import nothing but the core."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("importlinter", reason="import-linter is in the test extras")
REPO = Path(__file__).resolve().parent.parent


def _lint(root: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", "import sys; from importlinter.cli import "
                           "lint_imports_command as c; sys.exit(c())"],
                          cwd=root, capture_output=True, text=True,
                          env={"PATH": "/usr/bin:/bin", "PYTHONPATH": str(root)})


def test_the_layers_hold():
    done = _lint(REPO)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Contracts: 2 kept, 0 broken." in done.stdout


@pytest.mark.parametrize("module, upward", [
    ("physswarm/core/view.py", "from physswarm.runner import run"),
    ("physswarm/scenario/world.py", "from physswarm.substrates.physics import stability"),
    ("controllers/turing.py", "from physswarm.hardware import imperfect"),
])
def test_an_upward_import_breaks_them(tmp_path, module, upward):
    for folder in ("physswarm", "controllers"):
        shutil.copytree(REPO / folder, tmp_path / folder,
                        ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(REPO / "pyproject.toml", tmp_path)
    with open(tmp_path / module, "a") as fh:
        fh.write(f"\n{upward}\n")
    done = _lint(tmp_path)
    assert done.returncode == 1 and "BROKEN" in done.stdout, done.stdout + done.stderr
