"""ARP_FLEET_PURE_PYTHON=1 runs the core as Python, with numba never imported, and gives the
same results as the compiled core, bit for bit: the core's one source, run both ways.

One small workload runs in two fresh processes, one with the switch and one without; each
prints a digest of every part of it. Pure Python is slow, so the workload is small: short
training runs of each kind of method on two paper maps, the planner's near ties and long
reaches inside whole runs, small random worlds with every setting that changes a step's
arithmetic, and a few dozen steps of a four-robot fleet.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from arp_agent.core.jit import PURE_PYTHON

ROOT = Path(__file__).resolve().parents[1]

WORKLOAD = r"""
import hashlib, json, sys
from dataclasses import asdict

import numpy as np

sys.path.insert(0, "tests")
from conftest import fleet_scenario, paper_scenario

from arp_agent.config import (
    AgentConfig, ApfConfig, BatteryConfig, FuzzyConfig, LearningConfig, RewardConfig,
    TrainingConfig,
)
from arp_agent.core import episode, jit
from arp_agent.policies.factory import agent_for, make_policy
from arp_agent.runner import robot_generators, run_method
from arp_agent.single_robot import SingleRobot
from arp_agent.world import World
from fleet.env import FleetEnv

digests = {}


def add(part, value):
    digests.setdefault(part, hashlib.sha256()).update(repr(value).encode())


def runs(part, world, methods, seeds, agent, training):
    for method in methods:
        for seed in seeds:
            run = run_method(world, method, seed, agent, training)
            add(part, (method, seed, run.converged, [asdict(e) for e in run.episodes]))


# Each kind of method: the learners, the fuzzy vote, the rules on route lengths, coin flips.
short = TrainingConfig(max_episodes=8)
methods = ("fql", "ql", "fis", "reserve", "oracle", "random")
for name in ("paper-01", "paper-08"):
    scenario = paper_scenario(name)
    runs(name, scenario.to_world(), methods, (0, 1), scenario.agent, short)

# A walk whose neighbours' scores differ by float noise only (the rounding decides), and a
# reach of 6 over a whole paper map known from the start.
near_tie = World(3, frozenset({(0, 1), (2, 1)}), (1, 0), (1, 2), (0, 0))
agent = AgentConfig(sensing="full", apf=ApfConfig(rho0=4.0))
runs("near tie", near_tie, ("fql", "random", "oracle"), (0,), agent, TrainingConfig(max_steps=20))
scenario = paper_scenario("paper-03")
agent = scenario.agent.model_copy(update={"apf": ApfConfig(rho0=6.0), "sensing": "full"})
few = TrainingConfig(max_episodes=4)
runs("long reach", scenario.to_world(), ("fql", "threshold"), (0,), agent, few)

# Small random worlds: unreachable destinations, batteries that run out, penalties and
# bonuses, full sensing, every rule firing at once.
SPREAD = {
    "C": (0.0, 0.0, 100.0, 100.0), "N": (0.0, 0.0, 100.0, 100.0), "F": (0.0, 50.0, 100.0, 100.0)
}
tiny = TrainingConfig(max_steps=40, max_episodes=5)
draw = np.random.default_rng(2024)
for k in range(12):
    size = int(draw.integers(3, 7))
    cells = [(int(x), int(y)) for x, y in draw.integers(0, size, (3, 2))]
    start, destination, station = cells
    if start == destination:
        destination = ((start[0] + 1) % size, start[1])
    obstacles = {(int(x), int(y)) for x, y in draw.integers(0, size, (size * size // 3, 2))}
    obstacles = frozenset(obstacles - {start, destination, station})
    world = World(size, obstacles, start, destination, station)
    agent = AgentConfig(
        sensing=("bump", "full")[k % 2],
        battery=BatteryConfig(drain_per_step=(1.8245, 7.5, 21.0)[k % 3]),
        reward=RewardConfig(depleted=(0.0, -5.0)[k % 2], reached=(2.5, 0.0)[k % 2]),
        learning=LearningConfig(
            alpha=(0.01, 0.5)[k % 2], lam=(0.9, 0.0)[k % 3 == 2], epsilon_scale=(10.0, 0.5)[k % 2]
        ),
        fuzzy=FuzzyConfig(distance=SPREAD) if k % 3 == 1 else FuzzyConfig(),
    )
    runs("random worlds", world, ("fql", "ql", "random"), (k,), agent, tiny)

# What the episodes leave behind: the table, T, the traces and the generator of a learner.
scenario = paper_scenario("paper-05")
for method in ("fql", "ql"):
    policy = make_policy(method, scenario.agent, robot_generators(3, 1)[0])
    robot = SingleRobot(scenario.to_world(), agent_for(method, scenario.agent))
    records = [asdict(robot.run_episode(policy, 100, i)) for i in range(1, 6)]
    q = policy.table.q
    learnt = (np.flatnonzero(q).tolist(), q[q != 0].tolist(), policy.table.steps)
    traces = policy.traces.tolist() if method == "fql" else None
    add("learners", (records, learnt, traces, policy.rng.bit_generator.state))

# A fleet of four for a few dozen steps of seeded random actions.
env = FleetEnv(fleet_scenario(4, seed=3, max_steps=40), route_info=True)
actions = np.random.default_rng(5)
observations, infos = env.reset(seed=5)
while env.agents:
    chosen = {a: int(actions.integers(2)) for a in env.agents}
    observations, rewards, terminations, truncations, infos = env.step(chosen)
    shown = {a: {k: v for k, v in info.items() if k != "action_mask"} for a, info in infos.items()}
    seen = sorted((a, o.tobytes()) for a, o in observations.items())
    add("fleet", (seen, rewards, terminations, truncations, shown, env.state().tobytes()))
add("fleet", (env.cycles, env.robots_array.tobytes(), env.known.tobytes()))

print(json.dumps({
    "numba imported": "numba" in sys.modules,
    "compiled": jit.COMPILED and bool(getattr(episode.run_steps, "signatures", ())),
    "digests": {part: sha.hexdigest() for part, sha in digests.items()},
}))
"""


@pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="numba is not installed")
def test_the_pure_python_core_keeps_numba_out_and_gives_the_compiled_results():
    ways = {}
    for pure in ("1", ""):  # both at once: two cores
        env = {**os.environ, PURE_PYTHON: pure}
        ways[pure] = subprocess.Popen(
            [sys.executable, "-c", WORKLOAD],
            cwd=ROOT,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
    results = {}
    for pure, process in ways.items():
        out, err = process.communicate(timeout=300)
        assert process.returncode == 0, err
        results[pure] = json.loads(out)
    python, compiled = results["1"], results[""]
    assert python["numba imported"] is False and python["compiled"] is False
    assert compiled["numba imported"] is True and compiled["compiled"] is True
    assert len(python["digests"]) == 7
    assert python["digests"] == compiled["digests"]
