"""A pytest helper for controller authors: fail a test when a controller regressed.

    from physswarm.testing import assert_no_regression

    def test_my_controller_did_not_get_worse():
        assert_no_regression("tests/baselines/mine-quick.json", controller=MyController)

The baseline comes from ``physswarm regress record --controller mypackage.mine:MyController
--out tests/baselines/mine-quick.json``; the check runs the baseline's suite on its check
seeds (see `physswarm.analysis.regress`) and the assertion lists every regressed row.
"""

from __future__ import annotations

from pathlib import Path

from physswarm.analysis import regress
from physswarm.batch.executor import Executor
from physswarm.batch.store import Store


def controller_name(controller) -> str | None:
    """A controller given as a name (``turing``, ``module:Class``) or as a class."""
    if controller is None or isinstance(controller, str):
        return controller
    return f"{controller.__module__}:{controller.__qualname__}"


def assert_no_regression(baseline: str | Path, controller=None, same_seeds: bool = False,
                         substrates=None, scenarios=None, store: str | Path | None = None,
                         workers: int | None = None) -> regress.Check:
    """Check `controller` (a name or a class importable by its module's name; default the
    baseline's) against `baseline` and raise AssertionError listing what regressed (with
    `same_seeds`: the first run that differs). Runs go into the run store `store` (default
    ``runs/store``: what is stored is never run again). Returns the `regress.Check`."""
    recorded = regress.read_baseline(baseline)
    result = regress.check(recorded, controller=controller_name(controller),
                           same_seeds=same_seeds, substrates=substrates, scenarios=scenarios,
                           store=Store(store) if store is not None else None,
                           executor=Executor(workers=workers), progress=False)
    if result.passed:
        return result
    if same_seeds:
        problem = result.report()
    else:
        problem = (f"{len(result.regressed)} of {len(result.rows)} comparisons "
                   f"{result.words[regress.REGRESSED]}:\n"
                   + regress.table(result.regressed, result.words))
    if result.between_controllers:  # recording this baseline again would overwrite the other's
        advice = (f"{result.comparison_note()}.\nThis baseline is controller "
                  f"'{recorded['controller']}''s; do not record it again for "
                  f"'{result.controller}'. To check '{result.controller}' against its own "
                  f"behaviour, record a baseline of its own once:\n"
                  f"    {regress.own_baseline_command(recorded, result.controller)}")
    else:
        advice = (f"If the change is intended, record the baseline again:\n"
                  f"    {recorded['record_command']}")
    raise AssertionError(
        f"controller '{result.controller}' against the baseline '{baseline}' (recorded "
        f"{recorded['recorded']} with controller '{recorded['controller']}'):\n{problem}\n"
        f"{advice}")
