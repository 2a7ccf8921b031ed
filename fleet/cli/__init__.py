"""The ``fleet`` command: ``reproduce``, ``validate``, ``sweep``, ``run``, ``train``, ``eval``."""

from __future__ import annotations

from collections.abc import Sequence

from fleet.cli import signals


def main(argv: Sequence[str] | None = None) -> int:
    """The ``fleet`` command (:func:`fleet.cli.commands.main`), a signal during its imports
    included: one line and ``128 + signal``, not a traceback."""
    with signals.interrupting():
        try:
            from fleet.cli.commands import main as command

            return command(argv)
        except KeyboardInterrupt as stop:
            return signals.stopped("fleet", stop)


__all__ = ["main"]
