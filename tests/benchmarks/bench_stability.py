"""How close the stability limits (`physswarm.substrates.physics.stability`) are to where runs start to fail.

    python tests/benchmarks/bench_stability.py [--seeds 1 2 3] [--steps 30]

1. Bonds: the bond stiffness at which a small cluster (R = 3, 37 modules) first breaks an
   invariant within `--steps` control steps, found by bisection, against the limit, for
   bond damping 0 (which the limit leaves out) and 10 (the default), at two substep lengths.
2. Settling: steps whose end overlap exceeds the tolerance in the standard light case,
   with the settling substeps the limit gives and with none.
"""

from __future__ import annotations

import argparse

import numpy as np

from physswarm.core import invariants
from physswarm.substrates.physics import stability
from physswarm.scenario import world as worlds
from physswarm.substrates.physics.neighbours import Grid
from physswarm.runner.run import make_substrate, run


def holds(world: worlds.World, seeds, steps: int) -> bool:
    for seed in seeds:
        try:
            result = run(world, "physics", seed=seed, steps=steps, progress=False, check=True)
        except MemoryError:
            return False
        if result.summary["violation"]:
            return False
    return True


def bond_threshold(params: dict, seeds, steps: int) -> tuple[float, float]:
    """(largest stiffness that held, smallest that failed), within 2%."""
    lo, hi = 10.0, 1e5
    while hi / lo > 1.02:
        mid = (lo * hi) ** 0.5
        world = worlds.World("bonds", {**params, "bond_stiffness": mid, "break_force": 1e5})
        lo, hi = (mid, hi) if holds(world, seeds, steps) else (lo, mid)
    return lo, hi


def end_overlaps(settle: int | None, seeds, steps: int) -> tuple[int, int, float]:
    """(steps over the tolerance, steps run, deepest end-of-step overlap) in the light case."""
    over, total, deepest = 0, 0, 0.0
    for seed in seeds:
        rng = np.random.default_rng(seed)
        sub = make_substrate("physics", worlds.load("light", ["stop_at_light=false"]), rng)
        if settle is not None:
            sub.settle = settle
        for _ in range(steps):
            sub.step(rng)
            _, squared = Grid.build(sub.positions, 1.0).pairs_within(1.0)
            depth = 1 - np.sqrt(squared.min()) if squared.size else 0.0
            over += depth > invariants.TOLERANCE
            deepest = max(deepest, depth)
            total += 1
    return over, total, deepest


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--light-steps", type=int, default=1000)
    args = parser.parse_args()
    print("bond stiffness: limit, measured edge (held / failed), edge / limit")
    for dt in (0.04, 0.02):
        for damping in (0.0, 10.0):
            sets = ["R=3", f"dt={dt}", f"substeps={int(round(2.4 / dt))}",
                    f"move_timeout={int(round(0.88 / dt))}"]
            params = {**worlds.load("aggregate", sets).params, "bond_damping": damping}
            limit = stability.max_bond_stiffness(params)
            held, failed = bond_threshold(params, args.seeds, args.steps)
            print(f"  dt {dt}, bond_damping {damping:g}: limit {limit:.0f}, held {held:.0f}, "
                  f"failed {failed:.0f}, {held / limit:.2f}", flush=True)
    settle = stability.settle_substeps(worlds.load("light").params)
    print(f"end-of-step overlap in the light case, seeds {args.seeds}, {args.light_steps} steps")
    for label, substeps in ((f"settling {settle} substeps", None), ("no settling", 0)):
        over, total, deepest = end_overlaps(substeps, args.seeds, args.light_steps)
        print(f"  {label}: {over} of {total} steps over {invariants.TOLERANCE:g}, deepest "
              f"{deepest:.3f}", flush=True)


if __name__ == "__main__":
    main()
