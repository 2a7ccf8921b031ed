"""A small built-in fleet scenario, so ``parallel_env()`` works with no file at hand."""

from __future__ import annotations

from typing import Any

DEMO: dict[str, Any] = {
    "name": "demo-4-robots",
    "description": "Four robots on the first paper map share one station with two chargers.",
    "grid": {
        "size": 10,
        "ascii": "\n".join(
            [
                "..........",
                "..#....#..",
                "..#.......",
                "......##..",
                ".#........",
                "....#...#.",
                "..........",
                ".#..#..#..",
                "......#...",
                "..#.......",
            ]
        ),
    },
    "robots": [
        {"start": [0, 0], "destination": [5, 9]},
        {"start": [9, 0], "destination": [0, 9]},
        {"start": [0, 9], "destination": [9, 9]},
        {"start": [9, 9], "destination": [0, 0]},
    ],
    "stations": [
        {"position": [9, 5], "chargers": 2, "charge_model": {"model": "linear", "rate": 25.0}}
    ],
    "agent": {"battery": {"drain_per_step": 4.0}},
    "training": {"max_steps": 100},
}

SINGLE: dict[str, Any] = {
    "name": "paper-01-single",
    "description": "The paper's robot on the first paper map: R (0, 0), D (5, 9), the BCS (9, 5).",
    "grid": DEMO["grid"],
    "robots": [{"start": [0, 0], "destination": [5, 9]}],
    "stations": [{"position": [9, 5], "chargers": 1}],
}
"""The paper's problem for one robot: what the Gymnasium env runs with no file at hand."""
