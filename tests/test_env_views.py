"""What a caller sees of the fleet between steps: ``env.robots`` (read-only views of the env's
arrays), ``env.state()``, the stations and the last step's infos always agree; a view kept
from long ago reads the robot as it is now; a view cannot be written; ``env.charge_robot``
sets a battery (and the steps after go on from it); reading changes nothing that follows.

Also the behaviour the old compiled step's tests checked through it, now of the one step:
lifelong tasks, destinations on station cells, a lone robot, route lengths in the infos, a
small route cache, copies, and the stations' records of the visits.
"""

from __future__ import annotations

import copy
import math
import pickle
from dataclasses import astuple
from typing import Any

import numpy as np
import pytest
from conftest import DISCIPLINES, assert_same, fleet_scenario
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from arp_agent.core.robots import distance
from arp_agent.core.routes import ALL_KNOWN, ENTRY, GROWN, META
from fleet.env import STATUSES, FleetEnv, RobotView

AT_STATION = ("queued", "charging", "charged")
VISIT_STATUS = {"queued": "queued", "charging": "charging", "done": "charged"}
"""A robot's status by the state of its visit under way (SimPy's truth)."""
FINISHED = ("done", "depleted")
ATTRIBUTES = (
    "position",
    "destination",
    "start",
    "station",
    "station_cell",
    "level",
    "status",
    "session",
    "wait",
    "arrivals",
    "tasks_done",
    "known",
    "config",
    "name",
)
"""Every attribute a :class:`RobotView` shows."""

COPIED = [a for a in ATTRIBUTES if a not in ("session", "config")]
"""What a copy's views read alike (a copy's sessions and configs are its own objects)."""

Outputs = tuple[Any, ...]


# --- scenarios -------------------------------------------------------------------------------


def queues(seed: int = 0, n: int = 6, **kwargs: Any) -> dict[str, Any]:
    """A fleet sharing one slow charger (5 % a tick): robots queue."""
    kwargs.setdefault("charge_model", {"model": "linear", "rate": 5.0})
    return fleet_scenario(n, chargers=1, seed=seed, max_steps=150, **kwargs)


def lifelong_scenario(n: int, seed: int, **kwargs: Any) -> dict[str, Any]:
    """:func:`fleet_scenario` in lifelong mode, robot 0 with a list of tasks (one of them on
    a station's cell), the others' drawn."""
    scenario = fleet_scenario(n, seed=seed, **kwargs)
    scenario["episode"] = {"mode": "lifelong", "horizon": 300, "task_seed": seed}
    robots, station = scenario["robots"], scenario["stations"][0]["position"]
    robots[0]["tasks"] = [robots[-1]["start"], station, robots[0]["start"]]
    return scenario


def two_stations(seed: int = 0, n: int = 6) -> dict[str, Any]:
    """Two slow stations of one charger each, chosen by ``least_queued``."""
    scenario = fleet_scenario(
        n,
        chargers=1,
        seed=seed,
        n_stations=2,
        charge_model={"model": "linear", "rate": 5.0},
        max_steps=150,
    )
    scenario["station_choice"] = "least_queued"
    return scenario


def shared_cells_scenario(seed: int) -> dict[str, Any]:
    """Destinations on station cells (the robots' own and others'), the rest random."""
    scenario = fleet_scenario(6, chargers=1, seed=seed, size=7, n_stations=2, drain=3.0)
    stations = [s["position"] for s in scenario["stations"]]
    for k, robot in enumerate(scenario["robots"][:4]):
        robot["destination"] = stations[k % 2]
    return scenario


# --- reading the env ---------------------------------------------------------------------


def random_actions(env: FleetEnv, rng: np.random.Generator, p_a2: float = 0.4) -> dict:
    return {a: int(rng.random() < p_a2) for a in env.agents}


class Watcher:
    """Checks, after the reset and after every step, that the views, ``state()``, the
    stations and the infos agree; remembers what it saw, so that a test can say its
    episodes covered what it is about (queues, tasks, both stations)."""

    def __init__(self, env: FleetEnv) -> None:
        self.env = env
        self.known: dict[str, frozenset] = {}
        self.statuses: set[str] = set()
        self.stations_used: set[int] = set()
        self.tasks: int = 0
        self.destinations: dict[str, list[tuple[int, int]]] = {}
        """Each robot's destinations this episode, in order."""
        self.episodes: list[dict[str, list[tuple[int, int]]]] = []
        """:attr:`destinations` of every episode so far."""
        self.tasks_done: dict[str, int] = {}
        self.exempted = 0
        """Steps a robot was let off the status-by-visit check (see :meth:`step`)."""
        self.checks = 0

    def reset(self, observations: dict, infos: dict) -> None:
        env = self.env
        obstacles = env.obstacles
        for i, (name, spec) in enumerate(
            zip(env.possible_agents, env.scenario.robots, strict=True)
        ):
            view = env.robots[name]
            assert view.position == view.start == spec.start, name
            assert view.destination == spec.destination, name
            assert (view.level, view.status, view.wait) == (
                view.config.battery.capacity,
                "moving",
                0,
            )
            assert (view.arrivals, view.tasks_done, view.session) == (0, 0, None)
            full = view.config.sensing == "full"
            assert view.known == (frozenset(obstacles) if full else frozenset()), name
            assert view.config == env.robot_agents[i] and view.name == name
            self.known[name] = view.known
            self.tasks_done[name] = 0
        self.destinations = {name: [env.robots[name].destination] for name in env.possible_agents}
        self.episodes.append(self.destinations)
        self.check(observations, infos, "reset")

    def step(self, outputs: Outputs, where: str) -> None:
        observations, _, terminations, truncations, infos = outputs
        env = self.env
        # A lifelong robot whose D was its station's cell, reached this step: its status is
        # "charged" even while SimPy has it queued or charging, until the next step (a bug,
        # of the old env too: see test_a_lifelong_robot_at_d_on_its_station_shows_its_visit).
        exempt = {
            name
            for name in infos
            if env.robots[name].tasks_done > self.tasks_done[name]
            and env.robots[name].session is not None
        }
        self.exempted += len(exempt)
        for name, info in infos.items():
            view = env.robots[name]
            known = view.known
            assert known >= self.known[name], f"{where}, {name}: forgot an obstacle"
            assert len(known - self.known[name]) == info["bumps"], f"{where}, {name}"
            assert known <= env.obstacles, f"{where}, {name}: knows a free cell as an obstacle"
            self.known[name] = known
            if terminations[name] or truncations[name]:
                assert name not in env.agents, f"{where}, {name}"
            else:
                assert name in env.agents and view.status not in FINISHED, f"{where}, {name}"
            if view.destination != self.destinations[name][-1]:
                assert env.lifelong, f"{where}, {name}: D changed in a single-task episode"
                assert view.start == view.position, f"{where}, {name}: a task from elsewhere"
                self.destinations[name].append(view.destination)
            self.tasks = max(self.tasks, view.tasks_done)
            self.tasks_done[name] = view.tasks_done
        for name in set(env.possible_agents) - set(infos):  # finished before: nothing changes
            assert env.robots[name].known == self.known[name], f"{where}, {name}"
        self.check(observations, infos, where, exempt)

    def check(
        self, observations: dict, infos: dict, where: str, exempt: frozenset | set = frozenset()
    ) -> None:
        env = self.env
        n = len(env.possible_agents)
        state = env.state()
        assert state.dtype == np.float32
        for i, name in enumerate(env.possible_agents):
            view = env.robots[name]
            x, y = view.position
            alive = name in env.agents
            row = (x, y, view.level, STATUSES.index(view.status), float(alive))
            assert state[5 * i : 5 * i + 5].tolist() == np.float32(row).tolist(), f"{where}, {name}"
            assert view.station_cell == env.station_cells[view.station], f"{where}, {name}"
            assert 0.0 <= view.level <= view.config.battery.capacity
            session = view.session
            if session is not None:  # a visit under way: at its station, and SimPy says so
                assert view.status in AT_STATION, f"{where}, {name}: {view.status}"
                assert view.position == view.station_cell, f"{where}, {name}"
                assert name in env.stations[view.station], f"{where}, {name}"
                assert session.state in VISIT_STATUS, f"{where}, {name}"
                if name not in exempt:
                    assert view.status == VISIT_STATUS[session.state], f"{where}, {name}"
            else:
                assert view.status in ("moving", *FINISHED), f"{where}, {name}: {view.status}"
            if view.status in FINISHED:
                assert not alive and session is None, f"{where}, {name}"
            self.statuses.add(view.status)
            if view.status in AT_STATION:
                self.stations_used.add(view.station)
        for name, info in infos.items():
            view = env.robots[name]
            where_ = f"{where}, {name}"
            assert view.position == info["position"], where_
            assert view.level == info["battery"] == info["inputs"][0], where_
            assert view.status == info["status"], where_
            assert view.wait == info["wait"], where_
            assert view.arrivals == info["arrivals"], where_
            assert view.tasks_done == info["tasks_done"], where_
            assert view.station == info["station"], where_
            assert info["at_station"] == (view.position == view.station_cell), where_
            assert info["drain_per_step"] == view.config.battery.drain_per_step, where_
            observation = observations[name]
            assert observation[:3].tolist() == np.float32(info["inputs"]).tolist(), where_
            queued, in_use, chargers = env.stations[view.station].occupancy()
            view_row = np.float32([min(queued / n, 1.0), (chargers - in_use) / chargers])
            assert observation[3:].tolist() == view_row.tolist(), where_
        for k, station in enumerate(env.stations):
            here = [v for v in env.robots.values() if v.station == k]
            statuses = [
                VISIT_STATUS[v.session.state] if v.name in exempt else v.status for v in here
            ]
            assert station.queue_length == statuses.count("queued"), f"{where}, station {k}"
            assert station.chargers_in_use == statuses.count("charging"), f"{where}, station {k}"
            visiting = {v.name for v in here if v.session is not None}
            assert set(station.sessions) == visiting, f"{where}, station {k}"
            assert state[5 * n + 2 * k : 5 * n + 2 * k + 2].tolist() == [
                station.queue_length,
                station.chargers_in_use,
            ]
        self.checks += 1


def watched_episodes(
    scenario: dict[str, Any],
    seed: int,
    steps: int,
    *,
    p_a2: float = 0.4,
    route_info: bool = False,
) -> Watcher:
    """Episodes of ``scenario`` for ``steps`` steps in all (reset as they end), random
    actions from ``seed``, every step checked by a :class:`Watcher`."""
    env = FleetEnv(scenario, route_info=route_info)
    watcher = Watcher(env)
    rng = np.random.default_rng(seed)
    watcher.reset(*env.reset(seed=seed))
    for t in range(steps):
        if not env.agents:
            watcher.reset(*env.reset())
        watcher.step(env.step(random_actions(env, rng, p_a2)), f"step {t}")
    return watcher


# --- (1) views, state, stations and infos agree ----------------------------------------------


@pytest.mark.parametrize("seed", [0, 3, 4])
def test_views_state_and_infos_agree_while_robots_queue(seed: int) -> None:
    watcher = watched_episodes(queues(seed), seed, 400, p_a2=0.6)
    assert set(AT_STATION) <= watcher.statuses  # queues formed, robots charged in turn
    assert watcher.statuses & set(FINISHED)


@pytest.mark.parametrize("discipline", DISCIPLINES)
def test_views_state_and_infos_agree_under_each_discipline(discipline: str) -> None:
    watcher = watched_episodes(queues(3, n=8, discipline=discipline), 3, 300, p_a2=0.6)
    assert {"queued", "charging"} <= watcher.statuses


@pytest.mark.parametrize("seed", [0, 1])
def test_views_state_and_infos_agree_in_a_lifelong_episode(seed: int) -> None:
    scenario = lifelong_scenario(4, seed=seed, chargers=1, drain=1.5)
    watcher = watched_episodes(scenario, seed, 400, p_a2=0.2)
    assert watcher.tasks >= 2  # tasks after the first in one episode: the lifelong rule ran
    assert watcher.exempted >= 1  # (robot_0 reached its task on the station's cell)
    # robot_0 follows its task list, from where it reached the D before.
    tasks = [tuple(c) for c in scenario["robots"][0]["tasks"]]
    visited = watcher.episodes[0]["robot_0"]
    assert len(visited) > 1
    assert visited[1 : 1 + len(tasks)] == tasks[: len(visited) - 1]


@pytest.mark.parametrize("seed", [0, 1])
def test_views_state_and_infos_agree_with_two_stations_least_queued(seed: int) -> None:
    watcher = watched_episodes(two_stations(seed), seed, 400, p_a2=0.5)
    assert watcher.stations_used == {0, 1}  # robots charged at both


@pytest.mark.parametrize("seed", range(3))
def test_views_state_and_infos_agree_with_destinations_on_station_cells(seed: int) -> None:
    scenario = shared_cells_scenario(seed)
    scenario["station_choice"] = "least_queued"
    watched_episodes(scenario, seed, 200, route_info=True)


def test_views_state_and_infos_agree_for_one_robot() -> None:
    watcher = watched_episodes(fleet_scenario(1, seed=1), 1, 120)
    assert watcher.checks > 120  # (every step and every reset)


def test_robots_with_settings_of_their_own_agree_too() -> None:
    """Robots whose APF settings, planner, drain or sensing differ from the others'."""
    scenario = fleet_scenario(6, chargers=1, seed=3, size=9)
    scenario["robots"][0]["agent"] = {"apf": {"rho0": 3.0}}
    scenario["robots"][1]["agent"] = {"planner": "shortest"}
    scenario["robots"][2]["agent"] = {"battery": {"drain_per_step": 7.0}}
    scenario["robots"][3]["agent"] = {"sensing": "full"}
    watched_episodes(scenario, 3, 300, route_info=True)


def test_a_large_grid_with_many_robots_agrees() -> None:
    """48 robots on 64x64 with four stations: long routes, crowds, many maps."""
    scenario = fleet_scenario(48, chargers=2, size=64, seed=5, n_stations=4, max_steps=150)
    watcher = watched_episodes(scenario, 5, 120)
    assert "charging" in watcher.statuses


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(2, 10),
    size=st.integers(5, 12),
    stations=st.integers(1, 3),
    chargers=st.integers(1, 3),
    discipline=st.sampled_from(DISCIPLINES),
    charge_model=st.sampled_from(["instant", "linear", "cccv"]),
    least_queued=st.booleans(),
    full_sensing=st.booleans(),
    lifelong=st.booleans(),
    route_info=st.booleans(),
)
def test_random_fleets_agree(
    seed: int,
    n: int,
    size: int,
    stations: int,
    chargers: int,
    discipline: str,
    charge_model: str,
    least_queued: bool,
    full_sensing: bool,
    lifelong: bool,
    route_info: bool,
) -> None:
    make = lifelong_scenario if lifelong else fleet_scenario
    try:
        scenario = make(
            n,
            chargers=chargers,
            discipline=discipline,
            charge_model=charge_model,
            size=size,
            seed=seed,
            n_stations=stations,
            drain=float(1 + seed % 9),
        )
    except ValueError:  # too few free cells for this many robots
        return
    if least_queued:
        scenario["station_choice"] = "least_queued"
    if full_sensing:
        scenario["agent"]["sensing"] = "full"
    scenario["agent"]["reward"] = {"depleted": -5.0 - seed % 3, "reached": 2.0 + seed % 5}
    watched_episodes(scenario, seed, 150, route_info=route_info)


def test_a_lifelong_robot_at_d_on_its_station_shows_its_visit() -> None:
    """robot_0's second task is its station's cell: it moves in with 66 % left at the 45th
    step and SimPy puts it on the charger; its status says so (not "charged", which is
    "at the station and full")."""
    scenario = lifelong_scenario(4, seed=0, chargers=1, drain=1.5)
    env = FleetEnv(scenario)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    for _ in range(44):
        env.step(random_actions(env, rng, 0.2))
    view = env.robots["robot_0"]
    assert (view.destination, view.tasks_done) == (view.station_cell, 2)  # the setting
    _, _, _, _, infos = env.step(random_actions(env, rng, 0.2))
    assert view.tasks_done == 3 and view.position == view.station_cell  # reached, arrived
    assert (view.session.state, view.level) == ("charging", 66.0)
    assert env.stations[view.station].chargers_in_use == 1
    assert infos["robot_0"]["status"] == view.status == "charging"


# --- (2) a view is never stale ---------------------------------------------------------------


def test_a_view_kept_from_before_reads_the_robot_as_it_is_now() -> None:
    env = FleetEnv(queues(1))
    env.reset(seed=1)
    kept = {name: env.robots[name] for name in env.possible_agents}
    at_start = {name: (v.position, v.level) for name, v in kept.items()}
    rng = np.random.default_rng(1)
    last: dict[str, dict] = {}
    for t in range(40):
        if not env.agents:
            break
        last.update(env.step(random_actions(env, rng))[4])
        if t % 10 != 9:
            continue
        for name, view in kept.items():
            assert env.robots[name] is view  # one view a robot, for the env's life
            info = last[name]
            seen = (view.position, view.level, view.status, view.wait, view.arrivals)
            assert seen == (
                info["position"],
                info["battery"],
                info["status"],
                info["wait"],
                info["arrivals"],
            ), f"step {t}, {name}"
            assert (view.tasks_done, view.station) == (info["tasks_done"], info["station"])
    moved = [name for name, v in kept.items() if (v.position, v.level) != at_start[name]]
    assert moved  # the views did follow the robots
    # And the next episode: the same views read its start.
    env.reset(seed=2)
    for name, spec in zip(env.possible_agents, env.scenario.robots, strict=True):
        assert (kept[name].position, kept[name].level) == (spec.start, 100.0)
        assert kept[name].status == "moving" and kept[name].known == frozenset()


def test_a_views_repr_reads_the_robot_now() -> None:
    env = FleetEnv(queues(0, n=2))
    env.reset(seed=0)
    view = env.robots["robot_0"]
    before = repr(view)
    assert before.startswith("RobotView(robot_0: moving at") and "BL 100" in before
    env.step(dict.fromkeys(env.agents, 0))
    assert repr(view) != before and str(view.position) in repr(view)


# --- (3) a view cannot be written ------------------------------------------------------------


@pytest.mark.parametrize("attribute", [*ATTRIBUTES, "navigator", "tasks", "heading", "_env"])
def test_writing_a_view_attribute_raises_and_changes_nothing(attribute: str) -> None:
    env = FleetEnv(queues(0, n=3))
    env.reset(seed=0)
    env.step(dict.fromkeys(env.agents, 1))
    view = env.robots["robot_1"]
    before = (env.state().tobytes(), env.robots_array.tobytes(), env.fleet.tobytes())
    reads = {a: getattr(view, a) for a in ATTRIBUTES}
    for value in (reads.get(attribute), 0, None):
        with pytest.raises(AttributeError, match=rf"robot_1's {attribute} is read-only"):
            setattr(view, attribute, value)
    assert (env.state().tobytes(), env.robots_array.tobytes(), env.fleet.tobytes()) == before
    assert {a: getattr(view, a) for a in ATTRIBUTES} == reads
    assert not hasattr(view, "navigator")


def test_a_view_attribute_cannot_be_deleted() -> None:
    """A read-only view stays whole: ``del`` of any attribute is refused as well."""
    env = FleetEnv(queues(0, n=2))
    env.reset(seed=0)
    view = env.robots["robot_0"]
    for attribute in [*ATTRIBUTES, "_env", "_i"]:
        with pytest.raises(AttributeError):
            delattr(view, attribute)
    assert view.name == "robot_0" and view.position == env.scenario.robots[0].start


# --- (4) charge_robot ---------------------------------------------------------------------


def rows(n: int = 3, drain: float = 4.0) -> dict[str, Any]:
    """Robots each along a row of its own on an empty 8x8 grid (rows 0, 2, 4...), the
    station out of their way: nobody blocks anybody."""
    return {
        "name": "rows",
        "grid": {"size": 8, "obstacles": []},
        "robots": [{"start": [0, 2 * k], "destination": [7, 2 * k]} for k in range(n)],
        "stations": [{"position": [0, 7]}],
        "agent": {"battery": {"drain_per_step": drain}, "sensing": "full", "planner": "shortest"},
        "training": {"max_steps": 100},
    }


def test_charge_robot_sets_the_battery_and_the_next_steps_go_on_from_it() -> None:
    env = FleetEnv(rows(3, drain=4.0))
    env.reset(seed=2)
    env.step(dict.fromkeys(env.agents, 0))
    name = "robot_0"
    view = env.robots[name]
    env.charge_robot(name, 50.0)
    assert view.level == 50.0 and env.state()[2] == 50.0  # at once, before any step
    for moves in range(1, 4):
        observations, rewards, _, _, infos = env.step(dict.fromkeys(env.agents, 0))
        info = infos[name]
        assert info["step"] == "move", info  # (no obstacles; nobody in its way, on this map)
        assert info["battery"] == 50.0 - 4.0 * moves == view.level  # the drains count again
        assert observations[name][0] == np.float32(info["battery"])
        assert info["inputs"][0] == info["battery"]
    # A robot charged to full mid-way, and one emptied: the next move depletes it.
    env.charge_robot("robot_1", 100.0)
    env.charge_robot("robot_2", 0.0)
    assert env.robots["robot_2"].level == 0.0
    _, rewards, terminations, _, infos = env.step(dict.fromkeys(env.agents, 0))
    assert infos["robot_1"]["battery"] == 96.0
    assert infos["robot_2"]["status"] == "depleted" and terminations["robot_2"]
    assert rewards["robot_2"] < rewards["robot_1"]  # the depletion penalty


def test_charge_robot_changes_what_a_policy_reads() -> None:
    """The observation after a charge follows the charged battery, not the one before."""
    scenario = rows(2, drain=3.0)
    outs = []
    for level in (None, 10.0):
        env = FleetEnv(scenario)
        env.reset(seed=4)
        env.step(dict.fromkeys(env.agents, 0))
        if level is not None:
            env.charge_robot("robot_1", level)
        outs.append(env.step(dict.fromkeys(env.agents, 0)))
    (obs_a, rew_a, *_, inf_a), (obs_b, rew_b, *_, inf_b) = outs
    assert inf_a["robot_1"]["battery"] == 94.0 and inf_b["robot_1"]["battery"] == 7.0
    assert obs_a["robot_1"][0] != obs_b["robot_1"][0]
    assert (rew_a["robot_1"], rew_b["robot_1"]) == (0.0, -1.0)  # eq 12 reads BL: very low
    np.testing.assert_array_equal(obs_a["robot_0"], obs_b["robot_0"])  # the other one: as it was


@pytest.mark.parametrize("level", [-1.0, -1e-9, 100.000001, 150.0, math.inf, -math.inf, math.nan])
def test_charge_robot_refuses_a_level_outside_0_and_the_capacity(level: float) -> None:
    env = FleetEnv(queues(0, n=2))
    env.reset(seed=0)
    env.step(dict.fromkeys(env.agents, 0))
    before = (env.robots_array.tobytes(), env.state().tobytes())
    with pytest.raises(ValueError, match="between 0 and the battery's capacity"):
        env.charge_robot("robot_0", level)
    assert (env.robots_array.tobytes(), env.state().tobytes()) == before


def test_charge_robot_reads_each_robots_capacity() -> None:
    scenario = fleet_scenario(2, seed=0)
    scenario["robots"][1]["agent"] = {"battery": {"capacity": 40.0}}
    env = FleetEnv(scenario)
    env.reset(seed=0)
    env.charge_robot("robot_1", 40.0)  # its full level
    with pytest.raises(ValueError, match="capacity"):
        env.charge_robot("robot_1", 41.0)
    env.charge_robot("robot_0", 41.0)
    assert (env.robots["robot_0"].level, env.robots["robot_1"].level) == (41.0, 40.0)


# --- (5) reading changes nothing ------------------------------------------------------------


def read_everything(env: FleetEnv) -> None:
    """What a curious caller may read between steps (all of it thrown away)."""
    env.state()
    for view in env.robots.values():
        for attribute in ATTRIBUTES:
            getattr(view, attribute)
        repr(view)
        session = view.session
        if session is not None:
            _ = (session.level, session.wait, session.state, session.full, session.percent)
    for station in env.stations:
        _ = (station.queue_length, station.chargers_in_use, station.free_chargers)
        station.occupancy()
        for session in station.sessions.values():
            _ = (session.level, session.wait, session.charge_time, session.queue_position)


def rollout(scenario: dict, seed: int, steps: int, reads: bool, **kwargs: Any) -> list[Outputs]:
    env = FleetEnv(scenario, **kwargs)
    rng = np.random.default_rng(seed)
    records: list[Outputs] = [env.reset(seed=seed)]
    for _ in range(steps):
        if not env.agents:
            if reads:
                read_everything(env)
            records.append(env.reset())
        if reads:
            read_everything(env)
        records.append(env.step(random_actions(env, rng)))
    records.append((env.state(), env.rng.bit_generator.state))
    return records


@pytest.mark.parametrize(
    ("make", "kwargs"),
    [
        (lambda: queues(2), {}),
        (lambda: lifelong_scenario(4, seed=1, chargers=1, drain=1.5), {}),
        (lambda: two_stations(1), {"route_info": True}),
        (lambda: {**shared_cells_scenario(4), "station_choice": "least_queued"}, {}),
    ],
    ids=["queues", "lifelong", "two-stations", "shared-cells"],
)
def test_reading_between_steps_changes_nothing_that_follows(make, kwargs: dict) -> None:
    scenario = make()
    quiet = rollout(scenario, 7, 250, reads=False, **kwargs)
    assert_same(rollout(scenario, 7, 250, reads=True, **kwargs), quiet)


def test_route_info_changes_nothing_but_the_infos_routes() -> None:
    """Route lengths are planned for the infos and held: the episode is the same without."""
    scenario = two_stations(2)
    plain = rollout(scenario, 3, 250, reads=False)
    with_routes = rollout(scenario, 3, 250, reads=False, route_info=True)
    for record in with_routes[:-1]:
        for info in record[-1].values():
            assert set(astuple(info.pop("routes"))) <= {None} | set(range(10_000))
    assert_same(with_routes, plain)


# --- what the old compiled step's tests checked, of the one step ----------------------------


def test_route_lengths_in_the_infos_are_moves_along_the_routes() -> None:
    scenario = lifelong_scenario(6, seed=6, chargers=1, n_stations=2, drain=2.0)
    scenario["station_choice"] = "least_queued"
    env = FleetEnv(scenario, route_info=True)
    rng = np.random.default_rng(6)
    _, infos = env.reset(seed=6)
    lengths = [info["routes"] for info in infos.values()]
    before = infos
    followed = 0
    for _ in range(300):
        if not env.agents:
            break
        actions = random_actions(env, rng, 0.0)  # a1 only: each move one step along to D
        infos = env.step(actions)[4]
        for name, info in infos.items():
            lengths.append(info["routes"])
            was, now = before[name]["routes"], info["routes"]
            same_task = env.robots[name].tasks_done == before[name]["tasks_done"]
            if info["step"] == "move" and info["bumps"] == 0 and same_task:
                # One move along the route held: one move fewer to go.
                assert now.to_destination == was.to_destination - 1, (name, was, now)
                followed += 1
        before = {**before, **infos}
    assert {type(moves) for row in lengths for moves in astuple(row)} == {int}
    assert max(row.to_destination for row in lengths) > 0
    assert followed > 50


def test_a_lone_live_robot_is_granted_its_moves() -> None:
    scenario = {
        "name": "lone",
        "grid": {"size": 5, "obstacles": []},
        "robots": [
            {"start": [0, 0], "destination": [4, 4]},
            {"start": [2, 2], "destination": [2, 3]},
        ],
        "stations": [{"position": [4, 0], "chargers": 1, "charge_model": {"model": "instant"}}],
        "training": {"max_steps": 80},
    }
    env = FleetEnv(scenario)
    env.reset(seed=0)
    env.step({"robot_0": 0, "robot_1": 0})  # robot_1 reaches D
    assert env.agents == ["robot_0"] and env.robots["robot_1"].status == "done"
    for _ in range(7):
        infos = env.step({"robot_0": 0})[4]
        assert infos["robot_0"]["step"] == "move"
    assert env.robots["robot_0"].position == (4, 4) and not env.agents


@pytest.mark.parametrize(
    "copy_of", [copy.deepcopy, lambda env: pickle.loads(pickle.dumps(env))], ids=["deep", "pickle"]
)
def test_a_copy_goes_on_as_the_original(copy_of) -> None:
    scenario = fleet_scenario(6, chargers=2, charge_model="instant", seed=4, max_steps=300)
    env = FleetEnv(scenario)
    rng = np.random.default_rng(4)
    env.reset(seed=4)
    for _ in range(25):
        env.step(random_actions(env, rng))
    copied = copy_of(env)
    assert copied.robots["robot_0"] is not env.robots["robot_0"]
    for t in range(60):
        if not env.agents:
            break
        actions = random_actions(env, rng)
        assert_same(env.step(actions), copied.step(actions), f"step {t}")
        for name in env.possible_agents:  # the copy's views read the copy
            ours, theirs = env.robots[name], copied.robots[name]
            assert [getattr(ours, a) for a in COPIED] == [getattr(theirs, a) for a in COPIED]
    assert_same(env.state(), copied.state())


def test_the_stations_hold_the_visits_levels_as_plain_floats() -> None:
    env = FleetEnv(queues(9, n=6))
    rng = np.random.default_rng(9)
    env.reset(seed=9)
    for _ in range(150):
        if not env.agents:
            break
        env.step(random_actions(env, rng, 0.5))
    visits = [s for station in env.stations for s in station.stats.sessions]
    assert visits
    for s in visits:  # a visit under way (its session) or over (its frozen record)
        if hasattr(s, "level"):
            assert {type(s.initial_level), type(s.capacity), type(s.level)} == {float}
        assert type(s.record().energy) is float
        assert s.robot in env.possible_agents


def test_the_distance_of_eq_10_11_is_math_dist() -> None:
    """Eq 10-11's distances: ``math.dist`` of two cells, the correctly rounded root, for
    every offset on a 64x64 grid."""
    size = 64
    for x in range(size):
        for y in range(size):
            assert distance(0, x * size + y, size) == math.dist((0, 0), (x, y)), (x, y)
            assert distance(x * size + y, 0, size) == math.dist((0, 0), (x, y)), (x, y)


def tiny_cache(n_cells: int) -> tuple[np.ndarray, ...]:
    """A route cache with 16 slots a table and a ring of two routes' room: plans are
    forgotten and planned again all the time."""
    entries = np.zeros(16, ENTRY)
    entries["map"] = -1
    grown = np.zeros(16, GROWN)
    grown["map"] = -1
    meta = np.zeros(1, META)
    meta[0]["maps"] = ALL_KNOWN + 1
    return entries, grown, np.zeros(2 * n_cells, np.int32), meta


@pytest.mark.parametrize("route_info", [False, True])
def test_a_cache_that_forgets_plans_gives_the_same_episodes(route_info: bool) -> None:
    """Plans are pure: a cache too small to keep them (overwritten ring, full tables) makes
    them again, the same."""
    scenario = lifelong_scenario(8, seed=12, chargers=1, size=12, drain=1.5)
    expected = rollout(scenario, 12, 300, reads=False, route_info=route_info)
    env = FleetEnv(scenario, route_info=route_info)
    env.cache = tiny_cache(env.size**2)
    rng = np.random.default_rng(12)
    got: list[Outputs] = [env.reset(seed=12)]
    for _ in range(300):
        if not env.agents:
            got.append(env.reset())
        got.append(env.step(random_actions(env, rng)))
    got.append((env.state(), env.rng.bit_generator.state))
    assert env.cache[3][0]["wrap"] > 10  # (the ring went round and round)
    assert_same(got, expected)


def test_robot_view_is_exported() -> None:
    env = FleetEnv(queues(0, n=2))
    assert all(type(v) is RobotView for v in env.robots.values())
    assert list(env.robots) == env.possible_agents
