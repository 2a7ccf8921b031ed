"""SIGINT and SIGTERM as one exception, :class:`Interrupted`, raised in the main thread at
once; one that Python would swallow (raised while a finaliser runs, such as a SimPy process's
generator being collected: "Exception ignored in ...") is delivered again, so the first signal
always stops the command."""

from __future__ import annotations

import _thread
import contextlib
import signal
import sys
import threading
from collections.abc import Iterator
from typing import Any

HANDLED = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """The command was stopped by ``signum``; it exits with ``128 + signum`` (130 for Ctrl-C)."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        # Its args are the signal alone: what re-raises it as ``type(exc)(*exc.args)`` (SimPy
        # does, for an exception inside a process) or unpickles it gets it back as it was.
        self.signum = int(signum)
        super().__init__(self.signum)

    def __str__(self) -> str:
        return self.why

    @property
    def why(self) -> str:
        """``interrupted`` (Ctrl-C), or ``stopped by SIGTERM``."""
        if self.signum == signal.SIGINT:
            return "interrupted"
        return f"stopped by {signal.Signals(self.signum).name}"

    @property
    def status(self) -> int:
        """The exit status: ``128 + signum``."""
        return 128 + self.signum


def why(stop: KeyboardInterrupt) -> str:
    """What stopped the command: ``interrupted`` (Ctrl-C), ``stopped by SIGTERM``."""
    return stop.why if isinstance(stop, Interrupted) else "interrupted"


def exit_status(stop: KeyboardInterrupt) -> int:
    """The exit status for ``stop``: 128 + its signal, 130 for a plain KeyboardInterrupt."""
    return stop.status if isinstance(stop, Interrupted) else 128 + signal.SIGINT


def stopped(command: str, stop: KeyboardInterrupt, left: str | None = None) -> int:
    """A command stopped by a signal: its one line on stderr (``command: why``, then what it
    ``left`` if said), and its exit status."""
    print(f"{command}: {why(stop)}" + (f"; {left}" if left is not None else ""), file=sys.stderr)
    return exit_status(stop)


_AGAIN_AFTER = 0.001
"""Seconds before a swallowed signal is sent again."""


def _raise(signum: int, frame: Any) -> None:
    raise Interrupted(signum)


def _unraisable(hook: Any) -> Any:
    def on_unraisable(unraisable: Any) -> None:
        stop = unraisable.exc_value
        if isinstance(stop, KeyboardInterrupt):
            # Swallowed: signal the main thread again, from a thread, so that it lands after
            # this hook (raised inside the hook, it would be swallowed once more).
            signum = getattr(stop, "signum", signal.SIGINT)
            again = threading.Timer(_AGAIN_AFTER, _thread.interrupt_main, (signum,))
            again.daemon = True
            again.start()
        else:
            hook(unraisable)

    return on_unraisable


@contextlib.contextmanager
def interrupting() -> Iterator[None]:
    """While entered (in the main thread), SIGINT and SIGTERM raise :class:`Interrupted`."""
    if threading.current_thread() is not threading.main_thread():
        yield  # (only the main thread may set handlers; signals reach it anyway)
        return
    before = {signum: signal.signal(signum, _raise) for signum in HANDLED}
    hook = sys.unraisablehook
    sys.unraisablehook = _unraisable(hook)
    try:
        yield
    finally:
        sys.unraisablehook = hook
        for signum, handler in before.items():  # (None: a handler set outside Python)
            signal.signal(signum, handler if handler is not None else signal.SIG_DFL)
