"""The peers' benchmark (benchmarks/peers.py): its driver, its failures, its rows."""

from __future__ import annotations

import json
import os
import sys

import numpy as np
import pytest

from benchmarks import peers
from benchmarks.peers import CASES, Limits, PeerCase, PeerRate, Stepper, drive, measure, run_in
from benchmarks.report import peer_block
from benchmarks.suite import main
from benchmarks.suite_rows import peer_rows
from benchmarks.throughput import Rate


class Counting(Stepper):
    """Four agents; the episode is over every third step, and one agent has arrived."""

    def __init__(self, n: int = 4, seed: int = 0) -> None:
        self.steps = 0

    def step(self, rng: np.random.Generator) -> tuple[int, int]:
        rng.integers(0, 5, size=4)
        self.steps += 1
        if self.steps % 3 == 0:
            self.resets += 1
        return 4, 3


def test_the_driver_times_only_the_steps_after_the_warm_up() -> None:
    stepper = Counting()
    done, active, steps, resets, seconds = drive(
        stepper, np.random.default_rng(0), Limits(warmup=10, measured=40, seconds=60.0)
    )
    assert stepper.steps == 3 + 10  # ceil(10 / 4) warm-up steps, then ten timed
    assert (done, active, steps) == (40, 30, 10)
    assert resets == 3  # after steps 6, 9 and 12 (the one after step 3 was in the warm-up)
    assert seconds > 0


def test_the_driver_stops_at_its_time_limit() -> None:
    stepper = Counting()
    done, _, steps, _, _ = drive(
        stepper, np.random.default_rng(0), Limits(warmup=0, measured=10**9, seconds=0.0)
    )
    assert steps == 64 and done == 4 * 64  # the clock is read every 64 steps


def test_a_peer_not_installed_is_said_so_and_measures_nothing(monkeypatch) -> None:
    monkeypatch.setitem(peers.STEPPERS, "rware", (Counting, "no-such-distribution-here"))
    rate = measure(PeerCase("rware", 16), peers.QUICK, 0)
    assert rate.error == f"no-such-distribution-here is not installed in {sys.executable}"
    assert rate.robot_steps == 0 and rate.per_second == 0.0


def test_a_peer_that_fails_is_reported_with_its_error(monkeypatch) -> None:
    def broken(n: int, seed: int) -> Stepper:
        raise RuntimeError("no map")

    monkeypatch.setitem(peers.STEPPERS, "rware", (broken, "numpy"))
    assert measure(PeerCase("rware", 1), peers.QUICK, 0).error == "RuntimeError: no map"
    monkeypatch.setitem(peers.STEPPERS, "rware", (Counting, "numpy"))
    rate = measure(PeerCase("rware", 1), Limits(0, 8, 60.0), 0)
    assert (rate.error, rate.version, rate.robot_steps) == ("", np.__version__, 8)


def test_run_in_an_interpreter_without_the_peers_gives_every_case_its_reason() -> None:
    rates = run_in(sys.executable, quick=True, seed=0)
    assert [(r.peer, r.n) for r in rates] == [(c.peer, c.n) for c in CASES]
    assert all("is not installed in" in r.error and r.robot_steps == 0 for r in rates)


def test_run_in_an_interpreter_that_is_not_there_says_which() -> None:
    rates = run_in("/no/such/python", quick=True, seed=0)
    assert len(rates) == len(CASES)
    assert all(r.error.startswith("/no/such/python: ") for r in rates)


def rate(env: str, n: int, seconds: float) -> Rate:
    return Rate("10x10", n, 1_000, 63, 0, 600, seconds, env, 0.01)


def test_the_peer_rows_compare_with_our_floor_and_our_env() -> None:
    pogema = PeerRate("pogema", 16, "1.4.0", 50_000, 40_000, 3_125, 10, 1.0)
    failed = PeerRate("rware", 16, error="rware is not installed in x")
    rows = peer_rows([pogema, failed], [rate("fleet", 16, 0.02)], [rate("floor", 16, 0.004)])
    peer, over, missing = rows
    assert peer.value == 50_000 and abs(peer.floor - 20.0 / 4.0) < 1e-9  # 20 us over 4 us
    assert "of agents on their way 40,000/s" in peer.note
    assert over.key == "fleet_10x10_n16_over_pogema" and abs(over.value - 1.0) < 1e-9
    assert missing.value is None and missing.note == "rware is not installed in x"
    assert all(r.met is None and r.target == "" for r in rows)


def test_the_peer_block_shows_measured_peers_apart_from_quoted_ones() -> None:
    pogema = PeerRate("pogema", 16, "1.4.0", 48_000, 40_000, 3_000, 10, 1.0)
    block = peer_block({"fleet env (ours)": {16: 54_000.0}}, [pogema])
    measured = block.split("peers measured in this run")[1]
    assert "POGEMA 1.4.0 (native API" in measured and "48,000" in measured
    assert "peers measured in this run" not in peer_block({}, [])


def test_only_peers_without_an_interpreter_is_refused(capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["--only", "peers"])
    assert exit_.value.code == 2
    assert "--only peers needs --peers PYTHON" in capsys.readouterr().err


def test_run_in_reads_the_rates_after_what_a_peer_printed_and_refuses_other_output(
    tmp_path,
) -> None:
    rate = PeerRate("rware", 1, "2.0.0", 10, 10, 10, 0, 0.5)
    chatty = tmp_path / "chatty"
    rows = [{**vars(rate), "peer": c.peer, "n": c.n} for c in CASES]
    chatty.write_text(f"#!/bin/sh\necho 'a peer says hello'\necho '{json.dumps(rows)}'\n")
    chatty.chmod(0o755)
    rates = run_in(str(chatty), quick=True, seed=0)
    assert [r.per_second for r in rates] == [20.0] * len(CASES)
    mute = tmp_path / "mute"
    mute.write_text("#!/bin/sh\necho 'no json here'\n")
    mute.chmod(0o755)
    assert all("no rates in its output" in r.error for r in run_in(str(mute), True, 0))


def test_the_peers_budget_is_our_fleet_envs() -> None:
    from benchmarks.suite import FULL

    assert vars(peers.FULL) == vars(FULL.fleet)


@pytest.fixture(scope="module")
def peers_python(tmp_path_factory: pytest.TempPathFactory) -> str:
    """An interpreter with the pinned peers: ``PEERS_PYTHON``, or a venv made as
    ``python -m benchmarks.peers --setup`` makes it (skipped where pip cannot install)."""
    if given := os.environ.get("PEERS_PYTHON"):
        return given
    folder = tmp_path_factory.mktemp("peers") / "venv"
    if peers.setup(str(folder)) != 0:
        pytest.skip("the pinned peers could not be installed (no package registry?)")
    return str(folder / "bin" / "python")


@pytest.mark.slow
def test_the_peers_themselves_step_and_are_counted_as_their_apis_step(peers_python) -> None:
    rates = {(r.peer, r.n): r for r in run_in(peers_python, quick=True, seed=0)}
    assert set(rates) == {(c.peer, c.n) for c in CASES}
    assert all(not r.error and r.robot_steps > 0 for r in rates.values()), rates
    for (peer, n), r in rates.items():
        assert r.version == ("2.0.0" if peer == "rware" else "1.4.0")
        if peer == "pogema_pettingzoo":  # finished agents leave its dicts
            assert r.active_robot_steps == r.robot_steps <= n * r.env_steps
        else:  # every agent every step; POGEMA's native lists keep the finished ones
            assert r.robot_steps == n * r.env_steps
            assert r.active_robot_steps <= r.robot_steps
        if peer != "rware":  # 64-step episodes: several in the quick budget
            assert r.resets > 0
    assert rates[("pogema", 16)].active_robot_steps < rates[("pogema", 16)].robot_steps
