"""``fleet reproduce --profile``: a named set of ``--set`` values, before those given, shown in
the settings line and written to profile.json; an unknown name is one line and exit 2."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from test_reproduce import REPO, fake_runs  # noqa: F401 (a fixture)

from fleet import cli
from fleet.experiments.profiles import PROFILES
from fleet.scenario.loader import load_scenarios

PAPER = REPO / "scenarios" / "paper.yaml"


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_every_profile_loads_on_the_paper_file(name: str) -> None:
    plain = load_scenarios(PAPER)
    changed = load_scenarios(PAPER, PROFILES[name])
    assert (changed == plain) == (PROFILES[name] == ())  # design: exactly the defaults


def test_design_is_the_default_and_writes_no_set(
    fake_runs: list[tuple],  # noqa: F811
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["reproduce", "--out", str(tmp_path), "--methods", "fis", "--no-figures"]
    assert cli.main(argv) == 0
    assert "Settings: profile=design," in capsys.readouterr().out
    assert json.loads((tmp_path / "profile.json").read_text()) == {"profile": "design", "set": []}


def test_a_profile_comes_before_the_set_values_given(
    fake_runs: list[tuple],  # noqa: F811
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["reproduce", "--out", str(tmp_path), "--methods", "fis", "--no-figures"]
    argv += ["--profile", "paper-fit", "--set", "training.max_episodes=200"]
    assert cli.main(argv) == 0
    assert "Settings: profile=paper-fit," in " ".join(capsys.readouterr().out.split())
    written = json.loads((tmp_path / "profile.json").read_text())
    assert written == {
        "profile": "paper-fit",
        "set": [*PROFILES["paper-fit"], "training.max_episodes=200"],
    }
    expected = load_scenarios(PAPER, written["set"])[0]
    assert all((c[3], c[4]) == (expected.agent, expected.training) for c in fake_runs)
    assert len(fake_runs) == 15


def test_an_unknown_profile_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert cli.main(["reproduce", "--out", str(tmp_path / "o"), "--profile", "best"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err == (
        "--profile: unknown profile 'best'; choose one of design, paper-fit\n"
    )
    assert not (tmp_path / "o").exists()


def test_paper_fit_is_the_searchs_chosen_row() -> None:
    # docs/readings_search.csv is scripts/search_readings.py's table; paper-fit is the row its
    # one-standard-error rule chose: the fewest changes within one sd of the closest.
    with open(REPO / "docs" / "readings_search.csv", encoding="utf-8") as file:
        rows = list(csv.DictReader(file))
    (chosen,) = [r for r in rows if r["chosen"] == "yes"]
    assert chosen["within_sd"] == "yes" and chosen["stage"] not in ("seeds", "maps")
    assert tuple(chosen["set"].split()) == PROFILES["paper-fit"]
    assert float(chosen["behind"]) > 0  # not the closest row: its lead is within the noise
