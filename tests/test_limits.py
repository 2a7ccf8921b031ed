"""Every quantity taken from input is bounded (fleet/limits.py): at a limit it is taken, one
past it it is refused with one line naming the limit and the variable that raises it, read when
a check runs; and memory that nothing needs does not grow with an episode's steps."""

from __future__ import annotations

import math
import time
import tracemalloc
from pathlib import Path

import pytest

from fleet import limits
from fleet.env import FleetEnv
from fleet.experiments import evaluation, fleet_runs
from fleet.scenario.loader import ScenarioError, load_scenarios
from fleet.scenario.model import Scenario

ENVS = [limit.env for limit in limits.LIMITS]

SMALL = """\
name: small
grid: {size: 8, obstacles: [[2, 2], [5, 5]]}
stations:
  - {position: [4, 0], chargers: 1, charge_model: {model: linear, rate: 20}}
agent: {battery: {drain_per_step: 2.0}}
"""
"""A scenario without robots, episode or training: each test adds its own (line 6 on)."""

LISTED = (
    "robots:\n  - {start: [0, 0], destination: [7, 7]}\n  - {start: [7, 7], destination: [0, 0]}\n"
)


@pytest.fixture(autouse=True)
def _default_limits(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every test starts from the defaults, whatever the environment running the suite holds."""
    for name in ENVS:
        monkeypatch.delenv(name, raising=False)


def problems(tmp_path: Path, text: str, overrides: tuple[str, ...] = ()) -> list[str]:
    """The problem lines of the scenario file ``text`` (none: it validates), file named FILE."""
    path = tmp_path / "s.yaml"
    path.write_text(text)
    try:
        load_scenarios(path, overrides)
    except ScenarioError as err:
        return [line.replace(str(path), "FILE") for line in err.problems]
    return []


def past(value: object, limit: str, unit: str, env: str) -> str:
    return f"{value} {unit} is past the limit of {limit} ({env} raises it)"


# --- each limit at its boundary ------------------------------------------------------------------


@pytest.mark.parametrize(
    ("field", "text"),
    [
        ("training.max_steps", "training: {{max_steps: {}}}\n"),
        ("episode.max_cycles", "episode: {{max_cycles: {}}}\n"),
        ("episode.horizon", "episode: {{mode: lifelong, horizon: {}}}\n"),
    ],
)
def test_steps_at_the_limit_pass_and_one_more_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, field: str, text: str
) -> None:
    monkeypatch.setenv("ARP_FLEET_MAX_STEPS", "5000")  # (read now: after import)
    assert problems(tmp_path, SMALL + LISTED + text.format(5000)) == []
    refused = past(5001, "5,000", "steps", "ARP_FLEET_MAX_STEPS")
    assert problems(tmp_path, SMALL + LISTED + text.format(5001)) == [f"FILE:9: {field}: {refused}"]
    monkeypatch.setenv("ARP_FLEET_MAX_STEPS", "5001")
    assert problems(tmp_path, SMALL + LISTED + text.format(5001)) == []


def test_the_default_step_limit(tmp_path: Path) -> None:
    """One robot may take 10,000,000 steps an episode; two that long may train (the stations
    keep no record of a visit over), but pass the memory limit of ``fleet run`` (its figures
    and the stations' visit records, about 1.7 KB a robot-step)."""
    at = limits.STEPS.default
    assert at == 10_000_000
    one = SMALL + "robots:\n  - {start: [0, 0], destination: [7, 7]}\n"
    assert problems(tmp_path, one + f"training: {{max_steps: {at}}}\n") == []
    line = (
        f"FILE:8: training.max_steps: {past(at + 1, '10,000,000', 'steps', 'ARP_FLEET_MAX_STEPS')}"
    )
    assert problems(tmp_path, one + f"training: {{max_steps: {at + 1}}}\n") == [line]
    two = SMALL + LISTED + f"training: {{max_steps: {at}}}\n"
    assert problems(tmp_path, two) == []
    [line] = limits.run_problems(load_scenarios(_write(tmp_path, two))[0])
    assert line.startswith("fleet run: training.max_steps: a fleet run with its figures needs")
    assert "(10000000 steps x 2 robots: " in line


def test_episodes_at_the_limit_pass_and_one_more_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("ARP_FLEET_MAX_EPISODES", "300")
    assert problems(tmp_path, SMALL + LISTED + "training: {max_episodes: 300}\n") == []
    line = (
        f"FILE:9: training.max_episodes: {past(301, '300', 'episodes', 'ARP_FLEET_MAX_EPISODES')}"
    )
    assert problems(tmp_path, SMALL + LISTED + "training: {max_episodes: 301}\n") == [line]
    monkeypatch.setenv("ARP_FLEET_MAX_EPISODES", "301")
    assert problems(tmp_path, SMALL + LISTED + "training: {max_episodes: 301}\n") == []


def test_generated_robots_at_the_limit_pass_and_one_more_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("ARP_FLEET_MAX_ROBOTS", "6")
    assert problems(tmp_path, SMALL + "robots: {count: 6, seed: 1}\n") == []
    line = f"FILE:6: robots.count: {past(7, '6', 'robots', 'ARP_FLEET_MAX_ROBOTS')}"
    assert problems(tmp_path, SMALL + "robots: {count: 7, seed: 1}\n") == [line]
    monkeypatch.setenv("ARP_FLEET_MAX_ROBOTS", "7")
    assert problems(tmp_path, SMALL + "robots: {count: 7, seed: 1}\n") == []


def test_listed_robots_at_the_limit_pass_and_one_more_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("ARP_FLEET_MAX_ROBOTS", "2")
    assert problems(tmp_path, SMALL + LISTED) == []
    three = LISTED + "  - {start: [0, 7], destination: [7, 0]}\n"
    line = f"FILE:6: robots: {past(3, '2', 'robots', 'ARP_FLEET_MAX_ROBOTS')}"
    assert problems(tmp_path, SMALL + three) == [line]
    monkeypatch.setenv("ARP_FLEET_MAX_ROBOTS", "3")
    assert problems(tmp_path, SMALL + three) == []


def test_the_memory_estimate_at_the_limit_passes_and_below_it_is_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    text = SMALL.replace("size: 8", "size: 128") + "robots: {count: 2000, seed: 1}\n"
    text += "policy: threshold\n"
    (scenario,) = load_scenarios(_write(tmp_path, text))
    total = sum(t.bytes for t in limits.memory_terms(limits.demand(scenario))) / limits.MB
    assert 30 < total < 100  # 2,000 robots at 8 KB + 16 KB (their known cells), the grid's 16 MB
    monkeypatch.setenv("ARP_FLEET_MAX_MEMORY_MB", str(math.ceil(total)))
    assert problems(tmp_path, text) == []
    monkeypatch.setenv("ARP_FLEET_MAX_MEMORY_MB", str(math.ceil(total) - 1))
    [line] = problems(tmp_path, text)
    assert line.startswith(f"FILE:6: robots.count: the scenario needs about {total:,.0f} MB (2000 ")
    assert line.endswith(
        f"past the limit of {math.ceil(total) - 1:,} MB (ARP_FLEET_MAX_MEMORY_MB raises it)"
    )


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(text)
    return path


# --- what the tester found ------------------------------------------------------------------------


def test_1e12_steps_are_refused_as_past_the_limit(tmp_path: Path) -> None:
    """``1e12`` is a float to the YAML reader: ``max_steps`` (a lax int) took it as 10^12, and
    ``horizon`` (a strict one) refused it as no integer; both now name the limit."""
    refused = past(1000000000000, "10,000,000", "steps", "ARP_FLEET_MAX_STEPS")
    text = SMALL + LISTED + "training: {max_steps: 1e12}\n"
    assert problems(tmp_path, text) == [f"FILE:9: training.max_steps: {refused}"]
    text = SMALL + LISTED + "episode: {mode: lifelong, horizon: 1e12}\n"
    assert problems(tmp_path, text) == [f"FILE:9: episode.horizon: {refused}"]
    text = SMALL + LISTED + "episode: {mode: lifelong, horizon: 1000000000000}\n"
    assert problems(tmp_path, text) == [f"FILE:9: episode.horizon: {refused}"]
    set_ = ("episode.mode=lifelong", "episode.horizon=1e12")
    line = f"FILE: episode.horizon: {refused} (from --set episode.horizon=1e12)"
    assert problems(tmp_path, SMALL + LISTED, set_) == [line]
    # Within the limit a float horizon is still no whole number, as before.
    text = SMALL + LISTED + "episode: {mode: lifelong, horizon: 1e3}\n"
    [line] = problems(tmp_path, text)
    assert line == "FILE:9: episode.horizon: Input should be a valid integer, got 1000.0"


def test_30000_robots_on_256x256_are_refused_within_a_second(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    text = SMALL.replace("size: 8", "size: 256") + "robots: {count: 30000, seed: 1}\n"
    path = _write(tmp_path, text)
    started = time.perf_counter()
    with pytest.raises(ScenarioError) as err:
        load_scenarios(path)
    assert time.perf_counter() - started < 1.0
    assert err.value.problems == [
        f"{path}:6: robots.count: {past(30000, '10,000', 'robots', 'ARP_FLEET_MAX_ROBOTS')}"
    ]
    monkeypatch.setenv("ARP_FLEET_MAX_ROBOTS", "100000")  # then the memory estimate refuses it
    started = time.perf_counter()
    with pytest.raises(ScenarioError) as err:
        load_scenarios(path)
    assert time.perf_counter() - started < 1.0
    [line] = err.value.problems
    assert "the scenario needs about" in line and "30000 robots at" in line
    assert line.endswith("past the limit of 2,048 MB (ARP_FLEET_MAX_MEMORY_MB raises it)")


@pytest.mark.parametrize("text", ["lots", "0", "-3", "1e7", "10.5", "9" * 5000])
def test_a_malformed_limit_gives_one_clean_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, text: str
) -> None:
    shown = repr(text) if len(text) < 100 else None
    for limit, field in [
        (limits.STEPS, "training.max_steps"),
        (limits.EPISODES, "training.max_episodes"),
        (limits.ROBOTS, "robots"),
    ]:
        monkeypatch.setenv(limit.env, text)
        [line] = problems(tmp_path, SMALL + LISTED)
        assert line.startswith(f"FILE:6: {field}: {limit.env}=") or line.startswith(
            f"FILE:1: {field}: {limit.env}="
        )
        if shown is not None:
            assert f"{limit.env}={shown} is not a whole number of {limit.unit} of 1 or more" in line
        assert line.endswith(f"set it like {limit.env}={limit.default} (the default), or unset it")
        with pytest.raises(limits.LimitError):
            limit.value()
        monkeypatch.delenv(limit.env)
    monkeypatch.setenv("ARP_FLEET_MAX_MEMORY_MB", text)
    [line] = problems(tmp_path, SMALL + LISTED)
    assert line.startswith("FILE:1: ARP_FLEET_MAX_MEMORY_MB=")
    assert limits.env_problems() == [line.removeprefix("FILE:1: ")]


def test_limits_read_whitespace_and_underscores(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ARP_FLEET_MAX_STEPS", " 20_000_000 ")
    assert limits.STEPS.value() == 20_000_000
    monkeypatch.setenv("ARP_FLEET_MAX_STEPS", "")
    assert limits.STEPS.value() == limits.STEPS.default


def test_every_scenario_file_is_within_the_limits_with_room() -> None:
    """The files of scenarios/ pass (``fleet validate`` too), and ten times over."""
    root = Path(__file__).resolve().parents[1] / "scenarios"
    files = sorted(root.glob("*.yaml")) + sorted(root.glob("examples/*.yaml"))
    for path in files:
        try:
            found = load_scenarios(path)
        except ScenarioError:  # (a sweep file: its runs are checked by the sweep tests)
            continue
        for scenario in found:
            run = limits.memory_terms(limits.demand(scenario), figures=True)
            assert sum(t.bytes for t in run) / limits.MB < limits.MEMORY_MB.default / 10, path
            assert len(scenario.robots) * 10 <= limits.ROBOTS.default
            assert scenario.episode_length() * 10 <= limits.STEPS.default


# --- the commands' checks -----------------------------------------------------------------------


def test_the_commands_options(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (scenario,) = load_scenarios(_write(tmp_path, SMALL + LISTED))
    line = past(10**12, "1,000,000", "episodes", "ARP_FLEET_MAX_EPISODES")
    assert limits.option_problem(10**12, limits.EPISODES, "--episodes") == f"--episodes: {line}"
    assert limits.option_problem(1_000_000, limits.EPISODES, "--episodes") is None
    assert limits.eval_problems(scenario, 10**12) == [f"fleet eval: --episodes: {line}"]
    assert limits.eval_problems(scenario, 20) == []
    assert limits.train_problems(scenario, episodes=10**12) == [f"fleet train: --episodes: {line}"]
    assert limits.train_problems(scenario, episodes=1000) == []
    assert limits.run_problems(scenario) == []
    monkeypatch.setenv("ARP_FLEET_MAX_EPISODES", "lots")
    [line] = limits.eval_problems(scenario, 20)
    assert line.startswith("fleet eval: --episodes: ARP_FLEET_MAX_EPISODES='lots' is not a")


def test_fleet_run_counts_its_figures_and_train_its_tables(tmp_path: Path) -> None:
    text = SMALL + LISTED + "episode: {mode: lifelong, horizon: 1000000}\npolicy: threshold\n"
    (scenario,) = load_scenarios(_write(tmp_path, text))  # (training holds no per-step lists)
    [line] = limits.run_problems(scenario)
    assert line.startswith("fleet run: episode.horizon: a fleet run with its figures needs about")
    assert "1000000 steps x 2 robots" in line and "(ARP_FLEET_MAX_MEMORY_MB raises it)" in line
    many = SMALL.replace("size: 8", "size: 32") + "robots: {count: 200, seed: 1}\n"
    (scenario,) = load_scenarios(_write(tmp_path, many))
    assert limits.train_problems(scenario, method="ql", share=True) == []
    [line] = limits.train_problems(scenario, method="ql")  # 200 tables of 16.5 MB
    assert line.startswith("fleet train: robots: this training needs about 3,")


# --- memory that does not grow --------------------------------------------------------------------

LIFELONG = {
    "name": "lifelong",
    "grid": {"size": 8, "obstacles": [[2, 2], [2, 3], [5, 4], [5, 5]]},
    "robots": [{"start": [0, 0], "destination": [7, 7]}, {"start": [7, 7], "destination": [0, 0]}],
    "stations": [
        {"position": [4, 0], "chargers": 1, "charge_model": {"model": "linear", "rate": 20}}
    ],
    "agent": {"battery": {"drain_per_step": 0.5}},
    "policy": "threshold",
    "episode": {"mode": "lifelong", "horizon": 400, "task_seed": 42},
}


def _peak(horizon: int, traces: bool) -> tuple[int, int]:
    """Peak traced bytes of a training's episode of ``horizon`` ticks, and its robot-steps."""
    scenario = Scenario.model_validate(
        LIFELONG | {"episode": LIFELONG["episode"] | {"horizon": horizon}}
    )
    training = fleet_runs.Training(scenario, None, 0, traces=traces)
    training.run_episode()  # (compiled, warmed up)
    tracemalloc.start()
    try:
        records_ = training.run_episode()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return peak, sum(r.steps for r in records_.values())


def test_a_training_without_traces_does_not_grow_with_the_horizon() -> None:
    short, short_steps = _peak(500, traces=False)
    long, long_steps = _peak(5000, traces=False)
    assert long_steps >= 8000  # both robots lasted (or nearly): ten times the steps
    # Nothing grows with the steps but what the estimate counts (the stations tally visits).
    grown = (long - short) / (long_steps - short_steps)
    assert grown < limits.STEP_BYTES, grown
    kept, _ = _peak(5000, traces=True)  # and the measure does see lists when they are kept
    assert (kept - long) / long_steps > 30


def test_records_without_traces_have_the_same_numbers() -> None:
    scenario = Scenario.model_validate(LIFELONG)
    made = {}
    for traces in (True, False):
        training = fleet_runs.Training(scenario, "fql", 3, traces=traces)
        made[traces] = [training.run_episode() for _ in range(3)]
    for full, tally in zip(made[True], made[False], strict=True):
        for agent, record in full.items():
            other = tally[agent]
            assert other.trajectory == other.battery == other.actions == []
            if record is made[True][-1][agent] or record.actions:  # (the newest keeps its lists)
                assert record.a1 == record.actions.count(0)
                assert record.steps == len(record.actions)
            blank = {"trajectory": [], "battery": [], "actions": []}
            assert vars(other) == vars(record) | blank


def test_a_training_keeps_the_lists_it_reports_and_no_others() -> None:
    """A robot's newest episode and last success keep their lists, every other record loses
    its lists as soon as it is neither; the numbers of every record are those of a run with
    no lists at all."""
    scenario = Scenario.model_validate(
        LIFELONG | {"policy": "random", "episode": {"mode": "episodic"}}
    )
    scenario = scenario.model_copy(
        update={"training": scenario.training.model_copy(update={"successes": 6})}
    )
    run = fleet_runs.train(scenario, None, 1)
    bare = fleet_runs.train(scenario, None, 1, traces=False)
    assert run.episodes == bare.episodes > 6
    for agent, result in run.robots.items():
        newest, reported = result.episodes[-1], result.reported
        for record, other in zip(result.episodes, bare.robots[agent].episodes, strict=True):
            kept = record is newest or record is reported
            assert len(record.actions) == (record.steps if kept else 0)
            assert (
                len(record.trajectory) == len(record.battery) == (record.steps + 1 if kept else 0)
            )
            blank = {"trajectory": [], "battery": [], "actions": []}
            assert vars(record) | blank == vars(other)


def test_a_reproduction_keeps_two_episodes_of_a_run() -> None:
    """What a reproduction holds of a finished run: its reported and newest episodes, and the
    numbers its tables read of the others."""
    scenario = Scenario.model_validate(
        LIFELONG
        | {"policy": "random", "episode": {"mode": "episodic"}, "robots": LIFELONG["robots"][:1]}
    )
    whole = fleet_runs.train(scenario, "ql", 2).robots["robot_0"]
    short = whole.reported_only()
    assert whole.epochs > 2 and short.epochs == whole.epochs
    assert short.episodes == [whole.reported, whole.episodes[-1]] or (
        short.episodes == [whole.reported] and whole.reported is whole.episodes[-1]
    )
    assert short.reported == whole.reported and short.dropped == whole.epochs - len(short.episodes)
    assert short.run_reward == sum(e.total_reward for e in whole.episodes)  # (the same order)
    assert short.reported_only() == short


def _visits_kept(horizon: int, traces: bool) -> int:
    """Visit records, events and samples the stations hold after a training episode."""
    scenario = Scenario.model_validate(
        LIFELONG | {"episode": LIFELONG["episode"] | {"horizon": horizon}}
    )
    training = fleet_runs.Training(scenario, None, 0, traces=traces)
    training.run_episode()
    stats = [station.stats for station in training.env.stations]
    return sum(len(s.sessions) + len(s.events) + len(s.series.samples) for s in stats)


def test_the_stations_keep_no_record_per_visit_unless_asked() -> None:
    """Without traces, a station holds its visits under way (at most the robots), no log and
    two samples, however many visits the episode made; with them, every visit."""
    assert _visits_kept(500, traces=False) == _visits_kept(5000, traces=False) <= 2 + 2
    assert _visits_kept(5000, traces=True) > 10 * _visits_kept(500, traces=False)
    assert _visits_kept(5000, traces=True) > 5 * _visits_kept(500, traces=True)


def test_paper_yaml_with_200_seeds_fits_and_a_huge_reproduction_does_not() -> None:
    from arp_agent.runner import METHODS

    scenarios = load_scenarios(Path(__file__).parent.parent / "scenarios" / "paper.yaml")
    assert limits.reproduce_problems(scenarios, METHODS, 200) == []
    [line] = limits.reproduce_problems(scenarios, METHODS, 9000)
    assert line.startswith("fleet reproduce: --seeds: this reproduction needs about 17,")
    assert line.endswith("past the limit of 2,048 MB (ARP_FLEET_MAX_MEMORY_MB raises it)")
    [line] = limits.reproduce_problems(scenarios, METHODS, 10**6)
    assert line == (
        "fleet reproduce: --seeds: 15 scenarios x 7 methods x 1000000 seeds: "
        + past(105_000_000, "1,000,000", "runs", "ARP_FLEET_MAX_RUNS")
    )


def test_a_refused_reproduction_prints_its_one_line_first(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    from fleet import cli

    out = tmp_path / "out"
    assert cli.main(["reproduce", "--seeds", "9000", "--no-figures", "--out", str(out)]) == 2
    said = capsys.readouterr()
    assert said.out == ""
    [line] = said.err.splitlines()  # (no banner before it)
    assert line.startswith("fleet reproduce: --seeds: this reproduction needs about")
    assert not out.exists()


def test_evaluation_streams_its_episodes(monkeypatch: pytest.MonkeyPatch) -> None:
    """Seeds one at a time (the same as ``generate_state``), means summed as episodes end:
    the same means with every row kept or with two."""
    for seed in (0, 7, 2**40):
        for n in (0, 1, 4, 5, 1000):
            assert list(evaluation.iter_episode_seeds(seed, n)) == evaluation.episode_seeds(seed, n)
    scenario = Scenario.model_validate(LIFELONG | {"episode": {"mode": "lifelong", "horizon": 60}})
    whole = evaluation.evaluate_method(scenario, "random", episodes=9, seed=1)
    assert whole.played == len(whole.episodes) == 9
    old = {key: _old_mean([row[key] for row in whole.episodes]) for key in whole.episodes[0]}
    assert _same(whole.mean, old)
    monkeypatch.setattr(evaluation, "ROWS_KEPT", 2)
    few = evaluation.evaluate_method(scenario, "random", episodes=9, seed=1)
    assert few.episodes == whole.episodes[:2] and few.played == 9
    assert _same(few.mean, whole.mean)
    big = 10**12
    seeds = evaluation.iter_episode_seeds(0, big)  # nothing drawn ahead: 4 TB as an array
    assert next(seeds) == evaluation.episode_seeds(0, 1)[0]


def _old_mean(values: list[float]) -> float:
    defined = [v for v in values if not math.isnan(v)]
    return sum(defined) / len(defined) if defined else math.nan


def _same(a: dict[str, float], b: dict[str, float]) -> bool:
    return a.keys() == b.keys() and all(
        (math.isnan(a[k]) and math.isnan(b[k])) or a[k] == b[k] for k in a
    )


def test_an_env_holds_no_more_than_its_arrays() -> None:
    """A robot costs a byte a cell (its known obstacles) and a few KB: what the estimate says."""
    scenario = Scenario.model_validate(
        LIFELONG | {"grid": {"size": 64, "obstacles": []}, "robots": {"count": 200, "seed": 1}}
    )
    tracemalloc.start()
    try:
        env = FleetEnv(scenario)
        env.reset(seed=0)
        used = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    estimate = sum(t.bytes for t in limits.memory_terms(limits.demand(scenario)))
    assert env.known.nbytes == 200 * 64 * 64
    assert used < estimate, (used, estimate)
