"""Every method's decision, and the learners' updates: FQL (eq 4-9), QL, and the baselines.

A learner is a :data:`LEARNER` record and a table ``(q, steps)``: ``q`` flat (FQL's
``q(i, j)`` at ``2 i + j``, QL's ``Q(s, a)`` at ``2 s + a``), ``steps`` T, the decisions taken
on it since training began (shared by robots sharing the table). Uniforms come from a block
drawn ahead (``draws``, of which the learner took ``drawn``).
"""

from __future__ import annotations

import math

import numpy as np

from arp_agent.core.fuzzy import N_RULES, firing, pairwise_sum, strengths
from arp_agent.core.jit import jit
from arp_agent.core.record import record

FQL, QL, RANDOM, FIS, THRESHOLD, RESERVE, ORACLE = range(7)
"""The methods, by their number in :data:`LEARNER`'s ``kind``."""
KINDS: tuple[str, ...] = ("fql", "ql", "random", "fis", "threshold", "reserve", "oracle")
"""The methods' names, by number."""
NEEDS_ROUTES = (RESERVE, ORACLE)
"""Methods that decide from route lengths."""
MOST_DRAWS = 2 * N_RULES
"""Uniforms a decision takes at most (FQL: two per firing rule)."""
QL_LEVELS = 101
"""Integer values 0..100 of each of QL's inputs: 101^3 = 1,030,301 states, as the paper counts."""

LEARNER = record(
    (np.int64, "kind"),
    (np.float64, "alpha gamma decay scale threshold charge_to reserve_threshold safety capacity"),
    (np.float64, "last_q"),
    (np.int64, "last drawn"),
    (np.int64, "clock explore_all argmax random_ties begins episode_steps"),
    (np.float64, "sets", (2, 3, 4)),
    (np.int64, "outputs", (N_RULES,)),
    (np.float64, "traces", (2 * N_RULES,)),
    (np.uint8, "touched", (2 * N_RULES,)),
    (np.float64, "tied"),
)
"""One robot's decision maker: ``kind``; alpha, gamma, ``decay`` = gamma lambda and eps's
``scale`` c (learners); the threshold rule's ``threshold`` and ``charge_to``; the reserve
rule's ``reserve_threshold`` and ``safety``; the battery ``capacity``; FQL's ``last_q`` (eq
6 of its last choice), QL's ``last`` ``2 s + a`` (-1: none yet); ``drawn``: uniforms taken
from the block; the rule base's ``sets`` (FQL, FIS); FIS's expert ``outputs``; FQL's traces
e(2 i + j) of eq 7 and which of them this episode ``touched``; the readings of
:class:`~arp_agent.config.LearningConfig` as numbers (``clock``: T of eps, by
:data:`CLOCKS`; FQL's ``explore_all`` and ``argmax``, QL's ``random_ties``); the episodes
this learner ``begins`` and the steps of the current one; ``tied``, a diagnostic summed
over every decision since training began: QL's 1 for each taken in a state whose two Q are
equal, FQL's firing strength (summing to 1 a decision) of the rules whose two q are equal."""

CLOCKS: tuple[str, ...] = ("decisions", "episode_steps", "episodes")
"""What T of eps = c / (c + T) counts, by the learner's ``clock``."""
DECISIONS, EPISODE_STEPS, EPISODES = range(3)


@jit
def begin_episode(learner: np.ndarray) -> None:
    """Forget the last episode: FQL's traces, QL's last state."""
    me = learner[0]
    me["traces"][:] = 0.0
    me["touched"][:] = 0
    me["last"] = -1
    me["begins"] += 1
    me["episode_steps"] = 0


@jit
def epsilon(learner: np.ndarray, steps: np.ndarray) -> float:
    """eps = c / (c + T) for the next decision, T as the learner's ``clock`` counts: the
    table's decisions since training began, this episode's steps, or the episodes finished."""
    me = learner[0]
    t = steps[0]
    if me["clock"] == EPISODE_STEPS:
        t = me["episode_steps"]
    elif me["clock"] == EPISODES:
        t = max(me["begins"] - 1, 0)
    return me["scale"] / (me["scale"] + t)


@jit
def _tick(me: np.void, steps: np.ndarray) -> None:
    """One more decision: on the table (T), and in the episode."""
    steps[0] += 1
    me["episode_steps"] += 1


@jit
def fuzzy_argmax(q: np.ndarray, rules: np.ndarray, weights: np.ndarray) -> int:
    """The action of the larger fuzzy Q, sum_i alpha_i q(i, a) / sum alpha (eq 6 with every
    firing rule on a), ties to a1."""
    q_a1 = q_a2 = 0.0
    for i in range(rules.size):
        q_a1 += weights[i] * q[2 * rules[i]]
        q_a2 += weights[i] * q[2 * rules[i] + 1]
    return 1 if q_a2 > q_a1 else 0


@jit
def fql_act(learner: np.ndarray, table: tuple, draws: np.ndarray, inputs: tuple) -> int:
    """Eq 5-7: each firing rule's eps-greedy local action (two uniforms each: explore?, and
    which; with ``explore_all`` the first pair decides for every rule), the traces decayed
    then raised, the strength vote (ties to a1). With ``argmax`` the action is eps-greedy on
    the fuzzy Q (the first pair of uniforms) and every rule's local action."""
    me, (q, steps) = learner[0], table
    rules, weights = firing(inputs[0], inputs[1], inputs[2], me["sets"])
    n = rules.size
    at = me["drawn"]
    eps = epsilon(learner, steps)
    traces, touched = me["traces"], me["touched"]
    traces *= me["decay"]
    forced = -1
    if me["argmax"]:
        explored = draws[at] < eps
        forced = (1 if draws[at + n] < 0.5 else 0) if explored else fuzzy_argmax(q, rules, weights)
    fuzzy_q = vote_a1 = vote_a2 = tied = 0.0
    for i in range(n):
        key, weight = 2 * rules[i], weights[i]
        k = 0 if me["explore_all"] else i
        explore, coin = draws[at + k], draws[at + n + k]
        q1, q2 = q[key], q[key + 1]
        if q1 == q2:
            tied += weight
        if (forced == 1) if forced >= 0 else (coin < 0.5) if explore < eps else (q2 > q1):
            fuzzy_q += weight * q2
            vote_a2 += weight
            key += 1
        else:
            fuzzy_q += weight * q1
            vote_a1 += weight
        traces[key] += weight
        touched[key] = 1
    me["last_q"] = fuzzy_q  # eq 6 (the weights are alpha_i / sum alpha already)
    me["tied"] += tied
    me["drawn"] = at + 2 * n
    _tick(me, steps)
    return 1 if vote_a2 > vote_a1 else 0


@jit
def fql_value(q: np.ndarray, inputs: tuple, sets: np.ndarray) -> float:
    """Eq 4: sum_i alpha_i max_j q(i, j) / sum_i alpha_i at the inputs."""
    rules, weights = firing(inputs[0], inputs[1], inputs[2], sets)
    value = 0.0
    for i in range(rules.size):
        q1, q2 = q[2 * rules[i]], q[2 * rules[i] + 1]
        value += weights[i] * (q2 if q2 > q1 else q1)
    return value


@jit
def fql_learn(learner: np.ndarray, q: np.ndarray, reward: float, after: tuple, end: bool) -> None:
    """Eq 9 then eq 8 on every trace touched this episode (V = 0 at a terminal state)."""
    me = learner[0]
    value = 0.0 if end else fql_value(q, after, me["sets"])
    step = me["alpha"] * (reward + me["gamma"] * value - me["last_q"])
    traces, touched = me["traces"], me["touched"]
    for j in range(q.size):
        if touched[j]:
            q[j] += step * traces[j]


@jit
def fql_greedy(learner: np.ndarray, q: np.ndarray, inputs: tuple) -> int:
    """Eq 5 with every rule on its best action (or the fuzzy Q's argmax, with ``argmax``):
    no exploration, no trace, T unchanged."""
    rules, weights = firing(inputs[0], inputs[1], inputs[2], learner[0]["sets"])
    if learner[0]["argmax"]:
        return fuzzy_argmax(q, rules, weights)
    vote_a1 = vote_a2 = 0.0
    for i in range(rules.size):
        if q[2 * rules[i] + 1] > q[2 * rules[i]]:  # argmax, ties to a1
            vote_a2 += weights[i]
        else:
            vote_a1 += weights[i]
    return 1 if vote_a2 > vote_a1 else 0


@jit
def ql_level(value: float) -> int:
    """Round half up to an integer level in 0..100."""
    level = math.floor(value + 0.5)
    return 0 if level < 0 else QL_LEVELS - 1 if level >= QL_LEVELS else level


@jit
def ql_state(inputs: tuple) -> int:
    """QL's state number: (round BL, round DRD, round DRC) in base 101."""
    bl, drd, drc = ql_level(inputs[0]), ql_level(inputs[1]), ql_level(inputs[2])
    return (bl * QL_LEVELS + drd) * QL_LEVELS + drc


@jit
def ql_act(learner: np.ndarray, table: tuple, draws: np.ndarray, inputs: tuple) -> int:
    """Eps-greedy on Q at the state, two uniforms every step (explore?, and which), so the
    random stream does not depend on the branch taken; argmax ties to a1, or with
    ``random_ties`` by the second uniform (unused when not exploring)."""
    me, (q, steps) = learner[0], table
    index = 2 * ql_state(inputs)
    explore, pick = draws[me["drawn"]], draws[me["drawn"] + 1]
    me["drawn"] += 2
    if q[index] == q[index + 1]:
        me["tied"] += 1.0
    if explore < epsilon(learner, steps):
        action = 1 if pick < 0.5 else 0
    else:
        action = ql_argmax(learner, q, index, pick)
    me["last"] = index + action
    _tick(me, steps)
    return action


@jit
def ql_learn(learner: np.ndarray, q: np.ndarray, reward: float, after: tuple, end: bool) -> None:
    """One-step Q-learning: Q(s, a) += alpha (r + gamma max_a' Q(s', a') - Q(s, a))."""
    me = learner[0]
    if me["last"] < 0:
        raise RuntimeError("learn() called before act()")
    future = 0.0
    if not end:
        index = 2 * ql_state(after)
        q1, q2 = q[index], q[index + 1]
        future = q2 if q2 > q1 else q1  # max(), ties to the first
    target = reward + me["gamma"] * future
    old = q[me["last"]]
    q[me["last"]] = old + me["alpha"] * (target - old)


@jit
def ql_argmax(learner: np.ndarray, q: np.ndarray, index: int, pick: float) -> int:
    """The action of the larger of Q(s, a1) and Q(s, a2) at ``index`` = 2 s: ties to a1, or
    with ``random_ties`` to a2 when the uniform ``pick`` < 0.5."""
    q1, q2 = q[index], q[index + 1]
    if learner[0]["random_ties"] and q1 == q2:
        return 1 if pick < 0.5 else 0
    return 1 if q2 > q1 else 0


@jit
def ql_greedy(learner: np.ndarray, q: np.ndarray, inputs: tuple, pick: float) -> int:
    """:func:`ql_argmax` at the inputs' state (no exploration, T unchanged); ``pick`` the
    uniform a tie takes with ``random_ties``."""
    return ql_argmax(learner, q, 2 * ql_state(inputs), pick)


@jit
def random_act(learner: np.ndarray, draws: np.ndarray) -> int:
    """a1 or a2 with equal odds: what learning has to beat."""
    me = learner[0]
    me["drawn"] += 1
    return 1 if draws[me["drawn"] - 1] < 0.5 else 0


@jit
def fis_act(learner: np.ndarray, inputs: tuple) -> int:
    """FIS: the strength vote of FQL with the expert's fixed outputs (numpy's sums over the
    rules voting for each action; ties to a1)."""
    me = learner[0]
    alpha = strengths(inputs[0], inputs[1], inputs[2], me["sets"])
    votes = np.empty((2, N_RULES))
    counts = [0, 0]
    for i in range(N_RULES):
        action = me["outputs"][i]
        votes[action, counts[action]] = alpha[i]
        counts[action] += 1
    for_a2, for_a1 = pairwise_sum(votes[1], counts[1]), pairwise_sum(votes[0], counts[0])
    return 1 if for_a2 > for_a1 else 0


@jit
def short_of_reserve(level: float, drain: float, moves: float, reserve: float) -> bool:
    """Open-RMF's battery rule: whether ``moves`` more moves, at ``drain`` each, would leave
    the battery below ``reserve`` (the reserve policy's and, on arrays of robots, the
    battery-aware dispatcher's)."""
    return level - drain * moves < reserve


@jit
def rule_act(learner: np.ndarray, percept: tuple) -> int:
    """The rule-based baselines on ``(BL, at_station, drain, to_d, d_to_s)`` (-1: no route):

    - threshold: charge when BL < threshold, and once at the station stay until BL >=
      ``charge_to`` (Open-RMF's ``recharge_soc``);
    - reserve: charge when the battery predicted after D and then the station falls below
      ``safety * reserve_threshold`` (Open-RMF's rule), go once full;
    - oracle (full map, shortest routes): straight to D when the charge allows it, else
      charge, just enough to reach D.
    """
    me = learner[0]
    bl, at_station, drain, to_d, d_to_s = percept
    kind = me["kind"]
    if kind == THRESHOLD:
        if at_station and bl < me["charge_to"]:
            return 1
        return 1 if bl < me["threshold"] else 0
    full = bl >= me["capacity"]
    if kind == RESERVE:
        if at_station and full:
            return 0  # charging more is impossible: go, whatever the prediction says
        if to_d < 0:
            return 1
        moves = to_d + (d_to_s if d_to_s > 0 else 0)
        return (
            1 if short_of_reserve(bl, drain, moves, me["safety"] * me["reserve_threshold"]) else 0
        )
    if to_d >= 0 and bl - drain * to_d > 0:
        return 0
    if at_station:
        return 0 if full else 1  # full and still short: nothing is gained by staying
    return 1


@jit
def decide(learner: np.ndarray, table: tuple, draws: np.ndarray, percept: tuple) -> int:
    """Any method's action on ``percept`` = ``(BL, DRD, DRC, at_station, drain, to_d,
    d_to_s)`` (route lengths -1 for none, and unused but by reserve and oracle)."""
    kind = learner[0]["kind"]
    inputs = (percept[0], percept[1], percept[2])
    if kind == FQL:
        return fql_act(learner, table, draws, inputs)
    if kind == QL:
        return ql_act(learner, table, draws, inputs)
    if kind == RANDOM:
        return random_act(learner, draws)
    if kind == FIS:
        return fis_act(learner, inputs)
    return rule_act(learner, (percept[0], percept[3], percept[4], percept[5], percept[6]))


@jit
def learn(learner: np.ndarray, q: np.ndarray, reward: float, after: tuple, end: bool) -> None:
    """The learners' update after a step (nothing for the other methods)."""
    kind = learner[0]["kind"]
    if kind == FQL:
        fql_learn(learner, q, reward, after, end)
    elif kind == QL:
        ql_learn(learner, q, reward, after, end)
