"""``fleet run``'s figures and GIF explain themselves: y = 0 at the top as the map is written,
legends naming every mark, a robot that ran out marked, frames drawn by the env's picture."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from PIL import Image

from fleet.env import FleetEnv
from fleet.env.render import CELL, COLOURS, Robot, draw_grid
from fleet.experiments.run_command import RunReport, run_scenario
from fleet.reports import animation, run_figures
from fleet.scenario.loader import load_scenarios

DEPLETING: dict[str, Any] = {
    "name": "depleting",
    "grid": {"size": 8, "obstacles": [[3, 3], [4, 3]]},
    "robots": [  # robot_0 runs out on its 4th step; 1 and 2 share the charger; 3 reaches D
        {"start": [0, 7], "destination": [0, 0], "agent": {"battery": {"drain_per_step": 25.0}}},
        {"start": [6, 0], "destination": [0, 7], "agent": {"policy": {"threshold": 100.0}}},
        {"start": [7, 1], "destination": [1, 7], "agent": {"policy": {"threshold": 100.0}}},
        {"start": [5, 5], "destination": [6, 6]},
    ],
    "stations": [
        {"position": [7, 0], "chargers": 1, "charge_model": {"model": "linear", "rate": 10}}
    ],
    "agent": {"battery": {"drain_per_step": 10.0}, "policy": {"threshold": 0.0}},
    "policy": "threshold",
    "training": {"max_episodes": 1, "max_steps": 20},
}


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> RunReport:
    import yaml

    path = tmp_path_factory.mktemp("scenario") / "depleting.yaml"
    path.write_text(yaml.safe_dump(DEPLETING), encoding="utf-8")
    found = run_scenario(load_scenarios(path)[0], None, 0)
    outcomes = [r.outcome for r in found.reported.values()]
    assert outcomes == ["depleted", "truncated", "truncated", "success"]
    assert found.reported["robot_0"].steps == 4
    return found


def drawn(monkeypatch: pytest.MonkeyPatch) -> list:
    figures: list = []
    monkeypatch.setattr(run_figures, "save_figure", lambda f, p, dpi=0: figures.append(f) or p)
    return figures


def test_trajectories_put_y_0_on_top_and_name_their_marks(
    report: RunReport, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    figures = drawn(monkeypatch)
    run_figures.trajectories(report, tmp_path / "t.png")
    ax = figures[0].axes[0]
    assert ax.yaxis_inverted() and "0 at the top" in ax.get_ylabel()
    labels = [text.get_text() for text in ax.get_legend().texts]
    assert {"start", "destination", "station", "ran out of charge"} <= set(labels)
    routes = [line for line in ax.get_lines() if line.get_label().startswith("robot_")]
    station = next(line for line in ax.get_lines() if line.get_label() == "station")
    assert len(routes) == 4
    assert all(to_rgb(station.get_color()) != to_rgb(f"C{i}") for i in range(10))


def test_gantt_marks_the_robot_that_ran_out_and_colours_queues_by_station(
    report: RunReport, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    figures = drawn(monkeypatch)
    run_figures.gantt(report, tmp_path / "g.png")
    ax = figures[0].axes[0]
    out = [line for line in ax.get_lines() if line.get_label() == "ran out of charge"]
    assert len(out) == 1 and out[0].get_marker() == "X"
    assert (list(out[0].get_xdata()), list(out[0].get_ydata())) == ([4], [0])  # robot_0's row
    hatched = [c for c in ax.collections if c.get_hatch()]
    assert hatched and all(tuple(c.get_facecolor()[0][:3]) == to_rgb("C0") for c in hatched)
    labels = [text.get_text() for text in ax.get_legend().texts]
    assert labels[:2] == ["station 0 charging", "queued (station's colour)"]
    assert {"ran out of charge", "reached D"} <= set(labels)


def test_the_animation_draws_each_frame_with_the_envs_picture(
    report: RunReport, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    calls: list[tuple[int, int]] = []

    def spy(size: int, *args: Any) -> np.ndarray:
        calls.append((size, args[-1]))
        return draw_grid(size, *args)

    monkeypatch.setattr(animation, "draw_grid", spy)
    path = animation.write_animation(report, tmp_path / "a.gif")
    ticks = report.result.ticks
    cell = animation.cell_pixels(8)
    assert calls == [(8, cell)] * (ticks + 1) and cell >= 24
    with Image.open(path) as gif:
        assert gif.n_frames == ticks + 1
        assert gif.size == (8 * cell + animation.PANEL, 8 * cell)
        gif.seek(4)  # robot_0 ran out on step 4, at (0, 3): crossed out
        frame = np.asarray(gif.convert("RGB"))
    square = frame[3 * cell : 4 * cell, 0:cell].reshape(-1, 3)
    found = {tuple(int(v) for v in pixel) for pixel in square}
    assert COLOURS["cross"] in found and COLOURS["depleted"] in found


def test_robots_sharing_a_cell_are_counted(report: RunReport) -> None:
    visits = animation.spans(report)
    shared = next(
        t
        for t in range(report.result.ticks + 1)
        if len({r.cell for r in animation.robots_at(report, visits, t)}) < 4
    )
    robots = animation.robots_at(report, visits, shared)
    picture = np.asarray(animation.frame(report, robots, shared).convert("RGB"))
    cell = animation.cell_pixels(8)
    x, y = next(r.cell for r in robots if sum(o.cell == r.cell for o in robots) > 1)
    badge = picture[y * cell : (y + 1) * cell, x * cell : (x + 1) * cell].reshape(-1, 3)
    assert (0, 0, 0) in {tuple(int(v) for v in pixel) for pixel in badge}


def test_rgb_array_crosses_out_a_robot_that_ran_out() -> None:
    env = FleetEnv(DEPLETING, render_mode="rgb_array")
    env.reset(seed=0)
    while "robot_0" in env.agents:
        env.step(dict.fromkeys(env.agents, 0))
    image = env.render()
    x, y = env.robots["robot_0"].position
    assert image.shape == (8 * CELL, 8 * CELL, 3) and image.dtype == np.uint8
    square = image[y * CELL : (y + 1) * CELL, x * CELL : (x + 1) * CELL].reshape(-1, 3)
    assert {COLOURS["cross"], COLOURS["depleted"]} <= {tuple(int(v) for v in p) for p in square}


def test_draw_grid_shows_the_battery_as_a_bar() -> None:
    full, half = (draw_grid(2, [], [], [], [Robot((0, 0), "moving", bl)], 24) for bl in (100, 50))
    bar = np.all(full == COLOURS["battery"], axis=2).sum()
    assert bar > 0 and np.all(half == COLOURS["battery"], axis=2).sum() == bar // 2


def test_the_memory_estimate_counts_a_frame_as_big_as_the_largest() -> None:
    from fleet.limits import FRAME_BYTES

    assert FRAME_BYTES == animation.FRAME_PIXELS
    assert animation.cell_pixels(15) == 32 and animation.cell_pixels(80) == 6


def test_a_robots_status_in_a_frame_follows_its_visit() -> None:
    from types import SimpleNamespace

    from arp_agent.records import EpisodeRecord
    from stations.stats import SessionRecord

    cells = [(0, 0), (1, 0), (1, 0), (1, 0), (1, 0), (2, 0), (3, 0)]
    record = EpisodeRecord(1, "depleted", 6, 0.0, 6, 0, 0.0, 0, 1, cells, [100.0] * 7)
    # Arrived at SimPy time 0 (frame 1), a charger from time 1 (frames 2-3), full at time 3
    # (frame 4, still on the station's cell), gone on step 5, out of charge on its last, 6.
    visit = SessionRecord("a", 0, 1, 3, "left", 1, 2, 20.0, 0)
    report: Any = SimpleNamespace(
        result=SimpleNamespace(ticks=6, tasks=None),
        reported={"a": record},
        sessions=[[visit]],
        scenario=SimpleNamespace(stations=[SimpleNamespace(position=(1, 0))]),
    )
    visits = animation.spans(report)
    statuses = [animation.robots_at(report, visits, t)[0].status for t in range(8)]
    assert statuses == [
        "moving",
        "queued",
        "charging",
        "charging",
        "charged",
        "moving",
        "depleted",
        "depleted",
    ]


def test_the_svg_replay_moves_each_robot_and_crosses_out_the_one_that_ran_out(
    report: RunReport,
) -> None:
    from xml.etree import ElementTree

    from fleet.reports.replay import replay_svg

    svg = ElementTree.fromstring(replay_svg(report))
    ns = "{http://www.w3.org/2000/svg}"
    cell, margin = animation.cell_pixels(8), animation.cell_pixels(8) // 6
    squares = svg.findall(f"{ns}rect")[::2]  # (each robot's square, then its battery bar)
    assert len(squares) == 4
    xs = squares[0].find(f"{ns}animate[@attributeName='x']").get("values").split(";")
    trajectory = report.reported["robot_0"].trajectory
    padded = trajectory + [trajectory[-1]] * (report.result.ticks + 1 - len(trajectory))
    assert xs == [str(x * cell + margin) for x, _ in padded]
    crosses = [p.find(f"{ns}animate").get("values").split(";") for p in svg.findall(f"{ns}path")]
    assert crosses[0][:6] == ["0", "0", "0", "0", "1", "1"]  # robot_0 ran out on step 4
    assert all(set(values) == {"0"} for values in crosses[1:])
