"""The task stream's schema (``tasks:`` and ``dispatch:``): every rule broken alone is refused
at load time with exactly one line naming the file, the YAML line, the field path and the
problem (``fleet validate`` exits 2, no traceback); valid streams load as written; the
scenario files of the repository, which have no stream, load as before.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import ValidationError

from fleet.cli.commands import main
from fleet.experiments.sweep_spec import is_sweep_file, load_sweep
from fleet.scenario.loader import load_scenario, load_scenarios
from fleet.scenario.model import Scenario
from fleet.scenario.tasks import MAX_TASKS, ListedTask, TaskArrivals, stream_tasks
from fleet.scheduling.dispatchers import OWN, dispatcher_names
from fleet.scheduling.task import Task

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

# Line numbers matter: the expected problems name them.
LISTED = """\
name: s
grid:
  size: 6
  obstacles: [[2, 2]]
robots:
  - start: [0, 0]
  - start: [5, 5]
stations:
  - position: [0, 5]
    chargers: 1
episode: {mode: lifelong, horizon: 50}
dispatch: nearest_idle
tasks:
  - {release: 0, destination: [3, 4]}
  - {release: 5, pickup: [1, 2], dropoff: [4, 4], deadline: 60}
"""
"""A valid stream of two listed tasks (lines 14 and 15) on a 6x6 grid, one obstacle."""

POISSON = """\
name: p
grid:
  size: 6
  obstacles: [[2, 2]]
robots:
  - start: [0, 0]
  - start: [5, 5]
stations:
  - position: [0, 5]
    chargers: 1
episode: {mode: lifelong, horizon: 50}
dispatch: battery_aware
tasks:
  rate: 0.05
  seed: 1
  destinations: [[3, 4], [4, 1]]
"""
"""A valid Poisson stream (``rate`` on line 14, ``destinations`` on line 16)."""

FIRST_TASK = "{release: 0, destination: [3, 4]}"
SECOND_TASK = "{release: 5, pickup: [1, 2], dropoff: [4, 4], deadline: 60}"
DESTINATIONS = "destinations: [[3, 4], [4, 1]]"


def edited(base: str, *replacements: tuple[str, str]) -> str:
    text = base
    for old, new in replacements:
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    return text


def validate(tmp_path: Path, text: str, capsys: pytest.CaptureFixture[str]) -> list[str]:
    """``fleet validate`` on ``text`` (as ``bad.yaml``): exit 2 and nothing on stdout; the
    stderr lines, the file's path cut to ``FILE``."""
    path = tmp_path / "bad.yaml"
    path.write_text(text, encoding="utf-8")
    assert main(["validate", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert "Traceback" not in err
    return [line.replace(str(path), "FILE", 1) for line in err.splitlines()]


def loaded(tmp_path: Path, text: str) -> Scenario:
    path = tmp_path / "ok.yaml"
    path.write_text(text, encoding="utf-8")
    (scenario,) = load_scenarios(path)
    return scenario


# --- the bases are valid -------------------------------------------------------------------


def test_the_bases_load(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "ok.yaml"
    path.write_text(LISTED, encoding="utf-8")
    assert main(["validate", str(path)]) == 0
    assert capsys.readouterr().out == f"{path}: 1 scenarios OK\n"
    listed = loaded(tmp_path, LISTED)
    assert listed.dispatch == "nearest_idle"
    assert listed.task_stream() == [
        Task(0, 0, ((3, 4),)),
        Task(1, 5, ((1, 2), (4, 4)), 60),
    ]
    assert [r.destination for r in listed.robots] == [None, None]
    poisson = loaded(tmp_path, POISSON)
    assert poisson.dispatch == "battery_aware"
    assert isinstance(poisson.tasks, TaskArrivals)
    assert poisson.tasks.rate == 0.05 and poisson.tasks.destinations == ((3, 4), (4, 1))


def test_edges_that_are_still_valid(tmp_path: Path) -> None:
    # The last tick before the horizon, a deadline at the release, exactly MAX_TASKS.
    text = edited(
        LISTED, ("release: 5, pickup", "release: 49, pickup"), ("deadline: 60", "deadline: 49")
    )
    assert loaded(tmp_path, text).task_stream()[1] == Task(1, 49, ((1, 2), (4, 4)), 49)
    rate = MAX_TASKS // 50  # x 50 ticks = MAX_TASKS, not past it
    assert loaded(tmp_path, edited(POISSON, ("rate: 0.05", f"rate: {rate}"))).tasks.rate == rate


# --- one rule, one line ---------------------------------------------------------------------

DISPATCH_NAMES = "own, battery_aware, nearest_idle"
STREAM_NEEDS = "a task stream needs a dispatcher to assign it: one of battery_aware, nearest_idle"
WAIT_AT_STARTS = "robots wait at their starts for the stream's tasks: remove it"

CASES: dict[str, tuple[str, str]] = {
    # where a task cell is
    "destination on an obstacle": (
        edited(LISTED, ("destination: [3, 4]", "destination: [2, 2]")),
        "FILE:14: tasks[0].destination: (2, 2) is on an obstacle",
    ),
    "destination off the grid": (
        edited(LISTED, ("destination: [3, 4]", "destination: [6, 4]")),
        "FILE:14: tasks[0].destination: (6, 4) is outside the 6x6 grid",
    ),
    "pickup off the grid (negative)": (
        edited(LISTED, ("pickup: [1, 2]", "pickup: [1, -1]")),
        "FILE:15: tasks[1].pickup: (1, -1) is outside the 6x6 grid",
    ),
    "destination on a station": (
        edited(LISTED, ("destination: [3, 4]", "destination: [0, 5]")),
        "FILE:14: tasks[0].destination: (0, 5) is a station: a task is done away from the chargers",
    ),
    "destination walled off": (
        edited(
            LISTED,
            ("obstacles: [[2, 2]]", "obstacles: [[4, 0], [5, 1]]"),
            ("destination: [3, 4]", "destination: [5, 0]"),
        ),
        "FILE:14: tasks[0].destination: (5, 0) is not reachable from any station",
    ),
    "dropoff walled off": (
        edited(
            LISTED,
            ("obstacles: [[2, 2]]", "obstacles: [[4, 0], [5, 1]]"),
            ("dropoff: [4, 4]", "dropoff: [5, 0]"),
        ),
        "FILE:15: tasks[1].dropoff: (5, 0) is not reachable from any station",
    ),
    "poisson destination on an obstacle": (
        edited(POISSON, (DESTINATIONS, "destinations: [[3, 4], [2, 2]]")),
        "FILE:16: tasks.destinations[1]: (2, 2) is on an obstacle",
    ),
    "poisson destination off the grid": (
        edited(POISSON, (DESTINATIONS, "destinations: [[9, 4], [4, 1]]")),
        "FILE:16: tasks.destinations[0]: (9, 4) is outside the 6x6 grid",
    ),
    "poisson destination on a station": (
        edited(POISSON, (DESTINATIONS, "destinations: [[3, 4], [0, 5]]")),
        "FILE:16: tasks.destinations[1]: (0, 5) is a station: "
        "a task is done away from the chargers",
    ),
    "poisson destination walled off": (
        edited(
            POISSON,
            ("obstacles: [[2, 2]]", "obstacles: [[4, 0], [5, 1]]"),
            (DESTINATIONS, "destinations: [[3, 4], [5, 0]]"),
        ),
        "FILE:16: tasks.destinations[1]: (5, 0) is not reachable from any station",
    ),
    # the rate
    "rate zero": (
        edited(POISSON, ("rate: 0.05", "rate: 0")),
        "FILE:14: tasks.rate: Input should be greater than 0, got 0",
    ),
    "rate negative": (
        edited(POISSON, ("rate: 0.05", "rate: -1.5")),
        "FILE:14: tasks.rate: Input should be greater than 0, got -1.5",
    ),
    "rate nan": (
        edited(POISSON, ("rate: 0.05", "rate: .nan")),
        "FILE:14: tasks.rate: Input should be greater than 0, got nan",
    ),
    "rate inf": (
        edited(POISSON, ("rate: 0.05", "rate: .inf")),
        "FILE:14: tasks.rate: Input should be a finite number, got inf",
    ),
    "rate past MAX_TASKS": (
        edited(POISSON, ("rate: 0.05", "rate: 5000")),
        "FILE:14: tasks.rate: 5000 tasks a tick over a horizon of 50 ticks is about 2.5e+05 "
        "tasks, past the 200,000 an episode holds: lower the rate or the horizon",
    ),
    "due zero": (
        edited(POISSON, ("seed: 1", "seed: 1\n  due: 0")),
        "FILE:16: tasks.due: Input should be greater than or equal to 1, got 0",
    ),
    # times
    "release at the horizon": (
        edited(LISTED, ("release: 5,", "release: 50,")),
        "FILE:15: tasks[1].release: 50 is not before the horizon (50): it would never be released",
    ),
    "release after the horizon": (
        edited(LISTED, ("release: 0,", "release: 70,")),
        "FILE:14: tasks[0].release: 70 is not before the horizon (50): it would never be released",
    ),
    # the dispatcher
    "unknown dispatcher": (
        edited(LISTED, ("dispatch: nearest_idle", "dispatch: fastest")),
        f"FILE:12: dispatch: unknown dispatcher 'fastest'; the known ones: {DISPATCH_NAMES}",
    ),
    "own with a stream": (
        edited(LISTED, ("dispatch: nearest_idle", "dispatch: own")),
        f"FILE:12: dispatch: {STREAM_NEEDS}",
    ),
    "a stream and no dispatch (own by default)": (
        edited(POISSON, ("dispatch: battery_aware\n", "")),
        f"FILE:1: dispatch: {STREAM_NEEDS}",
    ),
    "stream without lifelong mode": (
        edited(LISTED, ("episode: {mode: lifelong, horizon: 50}", "episode: {max_cycles: 50}")),
        "FILE:13: tasks: a task stream needs episode.mode 'lifelong': robots wait for tasks",
    ),
    "dispatcher without a stream": (
        edited(
            LISTED,
            ("  - start: [0, 0]\n", "  - {start: [0, 0], destination: [3, 3]}\n"),
            ("  - start: [5, 5]\n", "  - {start: [5, 5], destination: [1, 1]}\n"),
            ("tasks:\n  - " + FIRST_TASK + "\n  - " + SECOND_TASK + "\n", ""),
        ),
        "FILE:12: dispatch: 'nearest_idle' dispatches a task stream: give 'tasks'",
    ),
    # the robots
    "robot with a destination": (
        edited(LISTED, ("  - start: [0, 0]\n", "  - {start: [0, 0], destination: [3, 3]}\n")),
        f"FILE:6: robots[0].destination: {WAIT_AT_STARTS}",
    ),
    "robot with a task list": (
        edited(LISTED, ("  - start: [5, 5]\n", "  - {start: [5, 5], tasks: [[3, 3]]}\n")),
        f"FILE:7: robots[1].tasks: {WAIT_AT_STARTS}",
    ),
    # destinations, pickups, drop-offs (a Poisson stream)
    "poisson pickups without dropoffs": (
        edited(POISSON, (DESTINATIONS, "pickups: [[3, 4]]")),
        "FILE:13: tasks.dropoffs: required with pickups",
    ),
    "poisson dropoffs without pickups": (
        edited(POISSON, (DESTINATIONS, "dropoffs: [[3, 4]]")),
        "FILE:13: tasks.pickups: required with dropoffs",
    ),
    "poisson destinations and pickups": (
        edited(
            POISSON, (DESTINATIONS, DESTINATIONS + "\n  pickups: [[1, 1]]\n  dropoffs: [[1, 3]]")
        ),
        "FILE:13: tasks: give destinations, or pickups and dropoffs, not both",
    ),
    "poisson dropoff also a pickup": (
        edited(POISSON, (DESTINATIONS, "pickups: [[3, 4], [1, 1]]\n  dropoffs: [[4, 1], [1, 1]]")),
        "FILE:17: tasks.dropoffs[1]: (1, 1) is also a pickup: a drop-off must be elsewhere",
    ),
}


@pytest.mark.parametrize(("text", "expected"), list(CASES.values()), ids=list(CASES))
def test_one_problem_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, expected: str
) -> None:
    assert validate(tmp_path, text, capsys) == [expected]


LIST_CASES: dict[str, tuple[str, str]] = {
    "deadline before the release": (
        edited(LISTED, ("deadline: 60", "deadline: 4")),
        "FILE:15: tasks[1].deadline: 4 is before the release (5)",
    ),
    "pickup without dropoff": (
        edited(LISTED, (", dropoff: [4, 4]", "")),
        "FILE:15: tasks[1].dropoff: required with pickup",
    ),
    "destination and pickup": (
        edited(
            LISTED,
            (FIRST_TASK, "{release: 0, destination: [3, 4], pickup: [1, 1], dropoff: [1, 3]}"),
        ),
        "FILE:14: tasks[0]: give destination, or pickup and dropoff, not both",
    ),
    "dropoff at the pickup": (
        edited(LISTED, ("dropoff: [4, 4]", "dropoff: [1, 2]")),
        "FILE:15: tasks[1].dropoff: (1, 2) is the pickup: a drop-off must be elsewhere",
    ),
    "negative release": (
        edited(LISTED, ("release: 0,", "release: -1,")),
        "FILE:14: tasks[0].release: Input should be greater than or equal to 0, got -1",
    ),
    "release not a whole tick": (
        edited(LISTED, ("release: 0,", "release: 1.5,")),
        "FILE:14: tasks[0].release: Input should be a valid integer, got 1.5",
    ),
    "unknown field in a listed task": (
        edited(LISTED, (FIRST_TASK, "{release: 0, destination: [3, 4], bogus: 1}")),
        "FILE:14: tasks[0].bogus: unknown field",
    ),
    "neither a mapping nor a list": (
        edited(LISTED, ("tasks:\n  - " + FIRST_TASK + "\n  - " + SECOND_TASK + "\n", "tasks: 5\n")),
        "FILE:13: tasks: ",
    ),
}
"""Each one line, starting so (the end of the line, where not given, is the loader's)."""


@pytest.mark.parametrize(("text", "expected"), list(LIST_CASES.values()), ids=list(LIST_CASES))
def test_a_listed_tasks_problem_is_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, expected: str
) -> None:
    lines = validate(tmp_path, text, capsys)
    assert len(lines) == 1 and lines[0].startswith(expected), lines


@pytest.mark.parametrize("text", [text for text, _ in LIST_CASES.values()], ids=list(LIST_CASES))
def test_a_listed_tasks_problem_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str
) -> None:
    lines = validate(tmp_path, text, capsys)
    assert lines and all(line.startswith("FILE:") for line in lines)


def test_a_mapping_scenario_is_refused_too() -> None:
    data = {
        "name": "m",
        "grid": {"size": 6, "obstacles": [[4, 0], [5, 1]]},
        "robots": [{"start": [0, 0]}],
        "stations": [{"position": [0, 5]}],
        "episode": {"mode": "lifelong", "horizon": 50},
        "dispatch": "nearest_idle",
        "tasks": [{"release": 0, "destination": [5, 0]}],
    }
    with pytest.raises(
        ValidationError, match=r"tasks\[0\]\.destination: \(5, 0\) is not reachable"
    ):
        load_scenario(data)
    data["tasks"] = [{"release": 0, "destination": [3, 0]}]
    assert load_scenario(data).task_stream() == [Task(0, 0, ((3, 0),))]


def test_several_problems_one_line_each(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = edited(
        LISTED,
        ("destination: [3, 4]", "destination: [2, 2]"),
        ("release: 5,", "release: 50,"),
        ("dispatch: nearest_idle", "dispatch: fastest"),
    )
    assert validate(tmp_path, text, capsys) == [
        f"FILE:12: dispatch: unknown dispatcher 'fastest'; the known ones: {DISPATCH_NAMES}",
        "FILE:14: tasks[0].destination: (2, 2) is on an obstacle",
        "FILE:15: tasks[1].release: 50 is not before the horizon (50): it would never be released",
    ]


# --- what a valid stream becomes -------------------------------------------------------------


def test_a_list_is_sorted_by_release_ties_as_written() -> None:
    stream = (
        ListedTask(release=7, destination=(1, 1)),
        ListedTask(release=2, pickup=(2, 2), dropoff=(3, 3), deadline=9),
        ListedTask(release=7, destination=(4, 4)),
        ListedTask(release=0, destination=(5, 5)),
    )
    assert stream_tasks(stream, 50) == [
        Task(0, 0, ((5, 5),)),
        Task(1, 2, ((2, 2), (3, 3)), 9),
        Task(2, 7, ((1, 1),)),
        Task(3, 7, ((4, 4),)),
    ]


def test_a_poisson_stream_is_seeded_and_within_the_horizon() -> None:
    arrivals = TaskArrivals(rate=0.5, seed=3, pickups=((1, 1), (2, 2)), dropoffs=((5, 5),), due=7)
    tasks = arrivals.draw(2000)
    assert tasks == arrivals.draw(2000)  # the stream's own seed: the same every time
    assert tasks != TaskArrivals(
        rate=0.5, seed=4, pickups=((1, 1), (2, 2)), dropoffs=((5, 5),)
    ).draw(2000)
    assert [t.id for t in tasks] == list(range(len(tasks)))
    releases = [t.release for t in tasks]
    assert releases == sorted(releases) and 0 <= releases[0] and releases[-1] <= 1999
    assert abs(len(tasks) - 1000) < 5 * 1000**0.5  # Poisson: mean rate x horizon, sd its root
    assert {t.legs for t in tasks} == {((1, 1), (5, 5)), ((2, 2), (5, 5))}
    assert all(t.deadline == t.release + 7 for t in tasks)
    one = TaskArrivals(rate=0.5, seed=3, destinations=((4, 4),)).draw(2000)
    assert [t.release for t in one] == releases  # the times come first, from the same seed
    assert all(t.legs == ((4, 4),) and t.deadline is None for t in one)


def test_generated_robots_wait_and_random_obstacles_keep_off_task_cells(tmp_path: Path) -> None:
    text = """\
name: g
grid:
  size: 8
  random: {count: 20, seed: 3}
robots: {count: 3, seed: 2}
stations:
  - position: [0, 7]
episode: {mode: lifelong, horizon: 50}
dispatch: nearest_idle
tasks: {rate: 0.2, seed: 1, pickups: [[3, 4], [1, 1]], dropoffs: [[6, 6], [7, 0]], due: 30}
"""
    scenario = loaded(tmp_path, text)
    assert len(scenario.robots) == 3
    assert all(r.destination is None and r.tasks == () for r in scenario.robots)
    assert len(scenario.obstacle_cells()) == 20
    assert not scenario.obstacle_cells() & {(3, 4), (1, 1), (6, 6), (7, 0)}


# --- the repository's scenarios: no stream, as before ----------------------------------------


PLAIN_FILES = (
    "contention.yaml",
    "contention_fleet.yaml",
    "examples/ascii.yaml",
    "examples/generated.yaml",
    "examples/heterogeneous.yaml",
    "examples/lifelong.yaml",
    "fleet_one_charger.yaml",
    "long_trip.yaml",
    "paper.yaml",
    "sweeps/smoke.yaml",
)
"""The scenario files from before task streams: none may have gained one."""


def scenarios_of(path: Path) -> list[Scenario]:
    if is_sweep_file(path):
        return [run.scenario for run in load_sweep(path).runs]
    return load_scenarios(path)


@pytest.mark.parametrize("name", PLAIN_FILES)
def test_every_older_scenario_file_loads_without_a_stream(name: str) -> None:
    scenarios = scenarios_of(SCENARIOS / name)
    assert scenarios
    for scenario in scenarios:
        assert scenario.dispatch == OWN == "own"
        assert scenario.tasks is None
        assert scenario.task_stream() == []
        assert all(r.destination is not None for r in scenario.robots)


@pytest.mark.parametrize(
    "path", sorted(SCENARIOS.rglob("*.yaml")), ids=lambda p: str(p.relative_to(SCENARIOS))
)
def test_every_scenario_file_loads(path: Path) -> None:
    # Files added since (a stream study's, say) load too, each stream with a dispatcher.
    for scenario in scenarios_of(path):
        assert (scenario.tasks is None) == (scenario.dispatch == OWN)
        assert scenario.dispatch in dispatcher_names()


def test_dispatcher_names() -> None:
    assert dispatcher_names() == ("own", "battery_aware", "nearest_idle")


def test_a_missing_destination_without_a_stream_is_said_as_before(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = edited(
        LISTED,
        ("dispatch: nearest_idle\n", ""),
        ("tasks:\n  - " + FIRST_TASK + "\n  - " + SECOND_TASK + "\n", ""),
        ("episode: {mode: lifelong, horizon: 50}\n", ""),
        ("  - start: [5, 5]\n", "  - {start: [5, 5], destination: [1, 1]}\n"),
    )
    assert validate(tmp_path, text, capsys) == [
        "FILE:6: robots[0].destination: required field is missing"
    ]


def test_a_missing_destination_without_a_stream_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = edited(
        LISTED,
        ("dispatch: nearest_idle\n", ""),
        ("tasks:\n  - " + FIRST_TASK + "\n  - " + SECOND_TASK + "\n", ""),
        ("episode: {mode: lifelong, horizon: 50}\n", ""),
        ("  - start: [5, 5]\n", "  - {start: [5, 5], destination: [1, 1]}\n"),
    )
    (line,) = validate(tmp_path, text, capsys)
    assert line.startswith("FILE:6: robots[0].destination: ")
