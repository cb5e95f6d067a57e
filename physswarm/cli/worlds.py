"""``physswarm worlds``: the bundled worlds, or every world key."""

from __future__ import annotations

from physswarm.core import registry
from physswarm.core.bundled import bundled
from physswarm.scenario import world as worlds


def add_parser(subparsers) -> None:
    p_worlds = subparsers.add_parser("worlds", help="list the bundled worlds")
    p_worlds.add_argument("--keys", action="store_true", help="list every world key instead")
    p_worlds.add_argument("--controller", metavar="NAME", default=registry.DEFAULT_CONTROLLER,
                          help="with --keys: the controller whose keys to list")
    p_worlds.set_defaults(handler=cmd_worlds)


def cmd_worlds(args) -> int:
    if args.keys:
        for key, spec in worlds.schema(args.controller).items():
            print(f"{key:20s} default {spec.default!r:12s} {spec.allowed}: {spec.help}")
        return 0
    for name, path in sorted(bundled("worlds").items()):
        print(f"{name:12s} {worlds.describe(path)}")
    return 0
