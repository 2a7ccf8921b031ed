"""Scenario files: the typed schema (:mod:`.model` and its parts) and the YAML loader."""

from fleet.scenario.model import Scenario, ScenarioSuite

__all__ = ["Scenario", "ScenarioSuite"]
