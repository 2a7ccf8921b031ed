"""The fleet env's step on arrays of every robot, its rules compiled (:mod:`fleet.step_kernel`).

While it runs, the arrays are the robots' truth: positions, batteries, headings, standoff
counts, the obstacles each has found and the routes it holds. The stations stay SimPy's, and
the visits, waits and statuses the :class:`~fleet.env.Robot` objects'. A route is planned the
first time a robot needs it from where it stands on the map it knows (in the kernel, by the
compiled planner; by the :class:`~arp_agent.planner.Planner` for the few it leaves to Python)
and kept in a hash table, keyed by the number of the obstacle map it was planned on (the
kernel numbers the maps robots find, and Python makes a map's set only when it needs it). A
robot's navigator is brought up to date when someone asks for the env's robots
(:meth:`FleetCore.sync`), and read back before the next step, so a caller may look at it or
change it between steps as with the Python step, through what ``env.robots`` hands out after
the step (what was handed out before it is not brought up to date).

The step is the Python step's, rule for rule, in the same order, with the same draws from the
env's generator: the same observations, rewards, infos and trajectories, bit for bit
(``tests/test_fleet_core.py`` runs both).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from arp_agent.battery import LinearBattery
from arp_agent.compiled_routes import enlarged
from arp_agent.navigation import RouteLengths
from arp_agent.world import World
from fleet import step_kernel as kernel
from fleet.env import (
    ACTION_MASK,
    OBSERVATION_SIZE,
    _checked_actions,
    station_load,
    station_view,
)

if TYPE_CHECKING:
    from fleet.env import FleetEnv, Robot

STEP_NAMES = ("move", "standby", "stuck", "blocked")
"""The navigator's step kinds by the kernel's number."""
MAX_SIZE = 300
"""Grids up to this side: ``math.dist`` of two cells is checked there to be the correctly
rounded square root the kernel computes (``tests/test_fleet_core.py``)."""
POOL_LIMIT = 1 << 22
"""Route cells the cache keeps before it starts afresh (the robots keep their own copies)."""
MAP_LIMIT = 1 << 20
"""Map numbers after which the robots' maps are numbered afresh, at the start of a step
(the kernel numbers every map a bump or a detour makes, and never reuses a number)."""
TABLE_SLOTS, POOL_CELLS, ROUTE_WIDTH, MAP_ROWS = 1 << 12, 1 << 12, 64, 1 << 10
"""What the hash table, the route pool, each robot's route rows and the maps' lineage start
with (they grow)."""

_MISSING = object()


def covers(env: FleetEnv) -> bool:
    """Whether the compiled step covers ``env``: two robots or more (one steps quicker in
    Python: the arrays cost a step more than they save it), linear batteries, a grid of at
    most :data:`MAX_SIZE` a side, known obstacles on it (the arrays hold no other cell; the
    Python planner's fields count one off it). Episodic or lifelong, with route lengths in
    the infos or not."""
    if len(env.possible_agents) < 2 or env.size > MAX_SIZE:
        return False
    navigators = [r.navigator for r in env._robots.values()]
    return all(type(nav.battery) is LinearBattery for nav in navigators) and all(
        all(map(nav.world.inside, nav.known)) for nav in navigators
    )


class FleetCore:
    """Every robot's rows (:mod:`fleet.step_kernel`'s columns), the maps they know, the routes
    they hold and the cache of planned routes, and the step on them."""

    def __init__(self, env: FleetEnv) -> None:
        self.env = env
        self.size = size = env.size
        self.n_cells = cells = size * size
        self.names = list(env.possible_agents)
        self.index = {name: i for i, name in enumerate(self.names)}
        n = len(self.names)
        robots = [env._robots[name] for name in self.names]
        paths = robots[0].navigator.planner.paths  # (every planner of the env numbers one grid)
        self.cells = paths.cells
        """The cells by number (the planners' numbering)."""
        self._number, self._inside = paths.number, paths.inside
        self.drains = [env._robots[name].navigator.drain_per_step for name in self.names]
        """Each robot's drain a move (fixed by its config)."""
        self.ints = np.zeros((n, kernel.COLUMNS), np.int64)
        self.floats = np.zeros((n, kernel.FLOAT_COLUMNS), np.float64)
        self.routes = np.zeros((2 * n, ROUTE_WIDTH), np.int64)
        self.known = np.zeros((n, cells), np.bool_)
        self.flags = np.zeros(cells, np.int8)
        """Each cell's :data:`~fleet.step_kernel.OBSTACLE` and ``SHARED`` bits."""
        self.flags[[paths.number(c) for c in env.obstacles]] |= kernel.OBSTACLE
        self.flags[[paths.number(c) for c in env.shared_cells]] |= kernel.SHARED
        self.planners = list(
            {id(r.navigator.planner): r.navigator.planner for r in robots}.values()
        )
        self._planner_of = {id(p): k for k, p in enumerate(self.planners)}
        rule_bases = list({id(r.rewards): r.rewards for r in robots}.values())
        self._rules_of = {id(r): k for k, r in enumerate(rule_bases)}
        self.sets = np.array(
            [[r.rules.battery_sets, r.rules.distance_sets] for r in rule_bases], np.float64
        )
        self.maps: dict[int, frozenset] = {}
        """The known obstacle sets by number, those Python has made (the kernel numbers maps
        too: :meth:`map_of` makes their sets when they are needed)."""
        self._map_of: dict[frozenset, int] = {}
        self.lineage = np.full((MAP_ROWS, 2), -1, np.int64)
        """The map each map the kernel numbered grew from, and the obstacle it added."""
        self._map_limit = min(MAP_LIMIT, (1 << 61) // (len(self.planners) * cells * cells))
        """:data:`MAP_LIMIT`, or less where the route keys would overflow int64 first."""
        self.keys = np.full(TABLE_SLOTS, kernel.EMPTY, np.int64)
        self.values = np.zeros(TABLE_SLOTS, np.int64)
        """A hash table (:func:`~fleet.step_kernel.lookup`): planned routes by
        :func:`~fleet.step_kernel.route_key`, maps grown by one cell by ``map_key``."""
        self.meta = np.zeros(kernel.META_SLOTS, np.int64)
        """The pool's cells used, the table's keys, and how the kernel may plan."""
        self._planner_arrays()
        self.pool = np.zeros(POOL_CELLS, np.int64)
        self.stale = False
        """Whether the navigators are behind the arrays (a step ran since :meth:`sync`)."""
        self.asked = False
        """Whether someone was handed the robots since :meth:`pull` (and may have changed
        them): the next step reads them back first."""
        self.on_grid = True
        """Whether every robot's known obstacles are cells of the grid, as :meth:`pull` read
        them (else the env hands its steps to Python)."""
        self._step = np.zeros((n, kernel.STEP_COLUMNS), np.int64)
        self._ids = np.arange(n, dtype=np.int64)
        """The live robots' rows, in the env's order."""
        self._ids_set: np.ndarray | None = None
        """The rows the step table's ``LIVE`` column holds."""
        self._view = np.zeros((len(env.station_cells), 2), np.float64)
        """Each station's (queue, free chargers) part of the observation, after a step."""
        distance = np.full((len(env.station_cells), cells), np.inf)
        for k, by_cell in enumerate(env._distances):
            distance[k, [paths.number(c) for c in by_cell]] = list(by_cell.values())
        self.stations = (
            np.array([paths.number(c) for c in env.station_cells], np.int64),
            distance,
            np.zeros(len(env.station_cells), np.int64),
        )
        """The kernel's station choice (:data:`~fleet.step_kernel.Stations`): their cells,
        their distances by route, and their loads as a step begins (``least_queued``; zeros
        choose the nearest)."""
        self.pull()

    # --- between the arrays and the robots -----------------------------------------------

    def map_number(self, known: frozenset) -> int:
        """The number of a known obstacle set."""
        number = self._map_of.get(known)
        if number is None:
            number = self._map_of[known] = self.meta.item(kernel.MAPS)
            self.maps[number] = known
            self.meta[kernel.MAPS] = number + 1
            self._lineage_room()
        return number

    def _renumber(self) -> None:
        """Number the robots' maps afresh (the table's routes and the maps' lineage go: they
        are keyed by the old numbers; the robots hold their own routes)."""
        known = [self.map_of(number) for number in self.ints[:, kernel.MAP].tolist()]
        self.maps, self._map_of = {}, {}
        self.lineage[:] = -1
        self.keys[:] = kernel.EMPTY
        self.meta[kernel.MAPS] = self.meta[kernel.TAKEN] = self.meta[kernel.POOLED] = 0
        for i, sets in enumerate(known):
            self.ints[i, kernel.MAP] = self.map_number(sets)

    def map_of(self, number: int) -> frozenset:
        """The obstacle set of map ``number``: made, where the kernel numbered it, from the
        sets of the maps it grew from (kept, as it is)."""
        maps, lineage = self.maps, self.lineage
        grown = []
        while number not in maps:
            grown.append(number)
            number = lineage.item(number, 0)
        known = maps[number]
        for number in reversed(grown):
            known = maps[number] = known | {self.cells[lineage.item(number, 1)]}
            self._map_of.setdefault(known, number)  # (a set's first number is its number)
        return known

    def _table(self) -> kernel.Table:
        """The kernel's hash table, route pool, ``meta`` and maps' lineage, as they are now
        (each may have been replaced by a larger one)."""
        return self.keys, self.values, self.pool, self.meta, self.lineage

    def _planner_arrays(self) -> None:
        """The compiled planner's arrays, where every robot plans with one planner that plans
        through it: the kernel then plans the routes its table has not got."""
        planner = self.planners[0]
        compiled = planner.compiled if len(self.planners) == 1 else None
        grid = np.full((2, self.n_cells, 4), -1, np.int64)
        self.plans: kernel.Plans = (grid, np.zeros((1, 1)), np.zeros((3, 1)), 0.0)
        """The arrays the kernel plans with (dummies where it does not plan)."""
        self.meta[kernel.SIZE] = self.size  # (the kernel's coordinates too)
        if compiled is None:
            return
        arrays = compiled.arrays
        grid[0], grid[1] = arrays.moves, arrays.adjacency
        self.plans = (grid, arrays.distance, arrays.repulsion, arrays.minus_xi)
        self.meta[kernel.CAN_PLAN] = 1
        self.meta[kernel.METHOD] = arrays.method
        self.meta[kernel.FIELD_WORK] = arrays.field_work

    def pull(self) -> None:
        """Read every robot's rows from it and its navigator."""
        robots, index = self.env._robots, self.index
        self._ids = np.array([index[a] for a in self.env.agents], np.int64)
        self.on_grid = True
        for i, name in enumerate(self.names):
            robot = robots[name]
            nav = robot.navigator
            world, battery = nav.world, nav.battery
            row, real = self.ints[i], self.floats[i]
            row[: kernel.HELD] = (
                self._number(nav.position),
                self._number(world.destination),
                self._number(world.station),
                self._number(world.start),
                robot.station,
                robot.heading,
                robot.blocked,
                robot.session is not None,
                self.map_number(nav.known),
                battery.moves,
                self._planner_of[id(nav.planner)],
                self._rules_of[id(robot.rewards)],
            )
            reward = nav.config.reward
            self.drains[i] = nav.drain_per_step
            real[:] = (
                battery.level,
                battery.charged,
                battery.drain_per_step,
                battery.capacity,
                nav.initial_to_destination,
                nav.initial_to_station,
                reward.depleted,
                reward.reached,
            )
            for slot, target in enumerate((world.destination, world.station)):
                self._hold(i, slot, nav._routes.get(target, _MISSING))
            held = [c for c in nav.known if self._inside(c)]
            self.on_grid &= len(held) == len(nav.known)
            self.known[i] = False
            self.known[i, [self._number(c) for c in held]] = True
        self.asked = False

    def _hold(self, i: int, slot: int, route: Any) -> None:
        """Robot ``i`` holds ``route`` (a list of cells, None, or :data:`_MISSING`)."""
        row = self.ints[i]
        if route is _MISSING:
            row[kernel.HELD + slot] = kernel.NOT_HELD
        elif route is None:
            row[kernel.HELD + slot] = kernel.NO_ROUTE
        else:
            self._room(len(route))
            self.routes[2 * i + slot, : len(route)] = [self._number(c) for c in route]
            row[kernel.HELD + slot], row[kernel.AT + slot] = kernel.ROUTE, 0
            row[kernel.END + slot] = len(route)

    def _room(self, length: int) -> None:
        """Room for a route of ``length`` cells in every robot's rows of the route table."""
        rows, width = self.routes.shape
        if length > width:
            self.routes = enlarged(self.routes, (rows, 2 * length), rows)

    def _pool_room(self, cells: int) -> None:
        """Room for ``cells`` in the route pool (it doubles until they fit)."""
        size = self.pool.size
        while size < cells:
            size *= 2
        if size > self.pool.size:
            self.pool = enlarged(self.pool, (size,), int(self.meta[kernel.POOLED]))

    def sync(self) -> None:
        """Bring every navigator (and robot's heading, standoff count and station) up to
        date with the arrays; they are read back before the next step."""
        self.asked = True
        if not self.stale:
            return
        robots, cells = self.env._robots, self.cells
        for i, name in enumerate(self.names):
            robot = robots[name]
            nav = robot.navigator
            row, real = self.ints[i].tolist(), self.floats[i].tolist()
            robot.station, robot.heading = row[kernel.STATION_K], bool(row[kernel.HEADING])
            robot.blocked = row[kernel.BLOCKED]
            world = nav.world
            start, station = cells[row[kernel.START]], cells[row[kernel.STATION]]
            destination = cells[row[kernel.DEST]]  # (a station chosen, a lifelong task begun)
            if (start, destination, station) != (world.start, world.destination, world.station):
                nav._set_world(World(world.size, world.obstacles, start, destination, station))
            nav.position = cells[row[kernel.POS]]
            battery = nav.battery
            battery.moves, battery.charged, battery.level = (
                row[kernel.MOVES],
                real[kernel.CHARGED],
                real[kernel.LEVEL],
            )
            nav.known = self.map_of(row[kernel.MAP])
            routes = {}
            targets = (nav.world.destination, station)
            for slot, target in enumerate(targets[: 1 if station == targets[0] else 2]):
                held = row[kernel.HELD + slot]
                if held == kernel.NO_ROUTE:
                    routes[target] = None
                elif held == kernel.ROUTE:
                    at, end = row[kernel.AT + slot], row[kernel.END + slot]
                    routes[target] = [cells[c] for c in self.routes[2 * i + slot, at:end].tolist()]
            nav._routes = routes
        self.stale = False

    # --- the step --------------------------------------------------------------------------

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """``FleetEnv.step`` on the arrays."""
        env = self.env
        if self.asked:
            self.pull()  # (a caller may have changed a robot since the arrays were read)
            if not self.on_grid:  # (the navigators are the truth: they were synced)
                env._core, env.compiled = None, False
                return env._python_step(actions)
        if self.meta.item(kernel.MAPS) > self._map_limit:
            self._renumber()
        self.stale = True
        robots = env._robots
        agents = env.agents
        live = [robots[a] for a in agents]
        chosen = _checked_actions(live, actions)
        m = len(live)
        ids = self._ids
        if ids.size != m:  # robots left: the live ones keep their order
            index = self.index
            ids = self._ids = np.array([index[a] for a in agents], np.int64)
        step = self._step[:m]
        if ids is not self._ids_set:
            step[:, kernel.LIVE] = self._ids_set = ids
        step[:, kernel.ACTION] = chosen
        order = list(range(m))
        if m > 1:
            env._rng.shuffle(order)  # the same draws as the Python step's shuffle of the names
        step[:, kernel.ORDER] = order
        if env.least_queued:  # (the loads the Python step's choices read: as the step began)
            loads = self.stations[2]
            for k, station in enumerate(env.stations):
                loads[k] = station_load(station)
        self._act(step)
        columns = step.T.tolist()
        chose = columns[kernel.CHOSE]
        if any(chose):  # FleetEnv._choose_station's robots (before their arrivals)
            for j in range(m):
                if chose[j]:
                    robot = live[j]
                    robot.station, robot.heading = self.ints.item(ids[j], kernel.STATION_K), True
        leaves, granted = columns[kernel.LEAVES], columns[kernel.GRANTED]
        if any(leaves):
            for j in range(m):
                if leaves[j] and granted[j]:  # before any arrival: a charger it frees serves
                    env._leave_station(live[j])  # them too
                    self.ints[ids[j], kernel.SESSION] = 0
        endings = columns[kernel.ENDING]
        arriving = [j for j, ending in enumerate(endings) if ending & kernel.ARRIVES]
        if arriving:
            real = self.floats
            env._arrive(
                [
                    (
                        live[j],
                        float(real[ids[j], kernel.LEVEL]),
                        float(real[ids[j], kernel.CAPACITY]),
                    )
                    for j in arriving
                ]
            )
            for j in arriving:
                self.ints[ids[j], kernel.SESSION] = 1
        env.sim.tick()
        env.cycles += 1
        truncate = env.cycles >= env.max_cycles
        busy = columns[kernel.BUSY]
        settling = [  # the Python step's condition: a visit, a status to settle, an ending
            j
            for j, robot in enumerate(live)
            if busy[j] or robot.session is not None or robot.status != "moving"
        ]
        if arriving:
            settling = sorted({*arriving, *settling})  # (in the env's order)
        robot_rows, levels = columns[kernel.LIVE], self.floats[:, kernel.LEVEL].tolist()
        for j in settling:  # a visit, or an ending: the rest have nothing to settle
            robot, ending, i = live[j], endings[j], robot_rows[j]
            reached, depleted = ending & kernel.REACHED != 0, ending & kernel.DEPLETED != 0
            charge = env._settle(robot, reached, depleted, levels[i])
            if charge is not None:
                self._charge_to(i, charge)
            if robot.session is None:
                self.ints[i, kernel.SESSION] = 0
        view, n = self._view, len(self.names)
        # FleetEnv._snapshot_stations, into an array (env._station_view is the Python step's,
        # which makes it afresh before reading it).
        for k, station in enumerate(env.stations):
            view[k] = station_view(station, n)
        seen = np.empty((m, 4), np.float64)
        rows = np.empty((m, OBSERVATION_SIZE), np.float32)
        kernel.outputs(self.ints, self.floats, self.sets, view, self.size, step, seen, rows)
        inputs = seen.tolist()
        if env.lifelong:
            reached = [j for j in settling if endings[j] & kernel.REACHED]
            if reached:
                self._next_tasks(live, reached, step, inputs, rows)
        lengths = self._route_lengths(step) if env.route_info else None
        return self._dicts(live, columns, inputs, rows, truncate, lengths)

    def _next_tasks(
        self,
        live: list[Robot],
        reached: list[int],
        step: np.ndarray,
        inputs: list[list[float]],
        rows: np.ndarray,
    ) -> None:
        """Lifelong mode: the robots of the step's rows ``reached`` (at D, in the env's order)
        go on to their next tasks from where they stand (``FleetEnv._next_task``), after
        their rewards; their inputs and observations measure towards the new D."""
        env, cells = self.env, self.cells
        for j in reached:
            robot, i = live[j], step.item(j, kernel.LIVE)
            row = self.ints[i]
            here, station = cells[row[kernel.POS]], cells[row[kernel.STATION]]
            destination = env._next_destination(robot, here)
            world = robot.navigator.world  # (its grid: the task checked as Navigator.assign's)
            World(world.size, world.obstacles, here, destination, station)
            row[kernel.START], row[kernel.DEST] = row[kernel.POS], self._number(destination)
            row[kernel.HELD] = row[kernel.HELD + 1] = kernel.NOT_HELD  # (routes of the old D)
            self.floats[i, kernel.IDD] = math.dist(here, destination)
            self.floats[i, kernel.IDC] = math.dist(here, station)
            robot.status = "charged" if robot.session is not None else "moving"
        seen = np.empty((len(reached), 4), np.float64)
        anew = np.empty((len(reached), OBSERVATION_SIZE), np.float32)
        again = step[reached]
        kernel.outputs(self.ints, self.floats, self.sets, self._view, self.size, again, seen, anew)
        rows[reached] = anew
        for j, (_, drd, drc, _) in zip(reached, seen.tolist(), strict=True):
            inputs[j][1:3] = drd, drc  # (the reward stays the one for reaching the old D)

    def _act(self, step: np.ndarray) -> None:
        """Every live robot's intent and move (:func:`~fleet.step_kernel.act`), Python
        answering what the kernel asks."""
        planners = len(self.planners)
        stations = self.stations
        first = True
        while True:
            needs = kernel.act(
                self.ints,
                self.floats,
                self.routes,
                self.flags,
                self.known,
                self._table(),
                self.plans,
                planners,
                stations,
                step,
                first,
            )
            self._make_room()
            first = False
            if needs == 0:
                return
            column = kernel.NEED if needs > 0 else kernel.DETOUR
            for j in np.flatnonzero(step[:, column] > 0).tolist():
                i = int(step[j, kernel.LIVE])
                row = self.ints[i]
                if needs < 0:
                    self._detour(j, i, step)
                    continue
                need = int(step[j, kernel.NEED])
                if need == kernel.DISCOVER:  # a map the kernel had no room to number
                    cell = int(step[j, kernel.CELL])
                    self._grown(int(row[kernel.MAP]), cell)
                else:  # a route the table has not got
                    self._plan(i, _target(row, int(step[j, kernel.SLOT])), int(row[kernel.MAP]))
                step[j, kernel.NEED] = kernel.PENDING
            if needs < 0:
                return

    def _grown(self, known: int, cell: int) -> int:
        """The number of map ``known`` with ``cell`` added, kept in the table."""
        grown = self.map_number(self.map_of(known) | {self.cells[cell]})
        self._store(int(kernel.map_key(known, cell, self.n_cells)), grown)
        return grown

    def _plan(
        self, i: int, target: int, known: int, start: int | None = None
    ) -> list[tuple[int, int]] | None:
        """Robot ``i``'s route from where it stands (or ``start``) to ``target`` on map
        ``known`` (its planner's), kept in the table."""
        cells, row = self.n_cells, self.ints[i]
        start = int(row[kernel.POS]) if start is None else start
        planner = self.planners[row[kernel.PLANNER]]
        route = planner.plan(self.cells[start], self.cells[target], self.map_of(known))
        mine = row[kernel.MAP]
        row[kernel.MAP] = known  # (for the key)
        key = int(kernel.plan_key(row, start, target, len(self.planners), cells))
        row[kernel.MAP] = mine
        found = -1 if route is None else self._pooled_at(route) * (cells + 1) + len(route)
        self._store(key, found)
        return route

    def _store(self, key: int, value: int) -> None:
        """Set ``key`` in the hash table."""
        self.meta[kernel.TAKEN] += kernel.store(self.keys, self.values, key, value)
        self._make_room()

    def _make_room(self) -> None:
        """Double the hash table once a quarter full, and the pool and the maps' lineage once
        half full (the kernel plans and numbers no more once they are full or half full)."""
        meta = self.meta
        self._lineage_room()
        if 4 * meta.item(kernel.TAKEN) > self.keys.size:  # (item: a Python int, quicker)
            self.keys, self.values = kernel.regrown(self.keys, self.values, 2 * self.keys.size)
        pooled = meta.item(kernel.POOLED)
        if 2 * pooled > self.pool.size:
            if pooled > POOL_LIMIT:  # start afresh (the robots hold their own copies)
                self.keys[:] = kernel.EMPTY
                meta[kernel.TAKEN] = meta[kernel.POOLED] = 0
            else:
                self._pool_room(2 * self.pool.size)

    def _lineage_room(self) -> None:
        """Double the maps' lineage once half full."""
        rows = self.lineage.shape[0]
        if 2 * self.meta.item(kernel.MAPS) > rows:
            self.lineage = enlarged(self.lineage, (2 * rows, 2), rows, -1)

    def _pooled_at(self, route: list[tuple[int, int]]) -> int:
        """Where ``route`` starts in the pool, added there."""
        at = int(self.meta[kernel.POOLED])
        end = at + len(route)
        self._pool_room(end)
        self.pool[at:end] = [self._number(c) for c in route]
        self.meta[kernel.POOLED] = end
        self._room(len(route))  # (the kernel copies it into a robot's row)
        return at

    def _detour(self, j: int, i: int, step: np.ndarray) -> None:
        """``Navigator.detour`` of a refused robot around the cell it wants, where the
        kernel had no room to number its map or left its route to Python."""
        row = self.ints[i]
        slot, avoid = int(step[j, kernel.SLOT]), int(step[j, kernel.CELL])
        target = _target(row, slot)
        around = kernel.lookup(
            self.keys, self.values, kernel.map_key(row[kernel.MAP], avoid, self.n_cells)
        )
        if around == kernel.MISSING:
            around = self._grown(int(row[kernel.MAP]), avoid)
        route = self._plan(i, target, int(around))
        if route:
            self._hold(i, slot, route)

    def _route_lengths(self, step: np.ndarray) -> list[RouteLengths]:
        """``Navigator.route_lengths`` of every live robot, in the env's order
        (:func:`~fleet.step_kernel.route_lengths`, Python planning what it leaves)."""
        lengths = np.empty((step.shape[0], 3), np.int64)
        needs = kernel.route_lengths(
            self.ints,
            self.routes,
            self.known,
            self._table(),
            self.plans,
            len(self.planners),
            step,
            lengths,
        )
        self._make_room()
        if needs:
            for j, k in np.argwhere(lengths == kernel.MISSING).tolist():
                i = step.item(j, kernel.LIVE)
                row = self.ints[i]
                dest, known = int(row[kernel.DEST]), int(row[kernel.MAP])
                if k == 2:  # from D on to the station: planned, not held
                    route = self._plan(i, int(row[kernel.STATION]), known, start=dest)
                else:
                    target = _target(row, k)
                    route = self._plan(i, target, known)
                    self._hold(i, 0 if target == dest else k, route)
                lengths[j, k] = -1 if route is None else len(route)
        return [
            RouteLengths(*(None if moves < 0 else moves for moves in row))
            for row in lengths.tolist()
        ]

    def _charge_to(self, i: int, level: float) -> None:
        """``LinearBattery.charge_to`` on the arrays."""
        capacity = self.floats[i, kernel.CAPACITY]
        if not 0.0 <= level <= capacity:
            raise ValueError(f'"level" must be in [0, {capacity}], got {level}.')
        self.ints[i, kernel.MOVES] = 0
        self.floats[i, kernel.CHARGED] = self.floats[i, kernel.LEVEL] = level

    def _dicts(
        self,
        live: list[Robot],
        columns: list[list[int]],
        seen: list[list[float]],
        rows: np.ndarray,
        truncate: bool,
        lengths: list[RouteLengths] | None,
    ) -> tuple[dict, dict, dict, dict, dict]:
        """The step's five dicts, as the Python step builds them (``lengths``: each robot's
        route lengths, for the infos of an env with ``route_info``)."""
        env, cells = self.env, self.cells
        rewards, terminations, truncations, infos = {}, {}, {}, {}
        still = []
        results, bumps = columns[kernel.RESULT], columns[kernel.BUMPS]
        endings = columns[kernel.ENDING]
        positions, at_station = columns[kernel.WHERE], columns[kernel.AT_STATION]
        robot_rows, drains = columns[kernel.LIVE], self.drains
        ends = kernel.DEPLETED if env.lifelong else kernel.REACHED | kernel.DEPLETED
        for j, robot in enumerate(live):
            name = robot.name
            bl, drd, drc, reward = seen[j]
            ended = endings[j] & ends != 0
            rewards[name] = reward
            terminations[name] = ended
            truncations[name] = truncate and not ended
            # FleetEnv._info's dict, written out here too: a call a robot-step costs about 1 %
            # of this step (tests/test_fleet_core.py keeps the two equal, key for key).
            infos[name] = {
                "position": cells[positions[j]],
                "status": robot.status,
                "battery": bl,
                "drain_per_step": drains[robot_rows[j]],
                "inputs": (bl, drd, drc),
                "wait": robot.wait,
                "arrivals": robot.arrivals,
                "tasks_done": robot.done_tasks,
                "station": robot.station,
                "at_station": at_station[j] == 1,
                "action_mask": ACTION_MASK,
                "step": STEP_NAMES[results[j]],
                "bumps": bumps[j],
            }
            if lengths is not None:
                infos[name]["routes"] = lengths[j]
            if not (ended or truncate):
                still.append(name)
        observations = dict(zip(env.agents, rows, strict=False))
        env.agents = still
        if env.render_mode == "human":
            env.render()
        return observations, rewards, terminations, truncations, infos


def _target(row: np.ndarray, slot: int) -> int:
    """The cell a robot's route in ``slot`` goes to (its row's D, or its station)."""
    return int(row[kernel.STATION if slot else kernel.DEST])
