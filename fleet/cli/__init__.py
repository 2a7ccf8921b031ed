"""The ``fleet`` command line: ``reproduce``, ``validate``, ``sweep``, ``run``, ``train``, ``eval``."""

from fleet.cli.commands import main

__all__ = ["main"]
