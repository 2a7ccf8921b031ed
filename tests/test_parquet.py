"""``--format parquet``: every table also as typed Parquet beside its CSV, the same values
(nulls where the CSV is empty), written once complete; without pyarrow, one line before any
work."""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import pytest
import yaml
from conftest import corridor

from fleet.cli.commands import main
from fleet.outputs.parquet import kind_of, write_parquet

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")

MISSING = "needs pyarrow, which is not installed: pip install 'arp-fleet[parquet]'"


def csv_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    with path.open(encoding="utf-8", newline="") as file:
        header, *rows = list(csv.reader(file))
    return header, rows


def same_as_csv(path: Path) -> pa.Table:
    """The ``.parquet`` beside ``path``, checked field by field against the CSV: a null where
    a field is empty, else the value the field writes; returned for its types."""
    header, rows = csv_rows(path)
    table = pq.read_table(path.with_suffix(".parquet"))
    assert table.column_names == header and table.num_rows == len(rows)
    for j, name in enumerate(header):
        values = table.column(name).to_pylist()
        for text, value in zip([row[j] for row in rows], values, strict=True):
            if text == "":
                assert value is None, (name, text)
            elif isinstance(value, bool):
                assert str(value) == text.capitalize(), (name, text)
            elif isinstance(value, float):
                assert value == float(text) and not math.isnan(value), (name, text)
            else:
                assert str(value) == text, (name, text)
    return table


def test_columns_are_typed_by_their_values_or_as_declared(tmp_path: Path) -> None:
    path = tmp_path / "t.csv"
    path.write_text(
        "n,x,whole,flag,name,empty,huge\n"
        "1,0.5,2,True,a,,9223372036854775808\n"
        ",,3,False,,,1\n"
        "-4,1e-05,,True,c d,,2\n"
    )
    table = pq.read_table(write_parquet(path, {"whole": "float"}))
    types = {field.name: str(field.type) for field in table.schema}
    assert types == {
        "n": "int64",
        "x": "double",
        "whole": "double",
        "flag": "bool",
        "name": "string",
        "empty": "string",
        "huge": "string",  # (past int64: kept as its text)
    }
    assert table.to_pydict() == {
        "n": [1, None, -4],
        "x": [0.5, None, 1e-05],
        "whole": [2.0, 3.0, None],
        "flag": [True, False, True],
        "name": ["a", None, "c d"],
        "empty": [None, None, None],
        "huge": ["9223372036854775808", "1", "2"],
    }
    assert kind_of(["1", "2.5"]) == "float" and kind_of(["1", "x"]) == "str"
    assert not list(tmp_path.glob(".*"))  # (written whole: no temporary file left)


def test_a_sweep_writes_its_results_as_parquet_once_complete(tmp_path: Path) -> None:
    grid = {"policy": ["threshold", "fis"], "agent.battery.drain_per_step": [10.0, 60.0]}
    spec = {"scenario": corridor(), "grid": grid}
    file = tmp_path / "sweep.yaml"
    file.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    out = tmp_path / "out"
    argv = ["sweep", str(file), "--out", str(out), "--workers", "1", "--no-figures"]
    assert main([*argv, "--format", "parquet"]) == 0
    table = same_as_csv(out / "results.csv")
    types = {field.name: str(field.type) for field in table.schema}
    assert types["run_id"] == types["policy"] == "string"
    assert types["seed"] == types["run_seed"] == "int64"
    assert types["agent.battery.drain_per_step"] == "double"
    assert types["robots"] == types["depleted"] == types["wall_time"] == "double"
    assert table.column("steps_per_task").null_count > 0  # (robots that ran out: no tasks)
    assert main(argv) == 2  # (the results exist: --resume) ...
    assert main([*argv, "--resume", "--format", "parquet"]) == 0  # nothing to run: rewritten
    assert pq.read_table(out / "results.parquet").num_rows == 4


def test_eval_writes_eval_parquet(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    file = tmp_path / "corridor.yaml"
    file.write_text(yaml.safe_dump(corridor(drain=60.0)), encoding="utf-8")
    out = tmp_path / "eval"
    argv = ["eval", str(file), "--baselines", "threshold,random", "--episodes", "2"]
    assert main([*argv, "--out", str(out), "--format", "parquet"]) == 0
    assert f"wrote {out / 'eval.parquet'}" in capsys.readouterr().out
    table = same_as_csv(out / "eval.csv")
    assert str(table.schema.field("method").type) == "string"
    assert {str(f.type) for f in table.schema if f.name != "method"} == {"double"}
    assert table.column("steps_per_task").null_count == 2  # every robot ran out


@pytest.mark.parametrize("command", ["sweep", "eval", "run", "reproduce"])
def test_without_pyarrow_parquet_is_one_line_before_any_work(
    command: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # (import pyarrow raises ImportError)
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    out = tmp_path / "out"
    file = tmp_path / "missing.yaml"  # (not even read: the format is refused first)
    assert main([command, str(file), "--out", str(out), "--format", "parquet"]) == 2
    said = capsys.readouterr()
    assert said.out == "" and said.err == f"fleet {command}: --format parquet {MISSING}\n"
    assert not out.exists()


def test_run_and_reproduce_write_their_tables_as_parquet(tmp_path: Path) -> None:
    file = tmp_path / "corridor.yaml"
    file.write_text(yaml.safe_dump(corridor() | {"policy": "threshold"}), encoding="utf-8")
    out = tmp_path / "run"
    assert main(["run", str(file), "--out", str(out), "--format", "parquet"]) == 0
    robots = same_as_csv(out / "robots.csv")
    assert str(robots.schema.field("converged").type) == "bool"
    assert str(robots.schema.field("wait").type) == "double"
    assert str(same_as_csv(out / "episodes.csv").schema.field("steps").type) == "int64"
    out = tmp_path / "rep"
    argv = ["reproduce", "--methods", "fis,threshold", "--no-figures", "--out", str(out)]
    assert main([*argv, "--format", "parquet"]) == 0
    table = same_as_csv(out / "results.csv")
    assert str(table.schema.field("epochs").type) == "int64"  # all null: no learner
    assert table.column("epochs").null_count == table.num_rows == 30
    assert str(table.schema.field("final_bl").type) == "double"
