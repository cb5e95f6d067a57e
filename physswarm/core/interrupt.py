"""Stopping a run on SIGINT, SIGTERM and SIGHUP alike.

Ctrl-C (SIGINT), `timeout`, a batch scheduler's time limit or `docker stop` (SIGTERM) and a
closed terminal (SIGHUP) all mean "stop now and keep what you made". Within `stop_on_signals`
each raises `Interrupted` (a KeyboardInterrupt, so code that handles Ctrl-C handles all three);
a run notes them instead (`stop_signals_noted`) and stops after the control step under way,
unless a second one comes while the step is still under way (a controller stuck in a loop):
that one raises at once, if Python code is running. (Inside compiled code, a numba kernel or a
C library, Python runs no handler until the call returns: a hang there stops only at SIGKILL.)
The command then exits with status 128 + the signal's number, as a shell reports a process
killed by it. A signal that is ignored when the block starts (a background job's SIGINT,
``nohup``'s SIGHUP) stays ignored.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Interrupted(KeyboardInterrupt):
    """A stop signal arrived."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def signal_of(exc: KeyboardInterrupt) -> int:
    """The signal behind a KeyboardInterrupt: its own, or SIGINT (Python's Ctrl-C)."""
    return getattr(exc, "signum", signal.SIGINT)


def signal_number(name: str) -> int:
    """The number of the signal named `name` ("SIGTERM")."""
    return int(signal.Signals[name])


def exit_status(exc: KeyboardInterrupt) -> int:
    """128 + the signal's number: what a shell shows for a process the signal stopped."""
    return 128 + signal_of(exc)


def _raise_interrupted(signum, frame):
    raise Interrupted(signum)


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextmanager
def stop_on_signals():
    """Within the block, SIGINT, SIGTERM and SIGHUP raise `Interrupted` (unless ignored)."""
    if not _in_main_thread():  # handlers can be set only there; every command runs there
        yield
        return
    previous = {}
    try:
        for signum in STOP_SIGNALS:
            if signal.getsignal(signum) != signal.SIG_IGN:
                previous[signum] = signal.signal(signum, _raise_interrupted)
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


class Noted:
    """The first stop signal that came while it was being noted (None: none)."""

    signum: int | None = None
    cuttable: bool = False  # within `cut_short`

    @contextmanager
    def cut_short(self):
        """Within the block a stop signal after the first raises `Interrupted` at once: for
        work that may be abandoned half done (a control step, whose state nobody reads after
        a stop), so that a second Ctrl-C ends a step that does not end by itself."""
        self.cuttable = True
        try:
            yield
        finally:
            self.cuttable = False


@contextmanager
def stop_signals_noted():
    """Within the block a stop signal does not raise: the first one is noted in the yielded
    `Noted`, for the code to act on where it is safe to stop; a later one raises only within
    its `cut_short`. (Raised from a handler that Python runs inside compiled code, numba's or
    Pymunk's, it would come out as a SystemError, with the compiled call half done.) Ignored
    signals stay ignored."""
    noted = Noted()
    if not _in_main_thread():
        yield noted
        return

    def note(signum, frame):
        if noted.signum is None:
            noted.signum = signum
        elif noted.cuttable:
            noted.cuttable = False  # one raise: the code that handles it is not cut again
            raise Interrupted(signum)

    previous = {}
    try:
        for signum in STOP_SIGNALS:
            if signal.getsignal(signum) != signal.SIG_IGN:
                previous[signum] = signal.signal(signum, note)
        yield noted
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


@contextmanager
def signals_deferred():
    """Hold the stop signals back until the block is done, then act on the first one caught
    as its handler would have. For work that must not be cut in two: a video frame half-sent
    to ffmpeg would shift every later byte, an output file half-written would be lost. (A
    blocked signal mask is not enough: a signal that arrived just before it is already
    pending in Python, which runs its handler inside the block.)"""
    if not _in_main_thread():
        yield
        return
    caught = []
    previous = {}
    try:
        for signum in STOP_SIGNALS:
            previous[signum] = signal.signal(
                signum, lambda signum, frame: caught.append((signum, frame)))
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if caught:
            signum, frame = caught[0]
            handler = previous[signum]
            if callable(handler):
                handler(signum, frame)  # e.g. Python's own: KeyboardInterrupt
            elif handler == signal.SIG_DFL:
                signal.raise_signal(signum)
