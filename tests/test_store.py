"""The run store and the executor: keys, reuse, resume after SIGKILL, executors' equivalence."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from physswarm.batch import sweep as batch, store as stores
from physswarm.scenario import world as worlds
from physswarm.batch.executor import Executor, execute
from physswarm.batch.store import RunKey, Store

SMALL = ["R=2", "width=30", "height=30", "start=[20,15]", "light_source=[5,15]"]


def _keys(seeds=(0, 1, 2), substrates=("lattice", "physics"), steps=25):
    world = worlds.load("light", SMALL)
    return [RunKey.of(world, s, seed, steps=steps) for s in substrates for seed in seeds]


def _outputs(store: Store, keys) -> dict:
    return {k.digest: ((store.folder(k) / "summary.json").read_bytes(),
                       (store.folder(k) / "metrics.csv").read_bytes()) for k in keys}


def test_a_key_names_everything_that_determines_the_result():
    world = worlds.load("light", SMALL)
    base = RunKey.of(world, "lattice", 0, steps=25)
    assert base == RunKey.of(worlds.load("light", SMALL), "lattice", 0, steps=25)
    others = [RunKey.of(world, "physics", 0, steps=25), RunKey.of(world, "lattice", 1, steps=25),
              RunKey.of(world, "lattice", 0, steps=26),
              RunKey.of(world, "lattice", 0, steps=25, stop_at_light=False),
              RunKey.of(worlds.load("light", [*SMALL, "p=7"]), "lattice", 0, steps=25)]
    assert len({base.digest, *(k.digest for k in others)}) == 6
    assert base.params["steps"] == 25 and base.code == stores.code_version("turing", "lattice")


def _copy_checkout(to: Path) -> None:
    import shutil

    repo = Path(__file__).resolve().parent.parent
    # numba's caches come along (their files' times too): it checks a cache against its
    # source's time and size, not its path, so the copy need not compile its kernels again
    for folder in ("physswarm", "controllers", "worlds"):
        shutil.copytree(repo / folder, to / folder, ignore=shutil.ignore_patterns("*.pyc"))
    shutil.copy(repo / "pyproject.toml", to)


def _in_copy(folder: Path, script: str) -> dict:
    """Run `script` in the checkout copied to `folder` (its physswarm, not the installed one);
    its last line of output, as JSON."""
    done = subprocess.run([sys.executable, "-c", script], cwd=folder, capture_output=True,
                          text=True, env={**os.environ, "PYTHONPATH": ""})
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def test_the_key_follows_the_code_a_run_executes_and_nothing_else(tmp_path):
    """The closure of imports decides: the command, the report and the analyses are in no run's
    closure; the lattice is not in a disk run's; a second bundled controller is in neither of
    the first's; a plug-in controller's own helper module is in its runs'."""
    _copy_checkout(tmp_path)
    (tmp_path / "plugin").mkdir()
    (tmp_path / "plugin" / "helper.py").write_text("FACTOR = 1\n")
    (tmp_path / "plugin" / "myctl.py").write_text(
        "from helper import FACTOR\nfrom physswarm.controllers.turing import TuringController\n"
        "class Mine(TuringController):\n    name = 'mine'\n")
    found = _in_copy(tmp_path, f"""
import json, sys
from pathlib import Path
sys.path.insert(0, {str(tmp_path / "plugin")!r})
from physswarm.batch import closure
from physswarm.core import registry
def keys():
    closure.code_version.cache_clear(); closure.closure.cache_clear()
    return [closure.code_version("turing", "physics"), closure.code_version("turing", "lattice"),
            closure.code_version("myctl:Mine", "physics")]
def edit(path, text="\\n# an edit\\n"):
    with open(path, "a") as fh:
        fh.write(text)
    return keys()
first = keys()
out = {{"command": edit("physswarm/cli/main.py") == first,
       "report": edit("physswarm/media/report.py") == first,
       "claims": edit("physswarm/analysis/claims.py") == first}}
lattice = edit("physswarm/substrates/lattice/substrate.py")
out["lattice"] = [lattice[0] == first[0], lattice[1] != first[1]]
Path("controllers/second.py").write_text(
    "from physswarm.controllers.turing import TuringController\\nCONTROLLER = TuringController\\n")
out["second"] = keys()[:2] == lattice[:2]
helper = edit({str(tmp_path / "plugin" / "helper.py")!r}, "FACTOR = 2\\n")
out["helper"] = [helper[:2] == lattice[:2], helper[2] != lattice[2]]
print(json.dumps(out))
""")
    assert found == {"command": True, "report": True, "claims": True, "lattice": [True, True],
                     "second": True, "helper": [True, True]}


def test_the_key_names_the_library_versions():
    from physswarm.batch import closure

    libraries = closure.closure(("physswarm.substrates.physics.backend", closure.RUNNER,
                                 "physswarm.controllers.turing"))[1]
    assert {entry.split("==")[0] for entry in libraries} >= {"numpy", "pymunk", "numba", "scipy"}
    assert closure.library_versions()["pymunk"] == pymunk_version()


def pymunk_version() -> str:
    from importlib.metadata import version

    return version("pymunk")


def test_a_stored_run_is_not_run_again_and_reads_back_as_written(tmp_path):
    store = Store(tmp_path / "store")
    keys = _keys(seeds=(0,), substrates=("lattice",))
    assert execute(keys, store, Executor(workers=1), progress=False) == 1
    assert execute(keys, store, Executor(workers=1), progress=False) == 0
    run = store.get(keys[0])
    assert run.summary["steps_run"] == 25 and len(run.rows) == 26
    assert json.loads((store.folder(keys[0]) / "key.json").read_text())["seed"] == 0
    assert not any((tmp_path / "store" / "tmp").iterdir())


def test_in_process_local_pool_and_dask_give_byte_identical_runs(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    keys = _keys()
    outputs = []
    for name, executor in [("one", Executor(workers=1)), ("pool", Executor(workers=2))]:
        store = Store(tmp_path / name)
        execute(keys, store, executor, progress=False)
        outputs.append(_outputs(store, keys))
    # one worker process: another interpreter, as a cluster's; a second would only repeat it
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        store = Store(tmp_path / "dask")
        execute(keys, store, Executor(scheduler=cluster.scheduler_address), progress=False)
        outputs.append(_outputs(store, keys))
    assert outputs[0] == outputs[1] == outputs[2]
    assert len(outputs[0]) == 6


def test_an_interrupted_run_is_never_stored(tmp_path, monkeypatch):
    from physswarm.batch import executor as executors

    store = Store(tmp_path / "store")
    keys = _keys(seeds=(0, 1), substrates=("lattice",))
    real = executors.execute_key

    def interrupted_second(key, media=None):
        summary, rows, _, seconds, folder = real(key, media)
        return summary, rows, key.seed == 1, seconds, folder

    monkeypatch.setattr(executors, "execute_key", interrupted_second)
    with pytest.raises(executors.BatchInterrupted, match="stopped after 1 of 2 runs"):
        execute(keys, store, Executor(workers=1), progress=False)
    assert store.has(keys[0]) and not store.has(keys[1])


SWEEP = ["light", "--substrate", "lattice,physics", "--grid", "p=0,8", "--seeds", "0-2",
         "--steps", "40", *(a for s in SMALL for a in ("--set", s))]


def _sweep(store: Path, out: Path, workers: int = 2, **kwargs):
    return subprocess.Popen(
        [sys.executable, "-m", "physswarm.cli.main", "sweep", *SWEEP, "--store", str(store),
         "--out", str(out), "--workers", str(workers)],
        # not the repository root: there `-m` would import the source tree, which lacks the
        # installed physswarm.worlds
        cwd=store.parent, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


def test_a_sweep_killed_with_sigkill_resumes_and_its_table_equals_an_uninterrupted_one(tmp_path):
    whole = _sweep(tmp_path / "whole", tmp_path / "whole.csv", workers=1)
    table, _ = whole.communicate(timeout=300)
    assert whole.returncode == 0

    killed = _sweep(tmp_path / "store", tmp_path / "part.csv", start_new_session=True)
    runs = tmp_path / "store" / "runs"
    deadline = time.time() + 240
    while time.time() < deadline and len(list(runs.glob("*/summary.json"))) < 3:
        time.sleep(0.05)
    os.killpg(killed.pid, signal.SIGKILL)  # the sweep and its workers, mid-battery
    killed.wait()
    stored = len(list(runs.glob("*/summary.json")))
    assert 3 <= stored < 12, "the kill did not land mid-battery"
    assert not (tmp_path / "part.csv").exists()

    again = _sweep(tmp_path / "store", tmp_path / "part.csv")
    resumed_table, log = again.communicate(timeout=300)
    assert again.returncode == 0
    assert log.count(" seed ") == 12 - stored  # only the missing runs ran
    assert (tmp_path / "part.csv").read_bytes() == (tmp_path / "whole.csv").read_bytes()
    assert resumed_table.splitlines()[:-1] == table.splitlines()[:-1]  # the last: its paths

    nothing = _sweep(tmp_path / "store", tmp_path / "part.csv")
    _, log = nothing.communicate(timeout=300)
    assert nothing.returncode == 0 and " seed " not in log  # nothing left to run


def test_a_parallel_sweep_stopped_by_a_signal_to_it_alone_exits_at_once(tmp_path):
    # a batch scheduler's SIGTERM reaches the sweep, not its workers; each worker has runs of
    # about a minute queued (no light, 40000 steps), which the sweep must not wait for
    sweep = subprocess.Popen(
        [sys.executable, "-m", "physswarm.cli.main", "sweep", "aggregate", "--grid", "p=8",
         "--substrate", "lattice", "--seeds", "0-5", "--steps", "40000",
         "--store", str(tmp_path / "store"),
         "--out", str(tmp_path / "runs.csv"), "--workers", "2"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True)
    deadline = time.time() + 60
    while len(_session(sweep.pid)) < 5 and time.time() < deadline:  # the sweep and its four
        time.sleep(0.2)
    time.sleep(2)  # the workers are into their first runs
    sweep.send_signal(signal.SIGTERM)
    try:
        _, log = sweep.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        os.killpg(sweep.pid, signal.SIGKILL)
        raise AssertionError("the sweep went on after SIGTERM")
    assert sweep.returncode == 128 + signal.SIGTERM and "stopped after 0 of 6 runs" in log
    deadline = time.time() + 10
    while True:  # and no worker is left running in its session
        try:
            os.killpg(sweep.pid, 0)
        except ProcessLookupError:
            break
        if time.time() > deadline:
            os.killpg(sweep.pid, signal.SIGKILL)
            raise AssertionError("workers outlived the sweep")
        time.sleep(0.1)
    assert not (tmp_path / "runs.csv").exists()


def test_repeated_grid_keys_and_steps_twice_are_errors():
    with pytest.raises(worlds.WorldError, match="'p' is given twice"):
        batch.parse_grid(["p=0,8", "p=4"])
    with pytest.raises(worlds.WorldError, match="'steps' either in --grid or as --steps"):
        batch.plan("light", {"steps": [1, 2]}, [0], steps=5)


def _note_folder(key, folder):
    (folder / "note.txt").write_text(f"seed {key.seed}\n")
    return []


def test_media_move_into_the_run_and_leave_no_temporary_folder(tmp_path, monkeypatch):
    import tempfile

    from physswarm.batch.executor import Media

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    store = Store(tmp_path / "store")
    keys = _keys(seeds=(3,), substrates=("lattice",), steps=3)
    execute(keys, store, Executor(workers=1), media=Media(("note.txt",), _note_folder),
            progress=False)
    assert (store.folder(keys[0]) / "note.txt").read_text() == "seed 3\n"
    assert list((tmp_path / "tmp").iterdir()) == []


def test_the_longest_runs_start_first_and_the_order_changes_no_result(tmp_path, monkeypatch):
    from physswarm.batch import executor

    short = RunKey.of(worlds.load("aggregate", ["steps=3"]), "lattice", 0)
    long = RunKey.of(worlds.load("growth", ["steps=3"]), "lattice", 0)
    longest = RunKey.of(worlds.load("growth", ["steps=5"]), "lattice", 0)
    order = []
    real = executor.execute_key
    monkeypatch.setattr(executor, "execute_key",
                        lambda key, media=None: (order.append(key), real(key, media))[1])
    store = Store(tmp_path / "store")
    execute([short, long, longest], store, Executor(workers=1), progress=False)
    assert order == [longest, long, short]
    again = Store(tmp_path / "again")
    execute([short], again, Executor(workers=1), progress=False)
    assert (again.folder(short) / "metrics.csv").read_bytes() == \
        (store.folder(short) / "metrics.csv").read_bytes()


def test_every_module_a_disk_run_executes_is_in_its_key(tmp_path):
    """Edit, in a copy of the checkout, each physswarm module a disk run has imported: each
    edit must change the run's key, or the store would hand back runs of the old code."""
    _copy_checkout(tmp_path)
    found = _in_copy(tmp_path, f"""
import json, sys
from pathlib import Path
import physswarm
from physswarm.scenario import world as worlds
from physswarm.runner.run import run
run(worlds.load("light", {SMALL!r}), "physics", 0, steps=2, progress=False)
files = sorted({{Path(m.__file__).resolve() for name, m in list(sys.modules.items())
                if name.split(".")[0] == "physswarm" and getattr(m, "__file__", None)}})
from physswarm.batch import closure
root = Path(physswarm.__file__).resolve().parent.parent
assert root == Path({str(tmp_path)!r}).resolve(), root
before = closure.code_version("turing", "physics")
unchanged = []
for path in files:
    text = path.read_bytes()
    path.write_bytes(text + b"\\n# an edit\\n")
    closure.code_version.cache_clear()
    closure.closure.cache_clear()
    if closure.code_version("turing", "physics") == before:
        unchanged.append(str(path.relative_to(root)))
    path.write_bytes(text)
print(json.dumps({{"files": [str(f.relative_to(root)) for f in files], "unchanged": unchanged}}))
""")
    assert {"physswarm/substrates/physics/stability.py", "physswarm/core/invariants.py",
            "physswarm/substrates/physics/substrate.py", "controllers/turing.py"} <= set(found["files"])
    # imported only to make the world's schema: what they can change of a run is its params,
    # which are in the key (the other substrates' keys and defaults, the other controllers'
    # keys, which a world of this one leaves out, the bundled worlds' package marker)
    schema_only = {"worlds/__init__.py", "controllers/baseline.py", "controllers/tolerant.py",
                   *(f"physswarm/substrates/{name}/{module}.py" for name in ("lattice", "program")
                     for module in ("__init__", "backend"))}
    assert set(found["unchanged"]) == schema_only, found["unchanged"]


def test_a_substrate_from_outside_the_package_runs_a_sweep(tmp_path, monkeypatch):
    from physswarm.core import registry

    monkeypatch.syspath_prepend(str(Path(__file__).parent / "plugins"))
    rows = batch.sweep("light", {"p": [0, 8]}, [0, 1], tmp_path / "toy.csv",
                       substrates=("toy_substrate:BACKEND", "lattice"), steps=20,
                       overrides=SMALL, store=Store(tmp_path / "store"),
                       executor=Executor(workers=1), progress=False)
    toy = [r for r in rows if r["substrate"] == "toy_substrate:BACKEND"]
    lattice = [r for r in rows if r["substrate"] == "lattice"]
    assert len(toy) == len(lattice) == 4
    # the lattice under another name: the same runs, from the same seeds
    assert [r["shape_index_mean"] for r in toy] == [r["shape_index_mean"] for r in lattice]
    toy_key, lattice_key = batch.plan("light", {}, [0], ("toy_substrate:BACKEND", "lattice"), 20,
                                      SMALL)
    assert toy_key.code != lattice_key.code  # its own module is in its runs' code
    with pytest.raises(worlds.WorldError, match="--substrate 'nowhere:BACKEND'"):
        batch.parse_substrates("nowhere:BACKEND")
    assert registry.substrate("toy_substrate:BACKEND").name == "toy"


def test_prune_removes_only_runs_no_key_of_todays_code_reaches(tmp_path):
    store = Store(tmp_path / "store")
    keys = _keys(seeds=(0, 1), substrates=("lattice",), steps=5)
    execute(keys, store, Executor(workers=1), progress=False)
    stale = store.folder(keys[1])
    d = json.loads((stale / "key.json").read_text())
    (stale / "key.json").write_text(json.dumps({**d, "code": "0" * 16}))  # an older code's run
    assert stores.prune(store, dry_run=True) == stores.Pruned(1, stores._size(stale), 0)
    assert stale.is_dir()
    assert stores.prune(store).removed == 1
    assert not stale.exists() and store.has(keys[0])
    assert stores.prune(store).removed == 0


def test_a_dask_worker_with_other_libraries_is_refused():
    from physswarm.batch import executor as executors
    from physswarm.batch.closure import library_versions

    class Cluster:
        def run(self, function):
            return {"tcp://a": library_versions(),
                    "tcp://b": {**library_versions(), "pymunk": "6.0.0"}}

    with pytest.raises(stores.StoreError, match="worker tcp://b has pymunk 6.0.0"):
        executors._same_libraries(Cluster())


def test_store_prune_on_the_command_line(tmp_path, capsys):
    from physswarm.cli.main import main

    store = Store(tmp_path / "store")
    keys = _keys(seeds=(0,), substrates=("lattice",), steps=5)
    execute(keys, store, Executor(workers=1), progress=False)
    d = json.loads((store.folder(keys[0]) / "key.json").read_text())
    (store.folder(keys[0]) / "key.json").write_text(json.dumps({**d, "code": "0" * 16}))
    assert main(["store", "prune", "--store", str(tmp_path / "store"), "--dry-run"]) == 0
    assert "would remove 1 runs" in capsys.readouterr().out and store.folder(keys[0]).is_dir()
    assert main(["store", "prune", "--store", str(tmp_path / "store")]) == 0
    assert "removed 1 runs" in capsys.readouterr().out and not store.folder(keys[0]).exists()
    assert main(["store", "prune", "--store", str(tmp_path / "nothing")]) == 2


def test_the_sweeps_python_default_substrate_is_the_commands():
    from physswarm.core.registry import DEFAULT_SUBSTRATE

    keys = batch.plan("light", {}, [0], steps=5, overrides=SMALL)
    assert [k.substrate for k in keys] == [DEFAULT_SUBSTRATE] == ["physics"]


# --- a stored run is read only whole, and never replaced under a reader ----------------------


def _cut_at_a_row(folder: Path) -> None:
    lines = (folder / "metrics.csv").read_text().splitlines(keepends=True)
    (folder / "metrics.csv").write_text("".join(lines[:12]))  # the header and steps 0-10


def _cut_mid_row(folder: Path) -> None:
    text = (folder / "metrics.csv").read_text()
    (folder / "metrics.csv").write_text(text[: len(text) // 2])


def _a_step_lost(folder: Path) -> None:
    lines = (folder / "metrics.csv").read_text().splitlines(keepends=True)
    (folder / "metrics.csv").write_text("".join(lines[:5] + lines[6:]))


def _metrics_lost(folder: Path) -> None:
    (folder / "metrics.csv").unlink()


def _summary_cut(folder: Path) -> None:
    text = (folder / "summary.json").read_text()
    (folder / "summary.json").write_text(text[: len(text) // 2])


def _summary_lost(folder: Path) -> None:
    (folder / "summary.json").unlink()


@pytest.mark.parametrize("damage, found", [
    (_cut_at_a_row, "11 rows (steps 0 to 10), its summary.json 25 steps"),
    (_cut_mid_row, "(cut short?)"),
    (_a_step_lost, "25 rows (steps 0 to 25)"),
    (_metrics_lost, "No such file or directory"),
    (_summary_cut, "its summary.json is not JSON"),
    (_summary_lost, "No such file or directory"),
])
def test_a_stored_run_that_is_not_whole_is_moved_aside_with_one_line_and_runs_again(
        tmp_path, capsys, damage, found):
    store = Store(tmp_path / "store")
    keys = _keys(seeds=(0, 1), substrates=("lattice",))
    execute(keys, store, Executor(workers=1), progress=False)
    whole = _outputs(store, keys)
    damage(store.folder(keys[0]))
    capsys.readouterr()
    assert execute(keys, store, Executor(workers=1), progress=False) == 1  # that one, again
    lines = [line for line in capsys.readouterr().err.splitlines() if "not whole" in line]
    assert len(lines) == 1 and found in lines[0], lines
    assert str(store.folder(keys[0])) in lines[0] and "it runs again" in lines[0]
    assert _outputs(store, keys) == whole
    aside = list((tmp_path / "store" / "corrupt").iterdir())
    assert len(aside) == 1 and f"moved to '{aside[0]}'" in lines[0]
    assert aside[0].name.startswith(keys[0].digest)


def test_a_run_found_not_whole_when_read_is_moved_aside_and_the_error_says_to_run_again(
        tmp_path):
    store = Store(tmp_path / "store")
    keys = _keys(seeds=(0,), substrates=("lattice",))
    execute(keys, store, Executor(workers=1), progress=False)
    _cut_at_a_row(store.folder(keys[0]))
    with pytest.raises(stores.StoreError) as info:
        store.get(keys[0])  # as `physswarm report` reads a store it does not run
    message = str(info.value)
    assert "\n" not in message and "not whole" in message and "run the command again" in message
    assert not store.folder(keys[0]).exists()
    assert execute(keys, store, Executor(workers=1), progress=False) == 1
    assert len(store.get(keys[0]).rows) == 26


WRITER = """
import sys, time
from physswarm.batch.store import Store
store = Store(sys.argv[1])
key = store.keys()[0]
folder = store.folder(key)
summary, rows = (folder / "summary.json").read_text(), (folder / "metrics.csv").read_text()
end = time.monotonic() + float(sys.argv[2])
while time.monotonic() < end:  # the same run stored again and again, as by a second batch
    store.put(key, summary, rows, 1.0)
"""


def test_storing_a_stored_run_again_never_hides_it_from_a_reader(tmp_path):
    store = Store(tmp_path / "store")
    key = _keys(seeds=(0,), substrates=("lattice",), steps=5)[0]
    execute([key], store, Executor(workers=1), progress=False)
    expected = store.get(key).rows
    writer = subprocess.Popen([sys.executable, "-c", WRITER, str(tmp_path / "store"), "4"],
                              stderr=subprocess.PIPE, text=True)
    reads, failed = 0, []
    while writer.poll() is None:
        try:
            assert store.get(key).rows == expected
        except stores.StoreError as exc:
            failed.append(str(exc))
        reads += 1
    assert writer.returncode == 0, writer.stderr.read()
    assert reads > 100 and failed == [], (reads, failed[:1])
    assert not list((tmp_path / "store" / "tmp").iterdir())


# --- local workers die with the batch ----------------------------------------------------------


def test_a_sweep_killed_with_sigkill_leaves_no_process_behind(tmp_path):
    """Its forkserver, resource tracker and workers (each with runs of about a minute queued)
    all end within seconds of the sweep's own end."""
    sweep = subprocess.Popen(
        [sys.executable, "-m", "physswarm.cli.main", "sweep", "aggregate", "--grid", "p=8",
         "--substrate", "lattice", "--seeds", "0-5", "--steps", "40000",
         "--store", str(tmp_path / "store"), "--out", str(tmp_path / "runs.csv"),
         "--workers", "2"],
        cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        start_new_session=True)
    deadline = time.time() + 60
    while len(_session(sweep.pid)) < 5 and time.time() < deadline:  # the sweep and its four
        time.sleep(0.2)
    assert len(_session(sweep.pid)) == 5, _session(sweep.pid)
    time.sleep(2)  # the workers are into their runs
    os.kill(sweep.pid, signal.SIGKILL)  # the sweep alone, as the OOM killer would
    sweep.wait()
    deadline = time.time() + 15
    while _session(sweep.pid) and time.time() < deadline:
        time.sleep(0.2)
    left = _session(sweep.pid)
    if left:
        os.killpg(sweep.pid, signal.SIGKILL)
    assert left == [], f"outlived the sweep: {left}"


def _session(sid: int) -> list[str]:
    """The command lines of the live processes in session `sid`."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmdline = (stat.parent / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if int(fields[3]) == sid and fields[0] != "Z":
            found.append(cmdline[:80])
    return found


@pytest.mark.parametrize("pidfd", [True, False], ids=["pidfd", "asking"])
def test_a_worker_dies_with_the_process_it_was_bound_to(pidfd):
    batch = subprocess.Popen(["sleep", "60"])
    worker = subprocess.Popen([sys.executable, "-c", f"""
import os, time
from physswarm.batch import executor
{'' if pidfd else 'del os.pidfd_open  # as where the kernel has none'}
executor.die_with({batch.pid})
print("bound", flush=True)
time.sleep(60)
"""], stdout=subprocess.PIPE, text=True)
    try:
        assert worker.stdout.readline() == "bound\n"
        assert worker.poll() is None  # alive while the batch is
        batch.kill()
        batch.wait()
        assert worker.wait(timeout=15) == -signal.SIGKILL
    finally:
        batch.kill()
        worker.kill()


def test_a_stored_summary_without_a_field_the_analysis_reads_is_an_error_saying_so(tmp_path):
    """A run stored before a summary field existed is never read as if it had it (its key
    follows the metrics' code, so today's runs have other keys; one stored by hand under
    today's key is refused)."""
    from physswarm.batch import closure

    modules = dict(closure.closure(closure._roots("turing", "lattice"))[0])
    assert "physswarm.core.metrics" in modules  # the summary's code is in every run's key
    store = Store(tmp_path / "store")
    key = _keys(seeds=(0,), substrates=("lattice",))[0]
    execute([key], store, Executor(workers=1), progress=False)
    path = store.folder(key) / "summary.json"
    old = json.loads(path.read_text())
    del old["largest_group_share_final"]
    path.write_text(json.dumps(old, indent=2) + "\n")
    assert store.get(key).summary == old  # a reader that does not need it reads it
    with pytest.raises(stores.StoreError, match="has no 'largest_group_share_final' in its "
                                                "summary.json .+remove that folder"):
        store.get(key, needs=("largest_group_share_final",))
