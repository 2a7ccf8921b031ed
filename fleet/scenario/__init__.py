"""Scenario files: the typed schema (:mod:`.model` and its parts) and the loader that turns
YAML into checked :class:`Scenario` objects."""

from fleet.scenario.model import Scenario, ScenarioSuite

__all__ = ["Scenario", "ScenarioSuite"]
