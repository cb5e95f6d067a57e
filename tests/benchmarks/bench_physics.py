"""Benchmark of the physics substrate: milliseconds per control step, split by concern.

For clusters of N modules (hex disks, no light, r = 3 so that modules keep moving) it prints the
time per control step, the part of it in Pymunk's own stepping and the overhead on top of it
(everything else, as a share of Pymunk's stepping), with the overhead split into view building
(contacts, faces, slots, light), the controller, joint bookkeeping (latching, releasing,
breaking) and the rest (thrust control and batched state transfer); then bare Pymunk stepping
of the same bodies, joints and substeps with no control, interleaved with the control steps.
The split comes from a second, identical run (same seed: the same trajectory) whose timers cost
time of their own; the totals come from a run that times Pymunk's stepping only. Then the
standard light case: wall time to the light and control steps per second. Not a test: a script.

    python tests/benchmarks/bench_physics.py [--sizes 100 1000 3000 10000] [--light-seeds 1 2]
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

import numpy as np

from physswarm.scenario import world as worlds
from physswarm.core.metrics import compact_cells
from physswarm.controllers.turing import TuringController
from physswarm.substrates.physics import substrate as physics
from physswarm.runner.run import run

CLOCK = defaultdict(float)


def _timed(owner, name, bucket):
    """Wrap owner.name so that its time is added to CLOCK[bucket]."""
    inner = getattr(owner, name)

    def wrapper(*args, **kwargs):
        t = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            CLOCK[bucket] += time.perf_counter() - t

    setattr(owner, name, wrapper)


def instrument(sub, detailed: bool) -> None:
    _timed(sub.space, "step", "pymunk")
    if not detailed:
        return
    _timed(sub, "_sense", "view")
    _timed(physics, "sense_light", "view")  # the light is sensed through the substrate's import
    for name in ("potentials", "moves", "dormant_steps", "revives", "goes_dormant"):
        _timed(sub.controller, name, "controller")
    for name in ("add", "release", "break_overloaded"):
        _timed(sub.bonds, name, "joints")


def hex_disk(n: int, centre: np.ndarray) -> np.ndarray:
    """Centres of the n lattice cells nearest a cell centre."""
    return compact_cells(n) + centre


def cluster(n: int, steps: int, detailed: bool) -> dict:
    """Seconds per control step by bucket, `bare` stepping and moves started, for N = n."""
    world = worlds.load("aggregate", ["width=300", "height=300", "r=3"])
    positions = hex_disk(n, np.array([150.0, 130.0 - 130.0 % (np.sqrt(3) / 2)]))
    rng = np.random.default_rng(0)
    sub = physics.PhysicsSubstrate(world, TuringController(world.params),
                                   rng, layout=(positions, np.ones(n, bool)))
    bare_step = sub.space.step  # Pymunk's own, before instrumenting
    sense_light = physics.sense_light
    instrument(sub, detailed)
    try:
        sub.step(rng)  # warm-up (first-call costs, lookup tables)
        CLOCK.clear()
        total = bare = 0.0
        moves = 0
        for _ in range(steps):
            t = time.perf_counter()
            sub.step(rng)
            total += time.perf_counter() - t
            moves += sub.moved
            # bare stepping of the same space for as many substeps with no control, between
            # the control steps so that both see the same machine load
            t = time.perf_counter()
            for _ in range(sub.params.substeps):
                bare_step(sub.params.dt)
            bare += time.perf_counter() - t
    finally:
        physics.sense_light = sense_light
    return dict(total=total / steps, bare=bare / steps, moves=moves / steps,
                **{k: v / steps for k, v in CLOCK.items()})


def light_case(seeds) -> None:
    world = worlds.load("light")
    for seed in seeds:
        result = run(world, "physics", seed=seed, progress=False)
        s = result.summary
        print(f"light seed {seed}: light at {s['steps_to_light']} steps "
              f"in {result.wall_time:.1f} s, "
              f"{s['steps_run'] / result.wall_time:.0f} control steps/s, "
              f"{s['moves_per_step']:.1f} moves started per step, groups {s['groups_final']}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="*", default=[100, 1000, 3000, 10000])
    parser.add_argument("--light-seeds", type=int, nargs="*", default=[1])
    args = parser.parse_args()
    steps_for = {100: 100, 1000: 20, 3000: 8, 10000: 3}
    print(f"{'N':>6} {'total':>8} {'pymunk':>8} {'overhead':>9} {'view':>7} {'ctrl':>7} "
          f"{'joints':>7} {'other':>7} {'bare':>8} {'total/bare':>10} {'moves':>6}"
          "  (ms per control step)")
    for n in args.sizes:
        steps = steps_for.get(n, max(2, 20000 // n))
        plain, split = cluster(n, steps, detailed=False), cluster(n, steps, detailed=True)
        overhead = plain["total"] - plain["pymunk"]
        parts = [split[k] for k in ("view", "controller", "joints")]
        other = split["total"] - split["pymunk"] - sum(parts)
        print(f"{n:6d} {1e3 * plain['total']:8.2f} {1e3 * plain['pymunk']:8.2f} "
              f"{100 * overhead / plain['pymunk']:8.0f}% "
              + " ".join(f"{1e3 * v:7.2f}" for v in parts + [other])
              + f" {1e3 * plain['bare']:8.2f} {plain['total'] / plain['bare']:10.2f}"
              f" {plain['moves']:6.1f}", flush=True)
    light_case(args.light_seeds)


if __name__ == "__main__":
    main()
