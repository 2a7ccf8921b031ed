"""`fleet reproduce`: the paper's values, our tables beside them, results.csv, figures, the CLI.

Runs are hand-made RunResults (or a fake ``run_robot`` returning them), so nothing here
depends on the learners.
"""

from __future__ import annotations

import csv
import json
import re
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from arp_agent.config import AgentConfig, TrainingConfig
from arp_agent.records import EpisodeRecord, RunResult
from arp_agent.world import World
from fleet.cli import commands as cli
from fleet.experiments import reproduce as rep
from fleet.experiments.reproduce import CSV_COLUMNS, ReproductionReport, ScenarioRuns
from fleet.reports import figures, tables
from fleet.reports.figures import FIGURE_NAMES, write_figures
from fleet.reports.paper_values import N_SCENARIOS, PAPER_METHODS, TABLE_METRICS, load_paper_tables

REPO = Path(__file__).resolve().parents[1]
PAPER_TEXT = REPO.parent / "shared" / "paper" / "arp-fql-navigation.txt"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

TINY = World.build(4, [(1, 1), (2, 1)], start=(0, 0), destination=(3, 3), station=(3, 0))
"""A 4x4 world: the robot goes round two obstacles to D."""

LEARNS = {"fql": True, "ql": True, "random": False}
TABLE_BYTES = {"fql": 432, "ql": 16_484_816}


# --- fixtures: hand-made records -------------------------------------------------------------


def episode(
    index: int = 1,
    outcome: str = "success",
    steps: int = 6,
    a2: int = 0,
    charges: int = 0,
    reward: float = 1.0,
) -> EpisodeRecord:
    """An episode of ``steps`` moves round TINY's obstacles, draining 1.8245 % per move."""
    route = [(0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (3, 2), (3, 3)]
    trajectory = (route * 10)[: steps + 1]
    battery = [100.0 - 1.8245 * k for k in range(steps + 1)]
    return EpisodeRecord(
        episode=index,
        outcome=outcome,  # type: ignore[arg-type]
        steps=steps,
        final_bl=battery[-1],
        a1=steps - a2,
        a2=a2,
        total_reward=reward,
        bumps=1,
        charges=charges,
        trajectory=trajectory,
        battery=battery,
        actions=[0] * (steps - a2) + [1] * a2,
    )


def run(
    method: str,
    seed: int = 0,
    epochs: int = 5,
    steps: int = 6,
    converged: bool = True,
    a2: int = 0,
    charges: int = 0,
) -> RunResult:
    """A learner: ``epochs`` episodes, the last five successes unless not converged; a
    baseline: one episode, a success if ``converged``."""
    learns = LEARNS.get(method, False)
    count = epochs if method in LEARNS else 1
    failed = "success" if converged else "depleted"
    if method in LEARNS:
        outcomes = ["depleted"] * (count - 5) + ["success"] * 5 if converged else [failed] * count
    else:
        outcomes = [failed]
    episodes = [episode(k + 1, o, steps, a2=a2, charges=charges) for k, o in enumerate(outcomes)]
    return RunResult(
        method=method,
        seed=seed,
        episodes=episodes,
        learns=learns,
        converged=converged,
        table_bytes=TABLE_BYTES.get(method, 0),
        successes_wanted=5 if method in LEARNS else 1,
    )


def scenario_runs(name: str, number: int | None, runs: dict[str, list[RunResult]]) -> ScenarioRuns:
    """One scenario of TINY with the given runs."""
    return ScenarioRuns(name, number, TINY, AgentConfig(), TrainingConfig(), runs)


def make_report(
    scenarios: list[ScenarioRuns], seeds: int = 1, paper: bool = True
) -> ReproductionReport:
    """A report over ``scenarios`` as ``reproduce`` would return it."""
    methods = tuple(scenarios[0].runs)
    return ReproductionReport(
        source="scenarios/paper.yaml",
        methods=methods,
        seeds=seeds,
        scenarios=scenarios,
        rows=[],
        seconds=3.2,
        paper=paper,
        csv_path=Path("out/results.csv"),
    )


RunsFor = Callable[[int, str, int], RunResult]


def paper_report(runs_for: RunsFor, methods: tuple[str, ...], seeds: int = 1) -> ReproductionReport:
    """The paper's 15 scenarios, ``runs_for(number, method, seed)`` giving each run."""
    scenarios = [
        scenario_runs(
            f"paper-{k:02d}", k, {m: [runs_for(k, m, s) for s in range(seeds)] for m in methods}
        )
        for k in range(1, N_SCENARIOS + 1)
    ]
    return make_report(scenarios, seeds)


def cells(text: str, label: str, column: int = 0) -> list[str]:
    """The cells of the table row whose ``column``-th cell is ``label`` (group bars dropped)."""
    for line in text.splitlines():
        parts = [p for p in re.split(r"\s*\|\s*|\s{2,}", line.strip()) if p]
        if len(parts) > column and parts[column] == label:
            return parts
    raise AssertionError(f"no row {label!r} in\n{text}")


def standard(k: int, method: str, seed: int) -> RunResult:
    """Scenario k: FQL takes 5 epochs and 14 steps, QL 10 + k epochs and 20 steps (k = 3: QL
    does not converge), FIS 16 steps, the oracle 14 steps, and only k = 2's threshold charges."""
    if method == "fql":
        return run("fql", seed, epochs=5, steps=14, a2=2)
    if method == "ql":
        return run("ql", seed, epochs=10 + k, steps=20, a2=4, converged=k != 3)
    if method == "fis":
        return run("fis", seed, steps=16)
    if method == "threshold":
        return run("threshold", seed, steps=18, a2=3, charges=int(k == 2))
    return run(method, seed, steps=14)


# --- the paper's values ----------------------------------------------------------------------


def test_paper_cells_match_the_paper_text() -> None:
    paper = load_paper_tables()
    assert paper.value(2, 5, "QL", "epochs") == 166
    assert paper.value(3, 11, "FIS", "final_bl") == 70.1
    assert paper.value(5, 15, "QL", "a2") == 14
    assert paper.value(4, 11, "fis", "steps") == 18
    assert paper.value(2, 1, "FIS", "epochs") is None  # NA: FIS does not learn
    with pytest.raises(KeyError, match="scenario=16"):
        paper.value(2, 16, "QL", "epochs")


def test_every_table_has_15_scenarios_by_3_methods() -> None:
    paper = load_paper_tables()
    for table, metrics in TABLE_METRICS.items():
        assert paper.scenarios(table) == list(range(1, N_SCENARIOS + 1))
        for k in range(1, N_SCENARIOS + 1):
            for method in PAPER_METHODS:
                for metric in metrics:
                    paper.value(table, k, method, metric)  # raises if missing
    assert len(paper.cells) == 15 * 3 * 5


def _caption(text: str, table: int) -> str:
    """The paper text from the caption of ``table`` on (the caption starts a line)."""
    return re.split(rf"^Table {table}\.", text, flags=re.MULTILINE)[1]


@pytest.mark.skipif(not PAPER_TEXT.is_file(), reason="the paper text is not beside the repo")
def test_every_cell_matches_the_paper_text() -> None:
    text = PAPER_TEXT.read_text(encoding="utf-8")
    paper = load_paper_tables()
    found = 0
    for table, metric in ((2, "epochs"), (3, "final_bl"), (4, "steps")):
        body = _caption(text, table).split("\nTable ")[0]
        for k, *values in re.findall(r"^(\d+)\t(\S+)\t(\S+)\t(\S+)$", body, re.MULTILINE):
            for method, value in zip(PAPER_METHODS, values, strict=True):
                want = None if value == "NA" else float(value)
                assert paper.value(table, int(k), method, metric) == want, (table, k, method)
                found += 1
    body = _caption(text, 5)
    k = 0
    for number, action, *values in re.findall(
        r"^(\d*)\ta_([12])\t(\d+)\t(\d+)\t(\d+)$", body, re.M
    ):
        k = int(number) if number else k
        for method, value in zip(PAPER_METHODS, values, strict=True):
            assert paper.value(5, k, method, f"a{action}") == float(value), (k, method, action)
            found += 1
    assert found == len(paper.cells)


# --- tables ----------------------------------------------------------------------------------


def test_tables_put_paper_values_beside_ours() -> None:
    report = paper_report(standard, ("fql", "ql", "fis", "oracle"))
    t2 = tables.table2(report)
    assert cells(t2, "5") == ["5", "NA", "166", "5", "15", "5"]  # paper FIS QL FQL | ours QL FQL
    assert cells(t2, "Scenario") == ["Scenario", "FIS", "QL", "FQL", "QL", "FQL"]
    assert "paper" in t2 and "ours" in t2
    t3 = tables.table3(report)
    # paper FIS QL FQL | ours FIS QL FQL ORACLE: 16 steps -> 100 - 1.8245 x 16 = 70.8
    assert cells(t3, "11") == ["11", "70.1", "80.0", "70.7", "70.8", "63.5", "74.5", "74.5"]
    assert cells(tables.table4(report), "1") == ["1", "14", "30", "16", "16", "20", "14", "14"]
    t5 = tables.table5(report)
    assert cells(t5, "15") == ["15", "a1", "14", "12", "10", "16", "16", "12", "14"]
    assert cells(t5, "a2", column=0)[:4] == ["a2", "0", "10", "7"]  # scenario 1's second row


def test_not_converged_and_failed_runs_are_marked() -> None:
    report = paper_report(standard, ("fql", "ql", "fis"))
    assert cells(tables.table2(report), "3")[-2:] == ["n.c.", "5"]
    # paper FQL 74.4 | ours FIS (16 moves) 70.8, QL n.c., FQL (14 moves) 74.5
    assert cells(tables.table3(report), "3")[-4:] == ["74.4", "70.8", "n.c.", "74.5"]

    def fis_fails(k: int, method: str, seed: int) -> RunResult:
        return run(method, seed, converged=not (method == "fis" and k == 4))

    assert cells(tables.table4(paper_report(fis_fails, ("fis",))), "4")[-1] == "fail"


def test_two_seeds_show_mean_and_sd() -> None:
    def by_seed(k: int, method: str, seed: int) -> RunResult:
        if method == "fql":
            return run("fql", seed, epochs=5 + 2 * seed, steps=14 + 2 * seed)
        return run("ql", seed, epochs=9, converged=seed == 0 or k != 2)

    report = paper_report(by_seed, ("fql", "ql"), seeds=2)
    t2 = tables.table2(report)
    assert cells(t2, "1")[-2:] == ["9.0 ± 0.0", "6.0 ± 1.4"]
    assert cells(t2, "2")[-2:] == ["9.0 (1/2)", "6.0 ± 1.4"]  # one seed of two converged
    t3 = tables.table3(report)  # 14 and 16 moves: 74.457 and 70.808
    assert cells(t3, "1")[-1] == "72.6 ± 2.6"
    assert "mean ± sd over 2 seeds" in " ".join(t3.split())  # the legend may wrap


def test_stat_cell() -> None:
    assert tables.stat_cell([5.0], 1, 0) == "5"
    assert tables.stat_cell([74.457], 1, 1) == "74.5"
    assert tables.stat_cell([5.0, 7.0], 2, 0) == "6.0 ± 1.4"
    assert tables.stat_cell([5.0], 3, 0) == "5.0 (1/3)"
    assert tables.stat_cell([], 2, 0) == "n.c."
    assert tables.stat_cell([], 1, 0, missing="fail") == "fail"


def test_closing_lines() -> None:
    report = paper_report(standard, ("fql", "ql", "fis", "threshold", "oracle"))
    text = " ".join(tables.format_report(report).split())  # closing lines may wrap
    # QL: 11..25 epochs without scenario 3 (13): median of 14 values = 18.5; paper 5 vs 24.
    assert "FQL vs QL: median epochs 5.0 vs 18.5 (paper 5.0 vs 24.0)" in text
    assert "mean steps 14.0 vs 20.0 (paper 15.9 vs 26.3); converged 15/15 vs 14/15" in text
    assert "15 scenarios x 5 methods x 1 seed in 3.2 s" in text
    gaps = tables.oracle_gaps(report)
    assert "fis +2.0, ql +6.0, fql +0.0, threshold +4.0" in gaps
    assert "shortest feasible route" in gaps
    memory = tables.memory(report)
    assert "fql 432 B [27 rules x 2 actions]" in memory
    assert "ql 16.5 MB (16,484,816 B) [101^3 states x 2 actions]" in memory
    charging = tables.charging(report)
    assert "threshold 1" in charging and "fql 0" in charging
    assert "a full battery suffices in 15 of 15" in charging

    def charges_without_converging(k: int, method: str, seed: int) -> RunResult:
        # Scenario 3's FQL charges in its last episode but never converges (n.c. in the tables)
        return run(method, seed, charges=int(k == 3), converged=not (method == "fql" and k == 3))

    charging = tables.charging(paper_report(charges_without_converging, ("fql", "ql")))
    assert "charged (n.c. and fail left out): ql 1, fql 0" in " ".join(charging.split())

    def oracle_charges_and_fails(k: int, method: str, seed: int) -> RunResult:
        return run(method, seed, charges=int(k == 2), converged=k != 2)

    charging = " ".join(
        tables.charging(paper_report(oracle_charges_and_fails, ("oracle",))).split()
    )
    assert "oracle 0. The oracle charged in 1: a full battery suffices in 14 of 15" in charging
    assert "BL = 100 - 1.8245 x moves" in text
    assert "100 - 1.83 (steps - 2)" in text and "not fitted" in text


def test_other_files_show_our_columns_only() -> None:
    scenarios = [scenario_runs("long-a", None, {"fql": [run("fql")], "fis": [run("fis")]})]
    report = make_report(scenarios, paper=False)
    text = tables.format_report(report)
    assert cells(tables.table3(report), "long-a") == ["long-a", "89.1", "89.1"]
    assert "paper" not in tables.table4(report)
    assert "not the paper's scenarios" in text


def test_paper_numbers_need_the_papers_names_in_order() -> None:
    names = [f"paper-{k:02d}" for k in range(1, 16)]
    assert rep.paper_numbers(names) == list(range(1, 16))
    assert rep.paper_numbers(names[::-1]) is None
    assert rep.paper_numbers(names[:14]) is None
    assert rep.paper_numbers([f"other-{k}" for k in range(15)]) is None


# --- reproduce: the runs and results.csv ----------------------------------------------------


@dataclass(frozen=True)
class FakeScenario:
    """What reproduce needs of a Scenario."""

    name: str
    world: World = TINY
    agent: AgentConfig = field(default_factory=AgentConfig)
    training: TrainingConfig = field(default_factory=lambda: TrainingConfig(max_steps=50))

    def to_world(self) -> World:
        return self.world


@pytest.fixture
def fake_runs(monkeypatch: pytest.MonkeyPatch) -> list[tuple]:
    """Replace run_robot with one that records its arguments and returns hand-made runs."""
    calls: list[tuple] = []

    def fake(scenario: rep.ScenarioLike, method: str, seed: int) -> RunResult:
        calls.append((scenario.to_world(), method, seed, scenario.agent, scenario.training))
        return run(method, seed, epochs=5 + seed, steps=6)

    monkeypatch.setattr(rep, "run_robot", fake)
    return calls


def test_reproduce_calls_run_robot_and_writes_results_csv(
    fake_runs: list[tuple], tmp_path: Path
) -> None:
    scenarios = [FakeScenario("a"), FakeScenario("b", agent=AgentConfig(sensing="full"))]
    report = rep.reproduce_scenarios(
        scenarios, tmp_path / "out", seeds=2, methods=["fql", "fis", "ql"], figures=False
    )
    expected = [
        (s.world, m, seed, s.agent, s.training)
        for s in scenarios
        for m in ("fql", "fis", "ql")
        for seed in (0, 1)
    ]
    assert sorted(fake_runs, key=repr) == sorted(expected, key=repr)
    assert report.seconds >= 0 and report.paper is False

    with (tmp_path / "out" / "results.csv").open(encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert tuple(rows[0]) == CSV_COLUMNS
    assert len(rows) == len(report.rows) == 2 * 3 * 2
    assert {(r["scenario"], r["method"], r["seed"]) for r in rows} == {
        (s, m, str(seed)) for s in "ab" for m in ("fql", "fis", "ql") for seed in (0, 1)
    }
    fql1 = next(r for r in rows if r["method"] == "fql" and r["seed"] == "1")
    assert fql1["epochs"] == "6" and fql1["steps"] == "6" and fql1["converged"] == "True"
    assert fql1["final_bl"] == "89.053" and fql1["outcome"] == "success"
    assert all(r["epochs"] == "" for r in rows if r["method"] == "fis")
    assert report.headline is not None and (tmp_path / "out" / "headline.json").is_file()
    rep.reproduce_scenarios(scenarios, tmp_path / "out", methods=["fql", "fis"], figures=False)
    assert not (tmp_path / "out" / "headline.json").exists()  # no QL: no headline, none stale


def test_reproduce_rejects_bad_requests(fake_runs: list[tuple], tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="seeds"):
        rep.reproduce_scenarios([FakeScenario("a")], tmp_path, seeds=0)
    with pytest.raises(ValueError, match="nope"):
        rep.reproduce_scenarios([FakeScenario("a")], tmp_path, methods=["fql", "nope"])
    assert fake_runs == []


# --- figures ---------------------------------------------------------------------------------


def test_figures_are_written_as_png(tmp_path: Path) -> None:
    scenarios = [
        scenario_runs(
            name,
            k,
            {
                "fql": [run("fql", epochs=7, a2=2, charges=1)],
                "ql": [run("ql", epochs=9, converged=k == 1)],
            },
        )
        for k, name in enumerate(("one", "two"), start=1)
    ]
    written = write_figures(scenarios, tmp_path / "figs")
    assert sorted(p.name for p in written) == sorted(FIGURE_NAMES.values())
    for path in written:
        assert path.parent == tmp_path / "figs"
        assert path.read_bytes()[:8] == PNG_MAGIC and path.stat().st_size > 1000


def test_figures_4_and_6_mark_the_runs_that_did_not_converge(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    drawn = []
    monkeypatch.setattr(figures, "save_figure", lambda fig, path, dpi=0: drawn.append(fig) or path)
    scenarios = [
        scenario_runs(name, k, {"fql": [run("fql", epochs=9, converged=k == 1)]})
        for k, name in enumerate(("one", "two"), start=1)
    ]
    figures.fig4_battery(scenarios, tmp_path / "4.png")
    figures.fig6_reward(scenarios, tmp_path / "6.png")
    lines = drawn[0].axes[0].get_lines()
    assert [(line.get_label(), line.get_linestyle()) for line in lines] == [
        ("1", "-"),
        ("2 (n.c.)", "--"),
    ]
    assert lines[0].get_color() != lines[1].get_color()
    notes = [(t.get_text(), t.xy[0]) for t in drawn[1].axes[0].texts]
    assert notes == [("n.c.", 1)]  # over the second bar only


def test_fig3_hatches_the_bars_that_did_not_converge_on_a_log_axis(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    drawn = []
    monkeypatch.setattr(figures, "save_figure", lambda fig, path, dpi=0: drawn.append(fig) or path)
    scenarios = [
        scenario_runs(
            name, k, {"fql": [run("fql", epochs=9), run("fql", epochs=500, converged=k == 1)]}
        )
        for k, name in enumerate(("one", "two"), start=1)
    ]
    figures.fig3_epochs(scenarios, tmp_path / "3.png")
    ax = drawn[0].axes[0]
    assert ax.get_yscale() == "log"
    bars = [patch for patch in ax.patches if patch.get_height() > 0]
    assert [bar.get_hatch() for bar in bars] == [None, "///"]
    assert [(t.get_text(), t.xy[0]) for t in ax.texts] == [("n.c.\n1/2", 1)]
    assert ax.get_ylim()[1] > 2 * max(bar.get_height() for bar in bars)  # (its label's room)
    assert "n.c. k/n: k of n seeds ran to the cap" in [t.get_text() for t in ax.get_legend().texts]


def test_fig7_puts_y_0_at_the_top_as_the_map_is_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    drawn = []
    monkeypatch.setattr(figures, "save_figure", lambda fig, path, dpi=0: drawn.append(fig) or path)
    figures.fig7_routes(
        [scenario_runs("one", 1, {"fql": [run("fql", epochs=9)]})], tmp_path / "7.png"
    )
    ax = drawn[0].axes[0]
    assert ax.yaxis_inverted() and "top" in ax.get_ylabel()


# --- the command line ------------------------------------------------------------------------


def test_validate_reports_problems_on_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("scenarios: [\n", encoding="utf-8")
    assert cli.main(["validate", str(bad)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert len(err.splitlines()) == 1 and str(bad) in err
    assert "Traceback" not in err


def test_validate_good_and_missing_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    good = REPO / "scenarios" / "paper.yaml"
    assert cli.main(["validate", str(good)]) == 0
    assert capsys.readouterr().out == f"{good}: 15 scenarios OK\n"
    missing = tmp_path / "nope.yaml"
    assert cli.main(["validate", str(good), str(missing)]) == 2
    out, err = capsys.readouterr()
    assert "15 scenarios OK" in out and err.strip() == f"{missing}: no such file"


def test_reproduce_command_prints_the_tables(
    fake_runs: list[tuple], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["reproduce", "--out", str(tmp_path), "--methods", "fql,ql", "--no-figures"]
    assert cli.main(argv) == 0  # FILE defaults to the repository's scenarios/paper.yaml
    out = capsys.readouterr().out
    assert "15 scenarios x 2 methods x 1 seed" in out
    assert cells(out, "5")[:4] == ["5", "NA", "166", "5"]
    assert len(fake_runs) == 30 and (tmp_path / "results.csv").is_file()
    # The headline: every pair of the fake runs ties (FQL and QL both 5 epochs at seed 0).
    flat = " ".join(out.split())
    assert "paired by scenario and seed (15 pairs: 15 scenarios x 1 seed;" in flat
    assert "FQL 5 [5, 5] vs QL 5 [5, 5]; FQL - QL median 0 [0, 0]" in flat
    assert "Wilcoxon signed-rank and sign test: no pair differs" in flat
    assert "Deciding on tied values until convergence" in flat
    assert json.loads((tmp_path / "headline.json").read_text())["tied"] == 15


def test_reproduce_command_reports_scenario_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("- just\n- a list\n", encoding="utf-8")
    assert cli.main(["reproduce", str(bad), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "Traceback" not in err


def test_reproduce_passes_overrides_to_the_loader(fake_runs: list[tuple], tmp_path: Path) -> None:
    overrides = ["agent.apf.rho0=1.0", "training.max_episodes=200"]
    paper = REPO / "scenarios" / "paper.yaml"
    report = rep.reproduce(paper, tmp_path, methods=["fis"], figures=False, overrides=overrides)
    assert len(fake_runs) == 15
    for _world, _method, _seed, agent, training in fake_runs:
        assert agent.apf.rho0 == 1.0 and training.max_episodes == 200
    assert all(s.agent.apf.rho0 == 1.0 for s in report.scenarios)


def test_reproduce_command_set_shows_in_the_settings(
    fake_runs: list[tuple], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["reproduce", "--out", str(tmp_path), "--methods", "fql", "--no-figures"]
    argv += ["--set", "agent.apf.rho0=1.0", "--set", "training.max_episodes=200"]
    assert cli.main(argv) == 0
    text = " ".join(capsys.readouterr().out.split())  # the settings line may wrap
    assert "rho0=1," in text and "max_episodes=200" in text and "others differ" not in text
    assert {call[3].apf.rho0 for call in fake_runs} == {1.0}


def test_validate_with_a_bad_set_value_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    paper = REPO / "scenarios" / "paper.yaml"
    assert cli.main(["validate", str(paper), "--set", "agent.learning.gamma=2"]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.splitlines() == [  # (alike in the 15 scenarios: one line for them all)
        f"{paper}: agent.learning.gamma: Input should be less than or equal to 1, got 2 "
        "(from --set agent.learning.gamma=2, in all 15 scenarios)"
    ]


def test_a_malformed_set_is_reported_once(
    fake_runs: list[tuple], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    paper = str(REPO / "scenarios" / "paper.yaml")
    assert cli.main(["validate", paper, paper, "--set", "agent.apf.rho0"]) == 2
    assert capsys.readouterr() == ("", "--set agent.apf.rho0: expected KEY=VALUE\n")
    assert cli.main(["reproduce", "--out", str(tmp_path), "--set", "=1"]) == 2
    assert capsys.readouterr().err == "--set =1: expected KEY=VALUE\n"
    assert fake_runs == []


@pytest.mark.parametrize(
    "argv",
    [
        ["reproduce", "--seeds", "0"],
        ["reproduce", "--methods", "fql,nope"],
        ["reproduce", "--methods", "fis,threshold,fis"],
        ["eval", str(REPO / "scenarios" / "fleet_one_charger.yaml"), "--baselines", "fis,fis"],
        ["reproduce", "--workers", "0"],
        [],
    ],
)
def test_bad_arguments_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exited:
        cli.main(argv)
    assert exited.value.code == 2
    assert "Traceback" not in capsys.readouterr().err


def test_default_file_falls_back_to_the_repository(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    assert cli.default_scenarios() == REPO / "scenarios" / "paper.yaml"
    (tmp_path / "scenarios").mkdir()
    (tmp_path / "scenarios" / "paper.yaml").write_text("x: 1\n", encoding="utf-8")
    assert cli.default_scenarios() == Path("scenarios") / "paper.yaml"


def test_python_m_fleet_validates_without_matplotlib() -> None:
    good = REPO / "scenarios" / "paper.yaml"
    done = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "fleet", "validate", str(good)],
        capture_output=True,
        text=True,
        check=False,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout == f"{good}: 15 scenarios OK\n"
    imported = {line.split("|")[-1].strip() for line in done.stderr.splitlines()}
    assert not any(name.startswith("matplotlib") for name in imported)


@pytest.mark.parametrize(
    ("stop", "status", "said"),
    [
        ("dead worker", 1, "a worker process died (killed); nothing was written"),
        ("ctrl-c", 130, "interrupted; nothing was written"),
    ],
)
def test_a_dead_worker_or_an_interrupt_is_one_line(
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    stop: str,
    status: int,
    said: str,
) -> None:
    from fleet.experiments.executors import ExecutorError

    def stops(*args: object, **kwargs: object) -> None:
        if stop == "ctrl-c":
            raise KeyboardInterrupt
        raise ExecutorError("a worker process died (killed)")

    monkeypatch.setattr(rep, "reproduce", stops)
    assert cli.main(["reproduce", "--workers", "2", "--no-figures"]) == status
    err = capsys.readouterr().err
    assert f"fleet reproduce: {said}" in err
    assert "Traceback" not in err


def test_a_fleet_file_is_one_line_per_scenario_and_exit_2(
    capsys: pytest.CaptureFixture[str],
) -> None:
    path = REPO / "scenarios" / "fleet_one_charger.yaml"
    assert cli.main(["reproduce", str(path), "--no-figures", "--workers", "2"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[-1] == (
        f"{path}: scenario 'fleet-one-charger': fleet reproduce runs one robot and one station "
        "per scenario, this one has 4 and 1 (run a fleet with fleet run or fleet train)"
    )
    assert not any("Traceback" in line for line in err)


def test_the_settings_line_names_every_reading_off_its_default(
    fake_runs: list[tuple], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from fleet import cli

    argv = ["reproduce", "--out", str(tmp_path), "--methods", "fis", "--no-figures", "-q"]
    assert cli.main(argv) == 0
    assert "other readings" not in capsys.readouterr().out  # the paper's file: all defaults
    ties = ["--set", "agent.learning.ql_ties=random", "--set", "agent.reward.state=before"]
    assert cli.main([*argv, *ties]) == 0
    settings = " ".join(capsys.readouterr().out.split()).split("Settings: ")[1]
    assert "other readings: learning.ql_ties=random, reward.state=before" in settings
