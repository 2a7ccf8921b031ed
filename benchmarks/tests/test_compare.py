"""This checkout beside another (benchmarks/compare.py): its table, its rounds, its worker and
its command line, on hand-made rates and tiny cases (the real comparison takes minutes)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from benchmarks import compare
from benchmarks.compare import HERE, Result, Spec, table
from benchmarks.compare_worker import run
from benchmarks.fleet_step import Case, make_scenario
from fleet.env import FleetEnv

TINY = Spec("5x5, n = 2", Case(5, 2, obstacles=2), False, warmup=20, window=30, windows=2)


def test_the_table_gives_the_medians_the_ratio_and_its_range() -> None:
    result = Result(TINY, ours=[900.0, 1_100.0, 1_000.0], base=[2_000.0, 1_950.5, 2_100.0])
    result.ratios = [0.52, 0.47, 0.5]
    header, rule, row = table([result]).splitlines()
    assert header.startswith("| case | baseline") and rule.count("|") == header.count("|")
    assert row == "| 5x5, n = 2 | 2,000 | 1,000 | 0.50x | 0.47-0.52x |"


def test_the_rounds_alternate_the_checkouts_and_take_the_ratio_of_medians(
    monkeypatch, tmp_path
) -> None:
    baseline = tmp_path / "baseline"
    calls = []

    def measured(checkout: Path, scenario: Path, spec: Spec) -> list[float]:
        calls.append(checkout)
        assert json.loads(scenario.read_text())  # the case's scenario, written for both
        return [10.0, 30.0, 20.0] if checkout == HERE else [40.0, 40.0, 50.0]

    monkeypatch.setattr(compare, "measure", measured)
    (result,) = compare.compare(baseline, rounds=3, specs=(TINY,))
    assert calls == [HERE, baseline, baseline, HERE, HERE, baseline]
    assert result.ratios == [0.5] * 3  # 20 over 40 each round
    assert len(result.ours) == len(result.base) == 9 and result.ours[:3] == [10.0, 30.0, 20.0]


class Stub:
    """Two robots, done after every second step; records what it is asked."""

    def __init__(self) -> None:
        self.agents: list[str] = []
        self.steps = 0
        self.log: list[str] = []

    def reset(self) -> None:
        self.agents, self.steps = ["a", "b"], 0
        self.log.append("reset")

    def step(self, actions: dict[str, int]) -> None:
        assert list(actions) == self.agents and set(actions.values()) <= {0, 1}
        self.steps += 1
        self.agents = [] if self.steps == 2 else self.agents
        self.log.append("step")

    def state(self) -> None:
        self.log.append("state")


def test_the_worker_counts_robot_steps_and_resets_the_fleet_when_it_is_done() -> None:
    env = Stub()
    env.reset()
    assert run(env, np.random.default_rng(0), 7, state=False) == 8  # four steps of two robots
    assert env.log == ["reset", "step", "step", "reset", "step", "step"]
    env.log.clear()
    assert run(env, np.random.default_rng(0), 2, state=True) == 2
    assert env.log == ["reset", "step", "state"]


def test_the_worker_steps_the_fleet_env_through_its_episodes() -> None:
    env = FleetEnv(max_cycles=3)  # the four-robot demo
    env.reset(seed=0)
    assert run(env, np.random.default_rng(0), 40, state=True) >= 40  # several episodes


def test_measure_runs_the_worker_on_a_checkout_and_reads_its_window_rates(tmp_path) -> None:
    path = tmp_path / "case.json"
    path.write_text(json.dumps(make_scenario(TINY.case, np.random.default_rng(0))))
    rates = compare.measure(HERE, path, TINY)
    assert len(rates) == TINY.windows and all(r > 0 for r in rates)


def test_measure_says_which_checkout_failed(tmp_path) -> None:
    with pytest.raises(RuntimeError, match="failed") as error:
        compare.measure(tmp_path, tmp_path / "no-such-case.json", TINY)
    assert str(error.value).startswith(f"{tmp_path}: ")


def test_a_baseline_that_is_no_checkout_is_refused(tmp_path, capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        compare.main(["--baseline", str(tmp_path)])
    assert exit_.value.code == 2
    assert "is not a checkout of this project (no fleet/ in it)" in capsys.readouterr().err


def test_main_prints_the_table_and_writes_the_rates_as_json(monkeypatch, tmp_path, capsys) -> None:
    (tmp_path / "fleet").mkdir()
    plain = Result(TINY, ours=[100.0], base=[50.0], ratios=[2.0])
    state = Result(TINY, ours=[80.0], base=[40.0], ratios=[2.0])
    asked = []

    def compared(baseline: Path, rounds: int) -> list[Result]:
        asked.append((baseline, rounds))
        return [plain, state]

    monkeypatch.setattr(compare, "compare", compared)
    out = tmp_path / "figures.json"
    assert compare.main(["--baseline", str(tmp_path), "--rounds", "2", "--json", str(out)]) == 0
    assert asked == [(tmp_path.resolve(), 2)]
    printed = capsys.readouterr().out
    assert table([plain, state]) in printed
    assert "state() every step: 0.80x of its plain rate" in printed
    assert f"command: python -m benchmarks compare --baseline {tmp_path}" in printed
    payload = json.loads(out.read_text())
    assert payload[0] == {"case": TINY.label, "baseline": [50.0], "ours": [100.0], "ratios": [2.0]}
