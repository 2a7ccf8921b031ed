"""SB3 PPO through SuperSuit (``examples/ppo_sb3.py``): it learns to recharge on a fleet that
must, and a seed gives one run. Skipped without the ``train`` extra."""

from __future__ import annotations

import csv
import importlib.util
import math
import sys
import time
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from fleet.env import FleetEnv
from fleet.experiments import evaluation
from fleet.experiments.evaluation import evaluate_method
from fleet.scenario.loader import load_scenarios

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = load_scenarios(ROOT / "scenarios" / "fleet_one_charger.yaml")[0]
"""Four robots, one slow charger; no trip reaches D on one battery."""

EPISODES = 10


def _example() -> ModuleType:
    """``examples/ppo_sb3.py`` as a module (examples/ is no package: its folder goes on
    ``sys.path``, as it does for a script run, for ``ppo_options`` beside it)."""
    if str(ROOT / "examples") not in sys.path:
        sys.path.insert(0, str(ROOT / "examples"))
    path = ROOT / "examples" / "ppo_sb3.py"
    spec = importlib.util.spec_from_file_location("ppo_sb3", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up here
    spec.loader.exec_module(module)
    return module


ppo_sb3 = _example()


def test_ppo_completes_more_trips_than_random() -> None:
    # 20,000 robot-steps: with the example's settings seeds 0-7 each then finish all four
    # trips. With gamma 0.99 and eq 12's reward alone PPO parks the robots at the charger,
    # finishes none, and this fails.
    curve = ppo_sb3.Curve(SCENARIO, every=5_000, episodes=2, seed=0)
    model, _ = ppo_sb3.train_ppo(SCENARIO, timesteps=20_000, seed=0, curve=curve)
    ppo = ppo_sb3.evaluate_ppo(SCENARIO, model, episodes=EPISODES, seed=0)
    random = evaluate_method(SCENARIO, "random", episodes=EPISODES, seed=0)
    assert ppo.mean["completion_rate"] > random.mean["completion_rate"]
    assert ppo.mean["depleted"] < random.mean["depleted"]
    # A point before training, then at the first rollout start past each 5,000 (rollouts of
    # 1024 robot-steps), and the end; the last is the model evaluated above.
    assert [row["timesteps"] for row in curve.rows] == [0, 5120, 10240, 15360, 20480]
    assert curve.rows[-1]["completion_rate"] == 1.0


def test_training_is_deterministic_for_a_seed() -> None:
    def parameters(seed: int) -> list[np.ndarray]:
        model, _ = ppo_sb3.train_ppo(SCENARIO, timesteps=1024, seed=seed)
        return [p.detach().numpy().copy() for p in model.policy.parameters()]

    first, again, other = parameters(3), parameters(3), parameters(4)
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)
    assert any(not np.array_equal(a, b) for a, b in zip(first, other, strict=True))


def test_the_curve_leaves_training_alone_and_out_of_its_time(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def parameters(model: ppo_sb3.PPO) -> list[np.ndarray]:
        return [p.detach().numpy().copy() for p in model.policy.parameters()]

    def slow(*args: object, **kwargs: object) -> evaluation.Evaluation:
        time.sleep(0.2)  # evaluation time the training time must not include
        return evaluation.evaluate_actor(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(ppo_sb3, "evaluate_actor", slow)
    plain, _ = ppo_sb3.train_ppo(SCENARIO, timesteps=2048, seed=3)
    curve = ppo_sb3.Curve(SCENARIO, every=1024, episodes=2, seed=0)
    started = time.perf_counter()
    watched, seconds = ppo_sb3.train_ppo(SCENARIO, timesteps=2048, seed=3, curve=curve)
    wall = time.perf_counter() - started
    for a, b in zip(parameters(plain), parameters(watched), strict=True):
        np.testing.assert_array_equal(a, b)
    assert [row["timesteps"] for row in curve.rows] == [0, 1024, 2048]
    assert curve.eval_seconds >= 3 * 0.2
    assert 0 < seconds <= wall - curve.eval_seconds
    trained = [row["train_seconds"] for row in curve.rows]
    assert trained == sorted(trained)
    assert all(row["train_seconds"] < row["wall_seconds"] for row in curve.rows)
    assert curve.rows[-1]["wall_seconds"] >= curve.rows[-1]["train_seconds"] + 2 * 0.2


def test_curve_is_written_as_csv_and_png(tmp_path: Path) -> None:
    rows = [
        {"timesteps": 0.0, "completion_rate": 0.0, "depleted": 1.0, "final_bl_mean": 0.0,
         "steps_per_task": math.nan, "train_seconds": 0.0, "wall_seconds": 0.1},
        {"timesteps": 5120.0, "completion_rate": 0.75, "depleted": 0.25, "final_bl_mean": 40.5,
         "steps_per_task": 30.0, "train_seconds": 2.0, "wall_seconds": 2.3},
    ]  # fmt: skip
    csv_path = ppo_sb3.write_curve(rows, tmp_path / ppo_sb3.CURVE_FILE)
    with csv_path.open(newline="") as file:
        read = list(csv.DictReader(file))
    assert list(read[0]) == list(ppo_sb3.CURVE_FIELDS)
    assert [row["timesteps"] for row in read] == ["0", "5120"]
    assert math.isnan(float(read[0]["steps_per_task"]))
    assert float(read[1]["completion_rate"]) == 0.75
    png = ppo_sb3.plot_curve(rows, tmp_path / ppo_sb3.CURVE_PLOT, title="t")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_actor_answers_every_robot_it_is_given_in_one_batch() -> None:
    model, _ = ppo_sb3.train_ppo(SCENARIO, timesteps=1024, seed=0)
    env = FleetEnv(SCENARIO)
    observations, infos = env.reset(seed=0)
    del observations["robot_0"], infos["robot_0"]  # as play_episode does once robot_0 is done
    actions = ppo_sb3.ppo_actor(model)(observations, infos)
    assert sorted(actions) == ["robot_1", "robot_2", "robot_3"]
    assert all(type(action) is int and action in (0, 1) for action in actions.values())
    batch = ppo_sb3.scale(np.stack(list(observations.values())))
    expected, _ = model.predict(batch, deterministic=True)
    assert list(actions.values()) == expected.tolist()


def test_main_rejects_an_unknown_scenario(capsys: pytest.CaptureFixture[str]) -> None:
    file = ROOT / "scenarios" / "long_trip.yaml"
    assert ppo_sb3.main([str(file), "--scenario", "nowhere"]) == 2
    assert "no scenario named 'nowhere'" in capsys.readouterr().err
    assert ppo_sb3.main([str(file), "--scenario", "long-16x16", "--eval-every", "-1"]) == 2
    assert "--eval-every" in capsys.readouterr().err


def test_main_s_options_pick_the_work_and_write_tensorboard_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    logs, out = tmp_path / "tb", tmp_path / "out"
    file = ROOT / "scenarios" / "fleet_one_charger.yaml"
    short = ["--timesteps", "1024", "--episodes", "1", "--eval-every", "0", "--fql-episodes", "2"]
    argv = [str(file), *short, "--baselines", "none", "--tensorboard", str(logs), "--out", str(out)]
    assert ppo_sb3.main(argv) == 0
    said = capsys.readouterr()
    rows = [line.split(" | ")[0] for line in said.out.splitlines() if line.startswith("| ")]
    assert rows == ["| method", "| ---", "| ppo (1024 steps)", "| fql (trained, 2 episodes)"]
    for meter in ("ppo: 100% 1024/1024 [", "fql: 100% 2/2 [", "evaluation: 100% 2/2 ["):
        assert meter in said.err  # (stderr is no terminal here: a line per tenth)
    assert "step/s" not in said.out
    events = EventAccumulator(str(logs / "ppo_1"))  # SB3's run folder
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"episode/completed", "episode/depleted", "episode/wait", "time/fps"} <= tags
    assert [event.step for event in events.Scalars("episode/depleted")] == [1024]


def test_main_refuses_tensorboard_without_it(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util,
        "find_spec",
        lambda name, *a: None if name == "tensorboard" else real(name, *a),
    )
    file = ROOT / "scenarios" / "fleet_one_charger.yaml"
    assert ppo_sb3.main([str(file), "--tensorboard", "tb"]) == 2
    assert capsys.readouterr().err == (
        "--tensorboard needs tensorboard, which is not installed: "
        "pip install 'arp-fleet[tensorboard]'\n"
    )
