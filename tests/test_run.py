"""``fleet run FILE``: one scenario trained, its last episode reported, tables and figures."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import pytest
import yaml

from fleet.cli.commands import main
from fleet.experiments import run_command as fleet_run
from fleet.experiments.fleet_runs import train
from fleet.experiments.run_command import (
    EPISODE_COLUMNS,
    REPORTED,
    ROBOT_COLUMNS,
    run_scenario,
    write_tables,
)
from fleet.scenario.loader import load_scenarios

HETEROGENEOUS = (
    Path(__file__).resolve().parents[1] / "scenarios" / "examples" / "heterogeneous.yaml"
)
PNG = b"\x89PNG\r\n\x1a\n"


def tiny(name: str = "tiny", **extra: Any) -> dict[str, Any]:
    """Two robots on a 5x5 grid, one station with one slow charger, so they may queue."""
    return {
        "name": name,
        "grid": {"size": 5, "obstacles": [[2, 2]]},
        "robots": [
            {"start": [0, 0], "destination": [4, 4]},
            {"start": [4, 0], "destination": [0, 4], "policy": "threshold"},
        ],
        "stations": [
            {"position": [2, 0], "chargers": 1, "charge_model": {"model": "linear", "rate": 20}}
        ],
        "agent": {"battery": {"drain_per_step": 12.0}},
        "policy": "ql",
        "training": {"max_episodes": 15, "max_steps": 60},
        "seeds": [7, 8],
        **extra,
    }


def write(path: Path, data: Any) -> Path:
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def rows(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with path.open(encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        return list(reader.fieldnames or []), list(reader)


def test_run_writes_tables_summary_and_figures(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    file = write(tmp_path / "tiny.yaml", tiny())
    out = tmp_path / "out"
    assert main(["run", str(file), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "fleet run: " in captured.err and "/15 [" in captured.err  # (a line per tenth)
    assert "tiny: mixed seed 7" in captured.out
    assert "converged, reported" in captured.out  # a learner among the robots: training

    columns, episodes = rows(out / "episodes.csv")
    assert columns == list(EPISODE_COLUMNS)
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    n = summary["episodes"]
    assert 1 <= n <= 15
    assert len(episodes) == 2 * n
    assert {r["robot"] for r in episodes} == {"robot_0", "robot_1"}
    assert [int(r["episode"]) for r in episodes] == [i for i in range(1, n + 1) for _ in (0, 1)]
    for r in episodes:
        assert r["outcome"] in {"success", "depleted", "truncated"}
        assert 0 <= float(r["final_bl"]) <= 100
        assert int(r["a1"]) + int(r["a2"]) == int(r["steps"]) <= 60

    columns, robots = rows(out / "robots.csv")
    assert columns == list(ROBOT_COLUMNS)
    assert [r["method"] for r in robots] == ["ql", "threshold"]
    last = [r for r in episodes if int(r["episode"]) == n]
    for reported, episode in zip(robots, last, strict=True):
        assert reported["steps"] == episode["steps"]
        assert float(reported["wait"]) >= 0

    assert summary["scenario"] == "tiny"
    assert summary["seed"] == 7
    assert summary["methods"] == {"robot_0": "ql", "robot_1": "threshold"}
    assert summary["reported"] == REPORTED == "last episode"
    assert summary["metrics"]["robots"] == 2
    assert summary["metrics"]["episodes"] == n
    assert 0 <= summary["metrics"]["completion_rate"] <= 1
    assert summary["wall_time_s"] >= 0
    assert len(summary["stations"]) == 1
    for name in ("trajectories.png", "battery.png", "stations.png", "gantt.png"):
        data = (out / name).read_bytes()
        assert data.startswith(PNG) and len(data) > 1000, name
    assert not (out / "animation.gif").exists()


def test_baselines_say_whether_they_reached_d_not_whether_they_converged(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    file = write(tmp_path / "tiny.yaml", tiny())
    assert main(["run", str(file), "--out", str(tmp_path / "out"), "--method", "fis"]) == 0
    report = capsys.readouterr().out
    assert "reached D, reported: last episode" in report and "converged" not in report


def test_a_learner_that_needs_one_success_still_says_converged(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    file = write(tmp_path / "tiny.yaml", tiny())
    argv = ["run", str(file), "--out", str(tmp_path / "out"), "--method", "fql"]
    assert main([*argv, "--set", "training.successes=1"]) == 0
    report = capsys.readouterr().out
    assert "converged, reported: last episode" in report and "reached D" not in report


def test_method_seed_and_animation(tmp_path: Path) -> None:
    if not fleet_run.pillow_available():
        pytest.skip("pillow not installed")
    file = write(tmp_path / "tiny.yaml", tiny())
    out = tmp_path / "out"
    args = ["run", str(file), "--out", str(out), "--seed", "3", "--method", "threshold"]
    assert main([*args, "--animate"]) == 0
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["seed"] == 3
    assert summary["method"] == "threshold"
    assert summary["episodes"] == 1  # a fleet of baselines runs one episode
    assert (out / "animation.gif").read_bytes().startswith(b"GIF8")
    assert (out / "animation.svg").read_text(encoding="utf-8").startswith("<svg ")
    assert {"animation.gif", "animation.svg"} <= set(summary["files"])


def test_default_out_is_the_scenarios_outputs_dir(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    file = write(tmp_path / "tiny.yaml", tiny(outputs={"dir": "results/tiny"}))
    assert main(["run", str(file), "--method", "oracle"]) == 0
    assert (tmp_path / "results" / "tiny" / "summary.json").is_file()


def test_animate_without_pillow_exits_2(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(fleet_run, "pillow_available", lambda: False)
    file = write(tmp_path / "tiny.yaml", tiny())
    assert main(["run", str(file), "--out", str(tmp_path / "o"), "--animate"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--animate needs pillow" in err[0]
    assert not (tmp_path / "o").exists()


def test_two_scenarios_exit_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    file = write(tmp_path / "two.yaml", {"scenarios": [tiny("a"), tiny("b")]})
    assert main(["run", str(file), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert str(file) in err[0] and "2 scenarios" in err[0]
    assert not (tmp_path / "o").exists()


def test_scenario_and_set_pick_and_change_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    file = write(tmp_path / "two.yaml", {"scenarios": [tiny("a"), tiny("b")]})
    args = ["run", str(file), "--scenario", "b", "--method", "threshold", "--out", str(tmp_path)]
    assert main([*args, "--set", "agent.battery.drain_per_step=2.5"]) == 0
    err = capsys.readouterr().err
    assert f"fleet run {file}: b, threshold" in err
    robots = (tmp_path / "robots.csv").read_text()
    assert main([*args, "--out", str(tmp_path / "plain")]) == 0
    assert (tmp_path / "plain" / "robots.csv").read_text() != robots  # --set changed the run


def test_bad_file_exits_2_with_its_problems(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = tiny()
    data["grid"]["size"] = "big"
    file = write(tmp_path / "bad.yaml", data)
    assert main(["run", str(file), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and all(line.startswith(str(file)) for line in err)
    assert main(["run", str(tmp_path / "missing.yaml")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_heterogeneous_matches_train(tmp_path: Path) -> None:
    """The episodes are train's, record for record; the reported one is the last."""
    (scenario,) = load_scenarios(HETEROGENEOUS)
    seed = scenario.seeds[0]
    report = run_scenario(scenario, None, seed)
    trained = train(scenario, None, seed)
    assert report.episodes == trained.episodes
    for robot, run in trained.robots.items():
        assert report.history[robot] == run.episodes
        assert report.reported[robot] == run.episodes[-1]
        assert report.converged[robot] == run.converged
    assert report.methods == {"robot_0": "fql", "robot_1": "ql", "robot_2": "reserve"}
    assert len(report.occupancy) == len(report.sessions) == len(scenario.stations)
    for samples in report.occupancy:
        assert all(q >= 0 and 0 <= u for _, q, u in samples)
    for records in report.sessions:
        for r in records:
            assert r.robot in report.reported
            assert r.started is None or r.arrived <= r.started
    write_tables(report, tmp_path)
    _, robots = rows(tmp_path / "robots.csv")
    assert [r["robot"] for r in robots] == ["robot_0", "robot_1", "robot_2"]
    assert all(not math.isnan(float(r["wait"])) for r in robots)


def test_a_lifelong_runs_robots_count_their_tasks_and_are_not_called_a_success(
    tmp_path: Path,
) -> None:
    scenario = Path(__file__).resolve().parents[1] / "scenarios" / "examples" / "lifelong.yaml"
    out = tmp_path / "lifelong"
    assert main(["run", str(scenario), "--method", "threshold", "--out", str(out)]) == 0
    _, robots = rows(out / "robots.csv")
    summary = json.loads((out / "summary.json").read_text())
    assert sum(int(r["tasks_done"]) for r in robots) > 0
    assert {r["outcome"] for r in robots} <= {"horizon", "depleted"}
    done = sum(int(r["tasks_done"]) for r in robots)
    steps = summary["metrics"]["makespan"]
    assert summary["metrics"]["throughput"] == pytest.approx(done * 100 / steps)
    _, episodes = rows(out / "episodes.csv")
    assert "success" not in {e["outcome"] for e in episodes}


def test_an_episodic_robot_has_done_one_task_or_none(tmp_path: Path) -> None:
    scenario = Path(__file__).resolve().parents[1] / "scenarios" / "fleet_one_charger.yaml"
    assert main(["run", str(scenario), "--method", "threshold", "--out", str(tmp_path)]) == 0
    _, robots = rows(tmp_path / "robots.csv")
    assert [int(r["tasks_done"]) for r in robots] == [
        int(r["outcome"] == "success") for r in robots
    ]
