"""What a robot's info says of its episode when the episode ends (``info["metrics"]``): the
numbers a learner's logger reads without our runner, as POGEMA's metric wrappers give them."""

from __future__ import annotations

from typing import Any


def episode_metrics(info: dict[str, Any], ticks: int, lifelong: bool) -> dict[str, float]:
    """A robot's episode in numbers, from its last info: ``completed`` (1: it reached D; in
    lifelong mode, it lasted to the horizon), ``depleted``, ``steps`` (ticks it lived),
    ``wait`` (ticks queued), ``charges`` (station visits) and ``tasks_done`` (destinations
    reached)."""
    depleted = info["status"] == "depleted"
    completed = not depleted if lifelong else info["status"] == "done"
    return {
        "completed": float(completed),
        "depleted": float(depleted),
        "steps": float(ticks),
        "wait": float(info["wait"]),
        "charges": float(info["arrivals"]),
        "tasks_done": float(info["tasks_done"]),
    }
