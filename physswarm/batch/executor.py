"""The executor: turns run keys into finished runs in the store, here, in local processes or
on a Dask cluster. It knows nothing of what a plan means; every caller (sweep, validate, ...)
hands it keys.

Whichever executor runs a key, the run's outputs are the same bytes: the worker returns the
text of summary.json and metrics.csv and only this process writes the store. A run that was
interrupted is never stored; Ctrl-C, SIGTERM or SIGHUP stop the batch keeping every run
finished so far, so starting it again runs only what is missing. Local workers die with the
batch, even one killed by SIGKILL (`die_with`); a Dask cluster's workers are the cluster's.
"""

from __future__ import annotations

import importlib.util
import json
import multiprocessing
import os
import select
import shutil
import signal
import sys
import tempfile
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from contextlib import closing
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator

from physswarm.core import registry
from physswarm.core.interrupt import Interrupted, signal_number, signal_of
from physswarm.runner.run import metrics_csv, run, summary_json
from physswarm.batch.closure import library_versions
from physswarm.batch.store import RunKey, Store, StoreError



@dataclass(frozen=True)
class Media:
    """What to record of a run besides its metrics: `observers(key, folder)` gives the
    observers that write the media files (among them `files`) into `folder`."""

    files: tuple[str, ...]
    observers: Callable[[RunKey, Path], list]


@dataclass(frozen=True)
class Executor:
    """Where runs execute: `workers` local processes (1: this process), or a Dask scheduler."""

    workers: int | None = None  # None: one per core
    scheduler: str | None = None

    @property
    def processes(self) -> int:
        return self.workers or os.cpu_count() or 1

    def problem(self) -> str | None:
        """Why runs cannot go where this executor sends them, in one line (None if they can):
        a scheduler address no one could mean, or no Dask to reach it with."""
        if self.scheduler is None:
            return None
        if (problem := address_problem(self.scheduler)) is not None:
            return f"--scheduler '{self.scheduler}': {problem}"
        if importlib.util.find_spec("distributed") is None:
            return "--scheduler needs Dask: pip install \"physswarm[cluster]\""
        return None


#: The protocols a Dask scheduler address may name (Dask's own; tcp when none is given).
SCHEDULER_PROTOCOLS = ("tcp", "tls", "ucx", "ws", "wss", "inproc")


def address_problem(address: str) -> str | None:
    """What is wrong with a Dask scheduler address (``tcp://host:8786``, ``host:8786``), in
    a few words; None if nothing is."""
    protocol, sep, rest = address.partition("://")
    if not sep:
        protocol, rest = "tcp", address
    if protocol not in SCHEDULER_PROTOCOLS:
        return f"the protocol must be one of {', '.join(SCHEDULER_PROTOCOLS)}"
    if protocol == "inproc":
        return None if rest else "an inproc address names its process"
    host, colon, port = rest.rpartition(":") if ":" in rest else (rest, "", "")
    host = host.strip("[]")  # an IPv6 host
    if not host or any(c.isspace() or c in "/?#@" for c in host):
        return "give a host and a port, e.g. tcp://host:8786"
    if colon and not (port.isdigit() and 1 <= int(port) <= 65535):
        return f"the port must be a number 1..65535, not '{port}'"
    return None


class BatchInterrupted(Exception):
    """The batch was stopped by the signal `signum`; finished runs are in the store."""

    def __init__(self, message: str, signum: int):
        super().__init__(message)
        self.signum = signum


def execute_key(key: RunKey, media: Media | None = None) -> tuple[str, str, bool, float, str | None]:
    """Run one key: (summary.json text, metrics.csv text, interrupted, seconds, media folder)."""
    backend = registry.substrate(key.substrate)
    if backend.execute is not None:  # runs elsewhere (the published program, on Node.js): no media
        return backend.execute(key)
    folder = Path(tempfile.mkdtemp(prefix="physswarm-media-")) if media else None
    observers = media.observers(key, folder) if media else []
    result = run(key.to_world(), substrate=key.substrate, seed=key.seed, progress=False,
                 observers=observers)
    return (summary_json(result.summary), metrics_csv(result.rows),
            result.summary["interrupted"], result.wall_time, None if folder is None else str(folder))


def execute(keys: list[RunKey], store: Store, executor: Executor = Executor(),
            media: Media | None = None, progress: bool | None = None,
            label: str = "runs") -> int:
    """Run every key not yet in `store` (or stored without `media`'s files, which are then
    recorded); returns how many ran. Raises `BatchInterrupted` when stopped, after storing
    what finished."""
    todo = sorted(store.missing(keys, media.files if media else ()), key=_cost, reverse=True)
    if not todo:
        return 0
    report = _Progress(len(todo), len(dict.fromkeys(keys)) - len(todo), label, progress)
    done = 0
    try:
        with closing(_results(todo, executor, media)) as results:
            for key, (summary, rows_csv, interrupted, seconds, folder) in results:
                if interrupted:  # a run stopped by the same signal: not a result
                    if folder is not None:
                        shutil.rmtree(folder, ignore_errors=True)
                    # (no signal named: a KeyboardInterrupt raised in code, Ctrl-C's)
                    raise Interrupted(signal_number(json.loads(summary)["signal"] or "SIGINT"))
                store.put(key, summary, rows_csv, seconds, None if folder is None else Path(folder))
                done += 1
                report.update(key)
    except KeyboardInterrupt as exc:
        raise BatchInterrupted(f"stopped after {done} of {len(todo)} runs; the finished ones "
                               f"are in the store '{store.root}'", signal_of(exc)) from None
    finally:
        report.close()
    return done


def _cost(key: RunKey) -> float:
    """A rough guess at a run's cost, so that the longest runs start first and no worker idles
    through a long last run: modules (the start group and the dormant ones) times steps (a
    light run seldom needs more than a few thousand), times the substrate's own cost per
    module-step. Only the order of the runs follows from it, never their results."""
    p = key.params
    modules = 3 * p["R"] * (p["R"] + 1) + 1 + p["q"] * p["width"] * p["height"]
    steps = min(p["steps"], 3000) if p["light"] and p["stop_at_light"] else p["steps"]
    return modules * steps * registry.substrate(key.substrate).cost


def _results(todo: list[RunKey], executor: Executor, media) -> Iterator[tuple[RunKey, tuple]]:
    if executor.scheduler is not None:
        if (problem := executor.problem()) is not None:
            raise ValueError(problem)
        yield from _on_dask(todo, executor.scheduler, media)
    elif executor.processes == 1:
        for key in todo:
            yield key, execute_key(key, media)
    else:
        yield from _on_local_pool(todo, executor.processes, media)


def die_with(pid: int) -> None:
    """Kill this process when the process `pid` ends, however it ends (SIGKILL too): a pool
    worker's, with the batch that started it. (Its parent is the forkserver, which lives as
    long as a worker does, and the worker waits for work from a batch that is gone.) Where
    the kernel offers no pidfd (not Linux), it asks once a second."""
    threading.Thread(target=_kill_when_ended, args=(pid,), daemon=True,
                     name="physswarm-die-with-batch").start()


def _kill_when_ended(pid: int) -> None:
    try:
        select.select([os.pidfd_open(pid)], [], [])  # readable once the process has ended
    except ProcessLookupError:
        pass  # ended already
    except AttributeError:
        while _alive(pid):
            time.sleep(1.0)
    # (run once the interpreter can: a worker inside a long compiled call dies when it returns)
    os.kill(os.getpid(), signal.SIGKILL)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def _on_local_pool(todo, processes: int, media):
    context = multiprocessing.get_context("forkserver")
    pool = ProcessPoolExecutor(max_workers=min(processes, len(todo)), mp_context=context,
                               initializer=die_with, initargs=(os.getpid(),))
    pending = {pool.submit(execute_key, key, media): key for key in todo}
    order = {key: i for i, key in enumerate(todo)}
    try:
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in sorted(finished, key=lambda f: order[pending[f]]):
                yield pending.pop(future), future.result()
    finally:
        if pending:  # stopped: the runs in flight are lost, never half-stored
            workers = list((pool._processes or {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            # killed, not asked to stop: a worker that stops its run at a signal goes on to
            # the run already queued to it, which no cancel reaches, and this process would
            # wait at exit for those runs, whose results nobody stores
            for process in workers:
                process.kill()
        else:
            pool.shutdown()


def _on_dask(todo, address: str, media):
    from dask.distributed import Client, as_completed  # there, if `Executor.problem` said so
    client = Client(address)
    try:
        _same_libraries(client)
        client.run(_without_profiler)
        futures = {client.submit(execute_key, key, media, pure=False): key for key in todo}
        for future in as_completed(list(futures)):
            yield futures[future], future.result()
    finally:
        client.cancel(list(futures))
        client.close()


def _same_libraries(client) -> None:
    """Refuse a cluster whose workers would compute with other library versions than the ones
    this process keys the runs by (a silent mix of results in one store)."""
    mine = library_versions()
    for worker, theirs in sorted(client.run(library_versions).items()):
        differ = sorted(set(mine.items()) ^ set(theirs.items()))
        if differ:
            name = differ[0][0]
            raise StoreError(f"Dask worker {worker} has {name} {theirs.get(name, 'missing')}, "
                             f"this machine {mine.get(name, 'missing')}: runs there would be "
                             f"stored under keys that name this machine's libraries")


def _without_profiler(dask_worker) -> None:
    """Stops a Dask worker's statistical profiler: every 10 ms it walks the running task's stack
    holding the GIL, a cost to a pure-Python run for a profile physswarm never reads."""
    for name in ("profile", "profile-cycle"):
        callback = dask_worker.periodic_callbacks.pop(name, None)
        if callback is not None:
            callback.stop()


class _Progress:
    """One bar over runs with the time left (a line per run when not on a terminal)."""

    def __init__(self, total: int, cached: int, label: str, enabled: bool | None):
        self.total, self.count, self.started = total, 0, time.perf_counter()
        self.tty = sys.stderr.isatty() if enabled is None else enabled
        self.bar = None
        self.quiet = enabled is False
        if self.tty and not self.quiet:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=f"{label} ({cached} already stored)", unit="run",
                            file=sys.stderr, dynamic_ncols=True)

    def update(self, key: RunKey) -> None:
        self.count += 1
        if self.bar is not None:
            self.bar.update(1)
        elif not self.quiet:
            elapsed = time.perf_counter() - self.started
            left = elapsed / self.count * (self.total - self.count)
            controller = registry.controller_label(key.params["controller"])
            print(f"[{self.count}/{self.total}] {key.world} {key.substrate} {controller} seed "
                  f"{key.seed} ({elapsed:.0f} s, about {left:.0f} s left)", file=sys.stderr,
                  flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
