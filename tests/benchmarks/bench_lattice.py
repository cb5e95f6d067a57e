"""Lattice speed: milliseconds per time step, standard light case and dense growth.

    python tests/benchmarks/bench_lattice.py [--steps N] [--repeats K]

Times `LatticeSubstrate.step` alone (the model), then the same with the per-step metrics the
runner records, and prints the figures beside the targets: 1.1 ms per step on the standard case
(the published program takes 11.7 ms per step on Node.js 20), 10 ms per step
on dense growth (q = 0.3, about 3000 modules), and 1.5 ms per step on the standard case with
every behaviour of the published program on (compat = "program"). Best of K repeats, after a
warm-up.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from physswarm.core import metrics
from physswarm.scenario import world as worlds
from physswarm.runner.run import make_substrate

CASES = [
    ("standard light case (89 modules)", "light", [], 1.1),
    ("dense growth (q = 0.3)", "growth", ["q=0.3"], 10.0),
    ("standard, program preset", "light", ["compat=program"], 1.5),
]
#: The published program's time per step on Node.js 20, measured over the 170 program runs of
#: the twin comparison (docs/how-to/program.md).
PUBLISHED_MS = 11.7


def time_steps(world_name, overrides, steps, repeats, with_metrics, seed=1):
    best = float("inf")
    for rep in range(repeats):
        world = worlds.load(world_name, overrides)
        rng = np.random.default_rng(seed + rep)
        sub = make_substrate("lattice", world, rng)
        for _ in range(20):  # warm-up (numba compile, caches)
            sub.step(rng)
        start = time.perf_counter()
        for i in range(steps):
            sub.step(rng)
            if with_metrics:
                metrics.row(sub.snapshot(i), sub.scene)
        best = min(best, (time.perf_counter() - start) / steps * 1e3)
    return best, sub.n_modules


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(f"{'case':34s} {'modules':>7s} {'ms/step':>8s} {'+metrics':>9s} {'target':>7s}  vs program")
    for label, name, overrides, target in CASES:
        model, n = time_steps(name, overrides, args.steps, args.repeats, False)
        full, _ = time_steps(name, overrides, args.steps, args.repeats, True)
        verdict = "met" if model <= target else "MISSED"
        print(f"{label:34s} {n:7d} {model:8.3f} {full:9.3f} {target:7.1f}  "
              f"{PUBLISHED_MS / model:5.1f}x faster ({verdict})")


if __name__ == "__main__":
    main()
