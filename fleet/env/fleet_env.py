"""The fleet: robots on one grid, sharing charging stations, as a PettingZoo ``ParallelEnv``.

Each robot is the single robot of :mod:`arp_agent`, stepped by the same rules
(:mod:`arp_agent.core`): its own APF routes, battery and discovered obstacles. A station's
chargers are a SimPy resource, and one ``step`` is one tick for every robot and for SimPy
alike.
"""

from __future__ import annotations

import functools
import math
import sys
from typing import Any, ClassVar

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

from arp_agent.config import AgentConfig
from arp_agent.core import robots as core
from arp_agent.core.navigation import DEPLETED, REACHED, STEP_KINDS
from arp_agent.policies.base import Percept, RouteLengths
from fleet.env.actions import checked_actions
from fleet.env.arrays import draw_levels, fleet_arrays
from fleet.env.dispatching import Dispatching
from fleet.env.episode_metrics import episode_metrics
from fleet.env.kernel import step as kernel
from fleet.env.kernel.conflicts import STEP
from fleet.env.kernel.step import SEEN_COUNTS, SEEN_VALUES, STATUSES
from fleet.env.render import render_ansi, render_rgb
from fleet.env.views import RobotView
from fleet.env.visits import Visits, station_load, station_view
from fleet.scenario.draw import next_task
from fleet.scenario.episodes import redrawn
from fleet.scenario.loader import load_scenario
from fleet.scenario.model import Scenario
from fleet.scheduling.dispatchers import DISPATCHERS
from stations import ChargingStation
from stations.clock import TickClock

ACTION_MASK = np.ones(2, dtype=np.int8)
ACTION_MASK.flags.writeable = False  # both actions are always legal; one shared, read-only array

OBSERVATION_SIZE = 5
"""BL, DRD, DRC (the paper's inputs, 0-100), then queue length and free chargers (0-1)."""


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
    Eq 12 on the state after the step, plus ``agent.reward.depleted`` when the battery runs out
    and ``agent.reward.reached`` when it reaches D.

    ## Episode End
    A robot terminates when it reaches D or runs out of charge, and leaves ``agents`` in that
    step (and the grid). All robots still live are truncated after ``max_cycles`` steps.

    ## Arguments
    ``scenario``: a :class:`~fleet.scenario.model.Scenario`, a mapping, or a YAML file holding one
    (default: a four-robot demo). ``max_cycles``: steps before truncation (default: the
    scenario's ``training.max_steps``). ``render_mode``: ``"ansi"``, ``"rgb_array"`` or
    ``"human"`` (the ansi text on stdout). ``route_info``: add route lengths to the infos, for
    policies that need them (``reserve``, ``oracle``). ``agents``: each robot's agent config
    (default: the scenario's, merged with the robot's own). A scenario's ``episode.redraw``
    makes each reset draw its robots' positions, obstacles or levels anew from the generator.

    Between steps, ``robots`` (views of each robot), ``state()``, ``stations`` and the infos
    always agree: they all read the env's arrays and SimPy's stations as they are.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "name": "arp_fleet_v0",
        "render_modes": ["ansi", "rgb_array", "human"],
        "render_fps": 4,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        scenario: Any = None,
        max_cycles: int | None = None,
        render_mode: str | None = None,
        route_info: bool = False,
        agents: list[AgentConfig] | None = None,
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
        self.render_mode, self.route_info = render_mode, route_info
        self.max_cycles = max_cycles if max_cycles is not None else self.scenario.episode_length()
        self.lifelong = self.scenario.episode.mode == "lifelong"
        self.visit_records = True  # the next reset's stations' ``records`` (fleet run reads them)
        self.possible_agents = [f"robot_{i}" for i in range(n)]
        self.agents: list[str] = []
        # Built once: the spaces must be the same object every call (PettingZoo's API test).
        high = np.array([100.0, 100.0, 100.0, 1.0, 1.0], dtype=np.float32)
        low = np.zeros(OBSERVATION_SIZE, np.float32)
        self._observation_spaces = {
            a: gymnasium.spaces.Box(low, high, dtype=np.float32) for a in self.possible_agents
        }
        self._action_spaces = {a: gymnasium.spaces.Discrete(2) for a in self.possible_agents}
        self.size = self.scenario.grid.size
        self.least_queued = self.scenario.station_choice == "least_queued"
        self.station_cells = [s.position for s in self.scenario.stations]
        self.cells = [(x, y) for x in range(self.size) for y in range(self.size)]
        """The cell of each cell number (``x * size + y``), as the arrays number them."""
        self.source = self.scenario
        """The scenario as loaded; :attr:`scenario` is the episode's (``episode.redraw``)."""
        self._redraw = self.source.episode.redraw
        self._lay_out(self.scenario)
        self._step_rows, self._events = np.zeros(n, STEP), np.zeros(3 * n, np.int64)
        self._counts, self._values = np.zeros(n, SEEN_COUNTS), np.zeros(n, SEEN_VALUES)
        self._views_array = np.zeros((len(self.station_cells), 2), np.float64)
        self._rng = np.random.default_rng()
        self.cycles, self.sim = 0, TickClock()
        self.stations: list[ChargingStation] = []
        self.visits = Visits(self.possible_agents, self.fleet, [])
        self._views = self._make_views()

    def _lay_out(self, scenario: Scenario) -> None:
        """Everything that follows the world and the robots' tasks, built for ``scenario``."""
        self.scenario, self.obstacles = scenario, scenario.obstacle_cells()
        self._task_cells = scenario.task_cells() if self.lifelong else ()
        arrays = fleet_arrays(scenario, self.robot_agents)
        self.robots_array, self.fleet, self.known = arrays.robots, arrays.fleet, arrays.known
        """Every robot's core record, its fleet record and its known obstacles (the arrays
        :mod:`fleet.env.kernel` steps)."""
        self.world, self.cache = arrays.world, arrays.cache
        shared = np.flatnonzero(self.world[0]["shared"]).tolist()
        self.shared_cells = frozenset(self.cells[c] for c in shared)
        """The cells robots may share: the stations' and the destinations' (the world's)."""
        self._stations, self._home_stations = arrays.stations, arrays.home_stations
        self.routes = arrays.routes  # (the true map's lengths, as a fleet manager measures)
        self.dispatching = self._dispatching() if scenario.tasks is not None else None
        """The task stream and its dispatcher (None: every robot keeps its own destinations)."""
        self._rules, self._drains = (self.world[4], self.size), self.robots_array["drain"].tolist()

    def _dispatching(self) -> Dispatching:
        reserves = [agent.policy.reserve for agent in self.robot_agents]
        dispatcher = DISPATCHERS[self.scenario.dispatch]()
        records = (self.robots_array, self.fleet)
        tasks = self.scenario.task_stream()
        return Dispatching(dispatcher, tasks, records, self.routes, reserves)

    def _make_views(self) -> dict[str, RobotView]:
        return {
            name: RobotView(self, i, name, self.robot_agents[i])
            for i, name in enumerate(self.possible_agents)
        }

    def _number(self, cell: tuple[int, int]) -> int:
        return cell[0] * self.size + cell[1]

    # --- spaces ----------------------------------------------------------------------------

    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Discrete:
        return self._action_spaces[agent]

    @functools.cached_property
    def state_space(self) -> gymnasium.spaces.Box:
        """Per robot x, y, BL, status index, alive; per station queue length, chargers in use;
        with a task stream, the tasks released, waiting, in progress and done (unbounded if
        redrawn)."""
        n, k = len(self.possible_agents), len(self.station_cells)
        per_robot = [self.size - 1, self.size - 1, 100.0, len(STATUSES) - 1, 1.0]
        per_station = [float(n), float(max(s.chargers for s in self.scenario.stations))]
        unbounded = self._redraw is not None and self._redraw.tasks  # (as many as drawn)
        most = math.inf if unbounded else len(self.dispatching.tasks) if self.dispatching else 0
        tasks = [] if self.dispatching is None else [most] * 4
        high = np.array(per_robot * n + per_station * k + tasks, dtype=np.float32)
        return gymnasium.spaces.Box(np.zeros_like(high), high, dtype=np.float32)

    @property
    def rng(self) -> np.random.Generator:
        """The env's own generator (the order moves are granted in, episodes redrawn): seeded by
        ``reset(seed)`` and carried on by later resets without one. A checkpoint saves its state."""
        return self._rng

    @property
    def robots(self) -> dict[str, RobotView]:
        """Each robot as it is now, by name: read-only views of the env's arrays, never stale
        (to change a robot, see :meth:`charge_robot`)."""
        return self._views

    # --- the episode -----------------------------------------------------------------------

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        if (redraw := self._redraw) is not None and redraw.redraws_world():
            self._lay_out(redrawn(self.source, self._rng))
        self.sim, records = TickClock(), self.visit_records
        self.stations = [spec.build(self.sim, records=records) for spec in self.scenario.stations]
        core.restart_all(self.robots_array, self.known, self.world)
        if redraw is not None and redraw.battery is not None:
            draw_levels(self.robots_array, redraw.battery, self._rng)
        self.fleet[:] = 0
        self.fleet["station"] = self._home_stations
        self.visits = Visits(self.possible_agents, self.fleet, self.stations)
        if self.dispatching is not None:
            self.dispatching.reset()
        # Lifelong destinations past the task lists: the same every episode (unless redrawn).
        self._task_rng = np.random.default_rng(self.scenario.episode.task_seed)
        self.agents = list(self.possible_agents)
        self._ids = np.arange(len(self.agents), dtype=np.int64)
        self._id_list = self._ids.tolist()
        step, self.cycles = self._step_rows, 0
        step["robot"] = self._ids
        step["ending"], step["result"], step["bumps"] = 0, -1, 0
        observations, _, _, _, infos = self._outputs(step, truncate=False, reset=True)
        return observations, infos

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.stations:  # a scenario has one at least: they are built by reset
            raise RuntimeError("call reset() before step(): the episode has not begun")
        step = self._step_rows[: len(self.agents)]
        step["action"] = checked_actions(self.agents, actions)
        if len(step) > 1:  # the order is drawn every step with two or more robots
            order = list(range(len(step)))
            self._rng.shuffle(order)
            step["order"] = order
        if self.least_queued:  # (the loads the choices read: as the step began)
            self._stations[0]["load"] = [station_load(s) for s in self.stations]
        events = self._events[: 3 * len(step)]
        leaving, arriving, settling = kernel.act(
            self.robots_array,
            self.fleet,
            self.known,
            step,
            self.world,
            self.cache,
            self._stations,
            events,
        )
        if leaving or arriving:
            self._visit(step, events[:leaving].tolist(), events[len(step) :][:arriving].tolist())
        self.sim.tick()  # exactly one tick of SimPy per step: run(until=now + 1)
        self.cycles += 1
        if settling:
            self._settle(step, events[2 * len(step) :][:settling].tolist())
        dicts = self._outputs(step, truncate=self.cycles >= self.max_cycles, reset=False)
        if self.render_mode == "human":
            self.render()
        return dicts

    def _visit(self, step: np.ndarray, leaving: list[int], arriving: list[int]) -> None:
        """Hand SimPy the robots leaving their station (granted their way out: before any
        arrival, so a charger one frees serves this tick's arrivals too) and those arriving,
        each list the step's rows (of ``act``'s events)."""
        ids, visits = self._id_list, self.visits
        for j in leaving:
            visits.leave(ids[j])
        if arriving:
            levels, capacities = self.robots_array["level"], self.robots_array["capacity"]
            here = [ids[j] for j in arriving]
            visits.arrive([(i, float(levels[i]), float(capacities[i])) for i in here])

    def _settle(self, step: np.ndarray, settling: list[int]) -> None:
        """After the tick: the statuses, the charges the stations gave, and the visits of
        robots whose episode ended, for the step's rows ``settling`` (in the env's order)."""
        ids, levels, lifelong = self._id_list, self.robots_array["level"], self.lifelong
        endings = step["ending"].tolist()
        charged, charges = [], []
        for j in settling:
            i = ids[j]
            reached, depleted = endings[j] & REACHED != 0, endings[j] & DEPLETED != 0
            ends = depleted or (reached and not lifelong)
            charge = self.visits.settle(i, (reached, depleted, ends), float(levels[i]))
            if charge is not None:
                charged.append(i)
                charges.append(charge)
        if charged:
            core.charge_robots(self.robots_array, np.array(charged), np.array(charges))

    def _outputs(self, step: np.ndarray, truncate: bool, reset: bool) -> tuple:
        """The step's (or the reset's) five dicts; the live robots after it."""
        n = len(self.possible_agents)
        views = self._views_array
        for k, station in enumerate(self.stations):
            views[k] = station_view(station, n)
        m = len(step)
        out = self._counts[:m], self._values[:m], np.empty((m, OBSERVATION_SIZE), np.float32)
        ends = DEPLETED if self.lifelong else REACHED | DEPLETED
        kernel.observe(self.robots_array, self.fleet, step, self._rules, views, ends, out)
        if self.dispatching is not None:
            changed = self.dispatching.after_tick(step, self.cycles, self.visits)
            if changed:
                self._observe_again(step, changed, views, ends, out)
        elif self.lifelong and not reset:
            self._next_tasks(step, views, ends, out)
        names = self.agents
        observations = dict(zip(names, out[2], strict=False))  # (not strict: 1.2 us a step)
        rewards, terminations, truncations, infos = {}, {}, {}, {}
        cells, drains, sessions, still = self.cells, self._drains, self.visits.sessions, []
        kinds = ("reset",) * len(STEP_KINDS) if reset else STEP_KINDS
        robots = zip(
            names,
            self._id_list,
            out[0].view(np.int64).reshape(m, len(SEEN_COUNTS)).tolist(),  # (rows: quicker to read)
            out[1].view(np.float64).reshape(m, len(SEEN_VALUES)).tolist(),
            strict=True,
        )
        for name, i, counts, values in robots:  # (in the order of SEEN_COUNTS, SEEN_VALUES)
            cell, at_station, ended, status, arrivals, done, k, visiting, result, bumps = counts
            bl, drd, drc, reward, waited = values
            rewards[name] = reward
            terminations[name] = ended == 1
            truncations[name] = truncate and not ended
            infos[name] = {
                "position": cells[cell],
                "status": STATUSES[status],
                "battery": bl,
                "drain_per_step": drains[i],
                "inputs": (bl, drd, drc),
                "wait": waited + sessions[i].wait if visiting else waited,
                "arrivals": arrivals,
                "tasks_done": done,
                "station": k,
                "at_station": at_station == 1,
                "action_mask": ACTION_MASK,
                "step": kinds[result],
                "bumps": bumps,
            }
            if not (ended or truncate):
                still.append(name)
            elif not reset:  # (its episode's end: its numbers, as POGEMA's metrics give them)
                infos[name]["metrics"] = episode_metrics(infos[name], self.cycles, self.lifelong)
        if self.dispatching is not None:
            self._job_infos(infos, names, truncate)
        if self.route_info:
            for name, lengths in zip(names, self._route_lengths(step), strict=True):
                infos[name]["routes"] = lengths
        if len(still) < len(names):
            keep = out[0]["ended"] == 0 if not truncate else np.zeros(m, np.bool_)
            self._ids = self._ids[keep]
            self._id_list = self._ids.tolist()
            self._step_rows[: len(self._ids)]["robot"] = self._ids
        self.agents = still
        return observations, rewards, terminations, truncations, infos

    def _next_tasks(self, step: np.ndarray, views: np.ndarray, ends: int, out: tuple) -> None:
        """Lifelong mode: the robots that reached D go on to their next task from where they
        stand, after their rewards (+1 is for the destination reached); their inputs and
        observations measure towards the new D."""
        reached = np.flatnonzero(step["ending"] & REACHED).tolist()
        if not reached:
            return
        for j in reached:
            i = self._id_list[j]
            here = self.cells[int(self.robots_array[i]["position"])]
            destination = self._next_destination(i, here)
            station = int(self.robots_array[i]["station"])
            core.assign_task(self.robots_array, i, self._number(destination), station, self.size)
            self.visits.begin_task(i)
        self._observe_again(step, reached, views, ends, out)

    def _observe_again(
        self, step: np.ndarray, reached: list[int], views: np.ndarray, ends: int, out: tuple
    ) -> None:
        """The step's rows ``reached`` observed again towards new destinations (rewards kept)."""
        counts, values, rows = out
        again = (
            np.empty(len(reached), SEEN_COUNTS),
            np.empty(len(reached), SEEN_VALUES),
            np.empty((len(reached), OBSERVATION_SIZE), np.float32),
        )
        kernel.observe(
            self.robots_array, self.fleet, step[reached], self._rules, views, ends, again
        )
        rewards = values["reward"][reached]  # (the reward stays the one for reaching the old D)
        counts[reached], values[reached], rows[reached] = again
        values["reward"][reached] = rewards

    def _job_infos(self, infos: dict, names: list[str], final: bool) -> None:
        """Each robot's job in its info, and at the horizon the episode's scheduling metrics
        (:meth:`fleet.scheduling.board.TaskBoard.summary`; None where one is undefined, as a
        completion time with no task done: NaN would make two equal infos differ)."""
        assert self.dispatching is not None
        mine = [infos[name] for name in names]
        self.dispatching.add_infos(mine, self._id_list)
        if final:
            found = self.dispatching.summary(self.max_cycles).items()
            summary = {key: None if math.isnan(value) else value for key, value in found}
            for info in mine:
                info["scheduling"] = summary

    def _next_destination(self, i: int, here: tuple[int, int]) -> tuple[int, int]:
        """Lifelong mode: the destination after the one robot ``i`` reached at ``here``, from
        its list, then from the seeded generator over the task cells."""
        tasks, done = self.scenario.robots[i].tasks, int(self.fleet[i]["tasks_done"])
        if done <= len(tasks):
            return tasks[done - 1]
        return next_task(self._task_cells, here, self._task_rng)

    def _route_lengths(self, step: np.ndarray) -> list[RouteLengths]:
        """Every live robot's route lengths, for the infos of an env with ``route_info``."""
        out = np.empty((len(step), 3), np.int64)
        kernel.all_route_lengths(self.robots_array, self.known, step, self.world, self.cache, out)
        return [RouteLengths(*(None if k < 0 else k for k in row)) for row in out.tolist()]

    # --- what a caller may read and do -----------------------------------------------------

    def percept(self, info: dict[str, Any]) -> Percept:
        """The single robot's percept from a robot's info: how our policies read a step. BL, DRD
        and DRC come from ``info["inputs"]`` in full precision (the observation's float32 would
        not reproduce the single-robot runs bit for bit)."""
        bl, drd, drc = info["inputs"]
        return Percept(  # by position: our training loops make one per robot a step
            bl, drd, drc, bool(info["at_station"]), info["drain_per_step"], info.get("routes")
        )

    def state(self) -> np.ndarray:
        if not self.stations:
            raise RuntimeError("call reset() before state(): the episode has not begun")
        robots, fleet = self.robots_array, self.fleet
        x, y = np.divmod(robots["position"], self.size)
        alive = np.zeros(len(robots))
        alive[self._ids] = 1.0
        per_robot = np.column_stack((x, y, robots["level"], fleet["status"], alive))
        per_station = [(s.queue_length, s.chargers_in_use) for s in self.stations]
        tasks = () if self.dispatching is None else self.dispatching.board.counts()
        parts = (per_robot.ravel(), np.ravel(per_station), tasks)
        return np.concatenate(parts).astype(np.float32)

    def charge_robot(self, name: str, level: float) -> None:
        """Set robot ``name``'s battery to ``level`` between steps, as a charger would leave
        it (for tests and what-if studies: the robot's episode goes on from there)."""
        core.charge_robot(self.robots_array, self.possible_agents.index(name), float(level))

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

    def __getstate__(self) -> dict[str, Any]:
        for station in self.stations:  # first: SimPy's queue would fail with no reason given
            station.check_copyable()
        return {name: value for name, value in self.__dict__.items() if name != "_views"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._views = self._make_views()  # (views of this env, not of the one copied)


def parallel_env(
    scenario: Any = None,
    max_cycles: int | None = None,
    render_mode: str | None = None,
    route_info: bool = False,
    agents: list[AgentConfig] | None = None,
) -> FleetEnv:
    """The fleet as a PettingZoo ``ParallelEnv``; the arguments are :class:`FleetEnv`'s."""
    return FleetEnv(scenario, max_cycles, render_mode, route_info, agents)
