"""The fleet env against PettingZoo's own API tests, and the parts of the API they leave out.

PettingZoo's tests run on every configuration (fleet sizes, one charger or several, each queue
discipline, each charge model); any warning they raise fails the test.
"""

from __future__ import annotations

import gc
import itertools
import weakref

import gymnasium
import numpy as np
import pytest
from conftest import CHARGE_MODELS, DISCIPLINES, fleet_scenario, paper_scenario
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    render_test,
)

import fleet.env
from fleet.env import STATUSES, FleetEnv, env, parallel_env

SIZES = (1, 4, 8)
CHARGERS = (1, 3)
CONFIGS = list(itertools.product(SIZES, CHARGERS, DISCIPLINES, CHARGE_MODELS))
"""Every combination of fleet size, chargers, discipline and charge model."""
CONFIG_IDS = [f"n{n}-c{c}-{d}-{m}" for n, c, d, m in CONFIGS]
INFO_KEYS = {"position", "status", "battery", "wait", "action_mask"}


def scenario_for(n: int, chargers: int, discipline: str, model: str) -> dict:
    # The seed varies with the configuration so the grids differ too.
    return fleet_scenario(
        n, chargers=chargers, discipline=discipline, charge_model=model, seed=n + 10 * chargers
    )


def random_actions(env_: FleetEnv, rng: np.random.Generator) -> dict[str, int]:
    return {a: int(rng.integers(2)) for a in env_.agents}


# --- PettingZoo's own tests ----------------------------------------------------------------


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize(("n", "chargers", "discipline", "model"), CONFIGS, ids=CONFIG_IDS)
def test_parallel_api(n: int, chargers: int, discipline: str, model: str) -> None:
    parallel_api_test(parallel_env(scenario=scenario_for(n, chargers, discipline, model)), 40)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize(("n", "chargers", "discipline", "model"), CONFIGS, ids=CONFIG_IDS)
def test_parallel_seed(n: int, chargers: int, discipline: str, model: str) -> None:
    scenario = scenario_for(n, chargers, discipline, model)
    parallel_seed_test(lambda: parallel_env(scenario=scenario), num_cycles=40)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize(("n", "chargers", "discipline", "model"), CONFIGS, ids=CONFIG_IDS)
def test_aec_api(n: int, chargers: int, discipline: str, model: str) -> None:
    api_test(env(scenario=scenario_for(n, chargers, discipline, model)), num_cycles=40)


@pytest.mark.filterwarnings("error")
def test_max_cycles() -> None:
    max_cycles_test(fleet.env)  # builds the env with nothing but max_cycles: the demo


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("n", SIZES)
def test_render_modes(n: int) -> None:
    scenario = fleet_scenario(n, seed=n)
    size = scenario["grid"]["size"]

    def grid_lines(text: str) -> bool:
        lines = text.splitlines()
        return len(lines) > size and all(len(line) == size for line in lines[:size])

    render_test(
        lambda render_mode=None: env(scenario=scenario, render_mode=render_mode),
        custom_tests={"ansi": grid_lines},
    )


# --- what the PettingZoo tests do not check ------------------------------------------------


def test_spaces_are_the_same_object_every_call() -> None:
    env_ = FleetEnv(fleet_scenario(4))
    for a in env_.possible_agents:
        assert env_.observation_space(a) is env_.observation_space(a)
        assert env_.action_space(a) is env_.action_space(a)
        assert env_.action_space(a) == gymnasium.spaces.Discrete(2)
    assert env_.state_space is env_.state_space


@pytest.mark.parametrize(("n", "chargers", "discipline", "model"), CONFIGS, ids=CONFIG_IDS)
def test_observations_and_state_stay_in_their_spaces(
    n: int, chargers: int, discipline: str, model: str
) -> None:
    env_ = FleetEnv(scenario_for(n, chargers, discipline, model))
    rng = np.random.default_rng(0)
    observations, _ = env_.reset(seed=0)
    steps = 0
    while True:
        assert set(observations) >= set(env_.agents)
        for a, obs in observations.items():
            space = env_.observation_space(a)
            assert obs.shape == space.shape == (5,)
            assert obs.dtype == np.float32
            assert space.contains(obs), (a, obs)
        state = env_.state()
        assert state.shape == env_.state_space.shape == (5 * n + 2 * len(env_.stations),)
        assert env_.state_space.contains(state), state
        if not env_.agents:
            break
        observations, *_ = env_.step(random_actions(env_, rng))
        steps += 1
    assert steps <= env_.max_cycles


def test_reset_observations_and_infos_describe_the_start() -> None:
    scenario = fleet_scenario(4, chargers=2)
    env_ = FleetEnv(scenario)
    observations, infos = env_.reset(seed=0)
    assert env_.agents == env_.possible_agents == [f"robot_{i}" for i in range(4)]
    for a, spec in zip(env_.possible_agents, scenario["robots"], strict=True):
        info = infos[a]
        assert INFO_KEYS <= set(info)
        assert info["position"] == tuple(spec["start"])
        assert info["status"] == "moving"
        assert info["battery"] == 100.0
        assert info["wait"] == 0
        # BL and DRD, DRC are full at the start; nobody queued, every charger free.
        np.testing.assert_array_equal(observations[a], [100, 100, 100, 0, 1])


def test_infos_every_step() -> None:
    env_ = FleetEnv(fleet_scenario(8, chargers=1))
    rng = np.random.default_rng(1)
    env_.reset(seed=1)
    while env_.agents:
        live = list(env_.agents)
        _, _, _, _, infos = env_.step(random_actions(env_, rng))
        assert set(infos) == set(live)
        for a, info in infos.items():
            assert INFO_KEYS <= set(info)
            assert info["status"] in STATUSES
            assert info["wait"] >= 0
            assert isinstance(info["position"], tuple) and len(info["position"]) == 2
            mask = info["action_mask"]
            assert isinstance(mask, np.ndarray) and mask.dtype == np.int8
            np.testing.assert_array_equal(mask, [1, 1])  # both actions are always legal
            assert env_.action_space(a).sample(mask) in (0, 1)


def test_action_mask_cannot_be_changed_by_a_caller() -> None:
    env_ = FleetEnv(fleet_scenario(2))
    _, infos = env_.reset(seed=0)
    with pytest.raises(ValueError, match="read-only"):
        infos["robot_0"]["action_mask"][0] = 0


def test_paper_scenario_is_one_robot_and_one_station() -> None:
    scenario = paper_scenario("paper-01")
    env_ = FleetEnv(scenario)
    observations, infos = env_.reset(seed=0)
    assert env_.possible_agents == ["robot_0"]
    assert infos["robot_0"]["position"] == (0, 0)
    assert env_.station_cells == [(9, 5)]
    np.testing.assert_array_equal(observations["robot_0"], [100, 100, 100, 0, 1])
    assert env_.max_cycles == scenario.training.max_steps


def test_truncation_after_max_cycles() -> None:
    env_ = FleetEnv(fleet_scenario(4), max_cycles=3)
    env_.reset(seed=0)
    for step in range(1, 4):
        live = list(env_.agents)
        _, _, terminations, truncations, _ = env_.step(dict.fromkeys(live, 1))
        for a in live:
            assert truncations[a] == (step == 3 and not terminations[a])
            assert (a in env_.agents) == (step < 3 and not terminations[a])
    assert env_.agents == []
    assert env_.cycles == 3


# --- render --------------------------------------------------------------------------------


def test_render_ansi_draws_the_grid() -> None:
    scenario = fleet_scenario(4, chargers=2, seed=3)
    env_ = FleetEnv(scenario, render_mode="ansi")
    env_.reset(seed=0)
    text = env_.render()
    assert isinstance(text, str)
    size = scenario["grid"]["size"]
    rows = text.splitlines()[:size]
    assert [len(row) for row in rows] == [size] * size
    for x, y in scenario["grid"]["obstacles"]:
        assert rows[y][x] == "#"
    (sx, sy) = scenario["stations"][0]["position"]
    assert rows[sy][sx] == "C"
    for i, robot in enumerate(scenario["robots"]):
        x, y = robot["start"]
        assert rows[y][x] == str(i)
        dx, dy = robot["destination"]
        assert rows[dy][dx] == "D"
    assert "t=0" in text


def test_render_rgb_array_is_an_image_that_follows_the_robots() -> None:
    env_ = FleetEnv(fleet_scenario(4), render_mode="rgb_array")
    env_.reset(seed=0)
    before = env_.render()
    assert isinstance(before, np.ndarray) and before.dtype == np.uint8
    assert before.ndim == 3 and before.shape[2] == 3
    assert before.shape[0] == before.shape[1] and before.shape[0] % env_.size == 0
    env_.step(dict.fromkeys(env_.agents, 0))
    after = env_.render()
    assert after.shape == before.shape
    assert not np.array_equal(before, after)  # the robots moved


def test_render_human_writes_the_text(capsys: pytest.CaptureFixture[str]) -> None:
    env_ = FleetEnv(fleet_scenario(2), render_mode="human")
    env_.reset(seed=0)
    assert env_.render() is None
    assert "t=0" in capsys.readouterr().out


def test_render_without_a_mode_warns_and_returns_none() -> None:
    env_ = FleetEnv(fleet_scenario(2))
    env_.reset(seed=0)
    with pytest.warns(UserWarning, match="without specifying any render mode"):
        assert env_.render() is None


def test_unknown_render_mode_is_refused() -> None:
    with pytest.raises(ValueError, match="'pixels'"):
        FleetEnv(fleet_scenario(2), render_mode="pixels")


# --- bugs found in fleet/env.py and fixed: regression tests ------------------------------

CORRIDOR = {
    "name": "corridor",
    "grid": {"size": 5, "obstacles": []},
    "robots": [
        {"start": [0, 0], "destination": [2, 0]},  # its destination is the station's cell
        {"start": [4, 0], "destination": [0, 0]},
    ],
    "stations": [{"position": [2, 0], "charge_model": {"model": "linear", "rate": 20.0}}],
    "agent": {"battery": {"drain_per_step": 4.0}},
}


def test_observation_shows_the_station_after_the_step() -> None:
    env_ = FleetEnv(CORRIDOR)
    env_.reset(seed=0)
    env_.step({"robot_0": 0, "robot_1": 1})
    observations, _, terminations, _, infos = env_.step({"robot_0": 0, "robot_1": 1})
    assert terminations["robot_0"] and infos["robot_1"]["status"] == "queued"  # the setting
    station = env_.stations[0]
    queue, free = station.queue_length / 2, station.free_chargers / station.capacity
    assert (queue, free) == (0.5, 1.0)  # robot_0 charged a tick, reached D and left
    np.testing.assert_array_equal(observations["robot_1"][3:], np.float32([queue, free]))


@pytest.mark.parametrize("max_cycles", [0, -1])
def test_max_cycles_below_one_is_refused(max_cycles: int) -> None:
    with pytest.raises(ValueError, match="max_cycles"):
        FleetEnv(fleet_scenario(2), max_cycles=max_cycles)


def test_invalid_action_is_refused_at_the_station_too() -> None:
    env_ = FleetEnv({**CORRIDOR, "robots": [{"start": [1, 0], "destination": [4, 0]}]})
    env_.reset(seed=0)
    _, _, _, _, infos = env_.step({"robot_0": 1})
    assert infos["robot_0"]["status"] in ("queued", "charging", "charged")  # the setting
    with pytest.raises(ValueError, match="7"):
        env_.step({"robot_0": 7})


def test_an_env_is_freed_after_use() -> None:
    env_ = FleetEnv(fleet_scenario(2))
    env_.observation_space("robot_0")
    env_.action_space("robot_0")
    ref = weakref.ref(env_)
    del env_
    gc.collect()
    assert ref() is None


EXIT_BLOCKED = {  # the station's only way out is (1, 0): robot_1 takes it as robot_0 leaves
    "name": "exit-blocked",
    "grid": {"size": 3, "obstacles": [[0, 1]]},
    "robots": [
        {"start": [1, 0], "destination": [0, 2]},
        {"start": [2, 0], "destination": [2, 2]},
    ],
    "stations": [
        {"position": [0, 0], "chargers": 2, "charge_model": {"model": "linear", "rate": 5.0}}
    ],
    "agent": {"battery": {"drain_per_step": 10.0}},
}


def test_a_robot_refused_its_way_out_of_the_station_stays_on_the_charger() -> None:
    env_ = FleetEnv(EXIT_BLOCKED)
    env_.reset(seed=0)
    _, _, _, _, infos = env_.step({"robot_0": 1, "robot_1": 1})  # robot_0 enters and charges
    level = infos["robot_0"]["battery"]
    _, _, _, _, infos = env_.step({"robot_0": 0, "robot_1": 1})  # a1, but robot_1 blocks it
    info = infos["robot_0"]
    assert (info["step"], info["status"], info["at_station"]) == ("blocked", "charging", True)
    assert infos["robot_1"]["position"] == (0, 0)  # robot_1 is now at the station too
    assert info["battery"] == level + 5.0  # still on the charger, so it charged this tick
    _, _, _, _, infos = env_.step({"robot_0": 1, "robot_1": 1})
    info = infos["robot_0"]
    assert (info["status"], info["arrivals"], info["battery"]) == ("charged", 1, 100.0)
    _, _, _, _, infos = env_.step({"robot_0": 0, "robot_1": 1})  # its way is free now
    assert infos["robot_0"]["position"] == (1, 0) and "robot_0" not in env_.stations[0]


def two_robots_entering_a_free_station(discipline: str, reverse: bool) -> dict:
    """Two robots beside a free station at (2, 2), from either side: one at 95 %, one at 70 %
    after the move in (drains of 5 and 30); critical below 80 % under ``preemptive``."""
    robots = [
        {"start": [1, 2], "destination": [0, 0], "agent": {"battery": {"drain_per_step": 5.0}}},
        {"start": [3, 2], "destination": [4, 4], "agent": {"battery": {"drain_per_step": 30.0}}},
    ]
    return {
        "name": "together",
        "grid": {"size": 5, "obstacles": []},
        "robots": robots[::-1] if reverse else robots,
        "stations": [
            {"position": [2, 2], "discipline": discipline, "critical": 80.0,
             "charge_model": {"model": "linear", "rate": 10.0}}
        ],
        "agent": {"sensing": "full", "planner": "shortest"},
    }  # fmt: skip


@pytest.mark.parametrize("reverse", [False, True])
@pytest.mark.parametrize("discipline", ["lowest_battery_first", "preemptive"])
def test_robots_arriving_together_are_served_by_the_discipline_not_their_order(
    discipline: str, reverse: bool
) -> None:
    env_ = FleetEnv(two_robots_entering_a_free_station(discipline, reverse))
    env_.reset(seed=0)
    _, _, _, _, infos = env_.step(dict.fromkeys(env_.agents, 1))  # both step onto the station
    by_battery = sorted(infos.values(), key=lambda info: info["battery"])
    assert [(i["status"], i["battery"]) for i in by_battery] == [
        ("charging", 80.0),
        ("queued", 95.0),
    ]
    assert [r.preemptions for r in env_.stations[0].stats.records()] == [0, 0]


def test_a_robot_that_starts_on_its_station_stands_by_on_a2() -> None:
    scenario = {**EXIT_BLOCKED, "robots": [{"start": [0, 0], "destination": [0, 2]}]}
    env_ = FleetEnv(scenario)
    env_.reset(seed=0)
    _, _, _, _, infos = env_.step({"robot_0": 1})
    info = infos["robot_0"]  # full, and no arrival: as the single robot, which never moved in
    assert (info["step"], info["status"], info["arrivals"]) == ("standby", "moving", 0)
    assert "robot_0" not in env_.stations[0]


@pytest.mark.parametrize("bad", [7, -1, 0.5, None, "1", np.array([1]), [0]])
def test_a_step_refused_for_one_bad_action_changes_nothing(bad) -> None:
    env_ = FleetEnv(
        {**CORRIDOR, "robots": [*CORRIDOR["robots"], {"start": [4, 1], "destination": [0, 1]}]}
    )
    env_.reset(seed=0)
    env_.step({"robot_0": 0, "robot_1": 1, "robot_2": 0})
    env_.step({"robot_0": 0, "robot_1": 1, "robot_2": 0})  # robot_1 reaches the station
    assert env_.robots["robot_1"].session is not None  # the setting
    before = (env_.state().tolist(), env_.cycles, env_.rng.bit_generator.state)
    with pytest.raises(ValueError, match="robot_2"):
        env_.step({"robot_1": 0, "robot_2": bad})  # robot_1, first, would leave the station
    assert (env_.state().tolist(), env_.cycles, env_.rng.bit_generator.state) == before
    assert env_.robots["robot_1"].session is not None


def test_a_missing_action_is_named() -> None:
    env_ = FleetEnv(fleet_scenario(2))
    env_.reset(seed=0)
    with pytest.raises(KeyError, match="robot_1"):
        env_.step({"robot_0": 0})


@pytest.mark.parametrize("good", [1, True, 1.0, np.int64(1), np.float32(1), np.array(1)])
def test_an_action_equal_to_1_is_a2(good) -> None:
    env_ = FleetEnv(CORRIDOR)
    env_.reset(seed=0)
    _, _, _, _, infos = env_.step({"robot_0": 0, "robot_1": good})
    assert infos["robot_1"]["position"] == (3, 0)  # towards the station at (2, 0), not D


@pytest.mark.parametrize("call", ["step", "state"])
def test_step_or_state_before_reset_says_so(call: str) -> None:
    env_ = FleetEnv(fleet_scenario(2))
    args = ({"robot_0": 0, "robot_1": 0},) if call == "step" else ()
    with pytest.raises(RuntimeError, match=r"call reset\(\) before"):
        getattr(env_, call)(*args)
    assert env_.cycles == 0


def test_a_step_with_no_robot_left_returns_empty_dicts() -> None:
    """SuperSuit 3.11's ``black_death_v3`` steps once more after an episode that ended by
    truncation only (see test_env_supersuit.py): with no live robot, nothing to report."""
    env_ = FleetEnv(fleet_scenario(4, chargers=2, max_steps=12, seed=0))
    env_.reset(seed=0)
    while env_.agents:
        env_.step(dict.fromkeys(env_.agents, 1))
    assert env_.cycles == 12  # (ended by truncation)
    assert env_.step({}) == ({}, {}, {}, {}, {})
    assert env_.agents == []
