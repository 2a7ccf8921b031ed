"""A scheduling sweep: the task metrics in its rows, the same rows for any worker count and on
Ray, the study's figures drawn from them."""

from __future__ import annotations

import csv
import re
import subprocess
import sys
from pathlib import Path

import pytest

from fleet.cli.commands import main
from fleet.env import FleetEnv
from fleet.experiments.evaluation import STREAM_COLUMNS
from fleet.experiments.metrics import METRICS
from fleet.experiments.sweep import run_sweep
from fleet.experiments.sweep_results import RESULTS
from fleet.experiments.sweep_spec import PAIRED_AXES, load_sweep, run_seed
from fleet.reports.scheduling_plots import SCHEDULING_METRICS, plot_scheduling
from fleet.scheduling import DISPATCHERS
from fleet.scheduling.board import TASK_METRICS

SMOKE = Path(__file__).resolve().parents[1] / "scenarios" / "sweeps" / "scheduling_smoke.yaml"


def rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as file:
        return [{k: v for k, v in row.items() if k != "wall_time"} for row in csv.DictReader(file)]


@pytest.fixture(scope="module")
def local(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("local")
    run_sweep(load_sweep(SMOKE), out, workers=1)
    return out


def test_the_rows_hold_the_task_metrics(local: Path) -> None:
    found = rows(local / RESULTS)
    assert len(found) == 8
    assert list(found[0])[-len(METRICS + TASK_METRICS) :] == [*METRICS, *TASK_METRICS]
    for row in found:
        released, done = float(row["tasks_released"]), float(row["tasks_completed"])
        assert 0 < done <= released
        assert float(row["throughput"]) == pytest.approx(done * 100 / 200)  # 200 ticks


def test_the_methods_of_a_cell_share_its_seed() -> None:
    sweep = load_sweep(SMOKE)
    assert "dispatch" in PAIRED_AXES
    by_rate: dict[str, set[int]] = {}
    for run in sweep.runs:
        by_rate.setdefault(run.cell["tasks.rate"], set()).add(run.seed)
    assert all(len(seeds) == 1 for seeds in by_rate.values())
    assert run_seed(0, {"tasks.rate": 0.05}) != run_seed(0, {"tasks.rate": 0.2})


def test_two_workers_give_the_same_rows(local: Path, tmp_path: Path) -> None:
    run_sweep(load_sweep(SMOKE), tmp_path, workers=2)
    assert rows(tmp_path / RESULTS) == rows(local / RESULTS)


def test_ray_gives_the_same_rows(local: Path, tmp_path: Path) -> None:
    pytest.importorskip("ray", reason="Ray is not installed (the [ray] extra)")
    run_sweep(load_sweep(SMOKE), tmp_path, executor="ray", workers=2)
    assert rows(tmp_path / RESULTS) == rows(local / RESULTS)


def test_the_figures_are_drawn_against_the_task_rate(local: Path, tmp_path: Path) -> None:
    paths = plot_scheduling(local / RESULTS, tmp_path)
    assert [p.name for p in paths] == [f"scheduling_{m}.png" for m in SCHEDULING_METRICS]
    assert all(p.stat().st_size > 1000 for p in paths)
    no_rate = tmp_path / "no_rate.csv"
    no_rate.write_text("run_id,robots.count,run_seed,throughput\nab,4,1,2.0\n")
    assert plot_scheduling(no_rate, tmp_path) == []


def test_the_warehouse_file_is_the_scripts() -> None:
    script = Path(__file__).resolve().parents[1] / "scripts" / "make_warehouse.py"
    done = subprocess.run([sys.executable, str(script), "--check"], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_the_docs_own_dispatcher_runs() -> None:
    doc = (Path(__file__).resolve().parents[1] / "docs" / "fleet.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", doc, re.DOTALL)
    (block,) = [b for b in blocks if "register_dispatcher" in b]
    try:
        exec(compile(block, "docs/fleet.md", "exec"), {})
        scenario = {
            "name": "own-dispatcher",
            "grid": {"size": 8, "obstacles": []},
            "robots": [{"start": [0, 0]}, {"start": [7, 7]}],
            "stations": [{"position": [0, 7], "chargers": 1}],
            "episode": {"mode": "lifelong", "horizon": 40},
            "tasks": [{"release": 0, "destination": [1, 1]}],
            "dispatch": "farthest_first",
        }
        env = FleetEnv(scenario)
        _, infos = env.reset(seed=0)
        assert infos["robot_1"]["job"] == "task" and infos["robot_0"]["job"] == "idle"
    finally:
        DISPATCHERS.pop("farthest_first", None)


def test_eval_shows_the_task_metrics(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["eval", str(SMOKE.parents[1] / "warehouse_fleet.yaml"), "--set", "robots.count=4"]
    argv += ["--set", "episode.horizon=60", "--episodes", "1", "--out", str(tmp_path)]
    assert main([*argv, "--baselines", "threshold,reservation"]) == 0
    with (tmp_path / "eval.csv").open(newline="") as file:
        table = list(csv.reader(file))
    assert table[0] == ["method", *STREAM_COLUMNS]
    assert [row[0] for row in table[1:]] == ["threshold", "reservation"]
    assert "| reservation |" in capsys.readouterr().out
