"""Cost of the invariant check (`physswarm run --check`) as a share of a control step.

    python tests/benchmarks/bench_check.py [--steps N] [--worlds light growth wall_gap3]

For each world and substrate: the median time of a control step (`step` plus its snapshot and
metrics row, what a run does every step) and of the check after it, timed on the same steps.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from physswarm.core import registry
from physswarm.core import metrics
from physswarm.scenario import world as worlds
from physswarm.runner.run import SUBSTRATES, make_substrate


def measure(world_name: str, substrate: str, steps: int, seed: int = 1) -> tuple[float, float, int]:
    """(median ms per control step, median ms per check, modules)."""
    world = worlds.load(world_name)
    rng = np.random.default_rng(seed)
    sub = make_substrate(substrate, world, rng)
    checker = registry.substrate(sub.name).checker(sub)
    checker.check(0)  # compiles what the check compiles
    step_times, check_times = [], []
    for step in range(1, steps + 1):
        started = time.perf_counter()
        sub.step(rng)
        metrics.row(sub.snapshot(step), sub.scene)
        between = time.perf_counter()
        checker.check(step)
        step_times.append(between - started)
        check_times.append(time.perf_counter() - between)
    return 1e3 * float(np.median(step_times)), 1e3 * float(np.median(check_times)), sub.n_modules


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--worlds", nargs="+", default=["light", "growth", "wall_gap3"])
    args = parser.parse_args()
    print(f"{'world':10s} {'substrate':9s} {'modules':>7s} {'step ms':>8s} {'check ms':>8s} "
          f"{'share':>6s}")
    for name in args.worlds:
        for substrate in SUBSTRATES:
            step, check, n = measure(name, substrate, args.steps)
            print(f"{name:10s} {substrate:9s} {n:7d} {step:8.2f} {check:8.3f} "
                  f"{100 * check / step:5.1f}%", flush=True)


if __name__ == "__main__":
    main()
