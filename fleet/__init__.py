"""The fleet: scenarios, the command line, experiments (and, later, the PettingZoo env)."""
