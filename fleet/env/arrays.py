"""A scenario's fleet as the core's arrays: every robot's record, its fleet record, the world
(robots with the same planner or fuzzy settings share a row of it), the route cache, and the
stations as the step's choice of station reads them."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from arp_agent.config import AgentConfig
from arp_agent.core.robots import ROBOT, charge_robots, configure
from arp_agent.core.routes import Cache, new_cache
from arp_agent.core.world_arrays import World, world_arrays
from fleet.env.kernel.step import FLEET, STATION
from fleet.scenario import Scenario
from fleet.scenario.tasks import stream_cells
from fleet.scheduling.routes import Routes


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
    routes: Routes
    """Route lengths on the true map (the stations' among them)."""


def fleet_arrays(scenario: Scenario, agents: Sequence[AgentConfig]) -> FleetArrays:
    """The arrays of ``scenario``'s fleet, robot ``i`` with the agent config ``agents[i]``."""
    size, n = scenario.grid.size, len(scenario.robots)
    cells = [s.position for s in scenario.stations]
    routes = Routes(size, scenario.obstacle_cells(), cells)
    robots, fleet = np.zeros(n, ROBOT), np.zeros(n, FLEET)
    home = np.zeros(n, np.int64)
    planners: dict[str, AgentConfig] = {}  # (the first config of each setting, by its JSON)
    rule_bases: dict[str, AgentConfig] = {}
    for i, (spec, agent) in enumerate(zip(scenario.robots, agents, strict=True)):
        k = home[i] = routes.nearest_station(spec.start)[0]
        task = (spec.start, spec.destination or spec.start, cells[k])  # (none: waits)
        configure(robots[i], agent, tuple(x * size + y for x, y in task))  # type: ignore[arg-type]
        robots[i]["planner"] = _row(
            planners, f"{agent.apf.model_dump_json()}/{agent.planner}", agent
        )
        robots[i]["rules"] = _row(rule_bases, agent.fuzzy.model_dump_json(), agent)
    shared = {*cells, *(r.destination for r in scenario.robots if r.destination is not None)}
    shared.update(scenario.grid.open_cells())
    if scenario.tasks is not None:  # (idle robots stand at their starts and where tasks end)
        shared.update(cell for _, cell in stream_cells(scenario.tasks))
        shared.update(r.start for r in scenario.robots)
    world = world_arrays(
        size,
        scenario.obstacle_cells(),
        [(a.apf, a.planner) for a in planners.values()],
        [a.fuzzy for a in rule_bases.values()],
        shared,
    )
    rows = np.zeros(len(cells), STATION)
    rows["cell"] = [x * size + y for x, y in cells]
    known = np.zeros((n, size * size), np.bool_)
    stations = (rows, routes.to_stations)
    return FleetArrays(robots, fleet, known, world, new_cache(size * size), stations, home, routes)


def draw_levels(robots: np.ndarray, battery: tuple[float, float], rng: np.random.Generator) -> None:
    """Every robot's battery at a level drawn uniformly in ``battery`` (% of its capacity)."""
    levels = rng.uniform(*battery, len(robots)) / 100 * robots["capacity"]
    charge_robots(robots, np.arange(len(robots)), levels)


def _row(rows: dict[str, AgentConfig], key: str, agent: AgentConfig) -> int:
    """The row of ``key`` among ``rows``, added if new."""
    if key not in rows:
        rows[key] = agent
    return list(rows).index(key)
