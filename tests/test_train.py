"""``fleet train``: a run stopped and resumed from its checkpoint is the unbroken run."""

from __future__ import annotations

import concurrent.futures
import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import fleet_scenario

from arp_agent.policies.fql import FuzzyQLearning
from fleet.cli.commands import main
from fleet.env import load_scenario
from fleet.experiments.checkpoint import (
    checkpoint_arrays,
    load_checkpoint,
    save_checkpoint,
    training_from,
)
from fleet.experiments.fleet_runs import Training
from fleet.experiments.learner_state import COUNTERS
from fleet.experiments.train_command import CURVE, curve_row, start_training, train_scenario

FLEET = fleet_scenario(3, chargers=1, seed=4, drain=6.0, max_steps=40)
"""Three robots, one slow charger: trips that need it, episodes that differ."""


def _run(training: Training, episodes: int, curve: list | None = None) -> list:
    """``episodes`` more episodes; the learning curve, extended."""
    curve = [] if curve is None else curve
    for _ in range(episodes):
        curve.append(curve_row(training, training.run_episode()))
    return curve


def _tables(training: Training) -> list[np.ndarray]:
    return [np.array(p.q) for p in training.policies.values() if hasattr(p, "q")]


def _steps(training: Training) -> list[int]:
    return [p.table.steps for p in training.policies.values() if hasattr(p, "table")]


def _tied(training: Training) -> list[float]:
    return [p.tied for p in training.policies.values()]


def _with_clock(clock: str) -> dict:
    """:data:`FLEET` with ``agent.learning.epsilon_clock`` = ``clock``."""
    agent = FLEET["agent"] | {"learning": {"epsilon_clock": clock}}
    return FLEET | {"agent": agent}


def _histories(training: Training) -> list[tuple]:
    return [
        (r.outcome, r.steps, r.total_reward, tuple(r.actions))
        for runs in training.history.values()
        for r in runs
    ]


@pytest.mark.parametrize(
    ("method", "share", "clock"),
    [
        ("fql", False, "decisions"),
        ("fql", True, "decisions"),
        ("ql", False, "decisions"),
        ("fql", False, "episodes"),
        ("ql", True, "episodes"),
        ("fql", True, "episode_steps"),
        ("ql", False, "episode_steps"),
    ],
)
def test_a_resumed_training_is_the_unbroken_one(
    tmp_path: Path, method: str, share: bool, clock: str
):
    """Every ``epsilon_clock``: T of eps (the table's decisions, the episodes begun, the
    episode's steps) and the ``tied`` diagnostic go on from where the checkpoint left them."""
    scenario = load_scenario(_with_clock(clock))
    unbroken = Training(scenario, method, 7, share=share)
    whole = _run(unbroken, 25)

    first = Training(scenario, method, 7, share=share)
    save_checkpoint(first, tmp_path / "c.npz", _run(first, 10))
    checkpoint = load_checkpoint(tmp_path / "c.npz")
    resumed = training_from(checkpoint, scenario, same_scenario=True)
    curve = _run(resumed, 15, checkpoint.curve)

    assert resumed.episodes == unbroken.episodes == 25
    for ours, theirs in zip(_tables(resumed), _tables(unbroken), strict=True):
        np.testing.assert_array_equal(ours, theirs)
    assert _steps(resumed) == _steps(unbroken)
    assert len(_steps(unbroken)) == 3 and min(_steps(unbroken)) > 0
    assert resumed.wins == unbroken.wins
    assert _tied(resumed) == _tied(unbroken) and sum(_tied(unbroken)) > 0
    # The episodes after the checkpoint are the unbroken run's last 15, action for action.
    tail = [
        (r.outcome, r.steps, r.total_reward, tuple(r.actions))
        for runs in unbroken.history.values()
        for r in runs[10:]
    ]
    assert _histories(resumed) == tail
    assert curve == whole
    # And the run did learn something: the tables moved from zero.
    assert any(np.abs(t).sum() > 0 for t in _tables(unbroken))


def test_a_version_2_checkpoint_without_the_counters_resumes_as_the_unbroken_run(tmp_path):
    """Before version 3 a checkpoint kept no counters: every robot began each episode, so
    eps by ``episodes`` goes on from where it was; only ``tied`` starts again at 0."""
    scenario = load_scenario(_with_clock("episodes"))
    first = Training(scenario, "ql", 7)
    curve = _run(first, 5)
    entries = checkpoint_arrays(first, curve)
    for name in COUNTERS:
        del entries[name]
    np.savez(tmp_path / "v2.npz", **(entries | {"version": np.array(2)}))
    save_checkpoint(first, tmp_path / "v3.npz", curve)
    old, new = (
        training_from(load_checkpoint(tmp_path / name), scenario, same_scenario=True)
        for name in ("v2.npz", "v3.npz")
    )
    assert [p.learner[0]["begins"] for p in old.policies.values()] == [5] * 3
    assert _run(old, 5) == _run(new, 5)
    assert _tied(old) < _tied(new)


def test_shared_tables_stay_shared_after_a_restore(tmp_path: Path):
    scenario = load_scenario(FLEET)
    training = Training(scenario, "fql", 1, share=True)
    save_checkpoint(training, tmp_path / "c.npz", _run(training, 1))
    restored = training_from(load_checkpoint(tmp_path / "c.npz"), scenario, same_scenario=True)
    tables = {id(p.table) for p in restored.policies.values() if isinstance(p, FuzzyQLearning)}
    assert len(tables) == 1
    assert len(load_checkpoint(tmp_path / "c.npz").arrays["fql_q"]) == 1


def test_the_checkpoint_holds_the_traces_and_counters(tmp_path: Path):
    scenario = load_scenario(FLEET)
    training = Training(scenario, "fql", 2)
    save_checkpoint(training, tmp_path / "c.npz", _run(training, 3))
    arrays = load_checkpoint(tmp_path / "c.npz").arrays
    policies = list(training.policies.values())
    np.testing.assert_array_equal(arrays["traces"], np.stack([p.traces for p in policies]))
    assert arrays["fql_steps"].tolist() == [p.table.steps for p in policies]
    assert int(arrays["episodes"]) == 3
    assert arrays["fql_q"].shape == (3, 27, 2)


def _write(tmp_path: Path, mapping: dict, name: str = "fleet.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(mapping, sort_keys=False))
    return path


def _curve(path: Path) -> list[dict[str, str]]:
    with path.open() as file:
        return list(csv.DictReader(file))


def test_fleet_train_resume_continues_the_curve_and_the_tables(tmp_path: Path, capsys):
    file = _write(tmp_path, FLEET | {"name": "fleet"})
    whole, part = tmp_path / "whole", tmp_path / "part"
    args = [str(file), "--method", "fql", "--seed", "3", "--checkpoint-every", "4"]
    assert main(["train", *args, "--episodes", "12", "--out", str(whole)]) == 0
    assert main(["train", *args, "--episodes", "8", "--out", str(part)]) == 0
    # A row the killed run wrote past its last checkpoint is dropped on resume.
    with (part / CURVE).open("a") as handle:
        handle.write("9,0.5,1.0,2.0,3.0,0.1\n")
    resume = ["train", str(file), "--resume", str(part / "checkpoint.npz")]
    assert main([*resume, "--episodes", "12", "--out", str(part)]) == 0
    capsys.readouterr()
    assert _curve(part / CURVE) == _curve(whole / CURVE)
    assert len(_curve(whole / CURVE)) == 12
    a, b = (load_checkpoint(d / "checkpoint.npz").arrays for d in (whole, part))
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert (whole / "curve.png").stat().st_size > 0


def test_fleet_train_killed_midway_resumes_to_the_unbroken_result(tmp_path: Path):
    """A real kill (SIGKILL) of ``fleet train``, then ``--resume``: the unbroken result."""
    file = _write(tmp_path, FLEET | {"name": "fleet"})
    args = ["--method", "fql", "--seed", "5", "--episodes", "200", "--checkpoint-every", "2"]
    fleet = [sys.executable, "-m", "fleet", "train", str(file), *args]
    whole, part = tmp_path / "whole", tmp_path / "part"
    subprocess.run([*fleet, "--out", str(whole)], check=True, capture_output=True)
    process = subprocess.Popen(
        [*fleet, "--out", str(part)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    checkpoint = part / "checkpoint.npz"
    deadline = time.monotonic() + 60
    while not checkpoint.exists() and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.01)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    episodes = load_checkpoint(checkpoint).episodes
    assert 0 < episodes < 200  # killed midway, not after the end
    resumed = subprocess.run(
        [
            sys.executable,
            "-m",
            "fleet",
            "train",
            str(file),
            "--resume",
            str(checkpoint),
            "--episodes",
            "200",
            "--out",
            str(part),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    assert f"from episode {episodes}" in resumed.stderr
    a, b = (load_checkpoint(d / "checkpoint.npz").arrays for d in (whole, part))
    for key in ("fql_q", "fql_steps", "traces", "wins", "rngs", "env_rng", "curve_return_mean"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert _curve(part / CURVE) == _curve(whole / CURVE)


def test_ctrl_c_in_fleet_train_ends_the_episode_and_keeps_it(tmp_path: Path):
    """A real SIGINT before any regular checkpoint: the episode under way ends, a checkpoint
    holds every episode run, exit status 130, and ``--resume`` gives the unbroken result."""
    file = _write(tmp_path, FLEET | {"name": "fleet"})
    args = ["--method", "fql", "--seed", "5", "--episodes", "300", "--checkpoint-every", "1000"]
    fleet = [sys.executable, "-m", "fleet", "train", str(file), *args]
    whole, part = tmp_path / "whole", tmp_path / "part"
    subprocess.run([*fleet, "--out", str(whole)], check=True, capture_output=True)
    process = subprocess.Popen(
        [*fleet, "--out", str(part)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and process.poll() is None:
        curve = part / CURVE
        if curve.exists() and len(curve.read_text().splitlines()) > 3:
            break
        time.sleep(0.01)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    episodes = load_checkpoint(part / "checkpoint.npz").episodes
    assert 3 <= episodes < 300
    assert f"interrupted after episode {episodes}; go on with --resume" in stderr
    assert "Traceback" not in stderr
    resume = ["--resume", str(part / "checkpoint.npz"), "--episodes", "300"]
    subprocess.run(
        [sys.executable, "-m", "fleet", "train", str(file), *resume, "--out", str(part)],
        check=True,
        capture_output=True,
    )
    a, b = (load_checkpoint(d / "checkpoint.npz").arrays for d in (whole, part))
    for key in ("fql_q", "traces", "rngs", "env_rng", "curve_return_mean"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert _curve(part / CURVE) == _curve(whole / CURVE)


def test_a_stop_ends_training_after_the_episode_with_a_checkpoint(tmp_path: Path):
    training, curve = start_training(load_scenario(FLEET), "fql", 5)
    asked = iter([False, False, True])
    report = train_scenario(training, curve, tmp_path, episodes=50, stop=lambda: next(asked))
    assert report.stopped and training.episodes == 3
    assert load_checkpoint(tmp_path / "checkpoint.npz").episodes == 3


def test_a_stop_asked_in_the_last_episode_is_no_interruption(tmp_path: Path):
    training, curve = start_training(load_scenario(FLEET), "fql", 5)
    report = train_scenario(training, curve, tmp_path, episodes=3, stop=lambda: True)
    assert training.episodes == 1 and report.stopped  # asked after the first: it stops there
    asked = iter([False, False, True])
    training, curve = start_training(load_scenario(FLEET), "fql", 5)
    report = train_scenario(training, curve, tmp_path, episodes=3, stop=lambda: next(asked))
    assert training.episodes == 3 and not report.stopped  # asked in the last: done anyway


def test_fleet_train_runs_from_a_thread_other_than_the_main_one(tmp_path: Path) -> None:
    file = _write(tmp_path, FLEET | {"name": "fleet"})
    argv = ["train", str(file), "--method", "fql", "--episodes", "2", "--out", str(tmp_path / "o")]
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        assert pool.submit(main, argv).result() == 0  # no SIGINT handler there, and none needed


def test_without_episodes_it_trains_until_the_scenario_s_successes(tmp_path: Path):
    scenario = load_scenario(FLEET)
    training, curve = start_training(scenario, "fql", 0)
    report = train_scenario(training, curve, tmp_path, checkpoint_every=100)
    wanted = scenario.training.successes
    assert report.training.finished
    assert all(w >= wanted for w in training.wins.values()) or (
        training.episodes == scenario.training.max_episodes
    )
    assert len(report.curve) == training.episodes


def test_resume_to_no_more_episodes_than_the_checkpoint_has_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    file = _write(tmp_path, FLEET | {"name": "fleet"})
    out = tmp_path / "out"
    assert main(["train", str(file), "--method", "fql", "--episodes", "4", "--out", str(out)]) == 0
    resume = ["--resume", str(out / "checkpoint.npz"), "--out", str(out)]
    assert main(["train", str(file), *resume, "--episodes", "4"]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == (
        f"{out / 'checkpoint.npz'}: has run 4 episodes already; --episodes counts them too "
        "(episodes in all), so give more than 4"
    )
    assert load_checkpoint(out / "checkpoint.npz").episodes == 4
