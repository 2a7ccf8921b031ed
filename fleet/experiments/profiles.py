"""Named readings of the paper's open points for ``fleet reproduce --profile``: each is a set
of ``--set`` values (the knobs of :mod:`arp_agent.config`, ``docs/design.md``), applied
before any ``--set`` given with it."""

from __future__ import annotations

PROFILES: dict[str, tuple[str, ...]] = {
    "design": (),
    "paper-fit": ("agent.sensing=full", "agent.learning.ql_ties=random"),
}
"""``design``: our readings, the defaults. ``paper-fit``: the obstacles known and QL's ties at
random, every map alike (never tuned per map), the row ``scripts/search_readings.py`` chooses
by the one-standard-error rule (Breiman et al.): of the readings within one sd of the default's
``overall`` over its map and seed sets (0.051) of the closest, the one with the fewest changes
(ties: the closer). The closest row (seven changes, 0.239) leads this one (0.269) by less than
that noise, so its five further changes are not shown to bring us closer to the paper's Tables
2-5 (``docs/reproduction.md``, ``docs/readings_search.csv``'s ``chosen``)."""

DEFAULT_PROFILE = "design"


def profile_problem(name: str) -> str | None:
    """The one line refusing an unknown profile, else ``None``."""
    if name in PROFILES:
        return None
    return f"--profile: unknown profile {name!r}; choose one of {', '.join(PROFILES)}"
