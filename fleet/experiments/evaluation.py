"""Greedy evaluation: a trained fleet, a baseline or any controller, over the same episodes.

Episode e resets the env with the e-th seed of :func:`episode_seeds`, so every method plays the
same paired episodes; learners act greedily (:class:`~arp_agent.policies.rules.Greedy`). A
method's row is the mean of :func:`fleet.experiments.metrics.summarise` over the episodes,
summed as they are played: memory does not grow with the episodes (nor with their steps) past
the :data:`ROWS_KEPT` rows an :class:`Evaluation` keeps.
"""

from __future__ import annotations

import math
import sys
from array import array
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from arp_agent.policies.base import Policy
from arp_agent.policies.rules import Greedy
from arp_agent.records import EpisodeRecord
from arp_agent.runner import robot_generators
from fleet.env import FleetEnv, load_scenario
from fleet.experiments import fleet_runs
from fleet.experiments.metrics import METRICS, episode_result, summarise
from fleet.scenario.model import Scenario

if TYPE_CHECKING:
    from fleet.cli.progress import Progress

BASELINES: tuple[str, ...] = ("fis", "threshold", "reserve", "oracle", "random")
"""What a trained fleet is compared with by default."""

COLUMNS: tuple[str, ...] = tuple(
    "completion_rate depleted final_bl_mean steps_per_task wait_mean utilisation throughput".split()
)
"""The metrics an evaluation table shows, of :data:`fleet.experiments.metrics.METRICS`."""
STREAM_COLUMNS: tuple[str, ...] = tuple(
    "throughput tasks_completed task_wait_p95 completion_time_p95 deadline_misses depleted "
    "idle_share".split()
)
"""What it shows for a scenario with a task stream (the task metrics among them)."""


def columns_for(scenario: Scenario) -> tuple[str, ...]:
    """The table's columns for ``scenario``: :data:`STREAM_COLUMNS` with a task stream."""
    return STREAM_COLUMNS if scenario.tasks is not None else COLUMNS


_Play = Callable[[int, int], dict[str, EpisodeRecord]]

Tell = Callable[[], None]
"""Called after each evaluation episode (a command's progress)."""

ROWS_KEPT = 10_000
"""Per-episode rows an :class:`Evaluation` keeps (its first ones); its means are over all."""

_SUM_COMPENSATED = sys.version_info >= (3, 12)
"""Whether ``sum()`` of floats is compensated (Python 3.12 on), not a running ``+``."""


class _Mean:
    """The mean of the values added but NaN, exactly ``sum(values) / len(values)``: a running
    total where ``sum`` is one (else the values, 8 bytes each, summed by ``sum`` at the end)."""

    __slots__ = ("count", "total", "values")

    def __init__(self) -> None:
        self.count, self.total = 0, 0.0
        self.values = array("d") if _SUM_COMPENSATED else None

    def add(self, value: float) -> None:
        if math.isnan(value):
            return
        self.count += 1
        if self.values is None:
            self.total += value
        else:
            self.values.append(value)

    @property
    def mean(self) -> float:
        if not self.count:
            return math.nan
        return (self.total if self.values is None else sum(self.values)) / self.count


@dataclass(frozen=True)
class Evaluation:
    """One method over the evaluation episodes."""

    label: str
    episodes: list[dict[str, float]]
    """:func:`~fleet.experiments.metrics.summarise` of each episode, in order: all of them, or
    the first :data:`ROWS_KEPT` of a longer evaluation."""
    count: int | None = None
    """Episodes played (None: ``len(episodes)``)."""
    totals: dict[str, _Mean] | None = field(default=None, compare=False, repr=False)
    """Each metric summed over every episode played, as played (None: from :attr:`episodes`)."""

    @property
    def played(self) -> int:
        """Episodes the means are over."""
        return len(self.episodes) if self.count is None else self.count

    @property
    def mean(self) -> dict[str, float]:
        """Each metric's mean over the episodes where it is defined (NaN where it never is)."""
        if self.totals is not None:
            return {key: total.mean for key, total in self.totals.items()}
        keys = self.episodes[0] if self.episodes else METRICS
        return {key: _mean(row[key] for row in self.episodes) for key in keys}


_INIT_B, _MULT_B, _WORD = 0x8B51F9DD, 0x58F38DED, 0xFFFFFFFF
"""``np.random.SeedSequence.generate_state``'s hash constants (its mixing of the pool)."""


def iter_episode_seeds(seed: int, episodes: int) -> Iterator[int]:
    """:func:`episode_seeds` one at a time, none drawn ahead: ``generate_state``'s words (a
    prefix of a longer draw is the shorter draw), worked out as it does."""
    pool = [int(word) for word in np.random.SeedSequence(seed).pool]
    mix = _INIT_B
    for i in range(episodes):
        value = pool[i % len(pool)] ^ mix
        mix = (mix * _MULT_B) & _WORD
        value = (value * mix) & _WORD
        yield value ^ (value >> 16)


def episode_seeds(seed: int, episodes: int) -> list[int]:
    """The env seed of each evaluation episode, drawn from ``seed``: the same for every method."""
    return [int(s) for s in np.random.SeedSequence(seed).generate_state(episodes)]


def evaluate_actor(
    scenario: Scenario,
    actor: fleet_runs.Actor,
    *,
    episodes: int,
    seed: int,
    label: str = "actor",
    max_cycles: int | None = None,
    env: FleetEnv | None = None,
    on_episode: Tell | None = None,
) -> Evaluation:
    """``actor`` (see :data:`fleet.experiments.fleet_runs.Actor`) on ``scenario`` for ``episodes``
    paired episodes, in ``env`` if given (else one built from ``scenario`` and ``max_cycles``);
    ``on_episode`` after each."""
    env = env if env is not None else FleetEnv(scenario, max_cycles=max_cycles)
    play = partial(fleet_runs.play_episode, env, actor, traces=False)
    return _evaluate(env, play, episodes, seed, label, on_episode)


def evaluate_policies(
    scenario: Scenario,
    policies: Sequence[Policy],
    agents: Sequence,
    *,
    episodes: int,
    seed: int,
    label: str,
    max_cycles: int | None = None,
    on_episode: Tell | None = None,
) -> Evaluation:
    """One policy per robot (with the robot's agent config) for ``episodes`` paired episodes;
    the policies are used as they are: wrap learners in ``Greedy`` first."""
    routes = any(p.needs_routes for p in policies)
    env = FleetEnv(scenario, max_cycles=max_cycles, route_info=routes, agents=list(agents))
    by_agent = dict(zip(env.possible_agents, policies, strict=True))
    play = partial(fleet_runs.policy_episode, env, by_agent, traces=False)
    return _evaluate(env, play, episodes, seed, label, on_episode)


def evaluate_method(
    scenario: Scenario | str | Path | dict[str, Any],
    method: str,
    *,
    episodes: int,
    seed: int,
    max_cycles: int | None = None,
    on_episode: Tell | None = None,
) -> Evaluation:
    """A baseline (or an untrained learner, acting greedily on empty tables) on every robot of
    ``scenario`` (or of the one scenario of a YAML file, or a mapping)."""
    scenario = load_scenario(scenario)
    options = {"episodes": episodes, "seed": seed, "label": method, "on_episode": on_episode}
    if method in fleet_runs.JOINT_METHODS:
        env = FleetEnv(scenario, max_cycles=max_cycles, route_info=True)
        actor = fleet_runs.JOINT_METHODS[method](env)
        return evaluate_actor(scenario, actor, env=env, **options)
    methods = [method] * len(scenario.robots)
    policies, agents = fleet_runs.make_fleet_policies(scenario, methods, seed, share=False)
    greedy = _greedy(policies, seed)
    return evaluate_policies(scenario, greedy, agents, max_cycles=max_cycles, **options)


def evaluate_training(
    training: fleet_runs.Training,
    *,
    episodes: int,
    seed: int,
    label: str | None = None,
    on_episode: Tell | None = None,
) -> Evaluation:
    """The fleet a ``Training`` has trained, greedy, on its own scenario."""
    agents = training.env.possible_agents
    greedy = _greedy([training.policies[a] for a in agents], seed)
    configs = [training.env.robots[a].config for a in agents]
    label = label or f"{training.method or 'mixed'} (trained, {training.episodes} episodes)"
    options = {"episodes": episodes, "seed": seed, "label": label, "on_episode": on_episode}
    scenario, cycles = training.scenario, training.max_cycles
    return evaluate_policies(scenario, greedy, configs, max_cycles=cycles, **options)


def compare(
    scenario: Scenario,
    first: Iterable[Evaluation],
    baselines: Sequence[str] = BASELINES,
    *,
    episodes: int,
    seed: int,
    max_cycles: int | None = None,
    progress: Progress | None = None,
) -> list[Evaluation]:
    """``first`` (trained fleets, other controllers), then each baseline on the same episodes;
    ``progress`` counts the baselines' episodes (started by the caller)."""
    rows = list(first)
    options = {"episodes": episodes, "seed": seed, "max_cycles": max_cycles}
    for method in baselines:
        tell = partial(progress.advance, 1, method) if progress is not None else None
        rows.append(evaluate_method(scenario, method, on_episode=tell, **options))
    return rows


def format_table(evaluations: Sequence[Evaluation], columns: Sequence[str] = COLUMNS) -> str:
    """A Markdown table: one row per evaluation, the mean of each metric."""
    header = ["method", *columns]
    rows = [header, ["---"] * len(header)]
    for evaluation in evaluations:
        mean = evaluation.mean
        rows.append([evaluation.label, *(_cell(mean[key]) for key in columns)])
    return "\n".join("| " + " | ".join(cells) + " |" for cells in rows)


def _evaluate(
    env: FleetEnv, play: _Play, episodes: int, seed: int, label: str, on_episode: Tell | None
) -> Evaluation:
    """``play(index, env_seed)`` for each paired episode, each one's metrics summed as it ends
    (the first :data:`ROWS_KEPT` rows kept), ``on_episode`` told after each."""
    rows: list[dict[str, float]] = []
    totals: dict[str, _Mean] = {}
    for i, env_seed in enumerate(iter_episode_seeds(seed, episodes), start=1):
        row = summarise(episode_result(env, play(i, env_seed)))
        if not totals:
            totals = {key: _Mean() for key in row}
        for key, value in row.items():
            totals[key].add(value)
        if len(rows) < ROWS_KEPT:
            rows.append(row)
        if on_episode is not None:
            on_episode()
    return Evaluation(label, rows, episodes, totals or None)


def _greedy(policies: list[Policy], seed: int) -> list[Policy]:
    """The learners among ``policies`` acting greedily; robot k's ties, where its reading
    breaks them at random, drawn from the k-th child of the evaluation's ``seed``."""
    rngs = robot_generators(seed, len(policies))
    return [
        Greedy(p, rngs[k]) if hasattr(p, "greedy_action") else p  # type: ignore[arg-type]
        for k, p in enumerate(policies)
    ]


def _mean(values: Iterable[float]) -> float:
    defined = [v for v in values if not math.isnan(v)]
    return sum(defined) / len(defined) if defined else math.nan


def _cell(value: float) -> str:
    return "-" if math.isnan(value) else f"{value:.3g}" if abs(value) < 10 else f"{value:.1f}"


__all__ = ["BASELINES", "COLUMNS", "STREAM_COLUMNS", "Evaluation", "columns_for", "compare"]
__all__ += [
    "ROWS_KEPT",
    "episode_seeds",
    "evaluate_actor",
    "iter_episode_seeds",
]
__all__ += ["evaluate_method", "evaluate_policies", "evaluate_training", "format_table"]
