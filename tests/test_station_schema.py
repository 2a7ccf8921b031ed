"""The station fields a fleet needs: charge model, queue discipline and critical level.

Each bad value comes back from the loader as exactly one problem line naming the file, the
YAML line and the field path as written (``stations[0].charge_model.rate``).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from conftest import BASE  # line numbers matter: see conftest
from pydantic import ValidationError

from fleet.scenario.loader import ScenarioError, load_scenarios
from fleet.scenario.model import (
    CcCvChargeSpec,
    InstantChargeSpec,
    LinearChargeSpec,
    StationSpec,
)
from stations import CcCvCharge, InstantCharge, LinearCharge

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def station_of(tmp_path: Path, extra: str) -> StationSpec:
    """The one station of BASE with ``extra`` (indented keys) added to it."""
    path = tmp_path / "ok.yaml"
    path.write_text(BASE + extra, encoding="utf-8")
    (scenario,) = load_scenarios(path)
    return scenario.stations[0]


def problems_of(tmp_path: Path, extra: str) -> list[str]:
    """The loader's problems for BASE plus ``extra``, the file name cut to ``FILE``."""
    path = tmp_path / "bad.yaml"
    path.write_text(BASE + extra, encoding="utf-8")
    with pytest.raises(ScenarioError) as caught:
        load_scenarios(path)
    return [p.replace(str(path), "FILE", 1) for p in caught.value.problems]


# --- what loads ------------------------------------------------------------------------------


def test_defaults_are_the_papers_station(tmp_path: Path) -> None:
    station = station_of(tmp_path, "")
    assert station.charge_model == InstantChargeSpec()
    assert station.discipline == "fifo"
    assert station.critical == 10.0
    assert station.charge_model.build() == InstantCharge()


def test_instant_model(tmp_path: Path) -> None:
    station = station_of(tmp_path, "    charge_model: {model: instant}\n")
    assert isinstance(station.charge_model, InstantChargeSpec)
    assert station.charge_model.build() == InstantCharge()


def test_linear_model(tmp_path: Path) -> None:
    station = station_of(tmp_path, "    charge_model: {model: linear, rate: 10}\n")
    assert station.charge_model == LinearChargeSpec(rate=10.0)
    built = station.charge_model.build()
    assert built == LinearCharge(10.0) and isinstance(built.rate, float)
    assert built.ticks_to_full(55.0) == 5


def test_linear_model_at_an_infinite_rate_is_the_instant_charge(tmp_path: Path) -> None:
    station = station_of(tmp_path, "    charge_model: {model: linear, rate: .inf}\n")
    built = station.charge_model.build()
    assert built == LinearCharge(math.inf)
    assert built.ticks_to_full(0.0) == 0 and built.charge(3.0, 0) == 100.0


def test_cccv_model(tmp_path: Path) -> None:
    extra = "    charge_model:\n      model: cccv\n      fast_rate: 10\n      slow_rate: 2\n"
    station = station_of(tmp_path, extra + "      knee: 70\n")
    assert station.charge_model == CcCvChargeSpec(fast_rate=10.0, slow_rate=2.0, knee=70.0)
    assert station.charge_model.build() == CcCvCharge(10.0, 2.0, 70.0)
    # Fast to 70 in 7 ticks, slow for the last 30 in 15: 22 ticks from empty.
    assert station.charge_model.build().ticks_to_full(0.0) == 22


def test_cccv_knee_defaults_to_80_and_equal_rates_are_allowed(tmp_path: Path) -> None:
    extra = "    charge_model: {model: cccv, fast_rate: 5, slow_rate: 5}\n"
    assert station_of(tmp_path, extra).charge_model.build() == CcCvCharge(5.0, 5.0, 80.0)


@pytest.mark.parametrize("discipline", ["fifo", "lowest_battery_first", "preemptive"])
def test_each_discipline(tmp_path: Path, discipline: str) -> None:
    station = station_of(tmp_path, f"    discipline: {discipline}\n    critical: 25\n")
    assert (station.discipline, station.critical) == (discipline, 25.0)


@pytest.mark.parametrize("critical", [0, 100, 12.5])
def test_critical_bounds_are_inclusive(tmp_path: Path, critical: float) -> None:
    assert station_of(tmp_path, f"    critical: {critical}\n").critical == critical


def test_specs_from_python() -> None:
    spec = StationSpec(position=(1, 1), charge_model=LinearChargeSpec(rate=3.0))
    assert spec.charge_model.build() == LinearCharge(3.0)
    data = {"position": [1, 1], "charge_model": {"model": "cccv", "fast_rate": 4, "slow_rate": 1}}
    assert StationSpec.model_validate(data).charge_model.build() == CcCvCharge(4.0, 1.0)
    with pytest.raises(ValidationError, match="slow_rate"):
        CcCvChargeSpec(fast_rate=1.0, slow_rate=2.0)


def test_the_shipped_scenarios_still_load_with_the_defaults() -> None:
    # The reproduction's maps; the contention study's files choose their stations on purpose.
    files = [SCENARIOS / "paper.yaml", SCENARIOS / "long_trip.yaml"]
    for path in files:
        for scenario in load_scenarios(path):
            for station in scenario.stations:
                assert station.charge_model.build() == InstantCharge(), path.name
                assert (station.discipline, station.critical) == ("fifo", 10.0), path.name


# --- one bad value, one problem --------------------------------------------------------------

CM = "stations[0].charge_model"
CCCV = "    charge_model:\n      model: cccv\n      fast_rate: 10\n      slow_rate: 2\n"
BAD = {
    "linear rate 0": (
        "    charge_model: {model: linear, rate: 0}\n",
        f"FILE:11: {CM}.rate: Input should be greater than 0, got 0",
    ),
    "linear rate negative": (
        "    charge_model:\n      model: linear\n      rate: -1.5\n",
        f"FILE:13: {CM}.rate: Input should be greater than 0, got -1.5",
    ),
    "linear rate nan": (
        "    charge_model: {model: linear, rate: .nan}\n",
        f"FILE:11: {CM}.rate: Input should be greater than 0, got nan",
    ),
    "linear rate a string": (
        "    charge_model: {model: linear, rate: fast}\n",
        f"FILE:11: {CM}.rate: Input should be a valid number, got 'fast'",
    ),
    "linear rate missing": (
        "    charge_model:\n      model: linear\n",
        f"FILE:11: {CM}.rate: required field is missing",
    ),
    "a field of another model": (
        "    charge_model:\n      model: linear\n      rate: 10\n      knee: 80\n",
        f"FILE:14: {CM}.knee: unknown field",
    ),
    "cccv fast_rate 0": (
        CCCV.replace("fast_rate: 10", "fast_rate: 0"),
        f"FILE:13: {CM}.fast_rate: Input should be greater than 0, got 0",
    ),
    "cccv slow_rate 0": (
        CCCV.replace("slow_rate: 2", "slow_rate: 0"),
        f"FILE:14: {CM}.slow_rate: Input should be greater than 0, got 0",
    ),
    "cccv slow above fast": (
        CCCV.replace("slow_rate: 2", "slow_rate: 12.5"),
        f"FILE:14: {CM}.slow_rate: Input should be less than or equal to fast_rate (10), got 12.5",
    ),
    "cccv knee 0": (
        CCCV + "      knee: 0\n",
        f"FILE:15: {CM}.knee: Input should be greater than 0, got 0",
    ),
    "cccv knee 100": (
        CCCV + "      knee: 100\n",
        f"FILE:15: {CM}.knee: Input should be less than 100, got 100",
    ),
    "cccv slow_rate missing": (
        "    charge_model: {model: cccv, fast_rate: 10}\n",
        f"FILE:11: {CM}.slow_rate: required field is missing",
    ),
    "unknown model": (
        "    charge_model:\n      model: solar\n      rate: 10\n",
        f"FILE:12: {CM}.model: unknown charge model 'solar' (known: instant, linear, cccv)",
    ),
    "model not a name": (
        "    charge_model: {model: 3}\n",
        f"FILE:11: {CM}.model: unknown charge model 3 (known: instant, linear, cccv)",
    ),
    "model missing": (
        "    charge_model: {rate: 10}\n",
        f"FILE:11: {CM}.model: required field is missing (known: instant, linear, cccv)",
    ),
    "charge model not a mapping": (
        "    charge_model: linear\n",
        f"FILE:11: {CM}: Input should be a mapping, got 'linear'",
    ),
    "unknown discipline": (
        "    discipline: lifo\n",
        "FILE:11: stations[0].discipline: "
        "Input should be 'fifo', 'lowest_battery_first' or 'preemptive', got 'lifo'",
    ),
    "critical above 100": (
        "    discipline: preemptive\n    critical: 101\n",
        "FILE:12: stations[0].critical: Input should be less than or equal to 100, got 101",
    ),
    "critical negative": (
        "    critical: -1\n",
        "FILE:11: stations[0].critical: Input should be greater than or equal to 0, got -1",
    ),
    "critical a bool": (
        "    critical: yes\n",
        "FILE:11: stations[0].critical: Input should be a valid number, got True",
    ),
}


@pytest.mark.parametrize(("extra", "expected"), BAD.values(), ids=BAD.keys())
def test_one_bad_value_gives_one_exact_problem(tmp_path: Path, extra: str, expected: str) -> None:
    assert problems_of(tmp_path, extra) == [expected]


def test_every_station_problem_is_reported_at_once(tmp_path: Path) -> None:
    extra = (
        "    charge_model: {model: linear, rate: 0}\n"
        "    discipline: lifo\n"
        "  - position: [4, 4]\n"
        "    charge_model: {model: cccv, fast_rate: 1, slow_rate: 2, knee: 120}\n"
    )
    assert problems_of(tmp_path, extra) == [
        f"FILE:11: {CM}.rate: Input should be greater than 0, got 0",
        "FILE:12: stations[0].discipline: "
        "Input should be 'fifo', 'lowest_battery_first' or 'preemptive', got 'lifo'",
        "FILE:14: stations[1].charge_model.knee: Input should be less than 100, got 120",
    ]  # the slow > fast check waits for the fields it compares to be valid


def test_a_bad_charge_model_in_a_merged_anchor_names_each_scenario(tmp_path: Path) -> None:
    text = """\
x-shared: &shared
  grid: {size: 5, obstacles: []}
  stations:
    - position: [4, 0]
      charge_model: {model: linear, rate: 0}
scenarios:
  - {<<: *shared, name: a, robots: [{start: [0, 0], destination: [4, 4]}]}
  - {<<: *shared, name: b, robots: [{start: [0, 4], destination: [4, 4]}]}
"""
    path = tmp_path / "suite.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError) as caught:
        load_scenarios(path)
    assert [p.replace(str(path), "FILE", 1) for p in caught.value.problems] == [
        f"FILE:5: scenarios[{k}].stations[0].charge_model.rate: "
        "Input should be greater than 0, got 0"
        for k in (0, 1)
    ]
