"""Named readings of the paper's open points for ``fleet reproduce --profile``: each is a set
of ``--set`` values (the knobs of :mod:`arp_agent.config`, ``docs/design.md``), applied
before any ``--set`` given with it."""

from __future__ import annotations

PROFILES: dict[str, tuple[str, ...]] = {
    "design": (),
    "paper-fit": ("agent.sensing=full",),
}
"""``design``: our readings, the defaults. ``paper-fit``: the combination closest to the
paper's Tables 2-5 in ``scripts/search_readings.py``'s run (seeds 0-9, every map alike:
never tuned per map; ``docs/reproduction.md``, ``docs/readings_search.csv``): the robot knows
the obstacles from the start."""

DEFAULT_PROFILE = "design"


def profile_problem(name: str) -> str | None:
    """The one line refusing an unknown profile, else ``None``."""
    if name in PROFILES:
        return None
    return f"--profile: unknown profile {name!r}; choose one of {', '.join(PROFILES)}"
