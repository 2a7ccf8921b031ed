"""Named readings of the paper's open points for ``fleet reproduce --profile``: each is a set
of ``--set`` values (the knobs of :mod:`arp_agent.config`, ``docs/design.md``), applied
before any ``--set`` given with it."""

from __future__ import annotations

PROFILES: dict[str, tuple[str, ...]] = {
    "design": (),
    "paper-fit": (
        "agent.sensing=full",
        "agent.learning.ql_ties=random",
        "agent.learning.fql_action=argmax",
        "agent.charger_ends=failure",
        "agent.apf.repulsion=printed",
        "training.max_steps=50",
        "agent.reward.sets=weighted",
    ),
}
"""``design``: our readings, the defaults. ``paper-fit``: the combination closest to the
paper's Tables 2-5 in ``scripts/search_readings.py``'s run (seeds 0-9, every map alike:
never tuned per map; ``docs/reproduction.md``, ``docs/readings_search.csv``), in the order its
greedy stage added them: the obstacles known, QL's ties at random, eq 5 as the argmax of the
fuzzy Q, the station ending an episode as a failure, eq 2 as printed, a 50-step cap and eq 12
by memberships. Its lead over the next readings is within the search's noise."""

DEFAULT_PROFILE = "design"


def profile_problem(name: str) -> str | None:
    """The one line refusing an unknown profile, else ``None``."""
    if name in PROFILES:
        return None
    return f"--profile: unknown profile {name!r}; choose one of {', '.join(PROFILES)}"
