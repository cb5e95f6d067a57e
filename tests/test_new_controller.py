"""physswarm new-controller: the controller it writes runs, and the pytest file it writes
passes as written, and fails when the controller gets worse."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from physswarm.cli.main import main
from physswarm.cli.new_controller import class_name, render

#: A small suite for the baseline (the default, quick, takes minutes): the quick suite's light
#: scenario on the lattice, 5 seeds (the fewest at which Mann-Whitney and Holm over its three
#: metrics can find a difference: p >= 2/252 * 3).
SUITE = """
[defaults]
seeds = 5
alpha = 0.05
tolerance = 0.1
substrates = ["lattice"]

[[scenario]]
id = "light"
world = "light"
set = { R = 3, width = 30, height = 20, start = [24, 10], light_source = [10, 10] }
steps = 600
metrics = [
    { metric = "steps_to_light", worse = "higher", tolerance = 0.15 },
    { metric = "reached_light", worse = "lower", tolerance = 0.25 },
    { metric = "shape_index_mean", worse = "higher", tolerance = 0.05 },
]
"""
SMALL = ["R=3", "width=30", "height=20", "start=[24,10]", "light_source=[10,10]"]


def _run(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    # -P: the current folder is not put on sys.path by Python, as for the installed command
    return subprocess.run([sys.executable, "-P", "-m", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=900, env={**os.environ, "SDL_VIDEODRIVER": "dummy"})


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    root = tmp_path_factory.mktemp("author")
    (root / "small.toml").write_text(SUITE)
    made = _run(root, "physswarm", "new-controller", "my_rule", "--out", "ctl", "--suite",
                "small.toml", "--store", "store", "--workers", "1")
    assert made.returncode == 0, made.stderr
    return root, made.stdout


def test_it_writes_the_controller_its_tests_and_its_baseline(written):
    root, printed = written
    folder = root / "ctl"
    assert sorted(p.name for p in folder.iterdir() if p.is_file()) == [
        "my_rule-baseline.json", "my_rule.py", "test_my_rule.py"]
    baseline = json.loads((folder / "my_rule-baseline.json").read_text())
    assert baseline["controller"] == "my_rule:MyRule" and baseline["seeds"] == list(range(5))
    assert baseline["record_command"].endswith("--seeds 5 --substrate lattice --out "
                                               "my_rule-baseline.json")
    assert baseline["record_command"] in (folder / "test_my_rule.py").read_text()
    source = (folder / "my_rule.py").read_text()
    assert "class MyRule(TuringController):" in source and "What a controller may read" in source
    assert "assert_local(MyRule" in (folder / "test_my_rule.py").read_text()
    assert "ctl/my_rule.py (controller my_rule:MyRule" in printed


def test_the_controller_runs_and_declares_its_key_beside_its_parents(written):
    root, _ = written
    keys = _run(root, "physswarm", "worlds", "--keys", "--controller", "ctl/my_rule.py:MyRule")
    assert keys.returncode == 0, keys.stderr
    listed = {line.split()[0] for line in keys.stdout.splitlines() if line.strip()}
    assert {"max_neighbours", "p", "l", "r", "w"} <= listed
    ran = _run(root, "physswarm", "run", "light", "--substrate", "lattice", "--controller",
               "ctl/my_rule.py:MyRule", "--steps", "20", "--set", "max_neighbours=3",
               *(a for s in SMALL for a in ("--set", s)), "--out", "out")
    assert ran.returncode == 0, ran.stderr
    assert ran.stdout.startswith("light on lattice, controller my_rule, seed 0: 20 steps")
    summary = json.loads((root / "out" / "summary.json").read_text())
    assert summary["params"]["max_neighbours"] == 3 and summary["moves_per_step"] > 0


def test_its_pytest_file_passes_as_written_and_fails_when_the_controller_gets_worse(written):
    root, _ = written
    folder = root / "ctl"
    passed = _run(folder, "pytest", "-q", "-p", "no:cacheprovider", "test_my_rule.py")
    assert passed.returncode == 0, passed.stdout + passed.stderr
    assert "3 passed" in passed.stdout  # its regression check, its rule, its locality
    # a module with two neighbours or more stays: the group hardly moves, never to the light
    source = folder / "my_rule.py"
    source.write_text(source.read_text().replace("Key(int, 4,", "Key(int, 1,"))
    failed = _run(folder, "pytest", "-q", "-p", "no:cacheprovider", "test_my_rule.py")
    assert failed.returncode == 1, failed.stdout + failed.stderr
    assert "1 failed, 2 passed" in failed.stdout
    assert "steps_to_light" in failed.stdout and "regressed" in failed.stdout
    # its own baseline: the advice is to record it again, from its folder
    assert "record the baseline again:" in failed.stdout
    assert "physswarm regress record --controller my_rule:MyRule" in failed.stdout


def test_the_template_names_the_class_after_the_module():
    assert class_name("my_rule") == "MyRule" and class_name("calm2") == "Calm2"
    files = render("calm2", "RECORD")
    assert sorted(files) == ["calm2.py", "test_calm2.py"]
    assert "class Calm2(TuringController):" in files["calm2.py"]
    assert 'name = "calm2"' in files["calm2.py"]
    assert "from calm2 import Calm2" in files["test_calm2.py"] and "RECORD" in files["test_calm2.py"]
    compile(files["calm2.py"], "calm2.py", "exec")
    compile(files["test_calm2.py"], "test_calm2.py", "exec")


@pytest.mark.parametrize("name, problem", [
    ("MyRule", "must be a module name"),
    ("my-rule", "must be a module name"),
    ("class", "must be a module name"),
    ("turing", "is taken"),
    ("test_rule", "is taken"),
    ("json", "the name of the module"),
    ("existing", "'ctl/existing.py' exists: new-controller writes only new files"),
])
def test_a_bad_name_is_one_line_exit_2_and_writes_nothing(name, problem, tmp_path, monkeypatch,
                                                          capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ctl").mkdir()
    (tmp_path / "ctl" / "existing.py").write_text("")
    status = main(["new-controller", name, "--out", "ctl", "--store", "store"])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and problem in err, err
    assert [p.name for p in (tmp_path / "ctl").iterdir()] == ["existing.py"]
    assert not (tmp_path / "store").exists()
