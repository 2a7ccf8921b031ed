"""Checkpoints that cannot be used: each gives one line naming the file and what is wrong."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import fleet_scenario

from fleet.cli.commands import main
from fleet.env import load_scenario
from fleet.experiments.checkpoint import (
    CheckpointError,
    load_checkpoint,
    save_checkpoint,
    training_from,
)
from fleet.experiments.fleet_runs import Training
from fleet.experiments.train_command import curve_row

FLEET = fleet_scenario(3, seed=4, drain=6.0, max_steps=30) | {"name": "fleet"}


@pytest.fixture(scope="module")
def good(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A checkpoint of FQL on :data:`FLEET` after two episodes."""
    training = Training(load_scenario(FLEET), "fql", 0)
    curve = [curve_row(training, training.run_episode()) for _ in range(2)]
    path = tmp_path_factory.mktemp("good") / "checkpoint.npz"
    save_checkpoint(training, path, curve)
    return path


def _edited(good: Path, tmp_path: Path, **changes: np.ndarray | None) -> Path:
    """``good`` with entries replaced (or dropped, for None), written to a new file."""
    with np.load(good, allow_pickle=False) as data:
        arrays = {name: data[name] for name in data.files}
    for name, value in changes.items():
        if value is None:
            arrays.pop(name)
        else:
            arrays[name] = value
    path = tmp_path / "edited.npz"
    np.savez(path, **arrays)
    return path


def _problem(path: Path, scenario: dict = FLEET, *, resume: bool = True) -> str:
    with pytest.raises(CheckpointError) as caught:
        training_from(load_checkpoint(path), load_scenario(scenario), same_scenario=resume)
    (line,) = caught.value.problems
    assert line.startswith(f"{path}: ")
    assert "\n" not in line
    return line


def test_a_good_checkpoint_loads(good: Path):
    training = training_from(load_checkpoint(good), load_scenario(FLEET), same_scenario=True)
    assert training.episodes == 2


def test_a_truncated_file(good: Path, tmp_path: Path):
    path = tmp_path / "cut.npz"
    path.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    assert "not a valid checkpoint: damaged or cut short" in _problem(path)


def test_random_bytes(tmp_path: Path):
    path = tmp_path / "noise.npz"
    path.write_bytes(np.random.default_rng(0).bytes(4096))
    assert _problem(path).endswith(": not a valid checkpoint: not an .npz archive")


def test_a_missing_file(tmp_path: Path):
    assert _problem(tmp_path / "nothing.npz").endswith("no such file")


def test_a_foreign_npz(tmp_path: Path):
    path = tmp_path / "weights.npz"
    np.savez(path, w=np.zeros(3), b=np.ones(2))
    line = _problem(path)
    assert "not a valid checkpoint: not an arp-fleet file (no 'format' entry" in line
    assert "it has 'b', 'w')" in line


def test_pickled_objects_are_never_loaded(good: Path, tmp_path: Path):
    path = _edited(good, tmp_path, scenario=np.array([{"evil": 1}], dtype=object))
    line = _problem(path)
    assert "not a valid checkpoint: entry 'scenario' holds pickled Python objects" in line


def test_another_format_version(good: Path, tmp_path: Path):
    path = _edited(good, tmp_path, version=np.array(4))
    line = _problem(path)
    assert "not a valid checkpoint: format version 4; this arp-fleet reads 1, 2 and 3" in line


def test_a_rule_base_of_26_rules(good: Path, tmp_path: Path):
    path = _edited(good, tmp_path, fql_q=np.zeros((3, 26, 2)))
    line = _problem(path)
    assert "entry 'fql_q'" in line and "(3, 26, 2)" in line and "27 rules" in line


def test_traces_of_the_wrong_shape(good: Path, tmp_path: Path):
    path = _edited(good, tmp_path, traces=np.zeros((3, 27)))
    assert "entry 'traces'" in _problem(path)


def test_a_missing_entry(good: Path, tmp_path: Path):
    line = _problem(_edited(good, tmp_path, env_rng=None))
    assert line.endswith("not a valid checkpoint: entry 'env_rng' is missing")


def test_a_table_index_out_of_range(good: Path, tmp_path: Path):
    path = _edited(good, tmp_path, table=np.array([0, 1, 5]))
    assert "robot 2 (fql) points at table 5 of 3" in _problem(path)


def test_a_fleet_of_another_size(good: Path):
    smaller = fleet_scenario(2, seed=4, drain=6.0, max_steps=30) | {"name": "pair"}
    assert "trained for 3 robots; scenario 'pair' has 2" in _problem(good, smaller)


def test_resuming_on_another_scenario(good: Path):
    other = FLEET | {"training": {**FLEET["training"], "max_steps": 31}}
    line = _problem(good, other)
    assert "trained on another scenario" in line and "training.max_steps" in line


def test_evaluating_on_another_map_of_the_same_fleet_size_is_allowed(good: Path):
    other = FLEET | {"training": {**FLEET["training"], "max_steps": 31}}
    training = training_from(load_checkpoint(good), load_scenario(other), same_scenario=False)
    assert training.scenario.training.max_steps == 31


def _cli(tmp_path: Path, capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, list[str]]:
    file = tmp_path / "fleet.yaml"
    file.write_text(yaml.safe_dump(FLEET, sort_keys=False))
    code = main([args[0], str(file), *args[1:]])
    return code, capsys.readouterr().err.strip().splitlines()


@pytest.mark.parametrize("command", ["train --resume", "eval --checkpoint"])
def test_the_commands_give_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str
):
    damaged = tmp_path / "damaged.npz"
    damaged.write_bytes(b"PK\x03\x04 not really a zip")
    verb, option = command.split()
    code, err = _cli(tmp_path, capsys, verb, option, str(damaged))
    assert code == 2
    assert err == [
        f"{damaged}: not a valid checkpoint: damaged or cut short (its zip directory "
        "cannot be read: File is not a zip file)"
    ]


def test_resume_with_another_method_is_refused(
    good: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
):
    code, err = _cli(tmp_path, capsys, "train", "--resume", str(good), "--method", "ql")
    assert code == 2
    assert err == [f"{good}: --method ql differs from the checkpoint's fql"]


def test_training_a_fleet_without_learners_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
):
    code, err = _cli(tmp_path, capsys, "train", "--method", "fis", "--out", str(tmp_path))
    assert code == 2
    assert err == [
        f"{tmp_path / 'fleet.yaml'}: scenario '{FLEET['name']}': fleet train trains fql or ql, "
        "and no robot runs one (methods: fis); pick one with --method"
    ]
