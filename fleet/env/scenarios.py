"""The scenario side of the env: a scenario from whatever a caller passes, and the stations
robots charge at by route."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import networkx as nx

from arp_agent.world import Cell
from fleet.scenario.model import Scenario


def load_scenario(scenario: Scenario | str | Path | dict[str, Any] | None) -> Scenario:
    """A scenario from an object, a mapping, a YAML file with one scenario, or the demo."""
    if isinstance(scenario, Scenario):
        return scenario
    if scenario is None:
        from fleet.scenario.demo import DEMO

        return Scenario.model_validate(DEMO)
    if isinstance(scenario, dict):
        return Scenario.model_validate(scenario)
    from fleet.scenario.loader import load_scenarios

    scenarios = load_scenarios(scenario)
    if len(scenarios) != 1:
        raise ValueError(f"{scenario}: holds {len(scenarios)} scenarios; pick one and pass it.")
    return scenarios[0]


def station_distances(graph: nx.Graph, stations: list[Cell]) -> list[dict[Cell, int]]:
    """Route length from each station to every cell (one search per station, not per robot)."""
    return [nx.single_source_shortest_path_length(graph, cell) for cell in stations]


def nearest_station(distances: list[dict[Cell, int]], start: Cell) -> int:
    """The station with the shortest route from ``start`` (the first of equals)."""
    return min(range(len(distances)), key=lambda k: distances[k].get(start, math.inf))
