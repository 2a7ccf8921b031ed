"""One checkout's side of ``python -m benchmarks compare``: robot-steps per second of its
``fleet.env.FleetEnv`` on a given scenario, with uniformly random actions through the dict
API, in windows after a warm-up. Run as a script with the checkout first on ``PYTHONPATH``
and as the working folder (it imports the checkout's env and its own benchmarks' warm-up):

    python compare_worker.py SCENARIO.json --warmup N --window N --windows K [--state]

and prints ``{"rates": [...]}``. ``--state`` calls ``env.state()`` after every step, as a
centralised critic's training does.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np


def warm() -> None:
    """Load the checkout's compiled code before timing, as its own benchmarks do."""
    from benchmarks.fleet_step import warm as its_own

    its_own()


def run(env, rng: np.random.Generator, robot_steps: int, state: bool) -> int:
    """Step ``env`` with random actions until ``robot_steps`` robot-steps ran (resetting it
    whenever every robot is done); the robot-steps run."""
    done = 0
    while done < robot_steps:
        if not env.agents:
            env.reset()
        agents = env.agents
        env.step(dict(zip(agents, rng.integers(0, 2, size=len(agents)).tolist(), strict=True)))
        if state:
            env.state()
        done += len(agents)
    return done


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario")
    parser.add_argument("--warmup", type=int, required=True)
    parser.add_argument("--window", type=int, required=True)
    parser.add_argument("--windows", type=int, required=True)
    parser.add_argument("--state", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    warm()
    from fleet.env import FleetEnv

    with open(args.scenario, encoding="utf-8") as file:
        env = FleetEnv(json.load(file))
    rng = np.random.default_rng(args.seed)
    env.reset(seed=args.seed)
    run(env, rng, args.warmup, args.state)
    rates = []
    for _ in range(args.windows):
        start = time.perf_counter()
        done = run(env, rng, args.window, args.state)
        rates.append(done / (time.perf_counter() - start))
    print(json.dumps({"rates": rates}))


if __name__ == "__main__":
    main()
