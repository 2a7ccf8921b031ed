"""``examples/ppo_sb3.py``'s command line: its options, each with its help text."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from fleet.cli.args import add_quiet_option, baseline_list, positive_int
from fleet.experiments.evaluation import BASELINES

OPTIONS: tuple[tuple[str, Any, Any, str, str], ...] = (
    ("--timesteps", positive_int, 100_000, "STEPS", "robot-steps PPO trains for"),
    ("--seed", int, 0, "N", "seed of both trainings and of the paired evaluation episodes"),
    ("--episodes", positive_int, 20, "N", "paired evaluation episodes of every method"),
    (
        "--fql-episodes", positive_int, None, "N",
        "episodes FQL trains for (default: the scenario's rule, training.successes per robot "
        "and at most training.max_episodes)",
    ),
    (
        "--baselines", baseline_list, BASELINES, "M1,M2",
        f"methods evaluated beside PPO and FQL, or 'none' (default: {','.join(BASELINES)})",
    ),
    ("--eval-every", int, 5_000, "STEPS", "robot-steps between points of PPO's curve, 0: none"),
    ("--curve-episodes", int, 5, "N", "paired episodes of the seed at each point of the curve"),
    (
        "--tensorboard", Path, None, "DIR",
        "write SB3's scalars and the robots' episode metrics (episode/completed, depleted, wait, "
        "charges, ...) as TensorBoard event files into DIR/ppo_1 (the [tensorboard] extra)",
    ),
    ("--out", Path, Path("out/ppo"), "DIR", "folder of the model, the curve and FQL's files"),
)  # fmt: skip
"""The options with values: flag, type, default, metavar, help (the default said if not)."""


def build_parser() -> argparse.ArgumentParser:
    """The command line of this example."""
    parser = argparse.ArgumentParser(
        description="Train SB3 PPO (shared by all robots) and compare it with FQL and baselines."
    )
    parser.add_argument("file", type=Path, metavar="FILE", help="scenario file (YAML)")
    parser.add_argument("--scenario", metavar="NAME", help="the scenario, if FILE has several")
    for flag, kind, default, metavar, text in OPTIONS:
        said = text if "default:" in text or default is None else f"{text} (default: {default})"
        parser.add_argument(flag, type=kind, default=default, metavar=metavar, help=said)
    add_quiet_option(parser)
    return parser
