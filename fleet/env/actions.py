"""The actions a step is given, checked before any robot acts: a step refused for a bad
action changes nothing."""

from __future__ import annotations

from typing import Any

import numpy as np


def checked_actions(names: list[str], actions: dict[str, Any]) -> list[int]:
    """Each live robot's action as the int 0 or 1; a KeyError naming a robot without one, a
    ValueError naming a robot with another value."""
    try:
        chosen = [actions[name] for name in names]
    except (KeyError, TypeError):  # (TypeError: actions that cannot be indexed by name)
        pass
    else:
        for action in chosen:  # (a loop: half the cost of sets of the types and the values)
            if type(action) is not int or not (action == 0 or action == 1):
                break
        else:
            return chosen  # (most steps: plain ints, all valid; any other is looked at below)
    chosen = []
    for name in names:
        try:
            action = actions[name]
        except KeyError:
            raise KeyError(f'"actions" has none for {name}: every live agent needs one.') from None
        # Besides ints: numpy integers, 0-d arrays, bools, floats such as 1.0 (not arrays of
        # one item, which compare as their item).
        if (type(action) is not int and np.ndim(action) != 0) or action not in (0, 1):
            raise ValueError(f'"action" of {name} must be 0 or 1, got {action!r}.')
        chosen.append(int(action))
    return chosen
