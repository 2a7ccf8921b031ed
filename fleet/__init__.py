"""The fleet: the PettingZoo env, scenarios, experiments, reports and the command line.

- :mod:`fleet.env`: the env and its compiled rules;
- :mod:`fleet.scenario`: the scenario schema and its loader;
- :mod:`fleet.experiments`: the reproduction, sweeps, training, evaluation, checkpoints;
- :mod:`fleet.reports`: the paper's tables, figures and plots;
- :mod:`fleet.cli`: the ``fleet`` command.
"""
