"""``episode.redraw``: every reset draws the episode anew from ``reset(seed)``'s generator (the
same seed, the same episode), each draw passing the checks a file's positions pass at load time;
without it every reset replays the one world the file gives."""

from __future__ import annotations

import copy
import pickle
from pathlib import Path

import gymnasium
import networkx as nx
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st
from pettingzoo.test import parallel_api_test
from pydantic import ValidationError

from fleet.cli.commands import main
from fleet.env import FleetEnv, load_scenario
from fleet.env.gym_env import SingleRobotEnv
from fleet.experiments.checkpoint import load_checkpoint, save_checkpoint, training_from
from fleet.experiments.evaluation import evaluate_actor, evaluate_method
from fleet.experiments.fleet_runs import Training
from fleet.experiments.metrics import fleet_episode
from fleet.experiments.train_command import curve_row
from fleet.scenario.episodes import RedrawError, redrawn
from fleet.scenario.grid import RandomObstacles
from fleet.scenario.loader import ScenarioError, load_scenarios
from fleet.scheduling.reservation import ReservationPlanner

ROOT = Path(__file__).resolve().parents[1]
VARIED_FILE = ROOT / "scenarios" / "fleet_one_charger_varied.yaml"
VARIED = load_scenarios(VARIED_FILE)[0]
"""Four robots, ten random obstacles, starts, destinations and levels in [50, 100] redrawn."""
PLAIN = load_scenarios(ROOT / "scenarios" / "fleet_one_charger.yaml")[0]

LIFELONG = {
    "name": "lifelong",
    "grid": {"size": 8, "random": {"count": 8, "seed": 1}},
    "robots": [
        {"start": [0, 0], "destination": [7, 7], "tasks": [[0, 7], [7, 0], [0, 7]]},
        {"start": [7, 6], "destination": [0, 1], "tasks": [[6, 6]]},
    ],
    "stations": [{"position": [4, 4]}],
    "episode": {"mode": "lifelong", "horizon": 40, "redraw": {"starts": True, "tasks": True}},
}
STREAM = {
    "name": "stream",
    "grid": {"size": 8, "random": {"count": 6, "seed": 2}},
    "robots": {"count": 3, "seed": 1},
    "stations": [{"position": [4, 4], "charge_model": {"model": "linear", "rate": 20.0}}],
    "tasks": {"rate": 0.3, "seed": 2, "destinations": [[0, 7], [7, 0], [6, 1]]},
    "dispatch": "nearest_idle",
    "episode": {
        "mode": "lifelong",
        "horizon": 50,
        "redraw": {"starts": True, "tasks": True, "obstacles": True},
    },
}


def _first(env: FleetEnv, seed: int | None) -> tuple:
    """What a reset draws: obstacles, starts, destinations, levels."""
    env.reset(seed=seed)
    robots = env.robots.values()
    return (
        tuple(sorted(env.obstacles)),
        tuple(r.start for r in robots),
        tuple(r.destination for r in robots),
        tuple(r.level for r in robots),
    )


def _rollout(env: FleetEnv, seed: int | None) -> list:
    """Every state of an episode under fixed actions (a2 for 4 steps, then a1), with rewards."""
    env.reset(seed=seed)
    states = [env.state().tolist()]
    while env.agents:
        action = int(env.cycles < 4)
        _, rewards, *_ = env.step(dict.fromkeys(env.agents, action))
        states.append((env.state().tolist(), sorted(rewards.items())))
    return states


def test_different_seeds_give_different_episodes():
    env = FleetEnv(VARIED)
    drawn = [_first(env, seed) for seed in range(10)]
    for part in range(4):  # obstacles, starts, destinations, levels: each differs seed to seed
        assert len({d[part] for d in drawn}) == 10
    assert len({str(_rollout(env, seed)) for seed in range(10)}) == 10


def test_the_same_seed_gives_the_same_episode_step_for_step():
    one, other = FleetEnv(VARIED), FleetEnv(VARIED)
    other.reset(seed=99)  # (whatever came before: reset(seed) starts the generator again)
    for seed in (0, 5):
        assert _rollout(one, seed) == _rollout(other, seed)
        assert _first(one, seed) == _first(other, seed)


def test_unseeded_resets_continue_the_generator():
    env = FleetEnv(VARIED)
    env.reset(seed=3)
    episodes = [_first(env, None) for _ in range(5)]
    assert len(set(episodes)) == 5
    again = FleetEnv(VARIED)
    again.reset(seed=3)
    assert [_first(again, None) for _ in range(5)] == episodes


def test_without_redraw_every_seed_replays_one_episode_and_nothing_is_rebuilt():
    env = FleetEnv(PLAIN)
    world, arrays = env.world, env.robots_array
    assert len({str(_rollout(env, seed)) for seed in range(3)}) == 1
    assert env.world is world and env.robots_array is arrays and env.scenario is env.source
    env.reset(seed=5)
    assert {r.level for r in env.robots.values()} == {100.0}


def _free_graph(env: FleetEnv) -> nx.Graph:
    graph = nx.grid_2d_graph(env.size, env.size)
    graph.remove_nodes_from(env.obstacles)
    return graph


def _check_world(env: FleetEnv, count: int) -> None:
    """The load-time invariants, on what the env steps (its arrays), not on the draw alone."""
    assert len(env.obstacles) == count
    mask = env.world[0]["obstacle"]
    assert {env.cells[c] for c in np.flatnonzero(mask).tolist()} == env.obstacles
    graph = _free_graph(env)
    starts = [r.start for r in env.robots.values()]
    assert len(set(starts)) == len(starts)
    for i, robot in enumerate(env.robots.values()):
        spec = env.scenario.robots[i]
        assert robot.start == spec.start and robot.start not in env.obstacles
        goals = [*spec.destinations(), *env.station_cells]
        assert robot.start != spec.destination
        for goal in goals:
            assert nx.has_path(graph, robot.start, goal), (robot.start, goal)
        for before, task in zip(spec.destinations(), spec.destinations()[1:], strict=False):
            assert before != task


def _with_redraw(scenario, **redraw) -> dict:
    """``scenario`` (a mapping or a model) with its ``episode.redraw`` updated by ``redraw``."""
    data = (
        scenario
        if isinstance(scenario, dict)
        else scenario.model_dump(mode="json", exclude_none=True)
    )
    episode = data.get("episode", {})
    return data | {"episode": episode | {"redraw": episode.get("redraw", {}) | redraw}}


FAR = _with_redraw(VARIED, min_distance=9)
"""VARIED with every trip at least 9 moves (of at most 22 on its 12 x 12 grid)."""
ENVS = {
    name: FleetEnv(scenario)
    for name, scenario in (("varied", VARIED), ("lifelong", LIFELONG), ("far", FAR))
}
"""Built once: ``reset(seed)`` alone decides an episode (the test above)."""


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**63 - 1))
def test_every_redrawn_world_passes_the_load_time_checks(seed: int):
    env, lifelong = ENVS["varied"], ENVS["lifelong"]
    env.reset(seed=seed)
    _check_world(env, 10)
    capacities = [r.config.battery.capacity for r in env.robots.values()]
    for robot, capacity in zip(env.robots.values(), capacities, strict=True):
        assert 0.5 * capacity <= robot.level <= capacity
    lifelong.reset(seed=seed)
    _check_world(lifelong, 8)
    assert [len(r.tasks) for r in lifelong.scenario.robots] == [3, 1]
    assert [r.level for r in lifelong.robots.values()] == [100.0, 100.0]  # (no battery asked)
    far = ENVS["far"]
    far.reset(seed=seed)
    _check_world(far, 10)
    graph = _free_graph(far)
    for robot in far.robots.values():
        assert nx.shortest_path_length(graph, robot.start, robot.destination) >= 9


# A 4 x 4 grid, no obstacle, the station at (3, 3): the cells 5 moves or more from (0, 0) are
# (2, 3) and (3, 2) (5 moves) and the station's (6 moves; no robot's position).
CORNER = {
    "name": "corner",
    "grid": {"size": 4, "obstacles": []},
    "robots": [{"start": [0, 0], "destination": [1, 0]}],
    "stations": [{"position": [3, 3]}],
}


@pytest.mark.parametrize("end", ["destination", "start"])
def test_min_distance_keeps_redrawn_trips_that_long(end: str):
    ends = ([0, 0], [1, 0]) if end == "destination" else ([1, 0], [0, 0])  # (kept: (0, 0))
    corner = CORNER | {"robots": [dict(zip(("start", "destination"), ends, strict=True))]}
    plural = f"{end}s"
    env = FleetEnv(_with_redraw(corner, **{plural: True, "min_distance": 5}))
    drawn = {getattr(_robot(env, seed), end) for seed in range(30)}
    assert drawn == {(2, 3), (3, 2)}
    anywhere = FleetEnv(_with_redraw(corner, **{plural: True}))  # (without: of every length)
    assert len({getattr(_robot(anywhere, seed), end) for seed in range(30)}) > 5


def _robot(env: FleetEnv, seed: int):
    env.reset(seed=seed)
    return env.robots["robot_0"]


def test_a_min_distance_no_trip_can_have_is_refused_at_load_time():
    refused = _refusal(_with_redraw(CORNER, destinations=True, min_distance=7))
    assert "no draw of 1000 placed the robots: a redrawn trip found no free cell 7 moves" in refused
    assert "episode.redraw.min_distance" in _refusal(_with_redraw(STREAM, min_distance=3))


def test_lifelong_tasks_and_a_poisson_stream_are_redrawn():
    env = FleetEnv(LIFELONG)
    tasks = {tuple(r.tasks for r in (env.reset(seed=s), env.scenario)[1].robots) for s in range(8)}
    assert len(tasks) == 8
    # The obstacles are not redrawn here: the file's draw stays.
    assert {frozenset(env.obstacles)} == {env.source.obstacle_cells()}
    stream = FleetEnv(STREAM)
    released = set()
    for seed in range(4):
        stream.reset(seed=seed)
        released.add(tuple((t.release, t.legs) for t in stream.dispatching.tasks))
        _check_world(stream, 6)
        while stream.agents:
            stream.step(dict.fromkeys(stream.agents, 0))
        assert stream.state() in stream.state_space
    assert len(released) == 4


def test_the_pettingzoo_api_test_passes_on_redrawn_episodes():
    parallel_api_test(FleetEnv(VARIED), 40)
    parallel_api_test(FleetEnv(STREAM), 40)


def test_the_single_robot_env_redraws_too():
    scenario = VARIED.model_copy(update={"robots": VARIED.robots[:1]})
    env = SingleRobotEnv(scenario)
    firsts = {tuple(env.reset(seed=seed)[1]["position"]) for seed in range(8)}
    assert len(firsts) > 1
    assert env.reset(seed=2)[0].tolist() == env.reset(seed=2)[0].tolist()
    check_env(env, skip_render_check=True)
    assert isinstance(env.observation_space, gymnasium.spaces.Box)


def test_eval_over_three_seeds_plays_three_episodes():
    seen: list[tuple] = []

    def actor(observations: dict, infos: dict) -> dict:
        if any(info["step"] == "reset" for info in infos.values()):
            seen.append(tuple((i["position"], i["battery"]) for i in infos.values()))
        return dict.fromkeys(observations, 0)

    for _ in range(2):  # (the same three, evaluated again)
        evaluate_actor(VARIED, actor, episodes=3, seed=0)
    assert len(set(seen)) == 3 and seen[3:] == seen[:3]
    for method in ("threshold", "reservation"):  # (the reservation planner follows the map)
        assert evaluate_method(VARIED, method, episodes=3, seed=1).played == 3


def test_the_reservation_planner_plans_on_each_episodes_map():
    env = FleetEnv(VARIED, route_info=True)
    planner = ReservationPlanner(env)
    for seed in (0, 1, 2):
        observations, infos = env.reset(seed=seed)
        planner(observations, infos)
        blocked = {env.cells[c] for c in np.flatnonzero(planner.routes.blocked).tolist()}
        assert blocked == env.obstacles != env.source.obstacle_cells()


def test_a_copied_env_plays_its_redrawn_episode_on_and_draws_the_same_next_one():
    env = FleetEnv(VARIED)
    env.reset(seed=6)
    for _ in range(3):
        env.step(dict.fromkeys(env.agents, 1))
    twins = [copy.deepcopy(env), pickle.loads(pickle.dumps(env))]
    assert all(t.obstacles == env.obstacles and t.scenario == env.scenario for t in twins)

    def rest(e: FleetEnv) -> list:
        states = []
        while e.agents:
            e.step(dict.fromkeys(e.agents, 0))
            states.append(e.state().tolist())
        return [*states, _first(e, None)]  # (then the next, unseeded episode)

    played = rest(env)
    assert all(rest(twin) == played for twin in twins)


def test_a_sweep_run_plays_the_episode_of_its_seed():
    """What a sweep runs for each of its run seeds (a baseline: one episode)."""
    runs = [fleet_episode(VARIED, "threshold", seed) for seed in (0, 1, 2, 0)]
    steps = [tuple(r.steps for r in run.records.values()) for run in runs]
    assert len(set(steps[:3])) == 3 and steps[3] == steps[0]


def test_training_meets_a_new_episode_each_reset_and_resumes_exactly(tmp_path: Path):
    curve: list = []

    def maps(training: Training, episodes: int) -> list:
        out = []
        for _ in range(episodes):
            records = training.run_episode()
            curve.append(curve_row(training, records))
            steps = tuple(r.steps for r in records.values())
            out.append((frozenset(training.env.obstacles), steps))
        return out

    unbroken = Training(VARIED, "fql", 7)
    whole = maps(unbroken, 6)
    assert len({m for m, _ in whole}) == 6
    curve.clear()
    first = Training(VARIED, "fql", 7)
    head = maps(first, 3)
    save_checkpoint(first, tmp_path / "c.npz", curve)
    resumed = training_from(load_checkpoint(tmp_path / "c.npz"), VARIED, same_scenario=True)
    assert head + maps(resumed, 3) == whole


BAD = [
    ("{starts: 1}", "episode.redraw.starts: Input should be a valid boolean, got 1"),
    ("{battery: [80, 20]}", "episode.redraw.battery: [low, high] with low <= high, got [80, 20]"),
    ("{battery: [0, 50]}", "episode.redraw.battery[0]: Input should be greater than 0, got 0"),
    ("{}", "episode.redraw: redraws nothing: set starts, destinations, tasks or obstacles, or"),
    ("{walls: true}", "episode.redraw.walls: unknown field (allowed: starts, destinations,"),
    ("{tasks: true}", "episode.redraw.tasks: only lifelong robots have tasks to redraw"),
    ("{starts: true, min_distance: 0}", "episode.redraw.min_distance: Input should be greater"),
    ("{battery: [50, 60], min_distance: 3}", "episode.redraw.min_distance: lengthens redrawn"),
    ("{destinations: true, min_distance: 2.5}", "episode.redraw.min_distance: Input should be"),
]


@pytest.mark.parametrize(("block", "expected"), BAD)
def test_a_malformed_redraw_block_is_one_line_naming_it(
    tmp_path: Path, block: str, expected: str, capsys: pytest.CaptureFixture[str]
):
    text = VARIED_FILE.read_text(encoding="utf-8")
    written = "  redraw: {starts: true, destinations: true, obstacles: true, battery: [50, 100]}"
    assert written in text
    path = tmp_path / "bad.yaml"
    path.write_text(text.replace(written, f"  redraw: {block}"), encoding="utf-8")
    with pytest.raises(ScenarioError) as caught:
        load_scenarios(path)
    (problem,) = caught.value.problems
    line = 1 + text.splitlines().index(written)
    assert problem.startswith(f"{path}:{line}: {expected}")
    assert main(["validate", str(path)]) == 2
    assert capsys.readouterr().err.strip().startswith(f"{path}:{line}: ")


def test_a_reset_whose_draws_all_fail_is_one_line_and_exit_2(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
):
    import fleet.env.fleet_env as fleet_env

    def fail(scenario: object, rng: object) -> None:  # (the load-time draw has passed)
        raise RedrawError("no draw of 1000 placed the robots: start (1, 1) is not reachable")

    monkeypatch.setattr(fleet_env, "redrawn", fail)
    out = tmp_path / "out"
    for argv in (["run", "--method", "threshold"], ["train", "--method", "fql"]):
        assert main([*argv, str(VARIED_FILE), "--out", str(out)]) == 2
        last = capsys.readouterr().err.strip().splitlines()[-1]
        assert last == f"{VARIED_FILE}: episode.redraw: at a reset, no draw of 1000 placed the " + (
            "robots: start (1, 1) is not reachable"
        )


def _refusal(data: dict) -> str:
    with pytest.raises(ValidationError) as caught:
        load_scenario(data)
    return str(caught.value)


def test_what_cannot_be_redrawn_is_refused_at_load_time():
    ascii_map = PLAIN.model_dump(mode="json", exclude_none=True)
    refused = _refusal(ascii_map | {"episode": {"redraw": {"obstacles": True}}})
    assert "redraw.obstacles: redraws random obstacles: give the grid 'random:" in refused
    listed = STREAM | {"tasks": [{"release": 0, "destination": [0, 7]}]}
    assert "a listed task stream is written out" in _refusal(listed)
    episode = {**STREAM["episode"], "redraw": {"destinations": True}}
    assert "they have no destinations to redraw" in _refusal(STREAM | {"episode": episode})
    cramped = {
        "name": "cramped",
        "grid": {"size": 2, "obstacles": []},
        "robots": [
            {"start": [1, 1], "destination": [0, 1]},
            {"start": [1, 0], "destination": [0, 1]},
        ],
        "stations": [{"position": [0, 0]}],
        "episode": {"redraw": {"destinations": True}},
    }
    expected = "2 robots need 2 cells for their destinations, the stations' area has 1 besides"
    assert expected in _refusal(cramped)


def test_a_grid_that_cannot_be_drawn_again_says_so():
    grid = VARIED.grid.model_copy(update={"random": RandomObstacles(count=130, seed=0)})
    with pytest.raises(RedrawError, match=r"could not place 130 random obstacles .* reset's gen"):
        redrawn(VARIED.model_copy(update={"grid": grid}), np.random.default_rng(0))
