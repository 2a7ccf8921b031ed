"""Scenario files: the typed schema (:mod:`.model` and its parts) and the loader that turns
YAML into checked :class:`Scenario` objects, with one-line problems naming the file, line
and field."""

from fleet.scenario.model import Scenario, ScenarioSuite

__all__ = ["Scenario", "ScenarioSuite"]
