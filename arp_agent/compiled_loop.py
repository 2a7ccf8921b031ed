"""The single robot's episode loop compiled: :func:`arp_agent.runner.run_episode` with FQL, QL
or the random policy deciding, as one numba function.

The loop does what every step does (decide, follow a route, learn an obstacle in the way,
drain, recharge, learn from the reward) and stops to ask Python for what it meets the first
time: a route (the :class:`~arp_agent.planner.Planner`), the obstacle map after a discovery,
a state's inputs (the rules firing, eq 12, QL's integer state), and more uniform draws. The
answers are Python's own numbers, kept in tables, and the arithmetic here is the Python
learners', operation for operation and in the same order (without ``fastmath`` numba neither
reassociates nor fuses multiply-adds), so every float is the same, bit for bit.
:mod:`arp_agent.compiled_episodes` drives it.

A state is a cell and a battery level. A linear battery charged full has a level set by the
moves since its charge, ``levels[k]``, so a state is numbered ``cell * len(levels) + k``.
An obstacle map is a number the driver gives each set of known obstacles; routes are kept by
map, cell and target.

The loop is re-entrant: it stops before anything it cannot finish, with its place in the step
kept in ``state``, and the driver calls it again once it has answered.
"""

from __future__ import annotations

import numba
import numpy as np

# What run_steps returns: the episode ended (the outcome in state[OUTCOME]), or what it needs
# (the state, cell or count in state[WANTED]).
ENDED, NEEDS_STATE, NEEDS_MAP, NEEDS_ROUTE, NEEDS_DRAWS, NO_RULE_FIRES = range(6)

# Slots of ``state`` (int64). The first five are set once per run.
MAX_STEPS, DESTINATION, STATION, CHARGE_ON_ARRIVAL, POLICY = range(5)
POSITION, MOVES, STEP, PHASE, ACTION, STEP_BUMPS, CHARGED, REACHED, DEPLETED = range(5, 14)
BUMPS, CHARGES, DECISIONS, NEXT_DRAW, MAP, OUTCOME, WANTED, LAST_INDEX = range(14, 22)
ROUTE_KIND, ROUTE_AT, ROUTE_END = 22, 24, 26
"""Two slots each: the route to D, then the route to the station."""
STATE_SLOTS = 28

# Slots of ``real`` (float64): the learning parameters, then the episode's running floats.
DECAY, ALPHA, GAMMA, SCALE, PENALTY, BONUS, TOTAL_REWARD, LAST_Q = range(8)
REAL_SLOTS = 8

# Policies.
FQL, QL, RANDOM = range(3)
# A step's phases.
DECIDE, MOVE, LEARN = range(3)
# Outcomes.
SUCCESS, DEPLETION, TRUNCATED = range(3)
# A route the robot holds: none since it last moved or learnt an obstacle, none to be had, one.
UNPLANNED, UNREACHABLE, PLANNED = range(3)
# Table entries not filled yet; a state where no rule fires; a route that does not exist.
UNKNOWN, NO_RULE, NO_ROUTE = -1, -1, -2


@numba.njit(cache=True)
def run_steps(
    state: np.ndarray,
    real: np.ndarray,
    q: np.ndarray,
    traces: np.ndarray,
    touched: np.ndarray,
    levels: np.ndarray,
    row_of: np.ndarray,
    counts: np.ndarray,
    keys: np.ndarray,
    weights: np.ndarray,
    rewards: np.ndarray,
    obstacles: np.ndarray,
    known: np.ndarray,
    next_map: np.ndarray,
    route_start: np.ndarray,
    route_stop: np.ndarray,
    route_cells: np.ndarray,
    draws: np.ndarray,
    actions: np.ndarray,
    cells: np.ndarray,
    moves: np.ndarray,
) -> int:  # pragma: no cover - compiled; tests/test_compiled_episodes.py checks it
    """Run the episode on from where ``state`` left it, until it ends or needs an answer.

    ``q`` is FQL's flat table (``2 i + j``) or QL's (``2 s + a``); ``keys``/``weights``
    (``counts`` of them) are the rules firing at a state's row, or QL's state in ``keys[row,
    0]``; ``rewards`` is eq 12 by row.
    """
    n_levels = levels.size
    max_steps, destination, station = state[MAX_STEPS], state[DESTINATION], state[STATION]
    policy = state[POLICY]
    decay, alpha, gamma, scale = real[DECAY], real[ALPHA], real[GAMMA], real[SCALE]
    while True:
        phase = state[PHASE]
        position, k = state[POSITION], state[MOVES]
        if phase == DECIDE:
            at = state[NEXT_DRAW]
            if policy == RANDOM:  # RandomChoice.act
                if at + 1 > draws.size:
                    state[WANTED] = 1
                    return NEEDS_DRAWS
                state[ACTION] = 1 if draws[at] < 0.5 else 0
                state[NEXT_DRAW] = at + 1
            else:
                row = row_of[position * n_levels + k]
                if row == UNKNOWN:
                    state[WANTED] = position * n_levels + k
                    return NEEDS_STATE
                n = counts[row]
                if n == NO_RULE:
                    state[WANTED] = position * n_levels + k
                    return NO_RULE_FIRES
                if at + 2 * n > draws.size:
                    state[WANTED] = 2 * n
                    return NEEDS_DRAWS
                epsilon = scale / (scale + state[DECISIONS])
                if policy == QL:  # TabularQLearning.act: both draws every step
                    index = 2 * keys[row, 0]
                    if draws[at] < epsilon:
                        action = 1 if draws[at + 1] < 0.5 else 0
                    else:
                        action = 1 if q[index + 1] > q[index] else 0
                    state[LAST_INDEX] = index + action
                    state[ACTION] = action
                else:  # FuzzyQLearning.act: eq 7's decay, then each rule's choice and vote
                    for j in range(traces.size):
                        traces[j] *= decay
                    fuzzy_q = vote_a1 = vote_a2 = 0.0
                    for i in range(n):
                        key, weight = keys[row, i], weights[row, i]
                        explore, coin = draws[at + i], draws[at + n + i]
                        q1, q2 = q[key], q[key + 1]
                        if (coin < 0.5) if explore < epsilon else (q2 > q1):
                            fuzzy_q += weight * q2
                            vote_a2 += weight
                            key += 1
                        else:
                            fuzzy_q += weight * q1
                            vote_a1 += weight
                        traces[key] += weight  # (0.0 + weight for a trace not yet touched)
                        touched[key] = True
                    real[LAST_Q] = fuzzy_q
                    state[ACTION] = 1 if vote_a2 > vote_a1 else 0
                state[NEXT_DRAW] = at + 2 * n
                state[DECISIONS] += 1
            state[STEP_BUMPS] = state[CHARGED] = state[REACHED] = state[DEPLETED] = 0
            state[PHASE] = MOVE
        elif phase == MOVE:
            # Navigator.step: a standby, stuck, or learn the obstacles ahead and move.
            target = destination if state[ACTION] == 0 else station
            # Routes are kept by target, as the navigator keeps them: the same one for both
            # actions when the station is at D.
            slot = 0 if target == destination else 1
            while position != target:
                kind = state[ROUTE_KIND + slot]
                if kind == UNPLANNED:
                    start = route_start[state[MAP], position, slot]
                    if start == UNKNOWN:
                        state[WANTED] = slot
                        return NEEDS_ROUTE
                    if start == NO_ROUTE:
                        kind = UNREACHABLE
                    else:
                        kind = PLANNED
                        state[ROUTE_AT + slot] = start
                        state[ROUTE_END + slot] = route_stop[state[MAP], position, slot]
                    state[ROUTE_KIND + slot] = kind
                at, end = state[ROUTE_AT + slot], state[ROUTE_END + slot]
                if kind == UNREACHABLE or at == end:
                    break  # stuck
                ahead = route_cells[at]
                if obstacles[ahead] and not known[ahead]:
                    after = next_map[state[MAP], ahead]
                    if after == UNKNOWN:
                        state[WANTED] = ahead
                        return NEEDS_MAP
                    known[ahead] = True  # a bump: both routes are planned again
                    state[MAP] = after
                    state[ROUTE_KIND] = state[ROUTE_KIND + 1] = UNPLANNED
                    state[STEP_BUMPS] += 1
                    continue
                state[POSITION] = ahead
                state[ROUTE_AT + slot] = at + 1
                state[ROUTE_KIND + 1 - slot] = UNPLANNED  # only the route followed stays
                k += 1
                if levels[k] <= 0.0:
                    state[DEPLETED] = 1
                else:
                    if state[CHARGE_ON_ARRIVAL] and ahead == station:
                        k = 0
                        state[CHARGED] = 1
                    state[REACHED] = ahead == destination
                state[MOVES] = k
                break
            state[PHASE] = LEARN
        else:
            # Eq 12 after the step (with the outcome's penalty or bonus), then learn.
            row = row_of[position * n_levels + k]
            if row == UNKNOWN:
                state[WANTED] = position * n_levels + k
                return NEEDS_STATE
            ended = state[REACHED] or state[DEPLETED]
            reward = rewards[row]
            if state[DEPLETED]:
                reward = reward + real[PENALTY]
            elif state[REACHED]:
                reward = reward + real[BONUS]
            if policy == FQL:  # FuzzyQLearning.learn: eq 4, 9, 8
                n = counts[row]
                if n == NO_RULE and not ended:
                    state[WANTED] = position * n_levels + k
                    return NO_RULE_FIRES
                value = 0.0
                if not ended:
                    for i in range(n):
                        key, weight = keys[row, i], weights[row, i]
                        q1, q2 = q[key], q[key + 1]
                        value += weight * (q2 if q2 > q1 else q1)
                step = alpha * (reward + gamma * value - real[LAST_Q])
                for j in range(q.size):
                    if touched[j]:
                        q[j] += step * traces[j]
            elif policy == QL:  # TabularQLearning.learn
                future = 0.0
                if not ended:
                    index = 2 * keys[row, 0]
                    q1, q2 = q[index], q[index + 1]
                    future = q2 if q2 > q1 else q1  # max(), ties to the first
                target = reward + gamma * future
                index = state[LAST_INDEX]
                old = q[index]
                q[index] = old + alpha * (target - old)
            s = state[STEP]
            actions[s] = state[ACTION]
            cells[s + 1] = position
            moves[s + 1] = k
            real[TOTAL_REWARD] += reward
            state[BUMPS] += state[STEP_BUMPS]
            state[CHARGES] += state[CHARGED]
            state[STEP] = s + 1
            state[PHASE] = DECIDE
            if ended:
                state[OUTCOME] = SUCCESS if state[REACHED] else DEPLETION
                return ENDED
            if s + 1 == max_steps:
                state[OUTCOME] = TRUNCATED
                return ENDED
