"""The single robot's episode loop compiled: :func:`arp_agent.runner.run_episode` with FQL, QL
or the random policy deciding, as one numba function.

The loop does what every step does (decide, follow a route, learn an obstacle in the way,
drain, recharge, learn from the reward), works out a state's rules firing, eq 12 and QL's
integer state the first time it meets it, and stops to ask Python for the rest of what it
meets the first time: the number of the obstacle map after a discovery, more uniform draws,
more room in its tables. It plans its routes with :mod:`arp_agent.compiled_planner`, and asks
Python (the :class:`~arp_agent.planner.Planner`) for the rare one that needs Python's
rounding. The arithmetic is the Python
code's, operation for operation and in the same order (without ``fastmath`` numba neither
reassociates nor fuses multiply-adds; numpy's sum of the 27 strengths is written out as numpy
adds them), so every float is the same, bit for bit.
:mod:`arp_agent.compiled_episodes` drives it.

A state is a cell and a battery level. A linear battery charged full has a level set by the
moves since its charge, ``levels[k]``, so a state is numbered ``cell * len(levels) + k``.
An obstacle map is a number the driver gives each set of known obstacles; routes are kept by
map, cell and target.

The loop is re-entrant: it stops before anything it cannot finish, with its place in the step
kept in ``state``, and the driver calls it again once it has answered.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from arp_agent.compiled_planner import APF, DEAR_FIELD, NEAR_TIE, SHORTEST, UNREACHABLE, plan

__all__ = ["APF", "DEAR_FIELD", "NEAR_TIE", "SHORTEST", "UNREACHABLE", "plan", "run_steps"]

_NO_FIELD = np.zeros(0)

# What run_steps returns: the episode ended (the outcome in state[OUTCOME]), or what it needs
# (the state, cell or count in state[WANTED]).
(
    ENDED,
    NEEDS_ROOM,
    NEEDS_MAP,
    NEEDS_ROUTE,
    NEEDS_DRAWS,
    NO_RULE_FIRES,
    NEEDS_ROUTE_ROOM,
    NEEDS_LOG_ROOM,
) = range(8)

# Slots of ``state`` (int64). The first five are set once per run.
MAX_STEPS, DESTINATION, STATION, CHARGE_ON_ARRIVAL, POLICY = range(5)
POSITION, MOVES, STEP, PHASE, ACTION, STEP_BUMPS, CHARGED, REACHED, DEPLETED = range(5, 14)
BUMPS, CHARGES, DECISIONS, NEXT_DRAW, MAP, OUTCOME, WANTED, LAST_INDEX = range(14, 22)
ROUTE_KIND, ROUTE_AT, ROUTE_END = 22, 24, 26
"""Two slots each: the route to D, then the route to the station."""
ROWS_USED, ROUTES_USED, SIZE, PLANNER, FIELD_WORK = 28, 29, 30, 31, 32
STATE_SLOTS = 33

# Slots of ``real`` (float64): the learning parameters, then the episode's running floats.
DECAY, ALPHA, GAMMA, SCALE, PENALTY, BONUS, MINUS_XI, TOTAL_REWARD, LAST_Q = range(9)
REAL_SLOTS = 9

# Policies.
FQL, QL, RANDOM = range(3)
# A step's phases.
DECIDE, MOVE, LEARN = range(3)
# Outcomes.
SUCCESS, DEPLETION, TRUNCATED = range(3)
# A route the robot holds: none since it last moved or learnt an obstacle, none to be had, one.
UNPLANNED, NO_WAY, PLANNED = range(3)
# Table entries not filled yet; a state where no rule fires; a route that does not exist.
UNKNOWN, NO_RULE, NO_ROUTE = -1, -1, -2
# The fuzzy sets in ``sets``: eq 12's (the run's rule base), then the learner's.
REWARD_BATTERY, REWARD_DISTANCE, RULES_BATTERY, RULES_DISTANCE = range(4)
N_RULES = 27
QL_LEVELS = 101
"""Integer values of each of QL's inputs (:data:`arp_agent.policies.ql.LEVELS`)."""


@numba.njit(cache=True)
def trapezoid(x: float, points: np.ndarray) -> float:
    """:func:`arp_agent.fuzzy.trapezoid`."""
    a, b, c, d = points[0], points[1], points[2], points[3]
    if b <= x <= c:
        return 1.0
    if a < x < b:
        return (x - a) / (b - a)
    if c < x < d:
        return (d - x) / (d - c)
    return 0.0


@numba.njit(cache=True)
def strongest(x: float, sets: np.ndarray) -> int:
    """The strongest of three sets, ties to the earlier (:meth:`FuzzyRuleBase.strongest`)."""
    best, top = 0, trapezoid(x, sets[0])
    for i in range(1, 3):
        membership = trapezoid(x, sets[i])
        if membership > top:
            best, top = i, membership
    return best


@numba.njit(cache=True)
def paper_reward(
    bl: float, drd: float, drc: float, battery: np.ndarray, distance: np.ndarray
) -> float:
    """Eq 12: :func:`arp_agent.reward.paper_reward` (set 0 is VLB and C, set 2 is F)."""
    if strongest(drd, distance) == 0:
        return 1.0
    to_station = strongest(drc, distance)
    if to_station == 0:
        return 0.1
    if to_station == 2 and strongest(bl, battery) == 0:
        return -1.0
    return 0.0


@numba.njit(cache=True)
def numpy_sum(values: np.ndarray) -> float:
    """``values.sum()`` of 27 floats, as numpy adds them: eight running sums over the first 24
    (its pairwise sum), added in pairs, then the last three in turn."""
    r = values[:8].copy()
    for i in range(8, 24, 8):
        for j in range(8):
            r[j] += values[i + j]
    total = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    for i in range(24, 27):
        total += values[i]
    return total


@numba.njit(cache=True)
def fire(
    bl: float,
    drd: float,
    drc: float,
    battery: np.ndarray,
    distance: np.ndarray,
    keys: np.ndarray,
    weights: np.ndarray,
) -> int:
    """:meth:`FuzzyRuleBase.firing`: how many rules fire (0: none), their ``2 i`` in ``keys``
    and their strengths over the sum of all 27 in ``weights``, as many as those hold."""
    strengths = np.empty(N_RULES)
    for b in range(3):
        m_b = trapezoid(bl, battery[b])
        for d in range(3):
            m_bd = m_b * trapezoid(drd, distance[d])  # numpy's outer of outer: (b d) c
            for c in range(3):
                strengths[9 * b + 3 * d + c] = m_bd * trapezoid(drc, distance[c])
    total = numpy_sum(strengths)
    n = 0
    for i in range(N_RULES):
        if strengths[i] != 0.0:
            if n < keys.size:
                keys[n] = 2 * i
                weights[n] = strengths[i] / total
            n += 1
    return n


@numba.njit(cache=True)
def ql_level(value: float) -> int:
    """:func:`arp_agent.policies.ql.to_level`."""
    level = math.floor(value + 0.5)
    return 0 if level < 0 else QL_LEVELS - 1 if level >= QL_LEVELS else level


@numba.njit(cache=True)
def state_row(
    index: int,
    bl: float,
    drd: float,
    drc: float,
    state: np.ndarray,
    row_of: np.ndarray,
    counts: np.ndarray,
    keys: np.ndarray,
    weights: np.ndarray,
    rewards: np.ndarray,
    sets: np.ndarray,
) -> int:
    """The row of state ``index`` (BL, DRD, DRC), filled the first time it is met:
    eq 12, and the rules firing (FQL) or the integer state (QL). :data:`UNKNOWN` if the
    tables need more room first."""
    row = row_of[index]
    if row != UNKNOWN:
        return row
    row = state[ROWS_USED]
    if row == counts.size:
        return UNKNOWN
    policy = state[POLICY]
    if policy == FQL:
        n = fire(bl, drd, drc, sets[RULES_BATTERY], sets[RULES_DISTANCE], keys[row], weights[row])
        if n > keys.shape[1]:
            return UNKNOWN
        counts[row] = n if n > 0 else NO_RULE
    elif policy == QL:
        counts[row] = 1
        keys[row, 0] = (ql_level(bl) * QL_LEVELS + ql_level(drd)) * QL_LEVELS + ql_level(drc)
    rewards[row] = paper_reward(bl, drd, drc, sets[REWARD_BATTERY], sets[REWARD_DISTANCE])
    row_of[index] = row
    state[ROWS_USED] = row + 1
    return row


@numba.njit(cache=True)
def run_steps(
    state: np.ndarray,
    real: np.ndarray,
    q: np.ndarray,
    traces: np.ndarray,
    touched: np.ndarray,
    levels: np.ndarray,
    ratios: np.ndarray,
    sets: np.ndarray,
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
    moves_of: np.ndarray,
    adjacency: np.ndarray,
    distance: np.ndarray,
    repulsion: np.ndarray,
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
        row = UNKNOWN
        if phase != MOVE:  # the state deciding, or the one after the move (the same numbers)
            row = state_row(
                position * n_levels + k,
                levels[k],
                ratios[position, 0],
                ratios[position, 1],
                state,
                row_of,
                counts,
                keys,
                weights,
                rewards,
                sets,
            )
            if row == UNKNOWN:
                return NEEDS_ROOM
        if phase == DECIDE:
            if state[STEP] == actions.size:  # the logs are full: longer ones first
                return NEEDS_LOG_ROOM
            at = state[NEXT_DRAW]
            if policy == RANDOM:  # RandomChoice.act
                if at + 1 > draws.size:
                    state[WANTED] = 1
                    return NEEDS_DRAWS
                state[ACTION] = 1 if draws[at] < 0.5 else 0
                state[NEXT_DRAW] = at + 1
            else:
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
                    if start == UNKNOWN:  # plan it, as Navigator.route does
                        used = state[ROUTES_USED]
                        if route_cells.size - used < known.size:
                            return NEEDS_ROUTE_ROOM
                        length = plan(
                            position,
                            target,
                            state[PLANNER],
                            state[SIZE],
                            known,
                            moves_of,
                            adjacency,
                            real[MINUS_XI],
                            distance,
                            repulsion,
                            _NO_FIELD,
                            state[FIELD_WORK],
                            route_cells[used:],
                        )
                        if length == NEAR_TIE or length == DEAR_FIELD:
                            # Python's rounding decides, or its kept field serves
                            state[WANTED] = slot
                            return NEEDS_ROUTE
                        if length == UNREACHABLE:
                            start = NO_ROUTE
                        else:
                            start = used
                            route_stop[state[MAP], position, slot] = used + length
                            state[ROUTES_USED] = used + length
                        route_start[state[MAP], position, slot] = start
                    if start == NO_ROUTE:
                        kind = NO_WAY
                    else:
                        kind = PLANNED
                        state[ROUTE_AT + slot] = start
                        state[ROUTE_END + slot] = route_stop[state[MAP], position, slot]
                    state[ROUTE_KIND + slot] = kind
                at, end = state[ROUTE_AT + slot], state[ROUTE_END + slot]
                if kind == NO_WAY or at == end:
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
