"""Benchmark: the quick validation battery's runs on 1 and 2 local workers and on a Dask
LocalCluster of 2 workers (a fresh store each, no videos, no report); and, optionally, the full
battery with the time per claim.

    python tests/benchmarks/bench_validate.py                 # quick: 1 vs 2 workers vs Dask
    python tests/benchmarks/bench_validate.py --full --workers 2 --store runs/full

Prints wall times and the ratios docs/results/performance.md quotes. Speed is measured here, never in tests.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from physswarm.analysis import claims
from physswarm.batch.executor import Executor, execute
from physswarm.batch.store import Store
from physswarm.analysis.validate import Battery, evaluate


def timed(battery: Battery, executor: Executor, root: Path) -> float:
    store = Store(root)
    started = time.perf_counter()
    execute(battery.keys(), store, executor, progress=False)
    return time.perf_counter() - started


def quick(repeats: int) -> None:
    text, path = claims.read()
    battery = Battery(text, path, ("lattice", "physics"), True, None)
    print(f"quick battery: {len(set(battery.keys()))} runs")
    import dask
    from dask.distributed import LocalCluster

    # as docs/how-to/cluster.md advises for a cluster's workers: their statistical profiler off
    dask.config.set({"distributed.worker.profile.enabled": False})

    results: dict[str, list[float]] = {"1 worker": [], "2 workers": [], "Dask, 2 workers": []}
    with tempfile.TemporaryDirectory() as scratch:
        for r in range(repeats):
            results["1 worker"].append(timed(battery, Executor(workers=1), Path(scratch, f"a{r}")))
            results["2 workers"].append(timed(battery, Executor(workers=2), Path(scratch, f"b{r}")))
            with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                              dashboard_address=None) as cluster:
                results["Dask, 2 workers"].append(
                    timed(battery, Executor(scheduler=cluster.scheduler_address),
                          Path(scratch, f"c{r}")))
    best = {name: min(times) for name, times in results.items()}
    for name, times in results.items():
        print(f"{name:16s} best {best[name]:7.1f} s   all: {', '.join(f'{t:.1f}' for t in times)}")
    print(f"speed-up of 2 local workers over 1: {best['1 worker'] / best['2 workers']:.2f}x")
    print(f"Dask LocalCluster / local pool: {best['Dask, 2 workers'] / best['2 workers']:.3f}")


def full(workers: int, store_root: Path) -> None:
    text, path = claims.read()
    battery = Battery(text, path, ("lattice", "physics"), False, None)
    store = Store(store_root)
    elapsed = timed(battery, Executor(workers=workers), store_root)
    print(f"full battery: {len(set(battery.keys()))} runs, {elapsed:.0f} s on {workers} workers "
          f"(runs already in '{store_root}' are not timed again)")
    for r in evaluate(battery, store):
        verdicts = ", ".join(f"{s}: {e['verdict']['verdict']}" for s, e in r["substrates"].items())
        print(f"{r['id']:24s} {r['seconds']:8.0f} s of runs   {verdicts}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--full", action="store_true", help="time the full battery instead")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--store", type=Path, default=Path("runs/bench-full"))
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    if args.full:
        full(args.workers, args.store)
    else:
        quick(args.repeats)


if __name__ == "__main__":
    main()
