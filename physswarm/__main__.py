"""The ``physswarm`` command's entry point (also ``python -m physswarm``).

The stop signals are handled from its first line, before numpy, Pymunk and numba load (a
second or more), so that a Ctrl-C while they do is one line, not a traceback.
"""

import signal
import sys

from physswarm.core.interrupt import exit_status, signal_of, stop_on_signals


def main() -> int:
    with stop_on_signals():
        try:
            from physswarm.cli.main import main as command
        except KeyboardInterrupt as exc:
            print(f"physswarm: stopped by {signal.Signals(signal_of(exc)).name}",
                  file=sys.stderr)
            return exit_status(exc)
        return command()


if __name__ == "__main__":
    sys.exit(main())
