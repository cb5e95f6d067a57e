"""The published program as a registered substrate: runs on Node.js, through the executor only.

Its runs are keyed by the program's text (a file the user gives) and the harness, not by the
model's code; it has no keys of its own and gives no snapshots to film.
"""

from __future__ import annotations

from physswarm.core.registry import Backend


def execute(key):
    """One run of the program (`physswarm.substrates.program.harness.execute`)."""
    from physswarm.substrates.program import harness

    return harness.execute(key)


def check_plan(program, plans) -> None:
    """Refuse a batch the program cannot run (`harness.check_runnable`)."""
    from physswarm.substrates.program import harness

    harness.check_runnable(program, plans)


BACKEND = Backend(name="program", execute=execute, takes_file=True, check_plan=check_plan,
                  data_files=("driver.js",))
