"""The fleet: the PettingZoo env (:mod:`fleet.env`), scenarios, experiments, reports and the
``fleet`` command."""

from importlib import metadata

try:
    __version__ = metadata.version("arp-fleet")
except metadata.PackageNotFoundError:  # (a checkout on the path, not installed)
    __version__ = "0.0.0+unknown"
