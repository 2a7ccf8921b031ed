"""Stable-Baselines3 PPO on the fleet: one network shared by every robot, through SuperSuit.

SuperSuit turns the PettingZoo env into a vector env with one entry per robot
(``pettingzoo_env_to_vec_env_v1``), so one PPO policy acts for, and learns from, every robot
(parameter sharing); ``concat_vec_envs_v1`` stacks a few copies of the fleet for SB3. After
training, the model acts greedily (``deterministic=True``) in the plain env and is evaluated with
:func:`fleet.experiments.evaluation.evaluate_actor` on the same paired episodes as our FQL (trained
here too) and the baselines; the table shows each learner's training time under it.

PPO's learning curve: every ``--eval-every`` robot-steps (:class:`Curve`, an SB3 callback at
the start of a rollout, so just after an update) the current policy plays ``--curve-episodes``
greedy paired episodes of the run's seed, the same episodes at every point, in an env of its
own; ``ppo_curve.csv`` and ``ppo_curve.png`` hold completion, depletions, final BL and steps
per task against robot-steps. The seconds these evaluations take are not training time: the
reported PPO training time (and the curve's ``train_seconds``) leave them out.

Run it with the ``train`` extra (torch on the CPU, stable-baselines3, supersuit)::

    .venv/bin/pip install -e '.[train]'
    .venv/bin/python examples/ppo_sb3.py scenarios/long_trip.yaml --scenario long-20x20
    .venv/bin/python examples/ppo_sb3.py scenarios/fleet_one_charger.yaml --episodes 10

It writes ``ppo.zip`` (the model), ``ppo_curve.csv`` and ``ppo_curve.png``, and FQL's
``checkpoint.npz`` and curve (in ``fql/``) into ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import functools
import importlib.util
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium
import numpy as np
from pettingzoo.utils.wrappers import BaseParallelWrapper
from ppo_options import build_parser  # (beside this file: a script's folder is on sys.path)

from fleet.cli.progress import Progress
from fleet.env import FleetEnv, parallel_env
from fleet.experiments.evaluation import (
    Evaluation,
    compare,
    evaluate_actor,
    evaluate_training,
    format_table,
)
from fleet.experiments.fleet_runs import Actor, Training
from fleet.experiments.tensorboard_log import EXTRA
from fleet.experiments.train_command import start_training, train_scenario
from fleet.reports.figures import new_figure, save_figure
from fleet.scenario.loader import ScenarioError, load_one_scenario
from fleet.scenario.model import Scenario

if TYPE_CHECKING:
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecEnv

OBSERVATION_HIGH = np.array([100.0, 100.0, 100.0, 1.0, 1.0], dtype=np.float32)
"""The top of each observation entry: the network sees each entry over it, all in 0-1."""

ENVS = 8
"""Vector entries PPO steps at once (robots x copies of the fleet), at least one copy."""

CURVE_FILE = "ppo_curve.csv"
CURVE_PLOT = "ppo_curve.png"
CURVE_FIELDS: tuple[str, ...] = (
    "timesteps",
    "completion_rate",
    "depleted",
    "final_bl_mean",
    "steps_per_task",
    "train_seconds",
    "wall_seconds",
)
"""A point of PPO's curve: the robot-steps trained on, the means of
:func:`fleet.experiments.evaluation.evaluate_actor` over the curve's episodes, the seconds of
training so far (the curve's evaluations left out) and the seconds so far with them."""


@dataclass(frozen=True)
class PpoSettings:
    """PPO's knobs: a small MLP, shorter rollouts and batches than SB3's defaults, a faster
    learning rate, a shorter horizon, and the reward shaping of :class:`TrainingView`.

    Why (``fleet_one_charger.yaml``, greedy evaluation): on eq 12 alone with SB3's gamma 0.99
    the robots park at the charger, its +0.1 a step being worth more than the few +1 near D,
    and finish no trip; at gamma 0.95 and 1e-3 they finish every trip after 60,000 steps
    (seeds 0-3). With both shaping terms every trip ends at D after 20,000 steps (seeds 0-7).
    ``long-20x20`` needs the progress term: without it no robot reached D (seeds 0 and 1,
    100,000 steps).
    """

    n_steps: int = 128
    """Steps of each vector entry per rollout."""
    batch_size: int = 256
    n_epochs: int = 10
    learning_rate: float = 1e-3
    gamma: float = 0.95
    gae_lambda: float = 0.95
    ent_coef: float = 0.01
    net_arch: tuple[int, ...] = (64, 64)
    completion_bonus: float = 10.0
    """Added to a robot's reward for each destination it reaches (see :class:`TrainingView`)."""
    progress: float = 5.0
    """Paid for a whole trip's worth of progress towards D (see :class:`TrainingView`)."""


class TrainingView(BaseParallelWrapper):
    """The fleet as PPO trains on it: observations scaled to 0-1 (:func:`scale`), and rewards
    shaped for training only (the evaluation reads the fleet's own outcomes).

    Eq 12 pays +0.1 for every step near the station and only a few +1 near D: over a long
    episode a robot earns more parked at the charger than by finishing its trip, and PPO (with
    gamma 0.99) finds that out. So a robot also gets ``bonus`` for every destination it
    reaches (the counterpart of ``agent.reward.depleted``), and ``progress`` times the share of
    its trip it covered in the step (DRD's fall over 100: negative when it moves away from D),
    which points a still-random policy at D.
    """

    def __init__(self, env: FleetEnv, bonus: float, progress: float) -> None:
        super().__init__(env)
        self.bonus = bonus
        self.progress = progress
        self.space = gymnasium.spaces.Box(0.0, 1.0, OBSERVATION_HIGH.shape, np.float32)
        """Every robot's observation space: the same object every call, as PettingZoo asks."""
        self._last: dict[str, tuple[int, float]] = {}
        """Each robot's destinations reached and DRD after the last step."""

    def observation_space(self, agent: str) -> gymnasium.spaces.Box:
        return self.space

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        observations, infos = self.env.reset(seed=seed, options=options)
        self._last = {a: (info["tasks_done"], info["inputs"][1]) for a, info in infos.items()}
        return {a: scale(o) for a, o in observations.items()}, infos

    def step(self, actions: dict[str, int]) -> Any:
        observations, rewards, terminations, truncations, infos = self.env.step(actions)
        for agent, info in infos.items():
            done, drd = self._last[agent]
            reached = info["tasks_done"] - done
            if reached:
                rewards[agent] += self.bonus * reached  # DRD starts again at a next task
            else:
                rewards[agent] += self.progress * (drd - info["inputs"][1]) / 100.0
            self._last[agent] = (info["tasks_done"], info["inputs"][1])
        scaled = {a: scale(o) for a, o in observations.items()}
        return scaled, rewards, terminations, truncations, infos


def scale(observations: np.ndarray) -> np.ndarray:
    """Observations (one or a batch) over :data:`OBSERVATION_HIGH`: what the network reads."""
    return (observations / OBSERVATION_HIGH).astype(np.float32)


def vector_env(
    scenario: Scenario, seed: int, settings: PpoSettings | None = None, envs: int = ENVS
) -> VecEnv:
    """An SB3 vector env of ``scenario``: one entry per robot, in ``envs // robots`` copies,
    as :class:`TrainingView` shows it.

    ``black_death_v3`` keeps robots that finished (at D or out of charge) as zero observations
    with zero reward until their copy ends: ``pettingzoo_env_to_vec_env_v1`` needs every robot
    in every step.
    """
    import supersuit as ss

    robots = len(scenario.robots)
    settings = settings or PpoSettings()
    env = TrainingView(
        parallel_env(scenario=scenario), settings.completion_bonus, settings.progress
    )
    vec = ss.pettingzoo_env_to_vec_env_v1(ss.black_death_v3(env))
    venv = ss.concat_vec_envs_v1(
        vec, max(1, envs // robots), num_cpus=0, base_class="stable_baselines3"
    )
    # SB3 seeds its env through VecEnv.seed, which SuperSuit's wrapper hands to a gymnasium
    # VectorEnv that has none: seed each copy here (copy i gets seed + i); SB3's reset()
    # then carries on their generators.
    venv.venv.reset(seed=seed)
    return venv


def train_ppo(
    scenario: Scenario,
    timesteps: int,
    seed: int,
    settings: PpoSettings | None = None,
    envs: int = ENVS,
    curve: Curve | None = None,
    progress: Progress | None = None,
    tensorboard: Path | None = None,
) -> tuple[PPO, float]:
    """PPO trained on ``scenario`` for ``timesteps`` robot-steps; the model and the seconds of
    training (without the time ``curve``, if given, spent evaluating). ``progress`` counts the
    robot-steps; ``tensorboard``, a folder, gets SB3's own scalars and the robots' episode
    metrics (:func:`watch`).

    Deterministic for a seed: torch on one thread, python, numpy and torch seeded, each copy
    of the fleet seeded; the same with or without ``curve``.
    """
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.utils import set_random_seed

    settings = settings or PpoSettings()
    torch.set_num_threads(1)
    set_random_seed(seed)
    venv = vector_env(scenario, seed, settings, envs)
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=settings.n_steps,
        batch_size=settings.batch_size,
        n_epochs=settings.n_epochs,
        learning_rate=settings.learning_rate,
        gamma=settings.gamma,
        gae_lambda=settings.gae_lambda,
        ent_coef=settings.ent_coef,
        policy_kwargs={"net_arch": list(settings.net_arch)},
        device="cpu",
        verbose=0,
        tensorboard_log=str(tensorboard) if tensorboard is not None else None,
    )
    callbacks = [watch(timesteps, progress, metrics=tensorboard is not None)]
    callbacks += [curve.callback()] if curve else []
    started = time.perf_counter()
    model.learn(total_timesteps=timesteps, callback=callbacks, tb_log_name="ppo")
    seconds = time.perf_counter() - started - (curve.eval_seconds if curve else 0.0)
    venv.close()
    return model, seconds


def watch(timesteps: int, progress: Progress | None, *, metrics: bool) -> BaseCallback:
    """An SB3 callback that advances ``progress`` by the robot-steps of every step, and if
    ``metrics`` records the metrics in the info of each robot whose episode ended
    (:mod:`fleet.env.episode_metrics`: ``completed``, ``depleted``, ``steps``, ``wait``,
    ``charges``, ``tasks_done``) as ``episode/NAME``: their means over each rollout are written
    with SB3's own scalars."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Watch(BaseCallback):
        def _on_training_start(self) -> None:
            if progress is not None:
                progress.start(timesteps)

        def _on_step(self) -> bool:
            if metrics:
                for info in self.locals.get("infos", ()):
                    for name, value in info.get("metrics", {}).items():
                        self.logger.record_mean(f"episode/{name}", value)
            if progress is not None:  # (the last rollout may go past the timesteps asked)
                progress.advance(min(self.training_env.num_envs, timesteps - progress.done))
            return True

    return Watch()


class Curve:
    """PPO's learning curve, taken while it trains: hand :meth:`callback` to ``learn``.

    At the start of the first rollout, of the first rollout at or past each multiple of
    ``every`` robot-steps (the policy has then been updated on all of them), and once more at
    the end, the policy plays ``episodes`` greedy episodes: the paired episodes of ``seed``,
    the same at every point. Points fall on whole rollouts (``n_steps`` times the vector
    entries: 1024 robot-steps with the defaults), so 5,000 gives 0, 5120, 10240, ... 40960,
    45056, ... They are played in a :class:`~fleet.env.FleetEnv` of the curve's own,
    which its resets seed, and ``predict(deterministic=True)`` draws nothing: the training's
    envs and generators are left as they were, so the weights are the same with or without
    the curve. :attr:`eval_seconds` is the time the evaluations took, which
    :func:`train_ppo` takes off its training time.
    """

    def __init__(self, scenario: Scenario, *, every: int, episodes: int, seed: int) -> None:
        if every < 1 or episodes < 1:
            raise ValueError(f"every ({every}) and episodes ({episodes}) must be at least 1")
        self.every = every
        self.episodes = episodes
        self.seed = seed
        self.env = FleetEnv(scenario)
        self.rows: list[dict[str, float]] = []
        self.eval_seconds = 0.0
        self._next = 0
        self._started = 0.0

    def start(self) -> None:
        """Training starts: the clock of the curve's seconds."""
        self._started = time.perf_counter()
        self._next = 0

    def maybe(self, model: PPO, timesteps: int) -> None:
        """A point, if ``timesteps`` has reached the next one due."""
        if timesteps >= self._next:
            self.point(model, timesteps)
            while self._next <= timesteps:
                self._next += self.every

    def finish(self, model: PPO, timesteps: int) -> None:
        """Training ended: a last point at ``timesteps``, unless there is one already."""
        if not self.rows or self.rows[-1]["timesteps"] != timesteps:
            self.point(model, timesteps)

    def point(self, model: PPO, timesteps: int) -> dict[str, float]:
        """``model`` evaluated now, appended to :attr:`rows`."""
        tick = time.perf_counter()
        evaluation = evaluate_actor(
            self.env.scenario,
            ppo_actor(model),
            episodes=self.episodes,
            seed=self.seed,
            env=self.env,
        )
        done = time.perf_counter()
        mean = evaluation.mean
        row = {
            "timesteps": float(timesteps),
            **{key: mean[key] for key in CURVE_FIELDS[1:5]},
            "train_seconds": tick - self._started - self.eval_seconds,
            "wall_seconds": done - self._started,
        }
        self.eval_seconds += done - tick
        self.rows.append(row)
        return row

    def callback(self) -> BaseCallback:
        """An SB3 callback that takes this curve's points."""
        from stable_baselines3.common.callbacks import BaseCallback

        curve = self

        class CurveCallback(BaseCallback):
            def _on_training_start(self) -> None:
                curve.start()

            def _on_rollout_start(self) -> None:
                curve.maybe(self.model, self.num_timesteps)

            def _on_step(self) -> bool:
                return True

            def _on_training_end(self) -> None:
                curve.finish(self.model, self.num_timesteps)

        return CurveCallback()


def write_curve(rows: list[dict[str, float]], path: Path) -> Path:
    """The curve as CSV (:data:`CURVE_FIELDS`); ``timesteps`` an integer, NaN where a metric
    is undefined (``steps_per_task`` with no task done)."""
    with path.open("w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=CURVE_FIELDS)
        writer.writeheader()
        for row in rows:
            writer.writerow(
                {k: str(int(v)) if k == "timesteps" else repr(float(v)) for k, v in row.items()}
            )
    return path


def plot_curve(rows: list[dict[str, float]], path: Path, title: str = "", dpi: int = 100) -> Path:
    """Completion rate and depletions against training robot-steps, two panels."""
    fig = new_figure(8.0, 3.2)
    axes = fig.subplots(1, 2, sharex=True)
    steps = [row["timesteps"] for row in rows]
    panels = [("completion_rate", "completion rate"), ("depleted", "robots depleted (mean)")]
    for ax, (key, label) in zip(axes, panels, strict=True):
        ax.plot(steps, [row[key] for row in rows], marker="o", markersize=3, color="tab:blue")
        ax.set_xlabel("training robot-steps")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].set_ylim(0, 1.05)
    axes[1].set_ylim(0, 1.05 * max(1.0, *(row["depleted"] for row in rows)))
    if title:
        fig.suptitle(title)
    return save_figure(fig, path, dpi=dpi)


def ppo_actor(model: PPO) -> Actor:
    """The fleet under ``model``, greedy: the live robots' observations in one batch."""

    def act(observations: dict[str, np.ndarray], _infos: dict[str, dict]) -> dict[str, int]:
        robots = list(observations)
        batch = scale(np.stack([observations[robot] for robot in robots]))
        actions, _ = model.predict(batch, deterministic=True)
        return {robot: int(action) for robot, action in zip(robots, actions, strict=True)}

    return act


def evaluate_ppo(
    scenario: Scenario, model: PPO, *, episodes: int, seed: int, label: str = "ppo"
) -> Evaluation:
    """``model`` on ``scenario``, greedy, over the paired episodes of ``seed``."""
    return evaluate_actor(scenario, ppo_actor(model), episodes=episodes, seed=seed, label=label)


def train_fql(
    scenario: Scenario,
    seed: int,
    out: Path,
    episodes: int | None = None,
    progress: Progress | None = None,
) -> tuple[Training, float]:
    """Our FQL trained for ``episodes`` (None: by the scenario's rule, ``training.successes``,
    at most ``training.max_episodes``), one table per robot, into ``out``; the Training and
    seconds."""
    training, curve = start_training(scenario, "fql", seed)
    report = train_scenario(training, curve, out, episodes=episodes, progress=progress)
    return report.training, report.episode_time


def run(
    scenario: Scenario, o: argparse.Namespace, settings: PpoSettings | None = None
) -> tuple[list[Evaluation], dict[str, float], Curve | None]:
    """PPO (with its curve every ``o.eval_every`` robot-steps, none if 0) and FQL trained, then
    both and the baselines evaluated on the same episodes; the table's rows, each learner's
    training seconds and PPO's curve, also written into ``o.out``. ``o``: the options
    (:func:`build_parser`'s, its defaults for those not given). Each stage shows its progress on
    stderr (:mod:`fleet.cli.progress`) unless ``o.quiet``."""
    o.out.mkdir(parents=True, exist_ok=True)
    curve = (
        Curve(scenario, every=o.eval_every, episodes=o.curve_episodes, seed=o.seed)
        if o.eval_every > 0
        else None
    )
    with Progress("ppo", "step", quiet=o.quiet) as bar:
        watched = {"curve": curve, "progress": bar, "tensorboard": o.tensorboard}
        model, ppo_seconds = train_ppo(scenario, o.timesteps, o.seed, settings, **watched)
    model.save(o.out / "ppo.zip")
    if curve is not None:
        write_curve(curve.rows, o.out / CURVE_FILE)
        title = f"{scenario.name}: PPO, seed {o.seed}, {o.curve_episodes} greedy episodes a point"
        plot_curve(curve.rows, o.out / CURVE_PLOT, title=title)
    with Progress("fql", "episode", quiet=o.quiet) as bar:
        training, fql_seconds = train_fql(scenario, o.seed, o.out / "fql", o.fql_episodes, bar)
    paired = {"episodes": o.episodes, "seed": o.seed}
    with Progress("evaluation", "episode", quiet=o.quiet) as bar:
        bar.start(o.episodes * (2 + len(o.baselines)))
        tell = functools.partial(bar.advance, 1)
        label = f"ppo ({o.timesteps} steps)"
        ppo = evaluate_actor(scenario, ppo_actor(model), label=label, on_episode=tell, **paired)
        fql = evaluate_training(training, on_episode=tell, **paired)
        rows = compare(scenario, [ppo, fql], o.baselines, progress=bar, **paired)
    return rows, {ppo.label: ppo_seconds, fql.label: fql_seconds}, curve


def main(argv: Sequence[str] | None = None) -> int:
    """Train, evaluate and print the table; 0 on success, 2 on a bad scenario."""
    args = build_parser().parse_args(argv)
    try:
        scenario = load_one_scenario(args.file, args.scenario)
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        return 2
    if args.eval_every < 0 or args.curve_episodes < 1:
        print("--eval-every must be 0 or more and --curve-episodes 1 or more", file=sys.stderr)
        return 2
    if args.tensorboard is not None and importlib.util.find_spec("tensorboard") is None:
        print(f"--tensorboard needs tensorboard, which is not installed: {EXTRA}", file=sys.stderr)
        return 2
    rows, seconds, curve = run(scenario, args)
    print(f"{scenario.name}: {args.episodes} paired episodes, seed {args.seed} (means)")
    print(format_table(rows))
    for label, value in seconds.items():
        print(f"training time, {label}: {value:.1f} s")
    written = [args.out / "ppo.zip", args.out / "fql"]
    if curve is not None:
        print(
            f"PPO's curve: {len(curve.rows)} points of {curve.episodes} episodes, "
            f"{curve.eval_seconds:.1f} s of evaluation (not in its training time)"
        )
        written[1:1] = [args.out / CURVE_FILE, args.out / CURVE_PLOT]
    print(f"wrote {', '.join(map(str, written))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
