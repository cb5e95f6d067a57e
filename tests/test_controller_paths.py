"""The controller author's path: a plug-in named as ``module:Class`` from the current folder or
as ``path/to/file.py:Class``, and every way of naming one wrongly a one-line error."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

from physswarm.batch import closure
from physswarm.core import registry
from physswarm.core.contract import ControllerError

CHECKOUT = Path(__file__).resolve().parents[1]

CROWDED = """\
from physswarm.controllers.turing import TuringController
from {helper} import SCALE


class Crowded(TuringController):
    name = "crowded"

    def draw_uniform(self, rng, n):
        from {lazy} import nothing  # a lazy import: the closure follows it too
        return super().draw_uniform(rng, n)
"""

#: Files beside the failing cases' world: name -> text.
PLUGINS = {
    "broken.py": "1 / 0\n",
    "needs_lib.py": "import no_such_library\n",
    "few.py": "class A:\n    pass\n\n\nclass B:\n    pass\n",
}


def _physswarm(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    # -P: the current folder is not put on sys.path by Python, as for the installed command
    env = {**os.environ, "PYTHONPATH": str(CHECKOUT)}
    return subprocess.run([sys.executable, "-P", "-m", "physswarm", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def _write_crowded(folder: Path, stem: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{stem}_helper.py").write_text("SCALE = 1\n")
    (folder / f"{stem}_lazy.py").write_text("nothing = None\n")
    path = folder / f"{stem}.py"
    path.write_text(CROWDED.format(helper=f"{stem}_helper", lazy=f"{stem}_lazy"))
    return path


@pytest.mark.parametrize("given_as", ["module", "relative", "absolute"])
def test_a_plugin_runs_from_the_current_folder_or_a_path_to_its_file(tmp_path, given_as):
    path = _write_crowded(tmp_path / "plugins", "myctl")
    cwd = {"module": path.parent, "relative": tmp_path, "absolute": tmp_path / "elsewhere"}
    cwd["absolute"].mkdir()
    name = {"module": "myctl:Crowded", "relative": "plugins/myctl.py:Crowded",
            "absolute": f"{path}:Crowded"}[given_as]
    proc = _physswarm(cwd[given_as], "run", "light", "--substrate", "lattice",
                      "--controller", name, "--steps", "2", "--out", str(tmp_path / "out"))
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "out" / "summary.json").is_file()


def test_the_code_version_of_a_file_plugin_hashes_it_and_the_helpers_it_imports(tmp_path):
    path = _write_crowded(tmp_path, "paths_ctl")
    name = f"{path}:Crowded"
    path_before = list(sys.path)
    try:
        cls = registry.controller_class(name)
        assert cls.__module__ == "paths_ctl" and sys.modules["paths_ctl"].__file__ == str(path)
        roots = (closure.RUNNER, cls.__module__)
        hashed = dict(closure.closure(roots)[0])
        assert {"paths_ctl", "paths_ctl_helper", "paths_ctl_lazy"} <= set(hashed)
        assert hashed["paths_ctl"] == path
        assert closure.code_version(name, "lattice") != closure.code_version("turing",
                                                                              "lattice")
    finally:
        for module in ("paths_ctl", "paths_ctl_helper", "paths_ctl_lazy"):
            sys.modules.pop(module, None)
        sys.path[:] = path_before
        registry.controller_class.cache_clear()


@pytest.mark.parametrize("name, problem", [
    ("nosuch:Crowded", "no module 'nosuch' in the current folder"),
    ("nosuch.py:Crowded", "no file"),
    ("sub/nosuch.py:Crowded", "no file"),
    ("broken:Crowded", "importing 'broken' raised ZeroDivisionError"),
    ("broken.py:Crowded", "raised ZeroDivisionError"),
    ("needs_lib:X", "raised ModuleNotFoundError: No module named 'no_such_library'"),
    ("few:Crowded", "module 'few' has no 'Crowded' (its classes: A, B)"),
    ("few.py:A", "is not a controller"),
    (":", "give module:Class or path/to/file.py:Class"),
    ("a:", "give module:Class"),
    (":B", "give module:Class"),
    ("a:b:c", "give module:Class"),
    ("x.py:", "give module:Class"),
    ("nowhere", "unknown controller"),
])
def test_a_controller_that_cannot_be_loaded_is_one_line_naming_it(tmp_path, name, problem):
    for file, text in PLUGINS.items():
        (tmp_path / file).write_text(text)
    proc = _physswarm(tmp_path, "run", "light", "--controller", name, "--steps", "2",
                      "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("physswarm: error:"), proc.stderr
    assert problem in lines[0] and name in lines[0]


@settings(max_examples=60, deadline=None)
@given(st.text(alphabet="ab.:/", min_size=1, max_size=8).filter(lambda s: ":" in s))
def test_any_odd_module_and_class_is_a_controller_error_in_one_line(name):
    registry.controller_class.cache_clear()
    with pytest.raises(ControllerError) as info:
        registry.controller_class(name)
    assert "\n" not in str(info.value) and name in str(info.value)


def test_a_key_of_another_controller_names_who_reads_it_and_an_unknown_key_where_to_look():
    from physswarm.scenario import world as worlds
    with pytest.raises(worlds.WorldError) as info:
        worlds.load("aggregate", ['controller="baseline"', "p=0"])
    assert str(info.value) == ("world key 'p' is not read by controller 'baseline' but by "
                               "turing, tolerant (see 'physswarm worlds --keys --controller baseline')")
    with pytest.raises(worlds.WorldError) as info:
        worlds.load("aggregate", ["colour=1"])
    assert str(info.value).startswith("unknown world key 'colour': no bundled controller reads")


@pytest.mark.parametrize("stem", ["json", "this"])  # imported already, or not yet
def test_a_file_named_like_another_module_is_refused_not_shadowing_it(tmp_path, stem):
    (tmp_path / f"{stem}.py").write_text("class C:\n    pass\n")
    with pytest.raises(ControllerError, match=f"the module name '{stem}' is taken by .+; rename"):
        registry.controller_class(f"{tmp_path / stem}.py:C")
