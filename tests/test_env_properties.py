"""Properties of every fleet episode, on random scenarios and random actions (hypothesis).

Each example draws a fleet (size, chargers, stations, discipline, charge model, map seed), an
env seed and an action seed, plays one whole episode and checks one family of invariants at
every step: cells, chargers, batteries, statuses, the clock, energy, moves.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import Any

import numpy as np
from conftest import CHARGE_MODELS, DISCIPLINES, fleet_scenario
from hypothesis import given, settings
from hypothesis import strategies as st

from fleet.env import STATUSES, FleetEnv

MODELS = {**CHARGE_MODELS, "slow": {"model": "linear", "rate": 5.0}}
"""The charge models drawn; a slow one makes long queues."""
AT_STATION = ("queued", "charging", "charged")
FINISHED = ("done", "depleted")
EPS = 1e-9


@dataclass(frozen=True)
class Case:
    """One drawn episode: the fleet, the env seed, the action seed and how often a2 is taken."""

    n: int
    chargers: int
    stations: int
    discipline: str
    model: str
    drain: float
    size: int
    map_seed: int
    seed: int
    action_seed: int
    p_a2: float


cases = st.builds(
    Case,
    n=st.integers(1, 8),
    chargers=st.sampled_from([1, 1, 2, 3]),
    stations=st.integers(1, 2),
    discipline=st.sampled_from(DISCIPLINES),
    model=st.sampled_from(list(MODELS)),
    drain=st.sampled_from([2.0, 4.0, 6.5]),
    size=st.integers(6, 10),
    map_seed=st.integers(0, 2**16),
    seed=st.integers(0, 2**32 - 1),
    action_seed=st.integers(0, 2**32 - 1),
    p_a2=st.sampled_from([0.0, 0.3, 0.5, 0.8, 1.0]),
)


@dataclass
class Step:
    """What one ``step`` did, with everything read from the env right after it."""

    t: int
    actions: dict[str, int]
    before: dict[str, dict[str, Any]]
    """Each robot live before the step: its info from the step before (or the reset)."""
    observations: dict[str, np.ndarray]
    terminations: dict[str, bool]
    truncations: dict[str, bool]
    infos: dict[str, dict[str, Any]]
    agents: list[str]
    """``env.agents`` after the step."""
    statuses: dict[str, str]
    """Every possible robot's status after the step."""
    stations: list[tuple[int, int, int]]
    """Each station's (chargers, chargers in use, queue length) after the step."""
    now: float
    cycles: int
    state: np.ndarray


@dataclass
class Episode:
    env: FleetEnv
    reset_observations: dict[str, np.ndarray]
    reset_infos: dict[str, dict[str, Any]]
    steps: list[Step]

    @property
    def plain_cells(self) -> set[tuple[int, int]]:
        """Cells at most one robot may hold: neither a station nor a destination."""
        cells = {(x, y) for x in range(self.env.size) for y in range(self.env.size)}
        return cells - set(self.env.shared_cells)


def play(case: Case) -> Episode:
    scenario = fleet_scenario(
        case.n,
        chargers=case.chargers,
        discipline=case.discipline,
        charge_model=MODELS[case.model],
        drain=case.drain,
        size=case.size,
        seed=case.map_seed,
        n_stations=case.stations,
    )
    env = FleetEnv(scenario)
    rng = np.random.default_rng(case.action_seed)
    observations, infos = env.reset(seed=case.seed)
    episode = Episode(env, observations, infos, [])
    before = dict(infos)
    while env.agents:
        actions = {a: int(rng.random() < case.p_a2) for a in env.agents}
        observations, _, terminations, truncations, infos = env.step(actions)
        episode.steps.append(
            Step(
                t=len(episode.steps) + 1,
                actions=actions,
                before={a: before[a] for a in actions},
                observations=observations,
                terminations=terminations,
                truncations=truncations,
                infos=infos,
                agents=list(env.agents),
                statuses={a: env.robots[a].status for a in env.possible_agents},
                stations=[(s.capacity, s.chargers_in_use, s.queue_length) for s in env.stations],
                now=env.sim.now,
                cycles=env.cycles,
                state=env.state(),
            )
        )
        before.update(infos)
        assert len(episode.steps) <= env.max_cycles, "the episode outlived max_cycles"
    return episode


EXAMPLES = settings(max_examples=150, deadline=None)


@EXAMPLES
@given(cases)
def test_no_two_robots_in_one_plain_cell(case: Case) -> None:
    episode = play(case)
    plain = episode.plain_cells
    positions = [episode.reset_infos] + [step.infos for step in episode.steps]
    for t, infos in enumerate(positions):
        # Robots that finish in a step moved there too: they count in that step.
        held = Counter(info["position"] for info in infos.values())
        crowded = {cell: k for cell, k in held.items() if k > 1 and cell in plain}
        assert not crowded, f"t={t}: {crowded}"


@EXAMPLES
@given(cases)
def test_stations_never_charge_more_robots_than_chargers(case: Case) -> None:
    episode = play(case)
    for step in episode.steps:
        for k, (chargers, in_use, queued) in enumerate(step.stations):
            here = [a for a in step.infos if step.infos[a]["station"] == k]  # its station then
            statuses = Counter(step.infos[a]["status"] for a in here)
            assert in_use <= chargers, f"t={step.t}, station {k}"
            assert statuses["charging"] <= chargers, f"t={step.t}, station {k}: {statuses}"
            assert statuses["charging"] == in_use, f"t={step.t}, station {k}: {statuses}"
            assert statuses["queued"] == queued, f"t={step.t}, station {k}: {statuses}"


@EXAMPLES
@given(cases)
def test_battery_stays_within_0_and_100(case: Case) -> None:
    episode = play(case)
    for step in episode.steps:
        for a, info in step.infos.items():
            assert 0.0 <= info["battery"] <= 100.0, f"t={step.t}, {a}: {info['battery']}"
            assert info["battery"] == info["inputs"][0]
            assert math.isclose(step.observations[a][0], info["battery"], rel_tol=1e-6)
            assert episode.env.observation_space(a).contains(step.observations[a])
        assert episode.env.state_space.contains(step.state)


@EXAMPLES
@given(cases)
def test_every_robot_has_one_status_and_finished_robots_stay_finished(case: Case) -> None:
    episode = play(case)
    env = episode.env
    assert all(info["status"] == "moving" for info in episode.reset_infos.values())
    finished: dict[str, str] = {}
    """Robots that terminated, and the status they ended with."""
    for step in episode.steps:
        assert set(step.actions) == set(step.infos) == set(step.observations)
        assert not set(finished) & set(step.actions), f"t={step.t}: a finished robot acted"
        for a, status in step.statuses.items():
            assert status in STATUSES
            assert step.state[5 * env.possible_agents.index(a) + 3] == STATUSES.index(status)
            assert status == finished.get(a, status), f"t={step.t}, {a} came back"
        for a, info in step.infos.items():
            assert info["status"] == step.statuses[a]
            assert (a in step.agents) == (not step.terminations[a] and not step.truncations[a])
            if not step.terminations[a]:
                assert info["status"] not in FINISHED, f"t={step.t}, {a}"
                continue
            assert info["status"] in FINISHED, f"t={step.t}, {a}"
            if info["status"] == "done":
                destination = env.scenario.robots[env.possible_agents.index(a)].destination
                assert info["position"] == destination and info["battery"] > 0
            else:
                assert info["battery"] == 0.0
            finished[a] = info["status"]
    assert episode.steps[-1].agents == []


@EXAMPLES
@given(cases)
def test_sim_clock_and_cycles_count_the_steps(case: Case) -> None:
    episode = play(case)
    for step in episode.steps:
        assert step.now == step.cycles == step.t
        truncate = step.t >= episode.env.max_cycles
        for a in step.infos:
            assert step.truncations[a] == (truncate and not step.terminations[a])
    episode.env.reset(seed=case.seed)
    assert episode.env.sim.now == episode.env.cycles == 0


@EXAMPLES
@given(cases)
def test_energy_is_spent_by_moves_and_given_by_stations(case: Case) -> None:
    episode = play(case)
    drain = episode.env.scenario.agent.battery.drain_per_step
    for step in episode.steps:
        for a, info in step.infos.items():
            was, now = step.before[a], info
            b0, b1 = was["battery"], now["battery"]
            where = f"t={step.t}, {a}: {b0} -> {b1}, {was['status']} -> {now['status']}"
            assert b1 <= 100.0 + EPS, where
            if was["position"] != now["position"]:
                spent = max(b0 - drain, 0.0)
                if now["status"] in AT_STATION:
                    # It moved onto its station and got a charger within the same tick.
                    assert now["position"] == episode.env.station_cells[now["station"]], where
                    assert b1 >= spent - EPS, where
                else:
                    assert math.isclose(b1, spent, abs_tol=EPS), where
            else:
                assert b1 >= b0 - EPS, where
                if b1 > b0 + EPS:
                    assert now["status"] in AT_STATION, where
                    assert now["position"] == episode.env.station_cells[now["station"]], where


@EXAMPLES
@given(cases)
def test_robots_move_at_most_one_cell_and_never_onto_an_obstacle(case: Case) -> None:
    episode = play(case)
    obstacles = episode.env.obstacles
    for step in episode.steps:
        for a, info in step.infos.items():
            (x0, y0), (x1, y1) = step.before[a]["position"], info["position"]
            assert abs(x1 - x0) + abs(y1 - y0) <= 1, f"t={step.t}, {a}"
            assert (x1, y1) not in obstacles
            assert 0 <= x1 < episode.env.size and 0 <= y1 < episode.env.size
            if step.before[a]["status"] in AT_STATION and step.actions[a] == 1:
                assert (x1, y1) == (x0, y0), f"t={step.t}, {a}: a2 at the station stays"


@EXAMPLES
@given(cases)
def test_no_two_robots_swap_cells(case: Case) -> None:
    episode = play(case)
    for step in episode.steps:
        moves = {
            (step.before[a]["position"], info["position"])
            for a, info in step.infos.items()
            if step.before[a]["position"] != info["position"]
        }
        swaps = {(here, there) for here, there in moves if (there, here) in moves}
        assert not swaps, f"t={step.t}: {swaps}"
