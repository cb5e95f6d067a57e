"""``physswarm store prune``: remove the stored runs no key of today's code reaches."""

from __future__ import annotations

from pathlib import Path

from physswarm.cli.common import UsageError


def add_parser(subparsers) -> None:
    from physswarm.batch.store import DEFAULT_STORE

    p_store = subparsers.add_parser("store", help="look after a run store")
    actions = p_store.add_subparsers(dest="action", required=True)
    p_prune = actions.add_parser(
        "prune", help="remove the runs no key of today's code reaches (a change to the code "
                      "a run executes, or to a library's version, leaves its old runs behind)")
    p_prune.add_argument("--store", type=Path, default=DEFAULT_STORE,
                         help=f"the run store (default {DEFAULT_STORE})")
    p_prune.add_argument("--dry-run", action="store_true", help="only say what would go")
    p_prune.set_defaults(handler=cmd_prune)


def cmd_prune(args) -> int:
    from physswarm.batch.store import Store, prune

    if not (args.store / "runs").is_dir():
        raise UsageError(f"'{args.store}' is not a run store (no runs/ folder)")
    found = prune(Store(args.store), dry_run=args.dry_run)
    verb = "would remove" if args.dry_run else "removed"
    print(f"{verb} {found.removed} runs ({found.freed / 1e6:.1f} MB) from '{args.store}'"
          + (f"; kept {found.unchecked} whose key cannot be made here (a plug-in controller "
             f"or a program file not found)" if found.unchecked else ""))
    return 0
