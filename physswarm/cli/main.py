"""The ``physswarm`` command: run worlds, list them.

    physswarm run WORLD [--substrate lattice|physics] [--controller NAME] [--seed N]
                        [--steps N] [--set KEY=VALUE ...] [--out DIR] [--no-stop-at-light]
                        [--check]
                        [--video [PATH]] [--video-every K] [--fps F] [--size WxH]
                        [--codec auto|h264|mp4v] [--snapshots S1,S2,...] [--bonds]
                        [--view X0,Y0,X1,Y1|follow]
    physswarm plot RUN_DIR [RUN_DIR ...] [--out PNG] [--size WxH] [--label TEXT ...]
    physswarm panel PNG_OR_RUN_DIR [...] [--step N] [--cols C] [--label TEXT ...] [--title T]
                        [--out PNG]
    physswarm sweep WORLD --grid KEY=V1,V2,... [--seeds 0-4] [--substrate lattice,physics]
                        [--controller NAME] [--steps N] [--set KEY=VALUE ...] --out FILE.csv
                        [--program PROGRAM.js (with --substrate program)]
    physswarm compare WORLD --controller A --controller B [...] [--substrate lattice,physics]
                        [--seeds 0-9] [--steps N] [--set KEY=VALUE ...] --out DIR
    physswarm regress record [--controller NAME] [--suite quick|full|FILE] [--seeds N]
                        [--substrate lattice,physics] --out BASELINE.json
    physswarm regress check --baseline BASELINE.json [--controller NAME] [--same-seeds]
                        [--substrate lattice,physics]
    physswarm new-controller NAME [--out DIR] [--suite quick|full|FILE] [--substrate lattice]
    physswarm robustness --imperfection KEY[,KEY] [--levels V1,V2,...] [--world W1,W2,...]
                        [--substrate lattice,physics] [--seeds 0-4] [--steps N[,WORLD=N]]
                        [--controller NAME] [--fixed-length] [--set KEY=VALUE ...] --out DIR
    physswarm robustness-compare DIR --controller A --controller B [--out FILE.csv]
    physswarm worlds [--keys [--controller NAME]]
    physswarm program PROGRAM.js WORLD [--seeds 1-5] [--grid KEY=V1,...] [--set KEY=VALUE ...]
                        --out FILE.csv
    physswarm twin [PROGRAM.js] [--ablation] [--rows FILE] [--seeds 0-9] --out DIR
    physswarm store prune [--store DIR] [--dry-run]
    physswarm docs reference|picture|gallery|battery|twin|robustness ...

Bad input exits with status 2 and one line naming the offending key or value, before anything
is written; so does a file that cannot be read or written, naming its path. A run stopped by a
violated invariant (--check) exits with status 3, a regress check that finds a regression
(or, with --same-seeds, a difference) with status 1, one stopped by SIGINT, SIGTERM or SIGHUP
with 128 + the signal's number; both write what they did.
"""

from __future__ import annotations

import argparse
import errno
import os
import signal
import sys

from physswarm.cli import (compare, docs, media, new_controller, program, regress, robustness,
                           run, store, sweep, validate, worlds)
from physswarm.cli.common import BAD_INPUT, SIGNALLED, Parser, UsageError, os_error_text
from physswarm.core.interrupt import exit_status, signal_of, stop_on_signals

#: The subcommand modules, in the order the help lists them; each adds its parser(s), whose
#: defaults name the function that carries the subcommand out (``handler``).
SUBCOMMANDS = (run, media, sweep, compare, robustness, validate, regress, new_controller, program,
               worlds, store, docs)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="physswarm", description=__doc__.split("\n\n")[0])
    subparsers = parser.add_subparsers(dest="command", required=True)
    for subcommand in SUBCOMMANDS:
        subcommand.add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    from physswarm.analysis.claims import ClaimError
    from physswarm.core.contract import ControllerError
    from physswarm.core.registry import SubstrateError
    from physswarm.batch.executor import BatchInterrupted
    from physswarm.analysis.regress import BaselineError
    from physswarm.batch.store import StoreError
    from physswarm.analysis.suite import SuiteError
    from physswarm.scenario.world import WorldError
    from physswarm.substrates.program.harness import ProgramError

    with stop_on_signals():
        try:
            args = build_parser().parse_args(argv)
            status = args.handler(args)
            sys.stdout.flush()  # here, not at exit, so that a closed pipe is reported
            return status
        except (WorldError, UsageError, StoreError, ClaimError, SuiteError,
                BaselineError, ControllerError, SubstrateError, ProgramError) as exc:
            print(f"physswarm: error: {exc}", file=sys.stderr)
            return BAD_INPUT
        except BatchInterrupted as exc:
            print(f"physswarm: {exc}; run the same command again to finish", file=sys.stderr)
            return SIGNALLED + exc.signum
        except OSError as exc:
            if exc.errno == errno.EPIPE:  # nothing more can go there, not even at exit
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            print(f"physswarm: error: {os_error_text(exc)}", file=sys.stderr)
            return BAD_INPUT
        except KeyboardInterrupt as exc:
            print(f"physswarm: stopped by {signal.Signals(signal_of(exc)).name}",
                  file=sys.stderr)
            return exit_status(exc)


if __name__ == "__main__":
    sys.exit(main())
