"""The reward of a step: eq 12 on the state after it (or before it), plus what the paper
leaves out (a penalty when the battery runs out, a bonus at D, both 0 by default)."""

from __future__ import annotations

import numpy as np

from arp_agent.core.fuzzy import paper_reward, weighted_reward
from arp_agent.core.jit import jit
from arp_agent.core.navigation import DEPLETED, REACHED
from arp_agent.core.robots import inputs


@jit
def step_reward(
    robot: np.void, ending: int, sets: np.ndarray, size: int
) -> tuple[float, float, float, float]:
    """``(BL, DRD, DRC, reward)`` after a step that ended in ``ending``: the robot's inputs,
    and eq 12 on them (or on ``prior``, with ``reward_before``; by memberships, with
    ``reward_weighted``) with its rule base's ``sets[robot["rules"]]``, plus its penalty if the
    battery ran out, or its bonus if it reached D."""
    bl, drd, drc = inputs(robot, size)
    on = (bl, drd, drc)
    if robot["reward_before"]:
        on = (robot["prior"][0], robot["prior"][1], robot["prior"][2])
    rules = sets[robot["rules"]]
    if robot["reward_weighted"]:
        reward = weighted_reward(on[0], on[1], on[2], rules)
    else:
        reward = paper_reward(on[0], on[1], on[2], rules)
    if ending & DEPLETED:
        reward = reward + robot["penalty"]
    elif ending & REACHED:
        reward = reward + robot["bonus"]
    return bl, drd, drc, reward
