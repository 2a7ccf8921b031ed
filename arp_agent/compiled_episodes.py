"""The single robot's training episodes through the compiled loop of
:mod:`arp_agent.compiled_loop`, for FQL, QL and the random policy.

:func:`arp_agent.runner.run_method` runs those methods through :class:`CompiledEpisodes`
where it can (:func:`compiled_episodes`): the same episode records, table, T, traces and
generator as :func:`arp_agent.runner.run_episode` with the Python policies, bit for bit
(``tests/test_compiled_episodes.py`` checks every paper scenario and random worlds), in a
fraction of the time. Where it cannot (no numba; a policy, rule base or reward memo of
another class, a battery other than the linear one, a generator whose draws are not taken
ahead; a grid and battery with more states than :data:`STATE_LIMIT`),
:func:`compiled_episodes` says ``None`` and the Python loop runs.

The loop asks this driver for what only Python has: routes, from the run's
:class:`~arp_agent.planner.Planner`; numbers for the obstacle maps it meets; uniforms, from
the policy's generator in the blocks its :class:`~arp_agent.policies.uniforms.Uniforms`
would draw; and room in its tables. Eq 10-11 by cell and the fuzzy sets it is given once.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from arp_agent.battery import LinearBattery
from arp_agent.compiled_routes import enlarged, load_compiled
from arp_agent.fuzzy import N_RULES, FuzzyRuleBase
from arp_agent.navigation import Navigator
from arp_agent.policies.fql import FuzzyQLearning
from arp_agent.policies.ql import LEVELS as QL_LEVELS
from arp_agent.policies.ql import TabularQLearning
from arp_agent.policies.rules import RandomChoice
from arp_agent.policies.uniforms import Uniforms
from arp_agent.records import EpisodeRecord, Outcome
from arp_agent.reward import PaperRewards
from arp_agent.world import Cell

STATE_LIMIT = 1 << 22
"""States (cells x battery levels) the state table may number: 16 MiB. A grid and battery with
more run the Python loop."""

MAP_LIMIT = 1 << 22
"""Entries (obstacle maps x cells) the route tables may hold, about 80 MiB; past it, or past
:data:`ROUTE_LIMIT`, they start afresh (routes are pure: they are asked for again)."""

ROUTE_LIMIT = 1 << 23
"""Cells of the routes kept (64 MiB)."""

OUTCOMES: tuple[Outcome, ...] = ("success", "depleted", "truncated")
"""By the loop's outcome codes."""

Policy = FuzzyQLearning | TabularQLearning | RandomChoice


def start_compiled_loop() -> bool:
    """Import the compiled loop and run it once on a 2 x 2 grid, and plan one route with
    the compiled planner, so that numba's start (its import and loading the machine code of
    both) is paid now; ``False`` without numba."""
    if load_compiled() is None:
        return False
    from arp_agent.config import ApfConfig
    from arp_agent.planner import Planner
    from arp_agent.runner import run_method
    from arp_agent.world import World

    run_method(World(2, frozenset(), (0, 0), (1, 1), (0, 1)), "fql", 0)
    Planner(2, ApfConfig()).plan((0, 0), (1, 1), frozenset())
    return True


def battery_levels(battery: LinearBattery) -> list[float]:
    """The levels of ``battery`` charged full after 0, 1, ... moves, to the first at or below
    0: the floats :class:`~arp_agent.battery.LinearBattery` gives."""
    capacity, drain = battery.capacity, battery.drain_per_step
    levels = [capacity]
    while levels[-1] > 0.0:
        level = capacity - drain * len(levels)
        levels.append(0.0 if level < 0.0 else level)
    return levels


def compiled_episodes(
    navigator: Navigator, policy: object, rewards: PaperRewards, max_steps: int
) -> CompiledEpisodes | None:
    """The compiled episodes of ``policy`` on ``navigator``, or ``None`` where only the Python
    loop gives the same results (see the module's docstring)."""
    battery = navigator.battery
    if type(policy) not in (FuzzyQLearning, TabularQLearning, RandomChoice):
        return None
    if type(battery) is not LinearBattery or not policy.uniforms.draws_ahead:  # type: ignore[attr-defined]
        return None
    if isinstance(policy, TabularQLearning):  # learnt in place: its Q must be a plain array
        q = policy.table.q
        if q.dtype != np.float64 or not (q.flags.c_contiguous and q.flags.writeable):
            return None
    rules = getattr(policy, "rules", rewards.rules)
    if type(rewards) is not PaperRewards or {type(rewards.rules), type(rules)} != {FuzzyRuleBase}:
        return None
    world = navigator.world
    size = world.size
    if size * size * (battery.capacity / battery.drain_per_step + 2) > STATE_LIMIT:
        return None
    if any(not world.inside(cell) for cell in world.obstacles):
        return None  # (a World built by hand may hold them; they repel, and block nothing)
    loop = load_compiled()
    if loop is None:
        return None
    return CompiledEpisodes(loop, navigator, policy, rewards, max_steps)  # type: ignore[arg-type]


class CompiledEpisodes:
    """Episodes of one robot, one navigator and one policy, as
    :func:`~arp_agent.runner.run_episode` runs them.

    Its tables (states, obstacle maps, routes) last as long as it does: a run's episodes meet
    the same states, maps and routes again and again. It reads the learning and reward
    settings, ``max_steps``, the world and the battery once, when it is built (the Python
    loop reads them at every step): build a new one to run with others, as
    :func:`~arp_agent.runner.run_method` does for every run.
    """

    ROWS = 256
    """States the tables start with room for (they double when full)."""
    WIDTH = 8
    """Rules firing at a state the tables start with room for (two sets of each input)."""
    MAPS = 16
    """Obstacle maps the route tables start with room for (they double when full)."""
    STEPS = 1024
    """Steps the episode's logs start with room for (they double when full, up to
    ``max_steps``)."""

    def __init__(
        self,
        loop: ModuleType,
        navigator: Navigator,
        policy: Policy,
        rewards: PaperRewards,
        max_steps: int,
    ) -> None:
        self.loop = loop
        self.navigator = navigator
        self.policy = policy
        self.rewards = rewards
        world = navigator.world
        size = world.size
        n_cells = size * size
        self.cells: tuple[Cell, ...] = tuple((x, y) for x in range(size) for y in range(size))
        self.levels = battery_levels(navigator.battery)
        self.kind = {FuzzyQLearning: loop.FQL, TabularQLearning: loop.QL}.get(
            type(policy), loop.RANDOM
        )
        self.state = np.zeros(loop.STATE_SLOTS, dtype=np.int64)
        self.state[[loop.MAX_STEPS, loop.DESTINATION, loop.STATION]] = (
            min(max_steps, 1 << 62),  # (more than any episode can run; int64 holds it)
            self._number(world.destination),
            self._number(world.station),
        )
        self.state[loop.CHARGE_ON_ARRIVAL] = navigator.charge_on_arrival
        self.state[loop.POLICY] = self.kind
        self.real = np.zeros(loop.REAL_SLOTS)
        if isinstance(policy, FuzzyQLearning | TabularQLearning):
            learning = policy.learning
            self.real[[loop.DECAY, loop.ALPHA, loop.GAMMA, loop.SCALE]] = (
                learning.gamma * learning.lam,  # the learners' own decay, the same product
                learning.alpha,
                learning.gamma,
                learning.epsilon_scale,
            )
        reward = navigator.config.reward
        self.real[[loop.PENALTY, loop.BONUS]] = reward.depleted, reward.reached
        self.plans = navigator.planner.compiled_arrays(loop)
        self.real[loop.MINUS_XI] = self.plans.minus_xi
        self.state[[loop.SIZE, loop.PLANNER, loop.FIELD_WORK]] = (
            size,
            self.plans.method,
            self.plans.field_work,
        )
        if isinstance(policy, TabularQLearning):
            self.q = policy.table.q.reshape(-1)  # a view: Q is learnt in place
        elif isinstance(policy, FuzzyQLearning):
            self.q = np.zeros(len(policy.table.q))
        else:
            self.q = np.zeros(0)
        self.traces = np.zeros(self.q.size if self.kind == loop.FQL else 0)
        self.touched = np.zeros(self.traces.size, dtype=np.bool_)
        self.level_array = np.array(self.levels, dtype=np.float64)
        self.ratios = np.array([navigator.ratios_at(cell) for cell in self.cells])
        """(DRD, DRC) of eq 10-11 by cell."""
        reward_rules, rules = rewards.rules, getattr(policy, "rules", rewards.rules)
        self.sets = np.array(
            [
                reward_rules.battery_sets,
                reward_rules.distance_sets,
                rules.battery_sets,
                rules.distance_sets,
            ],
            dtype=np.float64,
        )
        """The fuzzy sets of eq 12's rule base and of the learner's (the same in a run)."""
        self.row_of = np.full(n_cells * len(self.levels), loop.UNKNOWN, dtype=np.int32)
        self.counts = np.zeros(self.ROWS, dtype=np.int64)
        self.keys = np.zeros((self.ROWS, self.WIDTH), dtype=np.int64)
        self.weights = np.zeros((self.ROWS, self.WIDTH))
        self.reward_of = np.zeros(self.ROWS)
        self.obstacles = np.zeros(n_cells, dtype=np.bool_)
        self.obstacles[[self._number(c) for c in world.obstacles]] = True
        self.known = np.zeros(n_cells, dtype=np.bool_)
        self._new_maps()
        self.draws = np.zeros(0)
        self.actions = self.cell_log = self.move_log = np.zeros(0, dtype=np.int64)
        self._new_logs(min(max_steps, self.STEPS))

    def _new_logs(self, steps: int) -> None:
        """Logs of an episode's actions, cells and moves for ``steps`` steps, what the logs
        held so far kept."""
        self.actions = enlarged(self.actions, (steps,), len(self.actions))
        self.cell_log = enlarged(self.cell_log, (steps + 1,), len(self.cell_log))
        self.move_log = enlarged(self.move_log, (steps + 1,), len(self.move_log))

    def _number(self, cell: Cell) -> int:
        return cell[0] * self.navigator.world.size + cell[1]

    # --- an episode ------------------------------------------------------------------------

    def run_episode(self, index: int) -> EpisodeRecord:
        """Episode ``index``: what :func:`~arp_agent.runner.run_episode` gives, with the
        policy and navigator left as it leaves them."""
        loop, navigator, policy = self.loop, self.navigator, self.policy
        navigator.reset()
        policy.begin_episode()
        uniforms = policy.uniforms
        table = getattr(policy, "table", None)
        state, real = self.state, self.real
        start = self._number(navigator.position)
        state[[loop.POSITION, loop.MOVES, loop.STEP, loop.PHASE]] = (start, 0, 0, loop.DECIDE)
        state[[loop.BUMPS, loop.CHARGES, loop.NEXT_DRAW]] = 0
        state[loop.DECISIONS] = 0 if table is None else table.steps
        state[loop.ROUTE_KIND : loop.ROUTE_KIND + 2] = loop.UNPLANNED
        self._fresh_if_full()
        state[loop.MAP] = self._map_number(navigator.known)
        real[loop.TOTAL_REWARD] = 0.0
        if self.kind == loop.FQL:
            real[loop.LAST_Q] = policy.last_q  # type: ignore[union-attr]
            self.q[:] = table.q
            self.traces[:] = 0.0
            self.touched[:] = False
        self.known[:] = False
        if navigator.known:
            self.known[[self._number(c) for c in navigator.known]] = True
        self.cell_log[0] = start
        self.move_log[0] = 0
        self.draws = np.asarray(uniforms.detach(), dtype=np.float64)
        try:
            self._run(uniforms)
        finally:  # (also when a step raised: the state it raised in, as the Python loop's)
            uniforms.attach(self.draws[state[loop.NEXT_DRAW] :])
            self._leave_learner(table)
            self._leave_navigator()
        return self._record(index)

    def _leave_learner(self, table: object) -> None:
        """The learner as the Python loop leaves it: T, and FQL's q, traces (the entries
        touched this episode) and fuzzy Q, or QL's last state and action."""
        loop, state, policy = self.loop, self.state, self.policy
        if table is not None:
            table.steps = int(state[loop.DECISIONS])  # type: ignore[attr-defined]
        if self.kind == loop.FQL:
            table.q[:] = self.q.tolist()  # type: ignore[attr-defined]
            touched = np.flatnonzero(self.touched).tolist()
            policy._traces = dict(zip(touched, self.traces[touched].tolist(), strict=True))  # type: ignore[union-attr]
            policy.last_q = float(self.real[loop.LAST_Q])  # type: ignore[union-attr]
        elif self.kind == loop.QL and state[loop.STEP] + (state[loop.PHASE] != loop.DECIDE):
            cell, action = divmod(int(state[loop.LAST_INDEX]), 2)
            rest, drc = divmod(cell, QL_LEVELS)
            policy._last = ((*divmod(rest, QL_LEVELS), drc), action)  # type: ignore[union-attr]

    def _leave_navigator(self) -> None:
        """The navigator where the episode left it: its cell, battery, known obstacles and the
        routes it holds (the rest of the one it follows, and one planned since it moved)."""
        loop, navigator, state = self.loop, self.navigator, self.state
        navigator.position = self.cells[int(state[loop.POSITION])]
        navigator.known = self._maps[int(state[loop.MAP])]
        battery = navigator.battery
        moves = int(state[loop.MOVES])
        battery.charge_to(battery.capacity)  # then the moves since, as drain() counts them
        battery.moves, battery.level = moves, self.levels[moves]
        world = navigator.world
        routes: dict[Cell, list[Cell] | None] = {}
        for slot, target in enumerate((world.destination, world.station)):
            kind = state[loop.ROUTE_KIND + slot]
            if kind == loop.PLANNED:
                at, end = state[loop.ROUTE_AT + slot], state[loop.ROUTE_END + slot]
                routes[target] = [self.cells[c] for c in self.route_cells[at:end].tolist()]
            elif kind == loop.NO_WAY:
                routes[target] = None
        navigator._routes = routes  # (the navigator's own cache of the routes it follows)

    def _record(self, index: int) -> EpisodeRecord:
        """The episode just run, as the Python loop records it."""
        loop, state = self.loop, self.state
        steps = int(state[loop.STEP])
        levels = self.levels
        moves = self.move_log[: steps + 1].tolist()
        actions = self.actions[:steps].tolist()
        trajectory = [self.cells[c] for c in self.cell_log[: steps + 1].tolist()]
        return EpisodeRecord(
            episode=index,
            outcome=OUTCOMES[state[loop.OUTCOME]],
            steps=steps,
            final_bl=levels[moves[-1]],
            a1=actions.count(0),
            a2=actions.count(1),
            total_reward=float(self.real[loop.TOTAL_REWARD]),
            bumps=int(state[loop.BUMPS]),
            charges=int(state[loop.CHARGES]),
            trajectory=trajectory,
            battery=[levels[m] for m in moves],
            actions=actions,
        )

    def _run(self, uniforms: Uniforms) -> None:
        """Call the loop, answering what it asks, until the episode ends."""
        loop, state = self.loop, self.state
        while True:
            code = loop.run_steps(
                state,
                self.real,
                self.q,
                self.traces,
                self.touched,
                self.level_array,
                self.ratios,
                self.sets,
                self.row_of,
                self.counts,
                self.keys,
                self.weights,
                self.reward_of,
                self.obstacles,
                self.known,
                self.next_map,
                self.route_start,
                self.route_stop,
                self.route_cells,
                self.plans.moves,
                self.plans.adjacency,
                self.plans.distance,
                self.plans.repulsion,
                self.draws,
                self.actions,
                self.cell_log,
                self.move_log,
            )
            if code == loop.ENDED:
                return
            wanted = int(state[loop.WANTED])
            if code == loop.NEEDS_ROUTE:
                self._plan(wanted)
            elif code == loop.NEEDS_ROOM:
                self._make_room()
            elif code == loop.NEEDS_ROUTE_ROOM:
                self._route_room(len(self.cells))
            elif code == loop.NEEDS_LOG_ROOM:
                self._new_logs(min(2 * len(self.actions), int(state[loop.MAX_STEPS])))
            elif code == loop.NEEDS_MAP:
                self._learn_obstacle(wanted)
            elif code == loop.NEEDS_DRAWS:
                # Uniforms.take's refill: the rest of the block, then max(BLOCK, k) more.
                rest = self.draws[state[loop.NEXT_DRAW] :]
                fresh = uniforms.rng.random(max(Uniforms.BLOCK, wanted))
                self.draws = np.concatenate((rest, fresh))
                state[loop.NEXT_DRAW] = 0
            else:  # NO_RULE_FIRES: the rule base's own error
                self.policy.rules.firing(*self._inputs(wanted))  # type: ignore[union-attr]
                raise RuntimeError(f"the compiled loop found no rule firing at state {wanted}")

    # --- states ----------------------------------------------------------------------------

    def _inputs(self, index: int) -> tuple[float, float, float]:
        """(BL, DRD, DRC) of state ``index``."""
        cell, moves = divmod(index, len(self.levels))
        return (self.levels[moves], *self.navigator.ratios_at(self.cells[cell]))

    def _make_room(self) -> None:
        """Double the state rows if they are full, else make them wide enough for all 27
        rules (a state where more than :attr:`WIDTH` fire)."""
        rows, width = len(self.counts), self.keys.shape[1]
        if self.state[self.loop.ROWS_USED] == rows:
            self._grow(2 * rows, width)
        else:
            self._grow(rows, N_RULES)

    def _grow(self, rows: int, width: int) -> None:
        used = int(self.state[self.loop.ROWS_USED])
        self.counts = enlarged(self.counts, (rows,), used)
        self.keys = enlarged(self.keys, (rows, width), used)
        self.weights = enlarged(self.weights, (rows, width), used)
        self.reward_of = enlarged(self.reward_of, (rows,), used)

    # --- obstacle maps and routes ----------------------------------------------------------

    def _new_maps(self) -> None:
        """Empty route tables, room for :attr:`MAPS` maps."""
        loop, n_cells = self.loop, len(self.cells)
        self._maps: list[frozenset[Cell]] = []
        self._map_numbers: dict[frozenset[Cell], int] = {}
        self.next_map = np.full((self.MAPS, n_cells), loop.UNKNOWN, dtype=np.int32)
        self.route_start = np.full((self.MAPS, n_cells, 2), loop.UNKNOWN, dtype=np.int64)
        self.route_stop = np.zeros((self.MAPS, n_cells, 2), dtype=np.int64)
        self.route_cells = np.zeros(max(1024, 4 * n_cells), dtype=np.int64)
        self.state[loop.ROUTES_USED] = 0

    def _fresh_if_full(self) -> None:
        """Start the route tables afresh if they hold too much (:data:`MAP_LIMIT`,
        :data:`ROUTE_LIMIT`): at the start of an episode, where the loop holds no route. (An
        episode adds at most one map per obstacle.)"""
        used = self.state[self.loop.ROUTES_USED]
        if used > ROUTE_LIMIT or 2 * len(self._maps) * len(self.cells) > MAP_LIMIT:
            self._new_maps()

    def _map_number(self, known: frozenset[Cell]) -> int:
        """The number of the obstacle map ``known``, given one if it has none."""
        number = self._map_numbers.get(known)
        if number is None:
            number = len(self._maps)
            if number == len(self.next_map):
                self._grow_maps(2 * number)
            self._maps.append(known)
            self._map_numbers[known] = number
        return number

    def _grow_maps(self, maps: int) -> None:
        loop, used, cells = self.loop, len(self._maps), len(self.cells)
        self.next_map = enlarged(self.next_map, (maps, cells), used, loop.UNKNOWN)
        self.route_start = enlarged(self.route_start, (maps, cells, 2), used, loop.UNKNOWN)
        self.route_stop = enlarged(self.route_stop, (maps, cells, 2), used)

    def _learn_obstacle(self, cell: int) -> None:
        """Number the map the robot knows after it learns the obstacle at ``cell``."""
        state, loop = self.state, self.loop
        number = int(state[loop.MAP])
        self.next_map[number, cell] = self._map_number(self._maps[number] | {self.cells[cell]})

    def _plan(self, slot: int) -> None:
        """Plan the route to D (``slot`` 0) or the station (1) from where the robot is, on the
        map it knows, as :meth:`Navigator.route` does."""
        loop, state = self.loop, self.state
        world = self.navigator.world
        number, position = int(state[loop.MAP]), int(state[loop.POSITION])
        target = world.destination if slot == 0 else world.station
        route = self.navigator.planner.plan(self.cells[position], target, self._maps[number])
        if route is None:
            self.route_start[number, position, slot] = loop.NO_ROUTE
            return
        start = int(state[loop.ROUTES_USED])
        self._route_room(len(route))
        self.route_cells[start : start + len(route)] = [self._number(c) for c in route]
        state[loop.ROUTES_USED] = start + len(route)
        self.route_start[number, position, slot] = start
        self.route_stop[number, position, slot] = start + len(route)

    def _route_room(self, cells: int) -> None:
        """Room in the route store for ``cells`` more."""
        used = int(self.state[self.loop.ROUTES_USED])
        if used + cells > len(self.route_cells):
            size = max(2 * len(self.route_cells), used + cells)
            self.route_cells = enlarged(self.route_cells, (size,), used)
