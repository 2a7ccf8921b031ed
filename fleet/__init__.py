"""The fleet: the PettingZoo env (:mod:`fleet.env`), scenarios, experiments, reports and the
``fleet`` command."""
