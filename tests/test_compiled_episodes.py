"""The compiled episode loop against the Python one, bit for bit.

:func:`arp_agent.runner.run_method` runs FQL, QL and the random policy through
:mod:`arp_agent.compiled_loop`; ``compiled=False`` runs the Python loop, the reference. Every
record (trajectory, battery, rewards), the learner's table, T, traces and generator, and the
navigator after each episode must come out the same.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from arp_agent.fuzzy import FuzzyRuleBase
from arp_agent.navigation import Navigator
from arp_agent.reward import PaperRewards
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from arp_agent import compiled_episodes as compiled
from arp_agent import compiled_routes
from arp_agent.config import (
    AgentConfig,
    ApfConfig,
    BatteryConfig,
    FuzzyConfig,
    LearningConfig,
    RewardConfig,
    TrainingConfig,
)
from arp_agent.policies.factory import agent_for, make_policy
from arp_agent.runner import planner_for, robot_generators, run_episode, run_method
from arp_agent.world import World
from fleet.scenario.loader import load_scenarios

PAPER = load_scenarios(Path(__file__).resolve().parents[1] / "scenarios" / "paper.yaml")
COMPILED = ("fql", "ql", "random")

pytestmark = pytest.mark.skipif(compiled.load_compiled() is None, reason="numba is not installed")


def snapshot(policy, navigator: Navigator) -> tuple:
    """What an episode leaves behind in the policy and the navigator."""
    table = getattr(policy, "table", None)
    learned: tuple = ()
    if policy.name == "fql":
        learned = (list(table.q), dict(policy._traces), policy.last_q)
    elif policy.name == "ql":
        learned = (np.flatnonzero(table.q).tolist(), table.q[table.q != 0].tolist(), policy._last)
    battery = navigator.battery
    return (
        learned,
        None if table is None else table.steps,
        policy.rng.bit_generator.state,
        navigator.position,
        (battery.level, battery.moves, battery.charged),
        navigator.known,
        navigator._routes,  # the rest of the route followed, and any planned since
    )


def episodes_both_ways(world, method, seed, agent, max_steps, episodes):
    """The same ``episodes`` episodes through both loops: records and snapshots, each way."""
    ways = []
    for fast in (True, False):
        policy = make_policy(method, agent, robot_generators(seed, 1)[0])
        planner = planner_for(world.size, method, agent, compiled=fast)
        navigator = Navigator(world, agent_for(method, agent), planner)
        rewards = PaperRewards(FuzzyRuleBase(agent.fuzzy))
        loop = compiled.compiled_episodes(navigator, policy, rewards, max_steps) if fast else None
        assert (loop is not None) == fast
        way = []
        for index in range(1, episodes + 1):
            if loop is not None:
                record = loop.run_episode(index)
            else:
                record = run_episode(navigator, policy, rewards, max_steps, index)
            way.append((record, snapshot(policy, navigator)))
        ways.append(way)
    return ways


@pytest.mark.parametrize("method", COMPILED)
@pytest.mark.parametrize("scenario", PAPER, ids=lambda s: s.name)
def test_paper_runs_are_the_same_through_both_loops(scenario, method):
    world = scenario.to_world()
    for seed in (0, 1):
        fast = run_method(world, method, seed, scenario.agent, scenario.training)
        slow = run_method(world, method, seed, scenario.agent, scenario.training, compiled=False)
        assert fast == slow


@pytest.mark.parametrize("method", COMPILED)
def test_each_episode_leaves_learner_and_navigator_the_same(method):
    scenario = next(s for s in PAPER if s.name == "paper-08")  # 500 episodes, a loop near D
    fast, slow = episodes_both_ways(
        scenario.to_world(), method, 3, scenario.agent, scenario.training.max_steps, 40
    )
    assert fast == slow


def test_tables_grown_and_started_afresh_give_the_same_runs(monkeypatch):
    """Rows, rule slots and obstacle maps one at a time, and route tables that start afresh
    at every new map: every growth and reset path, the same episodes."""
    scenario = next(s for s in PAPER if s.name == "paper-03")
    world, agent = scenario.to_world(), scenario.agent
    reference = episodes_both_ways(world, "fql", 0, agent, 100, 30)[1]
    monkeypatch.setattr(compiled.CompiledEpisodes, "ROWS", 1)
    monkeypatch.setattr(compiled.CompiledEpisodes, "WIDTH", 1)
    monkeypatch.setattr(compiled.CompiledEpisodes, "MAPS", 1)
    assert episodes_both_ways(world, "fql", 0, agent, 100, 30)[0] == reference
    monkeypatch.setattr(compiled, "MAP_LIMIT", 1)
    monkeypatch.setattr(compiled, "ROUTE_LIMIT", 1)
    assert episodes_both_ways(world, "fql", 0, agent, 100, 30)[0] == reference


SPREAD = {
    "C": (0.0, 0.0, 100.0, 100.0),
    "N": (0.0, 0.0, 100.0, 100.0),
    "F": (0.0, 50.0, 100.0, 100.0),
}
"""Sets that all overlap: up to 27 rules fire at once."""


@st.composite
def worlds_and_agents(draw):
    size = draw(st.integers(3, 6))
    inside = st.tuples(st.integers(0, size - 1), st.integers(0, size - 1))
    start, destination, station = draw(inside), draw(inside), draw(inside)
    if start == destination:
        destination = ((start[0] + 1) % size, start[1])
    obstacles = draw(st.frozensets(inside, max_size=size * size // 3))
    obstacles -= {start, destination, station}
    wide = draw(st.booleans())
    agent = AgentConfig(
        sensing=draw(st.sampled_from(["bump", "full"])),
        battery=BatteryConfig(drain_per_step=draw(st.sampled_from([1.8245, 7.5, 21.0]))),
        reward=RewardConfig(
            depleted=draw(st.sampled_from([0.0, -5.0])), reached=draw(st.sampled_from([0.0, 2.5]))
        ),
        learning=LearningConfig(
            alpha=draw(st.sampled_from([0.01, 0.5])),
            gamma=draw(st.sampled_from([0.9, 1.0])),
            lam=draw(st.sampled_from([0.0, 0.9])),
            epsilon_scale=draw(st.sampled_from([10.0, 0.5])),
        ),
        fuzzy=FuzzyConfig(distance=SPREAD) if wide else FuzzyConfig(),
    )
    return World(size, obstacles, start, destination, station), agent


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=worlds_and_agents(), method=st.sampled_from(COMPILED), seed=st.integers(0, 2**32))
def test_random_worlds_are_the_same_through_both_loops(case, method, seed):
    """Blocked and unreachable destinations, starts on the station, batteries that run out,
    penalties and bonuses, full sensing, every rule firing at once."""
    world, agent = case
    fast, slow = episodes_both_ways(world, method, seed, agent, 40, 6)
    assert fast == slow


def routes_asked_of_python(monkeypatch) -> list[int]:
    """The routes the loop asks the Python planner for, as they are asked (their slots)."""
    asked: list[int] = []
    plan = compiled.CompiledEpisodes._plan
    monkeypatch.setattr(
        compiled.CompiledEpisodes,
        "_plan",
        lambda self, slot: asked.append(slot) or plan(self, slot),
    )
    return asked


def test_a_route_with_a_near_tie_is_planned_by_python(monkeypatch):
    """The compiled planner leaves a walk with two scores within float noise to the Python
    planner (tests/test_compiled_planner.py): the loop asks for it, and the runs agree."""
    asked = routes_asked_of_python(monkeypatch)
    world = World(3, frozenset({(0, 1), (2, 1)}), (1, 0), (1, 2), (0, 0))
    agent = AgentConfig(sensing="full", apf=ApfConfig(rho0=4.0))
    training = TrainingConfig(max_steps=20)
    for method in COMPILED:
        fast = run_method(world, method, 0, agent, training)
        assert fast == run_method(world, method, 0, agent, training, compiled=False)
    assert 0 in asked


def test_dear_fields_are_planned_by_python_with_its_kept_fields(monkeypatch):
    """A reach of 6 on a paper map, all 20 obstacles known: fields too dear to work out
    afresh; the loop asks the planner, which passes its kept field to the compiled walk. The
    same runs."""
    asked = routes_asked_of_python(monkeypatch)
    scenario = next(s for s in PAPER if s.name == "paper-03")
    agent = scenario.agent.model_copy(update={"apf": ApfConfig(rho0=6.0), "sensing": "full"})
    training = TrainingConfig(max_episodes=20)
    for method in COMPILED:
        fast = run_method(scenario.to_world(), method, 0, agent, training)
        assert fast == run_method(scenario.to_world(), method, 0, agent, training, compiled=False)
    assert asked


def test_episodes_longer_than_the_first_logs_and_a_huge_step_cap():
    """The logs grow past their first 1,024 steps (D walled in: the robot is stuck or stands
    by until the cap); a cap of 10**12 steps where every episode ends allocates nothing of its
    size."""
    walled = World(6, frozenset({(4, 5), (5, 4), (4, 4)}), (0, 0), (5, 5), (0, 0))
    training = TrainingConfig(max_steps=3000, max_episodes=2)
    fast = run_method(walled, "random", 1, AgentConfig(), training)
    assert fast == run_method(walled, "random", 1, AgentConfig(), training, compiled=False)
    assert fast.episodes[0].steps == 3000
    open_map = World(6, frozenset(), (0, 0), (5, 5), (0, 0))
    training = TrainingConfig(max_steps=10**12, max_episodes=3)
    fast = run_method(open_map, "random", 1, AgentConfig(), training)
    assert fast == run_method(open_map, "random", 1, AgentConfig(), training, compiled=False)


def test_obstacles_off_the_grid_take_the_python_loop():
    """A World built by hand may hold obstacles off its grid (they repel, block nothing)."""
    world = World(4, frozenset({(0, 4), (-1, 2), (4, 0), (1, 2)}), (0, 0), (3, 0), (0, 3))
    agent = AgentConfig()
    navigator = Navigator(world, agent)
    policy = make_policy("fql", agent, robot_generators(0, 1)[0])
    rewards = PaperRewards(FuzzyRuleBase(agent.fuzzy))
    assert compiled.compiled_episodes(navigator, policy, rewards, 100) is None
    training = TrainingConfig(max_episodes=20)
    fast = run_method(world, "fql", 0, agent, training)
    assert fast == run_method(world, "fql", 0, agent, training, compiled=False)


def test_numba_that_fails_to_load_leaves_the_python_loop(monkeypatch):
    """numba raising on import (one that cannot write its cache anywhere raises a
    RuntimeError at the first decorated function): a warning, then the Python loop."""

    def broken(name: str):
        raise RuntimeError("cannot cache function 'field': no locator available")

    monkeypatch.setattr(compiled_routes.importlib, "import_module", broken)
    monkeypatch.setattr(compiled_routes, "_FAILED", [])
    with pytest.warns(RuntimeWarning, match="no locator available"):
        assert compiled_routes.load_compiled() is None
    assert compiled_routes.load_compiled() is None  # (warned once)


def test_runs_it_cannot_match_take_the_python_loop(monkeypatch):
    scenario = PAPER[0]
    world, agent = scenario.to_world(), scenario.agent
    navigator = Navigator(world, agent)
    rewards = PaperRewards(FuzzyRuleBase(agent.fuzzy))
    for method in ("fis", "threshold", "reserve", "oracle"):
        policy = make_policy(method, agent, robot_generators(0, 1)[0])
        assert compiled.compiled_episodes(navigator, policy, rewards, 100) is None
    legacy = make_policy("fql", agent, np.random.Generator(np.random.MT19937(0)))
    assert compiled.compiled_episodes(navigator, legacy, rewards, 100) is None
    fql = make_policy("fql", agent, robot_generators(0, 1)[0])
    assert compiled.compiled_episodes(navigator, fql, rewards, 100) is not None
    ql = make_policy("ql", agent, robot_generators(0, 1)[0])
    assert compiled.compiled_episodes(navigator, ql, rewards, 100) is not None
    ql.table.q = np.asfortranarray(ql.table.q)  # Q is learnt in place: a copy would lose it
    assert compiled.compiled_episodes(navigator, ql, rewards, 100) is None
    monkeypatch.setattr(compiled, "STATE_LIMIT", 100 * 55)
    assert compiled.compiled_episodes(navigator, fql, rewards, 100) is None


def test_without_numba_the_python_loop_runs(monkeypatch):
    scenario = PAPER[1]
    world = scenario.to_world()
    expected = run_method(world, "fql", 0, scenario.agent, scenario.training)
    monkeypatch.setattr(compiled, "load_compiled", lambda: None)
    navigator = Navigator(world, scenario.agent)
    policy = make_policy("fql", scenario.agent, robot_generators(0, 1)[0])
    rewards = PaperRewards(FuzzyRuleBase(scenario.agent.fuzzy))
    assert compiled.compiled_episodes(navigator, policy, rewards, 100) is None
    assert run_method(world, "fql", 0, scenario.agent, scenario.training) == expected


def test_the_pure_python_switch_keeps_numba_out(tmp_path):
    """ARP_FLEET_PURE_PYTHON=1: a reproduction runs the Python loop and walk, numba never
    imported, and writes the same results."""
    import os
    import subprocess
    import sys

    script = (
        "import sys\n"
        "from pathlib import Path\n"
        "from fleet.scenario.loader import load_scenarios\n"
        "from fleet.experiments.reproduce import run_robot\n"
        "scenario = load_scenarios(Path('scenarios/paper.yaml'))[1]\n"
        "runs = [run_robot(scenario, m, 0) for m in ('fql', 'ql', 'random', 'oracle')]\n"
        "print('numba' in sys.modules, repr([r.episodes[-1] for r in runs]))\n"
    )
    root = Path(__file__).resolve().parents[1]
    outputs = {}
    for value in ("1", "0"):
        env = {**os.environ, compiled_routes.PURE_PYTHON: value}
        done = subprocess.run(
            [sys.executable, "-c", script], cwd=root, env=env, capture_output=True, text=True
        )
        assert done.returncode == 0, done.stderr
        outputs[value] = done.stdout.split(" ", 1)
    assert outputs["1"][0] == "False" and outputs["0"][0] == "True"
    assert outputs["1"][1] == outputs["0"][1]


def test_a_state_where_no_rule_fires_raises_the_rule_base_error():
    gap = {
        "C": (0.0, 0.0, 10.0, 20.0),
        "N": (30.0, 40.0, 50.0, 60.0),
        "F": (60.0, 80.0, 100.0, 100.0),
    }
    fuzzy = FuzzyConfig.model_construct(battery=FuzzyConfig().battery, distance=gap)
    agent = AgentConfig().model_copy(update={"fuzzy": fuzzy})
    world = World(10, frozenset(), (0, 0), (9, 9), (0, 9))
    messages = []
    for fast in (True, False):
        with pytest.raises(ValueError, match="no rule fires") as error:
            run_method(world, "fql", 0, agent, TrainingConfig(), compiled=fast)
        messages.append(str(error.value))
    assert messages[0] == messages[1]
