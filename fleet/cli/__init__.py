"""The ``fleet`` command: ``reproduce``, ``validate``, ``sweep``, ``run``, ``train``, ``eval``."""

from fleet.cli.commands import main

__all__ = ["main"]
