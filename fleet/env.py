"""The fleet: robots on one grid, sharing charging stations, as a PettingZoo ``ParallelEnv``.

Each robot embeds the single robot's :class:`~arp_agent.navigation.Navigator` unchanged: its own
APF routes, battery and discovered obstacles. A station's chargers are a SimPy resource, and one
``step`` is one tick for every robot and for SimPy alike.
"""

from __future__ import annotations

import functools
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import gymnasium
import networkx as nx
import numpy as np
from pettingzoo import ParallelEnv
from pettingzoo.utils import parallel_to_aec

from arp_agent.compiled_routes import load_compiled, planned_in_python, worth_compiling
from arp_agent.config import AgentConfig
from arp_agent.fuzzy import FuzzyRuleBase
from arp_agent.navigation import A1, Intent, Navigator, Percept, StepResult, plain_result
from arp_agent.planner import Planner
from arp_agent.reward import PaperRewards, with_outcome
from arp_agent.world import Cell, World
from fleet.conflicts import grant_moves
from fleet.render import render_ansi, render_rgb
from fleet.scenario import Scenario
from fleet.schema_draw import next_task
from stations import ChargingSession, ChargingStation
from stations.clock import TickClock

if TYPE_CHECKING:
    from fleet.fleet_core import FleetCore

Status = Literal["moving", "queued", "charging", "charged", "done", "depleted"]
STATUSES: tuple[Status, ...] = ("moving", "queued", "charging", "charged", "done", "depleted")
"""Every robot is in exactly one: on its way (or waiting for a cell), in a station's queue, on a
charger, at the station and full, at D (finished), out of charge (finished)."""

ACTION_MASK = np.ones(2, dtype=np.int8)
ACTION_MASK.flags.writeable = False  # both actions are always legal; one shared, read-only array

PATIENCE = 2
"""Ticks in a row two robots face each other, each wanting the other's cell, before a robot
plans around the other: swaps are refused, so robots meeting head-on in a corridor would
otherwise wait for each other until the episode ends."""

OBSERVATION_SIZE = 5
"""BL, DRD, DRC (the paper's inputs, 0-100), then queue length and free chargers (0-1)."""

_STANDING = plain_result("standby", 0)
"""The result of a robot that stays at its station (a2 while queued, charging or full)."""


@dataclass
class Robot:
    """One robot of the fleet and what the env tracks about it."""

    name: str
    navigator: Navigator
    station: int
    """Index of the station it charges at (the nearest to its start, by route)."""
    rewards: PaperRewards
    """Eq 12 of the robot's rule base, remembered (shared by the robots whose fuzzy sets are
    the same)."""
    status: Status = "moving"
    session: ChargingSession | None = None
    waited: float = 0.0
    """Ticks spent in station queues in earlier visits this episode."""
    arrivals: int = 0
    """Times it entered its station's cell this episode."""
    tasks: tuple[Cell, ...] = ()
    """Lifelong mode: the destinations after the first, in order."""
    done_tasks: int = 0
    """Destinations reached this episode."""
    heading: bool = False
    """Whether it has picked a station for its current trip there (``least_queued``)."""
    blocked: int = 0
    """Ticks in a row it has faced a robot that wants its cell (a refused swap)."""

    @property
    def rules(self) -> FuzzyRuleBase:
        """The robot's fuzzy rule base (the one its rewards are worked out with)."""
        return self.rewards.rules

    @property
    def wait(self) -> float:
        """Ticks queued so far this episode."""
        return self.waited + (self.session.wait if self.session else 0.0)


def station_view(station: ChargingStation, robots: int) -> tuple[float, float]:
    """A station's part of the observation: its queue over the fleet's size (at most 1), and
    its free chargers over its chargers."""
    queued, in_use, chargers = station.occupancy()
    return min(queued / robots, 1.0), (chargers - in_use) / chargers


def station_load(station: ChargingStation) -> int:
    """A station's robots charging or queued: what ``least_queued`` compares stations by."""
    queued, in_use, _ = station.occupancy()
    return queued + in_use


_STATUS_OF_VISIT: dict[str, Status] = {"queued": "queued", "charging": "charging"}
"""A robot's status by its visit's state (else, done or left: ``"charged"``)."""


def _checked_actions(live: list[Robot], actions: dict[str, Any]) -> list[int]:
    """Each live robot's action as the int 0 or 1, every one checked before any robot acts:
    a step refused for a bad action changes nothing."""
    try:
        chosen = [actions[robot.name] for robot in live]
    except (KeyError, TypeError):  # (TypeError: actions that cannot be indexed by name)
        pass
    else:
        for action in chosen:  # (a loop: half the cost of sets of the types and the values)
            if type(action) is not int or not (action == 0 or action == 1):
                break
        else:
            return chosen  # (most steps: plain ints, all valid; any other is looked at below)
    chosen = []
    for robot in live:
        name = robot.name
        try:
            action = actions[name]
        except KeyError:
            raise KeyError(f'"actions" has none for {name}: every live agent needs one.') from None
        # Besides ints: numpy integers, 0-d arrays, bools, floats such as 1.0 (not arrays of
        # one item, which compare as their item).
        if (type(action) is not int and np.ndim(action) != 0) or action not in (0, 1):
            raise ValueError(f'"action" of {name} must be 0 or 1, got {action!r}.')
        chosen.append(int(action))
    return chosen


def load_scenario(scenario: Scenario | str | Path | dict[str, Any] | None) -> Scenario:
    """A scenario from an object, a mapping, a YAML file with one scenario, or the demo."""
    if isinstance(scenario, Scenario):
        return scenario
    if scenario is None:
        from fleet.defaults import DEMO

        return Scenario.model_validate(DEMO)
    if isinstance(scenario, dict):
        return Scenario.model_validate(scenario)
    from fleet.loader import load_scenarios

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


class FleetEnv(ParallelEnv):
    """Robots that must reach their destinations and share charging stations.

    ## Description
    The paper's single robot, once per robot, on one grid. Each robot plans with its own APF
    routes, learns obstacles by bumping into them and drains its battery per move. Robots are
    obstacles to each other: no two share a cell other than a station or destination cell, none
    swap, and a robot whose next cell is taken waits (conflicts are settled in an order drawn
    from the env's generator every tick). A robot that enters its station's cell joins the
    station's queue; the station (a SimPy resource of ``chargers`` capacity) charges it by its
    charge model. With one robot and an instant charger this is exactly the single-robot run.

    ## Action Space
    ``Discrete(2)`` per robot: 0 = a1, go to D; 1 = a2, go to the station. At the station, a2
    stays (queued, charging or standing by when full) and a1 leaves the queue or the charger
    as the robot moves out (refused its way out, it stays).

    ## Observation Space
    ``Box(5,)`` float32: BL, DRD, DRC (eq 10-11), each in [0, 100], then the robot's station's
    queue length over the fleet size and its free chargers over its chargers, each in [0, 1].

    ## Reward
    Eq 12 on the state after the step, plus ``agent.reward.depleted`` when the battery runs out.

    ## Episode End
    A robot terminates when it reaches D or runs out of charge, and leaves ``agents`` in that
    step (and the grid). All robots still live are truncated after ``max_cycles`` steps.

    ## Arguments
    ``scenario``: a :class:`~fleet.scenario.Scenario`, a mapping, or a YAML file holding one
    (default: a four-robot demo). ``max_cycles``: steps before truncation (default: the
    scenario's ``training.max_steps``). ``render_mode``: ``"ansi"``, ``"rgb_array"`` or
    ``"human"`` (the ansi text on stdout). ``route_info``: add route lengths to the infos, for
    policies that need them (``reserve``, ``oracle``). ``compiled``: step through the
    compiled core (:mod:`fleet.fleet_core`) once numba is loaded, or once this process's
    Python plans and steps have taken :data:`~arp_agent.compiled_routes.START_SECONDS`,
    where the core covers the scenario: the same results, faster; ``False``: the Python step.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "name": "arp_fleet_v0",
        "render_modes": ["ansi", "rgb_array", "human"],
        "render_fps": 4,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        scenario: Scenario | str | Path | dict[str, Any] | None = None,
        max_cycles: int | None = None,
        render_mode: str | None = None,
        route_info: bool = False,
        agents: list[AgentConfig] | None = None,
        compiled: bool = True,
    ) -> None:
        self.scenario = load_scenario(scenario)
        n = len(self.scenario.robots)
        self.robot_agents = agents or [self.scenario.agent_for(i) for i in range(n)]
        """Each robot's agent config (the scenario's, merged with the robot's own)."""
        if len(self.robot_agents) != n:
            raise ValueError(f'"agents" must give {n} configs, one per robot, got {len(agents)}.')
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            modes = self.metadata["render_modes"]
            raise ValueError(f'"render_mode" must be one of {modes}, got {render_mode!r}.')
        if max_cycles is not None and max_cycles < 1:
            raise ValueError(f'"max_cycles" must be >= 1, got {max_cycles}.')
        self.render_mode = render_mode
        self.max_cycles = max_cycles if max_cycles is not None else self.scenario.episode_length()
        self.lifelong = self.scenario.episode.mode == "lifelong"
        self.route_info = route_info
        self.possible_agents = [f"robot_{i}" for i in range(len(self.scenario.robots))]
        self.agents: list[str] = []
        # Built once: the spaces must be the same object every call (PettingZoo's API test).
        # Not functools.cache on the methods: that cache lives on the class and keeps every
        # env that ever answered alive.
        high = np.array([100.0, 100.0, 100.0, 1.0, 1.0], dtype=np.float32)
        low = np.zeros(OBSERVATION_SIZE, np.float32)
        self._observation_spaces = {
            a: gymnasium.spaces.Box(low, high, dtype=np.float32) for a in self.possible_agents
        }
        self._action_spaces = {a: gymnasium.spaces.Discrete(2) for a in self.possible_agents}
        self.size = self.scenario.grid.size
        self.obstacles = self.scenario.obstacle_cells()
        self.least_queued = self.scenario.station_choice == "least_queued"
        self.station_cells = [s.position for s in self.scenario.stations]
        self.shared_cells = frozenset(self.station_cells) | {
            r.destination for r in self.scenario.robots
        }
        self._distances = station_distances(self.scenario.free_graph(), self.station_cells)
        self._task_cells = self.scenario.task_cells() if self.lifelong else ()
        self._robots = self._build_robots()
        self._rng = np.random.default_rng()
        self.cycles = 0
        self.sim = TickClock()
        self.stations: list[ChargingStation] = []
        self.compiled = compiled
        """Step through the compiled core where numba is loaded and the core covers the
        scenario (:mod:`fleet.fleet_core`: the same results); ``False``: the Python step."""
        self._core: FleetCore | None = None

    def _build_robots(self) -> dict[str, Robot]:
        # Plans and fuzzy answers are pure: robots with the same settings share them.
        planners: dict[tuple[str, str], Planner] = {}
        rule_bases: dict[str, PaperRewards] = {}
        robots = {}
        specs = zip(self.possible_agents, self.scenario.robots, self.robot_agents, strict=True)
        for name, spec, agent in specs:
            key = (agent.apf.model_dump_json(), agent.planner)
            if key not in planners:
                planners[key] = Planner(self.size, agent.apf, agent.planner)
            fuzzy = agent.fuzzy.model_dump_json()
            if fuzzy not in rule_bases:
                rule_bases[fuzzy] = PaperRewards(FuzzyRuleBase(agent.fuzzy))
            planner, rewards = planners[key], rule_bases[fuzzy]
            k = nearest_station(self._distances, spec.start)
            # One obstacle set for every robot (the schema's cells are plain int pairs already):
            # World.build would copy it per robot, about 80 KB each on a 64x64 map.
            world = World(
                self.size, self.obstacles, spec.start, spec.destination, self.station_cells[k]
            )
            navigator = Navigator(world, agent, planner, charge_on_arrival=False)
            robots[name] = Robot(name, navigator, k, rewards, tasks=spec.tasks)
        return robots

    @property
    def robots(self) -> dict[str, Robot]:
        """The robots by name, their navigators as they are now (a compiled step brings them
        up to date when asked for; the env reads them back before its next step). Ask again
        after a step: what was handed out before a compiled step is not brought up to date."""
        if self._core is not None:
            self._core.sync()
        return self._robots

    def _compiled_core(self) -> FleetCore | None:
        """The compiled core of the step, where numba is loaded and the core covers this
        env; None where not (the Python step then runs, the same results)."""
        from fleet.fleet_core import FleetCore, covers

        if load_compiled() is None or not covers(self):
            self.compiled = False  # (asked once)
            return None
        return FleetCore(self)

    # --- spaces ----------------------------------------------------------------------------

    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Discrete:
        return self._action_spaces[agent]

    @functools.cached_property
    def state_space(self) -> gymnasium.spaces.Box:
        """Per robot x, y, BL, status index, alive; per station queue length, chargers in use."""
        n, k = len(self.possible_agents), len(self.station_cells)
        per_robot = [self.size - 1, self.size - 1, 100.0, len(STATUSES) - 1, 1.0]
        per_station = [float(n), float(max(s.chargers for s in self.scenario.stations))]
        high = np.array(per_robot * n + per_station * k, dtype=np.float32)
        return gymnasium.spaces.Box(np.zeros_like(high), high, dtype=np.float32)

    # --- the episode -----------------------------------------------------------------------

    @property
    def rng(self) -> np.random.Generator:
        """The env's own generator (the order moves are granted in): seeded by ``reset(seed)``
        and carried on by later resets without one. A checkpoint saves its state."""
        return self._rng

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.sim = TickClock()
        self.stations = [
            ChargingStation(
                self.sim,
                spec.position,
                chargers=spec.chargers,
                charge_model=spec.charge_model.build(),
                discipline=spec.discipline,
                critical=spec.critical,
            )
            for spec in self.scenario.stations
        ]
        for robot in self._robots.values():
            robot.navigator.reset()
            robot.status, robot.session, robot.waited, robot.arrivals = "moving", None, 0.0, 0
            robot.done_tasks, robot.heading, robot.blocked = 0, False, 0
            robot.station = nearest_station(self._distances, robot.navigator.world.start)
        # Lifelong destinations past the task lists: the same draws every episode.
        self._task_rng = np.random.default_rng(self.scenario.episode.task_seed)
        self.agents = list(self.possible_agents)
        self.cycles = 0
        self._snapshot_stations()
        robots = [self._robots[a] for a in self.agents]
        seen = [r.navigator.inputs() for r in robots]
        infos = {r.name: self._info(r, None, i) for r, i in zip(robots, seen, strict=True)}
        if self._core is not None:
            self._core.pull()  # (after the infos: with route_info they hold routes planned)
        view = self._station_view
        flat = [x for r, i in zip(robots, seen, strict=True) for x in (*i, *view[r.station])]
        return self._observations(self.agents, flat), infos

    def step(self, actions: dict[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.stations:  # a scenario has one at least: they are built by reset
            raise RuntimeError("call reset() before step(): the episode has not begun")
        core = self._core
        if core is None and self.compiled:
            if worth_compiling():
                core = self._core = self._compiled_core()
            else:  # Python's steps count towards loading numba, as its plans do
                began = time.perf_counter()
                stepped = self._python_step(actions)
                planned_in_python(time.perf_counter() - began)
                return stepped
        if core is not None:
            return core.step(actions)
        return self._python_step(actions)

    def _python_step(self, actions: dict[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        """:meth:`step` in Python, the reference."""
        robots = self._robots
        live = [robots[a] for a in self.agents]
        results = self._act(live, actions)
        self.sim.tick()  # exactly one tick of SimPy per step: run(until=now + 1)
        self.cycles += 1
        truncate = self.cycles >= self.max_cycles
        for robot, result in zip(live, results, strict=True):
            # Nothing to settle for a robot on its way that did not finish (most of them).
            busy = robot.session is not None or robot.status != "moving"
            if busy or result.reached or result.depleted:
                battery = robot.navigator.battery
                charge = self._settle(robot, result.reached, result.depleted, battery.level)
                if charge is not None:
                    battery.charge_to(charge)
        self._snapshot_stations()  # after every robot settled: some may have left a station
        rewards, terminations, truncations, infos = {}, {}, {}, {}
        view = self._station_view
        flat: list[float] = []  # the observations, row after row
        still: list[str] = []  # the robots live after this step
        for robot, result in zip(live, results, strict=True):
            name, nav = robot.name, robot.navigator
            inputs = nav.inputs()
            reward = robot.rewards[inputs]  # eq 12 on the state after the step
            ended = False
            if result.reached or result.depleted:  # what the step's outcome adds
                reward = with_outcome(reward, nav.config.reward, result)
                if result.reached and self.lifelong:
                    self._next_task(robot)  # after the reward: +1 is for the destination reached
                    inputs = nav.inputs()  # eq 10-11 now measure towards the new D
                ended = self._ends(result.reached, result.depleted)
            rewards[name] = reward
            terminations[name] = ended
            truncations[name] = truncate and not ended
            infos[name] = self._info(robot, result, inputs)
            flat += inputs
            flat += view[robot.station]
            if not (ended or truncate):
                still.append(name)
        observations = self._observations(self.agents, flat)
        self.agents = still
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terminations, truncations, infos

    def _act(self, live: list[Robot], actions: dict[str, int]) -> list[StepResult]:
        """Every robot's decision, the conflicts between their moves settled; each robot's
        result, in the order of ``live``."""
        intents: list[Intent | None] = []
        wanted = {}
        positions: dict[str, Cell] = {}  # where each robot stands (intending moves none)
        leaving: list[Robot] = []  # at a station, choosing a1: they leave if they move out
        for robot, action in zip(live, _checked_actions(live, actions), strict=True):
            name, nav = robot.name, robot.navigator
            positions[name] = nav.position
            if robot.session is not None:
                if action != A1:
                    intents.append(None)  # stays queued, on the charger or standing by when full
                    continue
                leaving.append(robot)
            if action == A1:
                robot.heading = False
            elif not robot.heading:
                self._choose_station(robot)
            intent = nav.intend(action)
            intents.append(intent)
            if intent.kind == "move":
                wanted[name] = intent.cell
        if len(live) == 1:
            granted = set(wanted)  # nobody to run into
        else:
            # The order is drawn every step with two or more robots, whatever they do. Shuffling
            # the names draws exactly what rng.permutation(len(live)) would (the same swaps),
            # in a third of the time.
            order = list(positions)
            self._rng.shuffle(order)
            granted = grant_moves(order, positions, wanted, self.shared_cells)
        for robot in leaving:
            # Before any robot arrives (a charger it frees serves this tick's arrivals too);
            # one refused its way out stays in the queue or on the charger.
            if robot.name in granted:
                self._leave_station(robot)
        holders: dict[Cell, list[str]] = {}  # who stands where, for the refused robots
        if len(granted) < len(wanted):
            for name, cell in positions.items():
                holders.setdefault(cell, []).append(name)
        results = []
        arriving: list[tuple[Robot, float, float]] = []
        for robot, intent in zip(live, intents, strict=True):
            if intent is None:
                results.append(_STANDING)
                continue
            nav = robot.navigator
            if intent.kind == "move" and robot.name not in granted:
                results.append(nav.hold(intent))
                self._wait_or_detour(robot, intent, wanted, holders)
                continue
            robot.blocked = 0
            result = nav.commit(intent)
            results.append(result)
            if result.kind == "move" and not result.depleted and nav.position == nav.world.station:
                arriving.append((robot, nav.battery.level, nav.battery.capacity))
        if arriving:
            self._arrive(arriving)
        return results

    def _wait_or_detour(
        self, robot: Robot, intent: Intent, wanted: dict[str, Cell], holders: dict[Cell, list]
    ) -> None:
        """A refused robot waits, unless it is in a head-on standoff (the robot in its next
        cell wants its cell: a swap, which is never granted) for :data:`PATIENCE` ticks in a
        row; then it plans around that robot. A robot behind a queue or losing a merge waits."""
        here = robot.navigator.position
        facing = False  # (a loop: any() over a generator costs more than the check)
        for name in holders.get(intent.cell, ()):
            if wanted.get(name) == here:
                facing = True
                break
        robot.blocked = robot.blocked + 1 if facing else 0
        if robot.blocked >= PATIENCE:
            robot.navigator.detour(intent.target, intent.cell)
            robot.blocked = 0

    def _choose_station(self, robot: Robot) -> None:
        """The station for this trip (:meth:`_station_for`), which the robot heads for."""
        k = self._station_for(robot.navigator.position)
        robot.station, robot.heading = k, True
        robot.navigator.use_station(self.station_cells[k])

    def _station_for(self, here: Cell) -> int:
        """The station for a trip from ``here``: the nearest by route, or with
        ``least_queued`` the one with the fewest robots charging or waiting (ties: nearest)."""

        def distance(k: int) -> float:
            return self._distances[k].get(here, math.inf)

        if len(self.stations) == 1:
            return 0  # the only choice (the keys below have no side effects)
        if self.least_queued:

            def load(k: int) -> tuple[float, float]:
                return station_load(self.stations[k]), distance(k)

            return min(range(len(self.stations)), key=load)
        return min(range(len(self.stations)), key=distance)

    def _arrive(self, arrivals: list[tuple[Robot, float, float]]) -> None:
        """Robots that moved into their station's cell with charge left, each with its level
        and capacity, join its queue, a station's arrivals together: its discipline, not the
        robots' order, says which of them a free charger serves first."""
        if len(arrivals) == 1:  # most steps with an arrival: nobody to order it against
            robot, level, capacity = arrivals[0]
            self._queued(robot, self.stations[robot.station].arrive(robot.name, level, capacity))
            return
        groups: dict[int, list[tuple[Robot, float, float]]] = {}
        for arrival in arrivals:
            groups.setdefault(arrival[0].station, []).append(arrival)
        for k, group in groups.items():
            named = [(robot.name, level, capacity) for robot, level, capacity in group]
            sessions = self.stations[k].arrive_all(named)
            for (robot, _, _), session in zip(group, sessions, strict=True):
                self._queued(robot, session)

    @staticmethod
    def _queued(robot: Robot, session: ChargingSession) -> None:
        robot.session = session
        robot.status = "queued"
        robot.arrivals += 1

    def _leave_station(self, robot: Robot) -> None:
        if robot.session is not None:
            robot.waited += robot.session.wait
            if robot.session.state in ("queued", "charging", "done"):
                self.stations[robot.station].leave(robot.name)
            robot.session = None
        robot.status = "moving"

    def _settle(self, robot: Robot, reached: bool, depleted: bool, level: float) -> float | None:
        """After the tick: the robot's status, and the level a station charged its battery
        (at ``level`` now) to, if it did (None if not)."""
        charge = None
        session = robot.session
        if session is not None:
            charged = session.level
            if charged > level:
                charge = charged
            robot.status = _STATUS_OF_VISIT.get(session.state, "charged")
        elif robot.status != "moving":
            robot.status = "moving"
        if reached or depleted:  # (rare: the step's outcome)
            if reached:
                robot.done_tasks += 1
            robot.status = "done" if reached else "depleted"
            if self._ends(reached, depleted) and session is not None:
                self._leave_station(robot)
                robot.status = "done" if reached else "depleted"
        return charge

    def _ends(self, reached: bool, depleted: bool) -> bool:
        """Whether a step ends the robot's episode: out of charge, or at D (but in lifelong
        mode, where D is only the end of one task)."""
        return depleted or (reached and not self.lifelong)

    def _next_task(self, robot: Robot) -> None:
        """Lifelong mode: the robot's next task (:meth:`_next_destination`); it carries on
        from where it stands."""
        robot.navigator.assign(self._next_destination(robot, robot.navigator.position))
        robot.status = "charged" if robot.session is not None else "moving"

    def _next_destination(self, robot: Robot, here: Cell) -> Cell:
        """Lifelong mode: the destination after the one ``robot`` reached at ``here``, from
        its list, then from the seeded generator over the task cells."""
        if robot.done_tasks <= len(robot.tasks):
            return robot.tasks[robot.done_tasks - 1]
        return next_task(self._task_cells, here, self._task_rng)

    # --- what robots see -------------------------------------------------------------------

    def _snapshot_stations(self) -> None:
        """Each station's (queue, free chargers) part of the observation, once per step: the
        robots at one station all see the same, so the cost stays per station, not per robot.
        (The compiled step writes the same into its own array: ``FleetCore.step``.)"""
        n = len(self.possible_agents)
        self._station_view = [station_view(s, n) for s in self.stations]

    @staticmethod
    def _observations(names: list[str], flat: list[float]) -> dict[str, np.ndarray]:
        """Each robot's observation, its (BL, DRD, DRC) and its station's view, from ``flat``,
        row after row: the rows of one array (one conversion to float32 for the fleet, not
        one per robot)."""
        rows = np.array(flat, dtype=np.float32).reshape(len(names), OBSERVATION_SIZE)
        # Not strict: that asks the rows for one more, and numpy raises and catches an
        # IndexError for it (1.2 us a step). The reshape gives one row per name.
        return dict(zip(names, rows, strict=False))

    def _info(
        self, robot: Robot, result: StepResult | None, inputs: tuple[float, float, float]
    ) -> dict[str, Any]:
        nav = robot.navigator
        position = nav.position
        info: dict[str, Any] = {  # (the compiled step's FleetCore._dicts builds the same)
            "position": position,
            "status": robot.status,
            "battery": inputs[0],
            "drain_per_step": nav.drain_per_step,
            "inputs": inputs,
            "wait": robot.wait,
            "arrivals": robot.arrivals,
            "tasks_done": robot.done_tasks,
            "station": robot.station,
            "at_station": position == nav.world.station,
            "action_mask": ACTION_MASK,
            "step": "reset" if result is None else result.kind,
            "bumps": 0 if result is None else result.bumps,
        }
        if self.route_info:
            info["routes"] = nav.route_lengths()
        return info

    def __getstate__(self) -> dict[str, Any]:
        for station in self.stations:  # first: SimPy's queue would fail with no reason given
            station.check_copyable()
        if self._core is not None:
            self._core.sync()
        return {**self.__dict__, "_core": None}  # (made again from the robots when next needed)

    def percept(self, info: dict[str, Any]) -> Percept:
        """The single robot's percept from a robot's info: how our policies read a step.

        It takes BL, DRD and DRC from ``info["inputs"]``, in full precision: the observation
        holds the same values as float32, and a learner fed those would not reproduce the
        single-robot runs bit for bit.
        """
        bl, drd, drc = info["inputs"]
        return Percept(  # by position: our training loops make one per robot a step
            bl,
            drd,
            drc,
            bool(info["at_station"]),
            info["drain_per_step"],  # the robot's own: robots may differ
            info.get("routes"),
        )

    def state(self) -> np.ndarray:
        if not self.stations:
            raise RuntimeError("call reset() before state(): the episode has not begun")
        values: list[float] = []
        for name in self.possible_agents:
            robot = self.robots[name]  # (the navigators as they are now)
            x, y = robot.navigator.position
            alive = float(name in self.agents)
            status = float(STATUSES.index(robot.status))
            values += [x, y, robot.navigator.battery.level, status, alive]
        for station in self.stations:
            values += [station.queue_length, station.chargers_in_use]
        return np.array(values, dtype=np.float32)

    def render(self) -> str | np.ndarray | None:
        if self.render_mode is None:
            gymnasium.logger.warn(
                "You are calling render method without specifying any render mode. "
                "Set render_mode at initialization, e.g. parallel_env(render_mode='ansi')."
            )
            return None
        if self.render_mode == "rgb_array":
            return render_rgb(self)
        text = render_ansi(self)
        if self.render_mode == "human":
            sys.stdout.write(text + "\n")
            return None
        return text

    def close(self) -> None:
        pass


def parallel_env(**kwargs: Any) -> FleetEnv:
    """The fleet as a PettingZoo ``ParallelEnv``; arguments as :class:`FleetEnv`."""
    return FleetEnv(**kwargs)


def env(**kwargs: Any):
    """The fleet in PettingZoo's AEC form (through ``parallel_to_aec``)."""
    return parallel_to_aec(parallel_env(**kwargs))
