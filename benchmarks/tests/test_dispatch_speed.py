"""The dispatch benchmark measures what it says: the same fleet, its own tasks or a stream."""

from __future__ import annotations

from benchmarks.dispatch_speed import CASE, TARGET, VARIANTS, ratios, scenario
from benchmarks.suite_rows import dispatch_rows
from fleet.scenario.loader import load_scenario


def test_the_variants_are_one_fleet() -> None:
    own, *streams = (load_scenario(scenario(variant, 0)) for variant in VARIANTS)
    assert own.tasks is None and own.dispatch == "own" and len(own.robots) == CASE.robots
    for variant, stream in zip(VARIANTS[1:], streams, strict=True):
        assert stream.dispatch == variant and stream.tasks is not None
        assert [r.start for r in stream.robots] == [r.start for r in own.robots]
        assert stream.obstacle_cells() == own.obstacle_cells()
        cells = {*stream.tasks.pickups, *stream.tasks.dropoffs}
        assert cells == {r.destination for r in own.robots}


def test_the_rows_judge_each_dispatcher_against_own() -> None:
    rates = {"own": [100.0, 120.0, 110.0], "nearest_idle": [80.0, 75.0, 70.0]}
    rates["battery_aware"] = [60.0, 90.0, 50.0]
    assert ratios(rates) == {"nearest_idle": 75 / 110, "battery_aware": 60 / 110}
    rows = {row.key: row for row in dispatch_rows(rates)}
    assert rows["dispatch_own"].value == 110.0
    assert rows["dispatch_nearest_idle_ratio"].met is (75 / 110 >= TARGET)
    assert rows["dispatch_battery_aware_ratio"].met is False
    assert dispatch_rows({}) == []
