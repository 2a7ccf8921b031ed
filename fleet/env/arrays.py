"""A scenario's fleet as the core's arrays: every robot's record, its fleet record, the world
(robots with the same planner or fuzzy settings share a row of it), the route cache, and the
stations as the step's choice of station reads them."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import networkx as nx
import numpy as np

from arp_agent.config import AgentConfig
from arp_agent.core.robots import ROBOT, configure
from arp_agent.core.routes import Cache, new_cache
from arp_agent.core.world_arrays import World, world_arrays
from arp_agent.world import Cell
from fleet.env.kernel.step import FLEET, STATION
from fleet.scenario import Scenario


@dataclass
class FleetArrays:
    """What a fleet env's step runs on (the env's own attributes of the same names)."""

    robots: np.ndarray
    """Every robot's :data:`~arp_agent.core.robots.ROBOT` record, by its number."""
    fleet: np.ndarray
    """Every robot's :data:`~fleet.env.kernel.step.FLEET` record, by its number."""
    known: np.ndarray
    """Each robot's known obstacles, one row a robot, one column a cell."""
    world: World
    cache: Cache
    stations: tuple[np.ndarray, np.ndarray]
    """The stations' :data:`~fleet.env.kernel.step.STATION` records, and each one's route
    length from every cell (``inf`` where it cannot be reached)."""
    home_stations: np.ndarray
    """The station each robot charges at as an episode begins: the nearest to its start."""


def fleet_arrays(scenario: Scenario, agents: Sequence[AgentConfig]) -> FleetArrays:
    """The arrays of ``scenario``'s fleet, robot ``i`` with the agent config ``agents[i]``."""
    size, n = scenario.grid.size, len(scenario.robots)
    cells = [s.position for s in scenario.stations]
    distances = station_distances(scenario.free_graph(), cells)
    robots, fleet = np.zeros(n, ROBOT), np.zeros(n, FLEET)
    home = np.zeros(n, np.int64)
    planners: dict[str, AgentConfig] = {}  # (the first config of each setting, by its JSON)
    rule_bases: dict[str, AgentConfig] = {}
    for i, (spec, agent) in enumerate(zip(scenario.robots, agents, strict=True)):
        k = home[i] = nearest_station(distances, spec.start)
        task = (spec.start, spec.destination, cells[k])
        configure(robots[i], agent, tuple(x * size + y for x, y in task))  # type: ignore[arg-type]
        robots[i]["planner"] = _row(
            planners, f"{agent.apf.model_dump_json()}/{agent.planner}", agent
        )
        robots[i]["rules"] = _row(rule_bases, agent.fuzzy.model_dump_json(), agent)
    shared = frozenset(cells) | {r.destination for r in scenario.robots}
    world = world_arrays(
        size,
        scenario.obstacle_cells(),
        [(a.apf, a.planner) for a in planners.values()],
        [a.fuzzy for a in rule_bases.values()],
        shared,
    )
    rows = np.zeros(len(cells), STATION)
    rows["cell"] = [x * size + y for x, y in cells]
    by_cell = np.full((len(cells), size * size), np.inf)
    for k, found in enumerate(distances):
        by_cell[k, [x * size + y for x, y in found]] = list(found.values())
    known = np.zeros((n, size * size), np.bool_)
    return FleetArrays(robots, fleet, known, world, new_cache(size * size), (rows, by_cell), home)


def _row(rows: dict[str, AgentConfig], key: str, agent: AgentConfig) -> int:
    """The row of ``key`` among ``rows``, added if new."""
    if key not in rows:
        rows[key] = agent
    return list(rows).index(key)


def station_distances(graph: nx.Graph, stations: list[Cell]) -> list[dict[Cell, int]]:
    """Route length from each station to every cell (one search per station, not per robot)."""
    return [nx.single_source_shortest_path_length(graph, cell) for cell in stations]


def nearest_station(distances: list[dict[Cell, int]], start: Cell) -> int:
    """The station with the shortest route from ``start`` (the first of equals)."""
    return min(range(len(distances)), key=lambda k: distances[k].get(start, math.inf))
