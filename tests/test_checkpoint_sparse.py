"""QL tables in checkpoints are kept as their written states (format version 2): the same
bits back, version 1 files (whole tables) still load, and damaged entries give one line."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import fleet_scenario
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from fleet.env import load_scenario
from fleet.experiments.checkpoint import (
    VERSION,
    CheckpointError,
    checkpoint_arrays,
    load_checkpoint,
    save_checkpoint,
    training_from,
)
from fleet.experiments.fleet_runs import Training
from fleet.experiments.learner_state import COUNTERS
from fleet.experiments.sparse_tables import to_dense, to_sparse
from fleet.experiments.train_command import curve_row

FLEET = fleet_scenario(3, seed=4, drain=6.0, max_steps=30) | {"name": "fleet"}


@pytest.fixture(scope="module")
def trained() -> tuple[Training, list[dict[str, float]]]:
    """QL on :data:`FLEET`, one table per robot, after three episodes."""
    training = Training(load_scenario(FLEET), "ql", 0)
    return training, [curve_row(training, training.run_episode()) for _ in range(3)]


def bits(table: np.ndarray) -> np.ndarray:
    return table.view(np.uint64)


def test_a_checkpoint_keeps_the_written_states_and_gives_back_the_same_bits(trained, tmp_path):
    training, curve = trained
    path = tmp_path / "c.npz"
    save_checkpoint(training, path, curve)
    with np.load(path, allow_pickle=False) as data:
        assert "ql_q" not in data.files and int(data["version"]) == VERSION >= 2
        written = len(data["ql_positions"])
    tables = [training.policies[a].table.q for a in training.env.possible_agents]
    assert written == sum(int(np.count_nonzero(bits(t).reshape(-1, 2).any(axis=1))) for t in tables)
    loaded = load_checkpoint(path).arrays["ql_q"]
    assert all(np.array_equal(bits(loaded[i]), bits(t)) for i, t in enumerate(tables))


def test_a_version_1_checkpoint_with_whole_tables_still_resumes(trained, tmp_path):
    training, curve = trained
    entries = checkpoint_arrays(training, curve)
    positions, values = entries.pop("ql_positions"), entries.pop("ql_values")
    entries["ql_q"] = to_dense(positions, values, len(entries["ql_steps"]), (101,) * 3 + (2,))
    entries["version"] = np.array(1)
    for name in COUNTERS:  # (version 3 on)
        del entries[name]
    old, new = tmp_path / "v1.npz", tmp_path / "v2.npz"
    np.savez(old, **entries)
    save_checkpoint(training, new, curve)
    scenario = load_scenario(FLEET)
    one = training_from(load_checkpoint(old), scenario, same_scenario=True)
    two = training_from(load_checkpoint(new), scenario, same_scenario=True)
    for agent in one.env.possible_agents:
        assert np.array_equal(bits(one.policies[agent].q), bits(two.policies[agent].q))
    assert curve_row(one, one.run_episode()) == curve_row(two, two.run_episode())


@pytest.mark.parametrize(
    ("entry", "value", "words"),
    [
        ("ql_positions", np.array([[0, 0, 0, 101]]), "outside 3 table(s) of 101x101x101 states"),
        ("ql_positions", np.array([[5, 0, 0, 0]]), "position [5, 0, 0, 0] is outside"),
        ("ql_positions", np.zeros((1, 3), dtype=np.int64), "expected integers of shape (k, 4)"),
        ("ql_values", np.zeros((7, 3)), "expected floats of shape"),
        ("ql_values", None, "entry 'ql_values' is missing"),
        ("ql_positions", np.array([[0, 1, 2, 3], [0, 1, 2, 3]]), "a state is listed twice"),
        ("ql_steps", np.zeros(100_000, dtype=np.int64), "100000 QL tables for 3 robots"),
    ],
)
def test_damaged_sparse_entries_give_one_line(trained, tmp_path, entry, value, words):
    training, curve = trained
    entries = checkpoint_arrays(training, curve)
    if value is None:
        del entries[entry]
    else:
        entries[entry] = value
        if entry == "ql_positions" and value.shape[1] == 4:
            entries["ql_values"] = np.zeros((len(value), 2))
        if entry == "ql_steps":  # positions in range of the tables it claims
            entries["ql_positions"] = np.zeros((0, 4), dtype=np.int64)
            entries["ql_values"] = np.zeros((0, 2))
    path = tmp_path / "bad.npz"
    np.savez(path, **entries)
    with pytest.raises(CheckpointError) as caught:
        load_checkpoint(path)
    (line,) = caught.value.problems
    assert line.startswith(f"{path}: not a valid checkpoint: ") and words in line
    assert "\n" not in line


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(0, 3), st.just(4), st.just(3), st.just(2))))
def test_sparse_and_back_is_the_same_bits(tables: np.ndarray) -> None:
    positions, values = to_sparse(tables)
    back = to_dense(positions, values, len(tables), tables.shape[1:])
    assert np.array_equal(bits(back), bits(tables))
