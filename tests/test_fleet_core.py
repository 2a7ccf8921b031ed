"""The compiled step (fleet/fleet_core.py, fleet/step_kernel.py) against the Python step: the
same observations, rewards, flags, infos and robots, bit for bit, step by step."""

from __future__ import annotations

import copy
import math
import pickle
from dataclasses import astuple
from typing import Any

import numpy as np
import pytest
from arp_agent.compiled_episodes import start_compiled_loop
from conftest import DISCIPLINES, fleet_scenario
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_env_determinism import assert_same

from benchmarks.fleet_step import Case, make_scenario
from fleet import env as env_module
from fleet import fleet_core
from fleet import step_kernel as kernel
from fleet.env import FleetEnv


@pytest.fixture(autouse=True, scope="module")
def _numba() -> None:
    start_compiled_loop()  # the compiled step runs once numba is loaded


def robots_now(env: FleetEnv) -> list[Any]:
    """What a caller reads off the env's robots (after a compiled step, made up to date)."""
    out = []
    for name, robot in env.robots.items():
        nav, battery = robot.navigator, robot.navigator.battery
        out.append(
            (
                name,
                robot.status,
                robot.station,
                robot.heading,
                robot.blocked,
                robot.arrivals,
                robot.done_tasks,
                robot.wait,
                nav.position,
                nav.world,
                nav.known,
                sorted(nav._routes.items()),  # (the order they were planned in aside)
                (battery.level, battery.charged, battery.moves),
            )
        )
    return out


def random_actions(env: FleetEnv, rng: np.random.Generator) -> dict[str, int]:
    return dict(zip(env.agents, rng.integers(0, 2, len(env.agents)).tolist(), strict=True))


def twins(scenario: dict[str, Any], **kwargs: Any) -> tuple[FleetEnv, FleetEnv]:
    """The scenario's env stepped in Python, and stepped compiled."""
    return FleetEnv(scenario, compiled=False, **kwargs), FleetEnv(scenario, **kwargs)


def run_both(
    python: FleetEnv,
    compiled: FleetEnv,
    steps: int,
    seed: int,
    look_every: int = 0,
    expect_core: bool = True,
) -> list[dict[str, dict[str, Any]]]:
    """Step both envs with the same random actions, resetting when all are done; every
    output the same, and the robots the same every ``look_every`` steps and at the end.
    Returns the infos of every step."""
    rng = np.random.default_rng(seed)
    assert_same(python.reset(seed=seed), compiled.reset(seed=seed), "reset")
    infos = []
    for t in range(steps):
        if not python.agents:
            assert_same(python.reset(), compiled.reset(), f"reset at {t}")
        actions = random_actions(python, rng)
        out = compiled.step(actions)
        assert_same(python.step(actions), out, f"step {t}")
        infos.append(out[4])
        assert python.agents == compiled.agents
        if look_every and t % look_every == 0:
            assert_same(robots_now(python), robots_now(compiled), f"robots at {t}")
    assert (compiled._core is not None) == expect_core
    assert python._core is None
    assert_same(robots_now(python), robots_now(compiled), "robots at the end")
    assert_same(python.state(), compiled.state(), "state")
    assert python.rng.bit_generator.state == compiled.rng.bit_generator.state
    return infos


@pytest.mark.parametrize("discipline", DISCIPLINES)
@pytest.mark.parametrize("n", [2, 6, 16])
def test_the_compiled_step_is_the_python_step(n: int, discipline: str) -> None:
    scenario = fleet_scenario(n, chargers=2, discipline=discipline, seed=n, max_steps=80)
    scenario["agent"]["reward"] = {"depleted": -10.0, "reached": 5.0}
    run_both(*twins(scenario), steps=600, seed=n, look_every=37)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(2, 12),
    size=st.integers(5, 14),
    stations=st.integers(1, 3),
    chargers=st.integers(1, 3),
    discipline=st.sampled_from(DISCIPLINES),
    charge_model=st.sampled_from(["instant", "linear", "cccv"]),
    least_queued=st.booleans(),
    full_sensing=st.booleans(),
    lifelong=st.booleans(),
    route_info=st.booleans(),
)
def test_random_fleets_step_the_same(
    seed: int,
    n: int,
    size: int,
    stations: int,
    chargers: int,
    discipline: str,
    charge_model: str,
    least_queued: bool,
    full_sensing: bool,
    lifelong: bool,
    route_info: bool,
) -> None:
    try:
        make = lifelong_scenario if lifelong else fleet_scenario
        scenario = make(
            n,
            chargers=chargers,
            discipline=discipline,
            charge_model=charge_model,
            size=size,
            seed=seed,
            n_stations=stations,
            drain=float(1 + seed % 9),
        )
    except ValueError:  # too few free cells for this many robots
        return
    if least_queued:
        scenario["station_choice"] = "least_queued"
    if full_sensing:
        scenario["agent"]["sensing"] = "full"
    scenario["agent"]["reward"] = {"depleted": -5.0 - seed % 3, "reached": 2.0 + seed % 5}
    run_both(*twins(scenario, route_info=route_info), steps=150, seed=seed, look_every=29)


@pytest.mark.parametrize("route_info", [False, True])
def test_robots_with_their_own_planners_plan_in_python_the_same(route_info: bool) -> None:
    """Robots whose APF settings differ share no planner: the kernel leaves their plans to
    Python (its table still keeps them), those for the infos' route lengths too."""
    scenario = fleet_scenario(6, chargers=1, seed=3, size=9)
    scenario["robots"][0]["agent"] = {"apf": {"rho0": 3.0}}
    scenario["robots"][1]["agent"] = {"planner": "shortest"}
    python, compiled = twins(scenario, route_info=route_info)
    run_both(python, compiled, steps=300, seed=3)
    assert compiled._core.meta[kernel.CAN_PLAN] == 0


def test_a_large_grid_with_many_robots_steps_the_same() -> None:
    """64x64: routes longer than the route table's first width, fields the kernel leaves to
    Python (dear ones), and four stations."""
    rng = np.random.default_rng(5)
    case = Case(64, 48, obstacles=round(0.2 * 64 * 64), stations=4, chargers=2)
    python, compiled = twins(make_scenario(case, rng))
    run_both(python, compiled, steps=120, seed=5)


def test_tables_that_start_small_grow(monkeypatch: pytest.MonkeyPatch) -> None:
    small = (("TABLE_SLOTS", 8), ("POOL_CELLS", 4), ("ROUTE_WIDTH", 1), ("MAP_ROWS", 1))
    for name, size in small:
        monkeypatch.setattr(fleet_core, name, size)
    python, compiled = twins(fleet_scenario(8, chargers=1, seed=12, size=12))
    run_both(python, compiled, steps=300, seed=12)
    core = compiled._core
    assert core.keys.size > 8 and core.pool.size > 4 and core.routes.shape[1] > 1
    assert core.lineage.shape[0] > 1


def test_where_the_kernel_has_no_room_to_number_a_map_python_does(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(fleet_core, "MAP_ROWS", 4)
    monkeypatch.setattr(fleet_core.FleetCore, "_lineage_room", lambda self: None)  # (4 rows)
    answered = {"_grown": 0, "_detour": 0}
    for name in answered:
        method = getattr(fleet_core.FleetCore, name)

        def counted(self, *args, _method=method, _name=name):
            answered[_name] += 1
            return _method(self, *args)

        monkeypatch.setattr(fleet_core.FleetCore, name, counted)
    python, compiled = twins(fleet_scenario(8, chargers=1, seed=12, size=12))
    run_both(python, compiled, steps=300, seed=12)
    assert answered["_grown"] > 0 and answered["_detour"] > 0


def test_past_the_limit_the_maps_are_numbered_afresh(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(fleet_core, "MAP_LIMIT", 12)
    renumbered = []
    renumber = fleet_core.FleetCore._renumber
    monkeypatch.setattr(
        fleet_core.FleetCore, "_renumber", lambda self: renumbered.append(renumber(self))
    )
    python, compiled = twins(fleet_scenario(8, chargers=1, seed=5, size=12))
    run_both(python, compiled, steps=300, seed=5)
    core = compiled._core
    assert len(renumbered) > 2 and core.meta.item(kernel.MAPS) <= 12 + 8 * 12


def test_the_kernel_numbers_the_maps_robots_find_and_python_makes_their_sets_on_demand() -> None:
    python, compiled = twins(fleet_scenario(8, chargers=1, seed=3, size=12))
    run_both(python, compiled, steps=200, seed=3)
    core = compiled._core
    numbered = core.meta.item(kernel.MAPS)
    made_here = [k for k in range(numbered) if core.lineage[k, 0] >= 0]
    assert made_here  # robots bumped into obstacles or went round each other
    for k in made_here[:50]:
        parent, cell = core.lineage[k].tolist()
        assert core.map_of(k) == core.map_of(parent) | {core.cells[cell]}


def test_a_full_route_pool_starts_afresh(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(fleet_core, "POOL_LIMIT", 64)
    python, compiled = twins(fleet_scenario(8, chargers=1, seed=11))
    run_both(python, compiled, steps=300, seed=11)


def test_a_caller_may_read_and_change_the_robots_between_steps() -> None:
    python, compiled = twins(fleet_scenario(5, chargers=1, seed=2, max_steps=200))
    rng = np.random.default_rng(2)
    python.reset(seed=2), compiled.reset(seed=2)
    for t in range(120):
        if not python.agents:
            break
        if t % 10 == 5:  # both robots drained by hand, through the navigators
            for env in (python, compiled):
                robot = env.robots[env.agents[0]]
                if robot.session is None:
                    robot.navigator.battery.charge_to(robot.navigator.battery.level / 2)
        actions = random_actions(python, rng)
        assert_same(python.step(actions), compiled.step(actions), f"step {t}")


def test_a_known_obstacle_put_off_the_grid_hands_the_steps_to_python() -> None:
    # The arrays hold the grid's cells only; the Python planner's fields count one just off
    # the edge, so the env goes on with the Python step, the same as its twin.
    scenario = fleet_scenario(9, chargers=1, seed=3, size=10, n_stations=2, max_steps=150)
    python, compiled = twins(scenario)  # (seed 3: the arrays' step went astray at step 28)
    rng = np.random.default_rng(3)
    assert_same(python.reset(seed=3), compiled.reset(seed=3))
    for t in range(300):
        if not python.agents:
            assert_same(python.reset(), compiled.reset(), f"reset {t}")
        if t >= 20 and t % 4 == 0:  # beside the edge of the robot's row, off the grid
            k = t % len(python.agents)
            for env in (python, compiled):
                nav = env.robots[env.agents[k]].navigator
                nav.known = nav.known | {(10, nav.position[1])}
        actions = random_actions(python, rng)
        assert_same(python.step(actions), compiled.step(actions), f"step {t}")
        if t == 19:
            assert compiled._core is not None  # (compiled until then)
    assert compiled._core is None and not compiled.compiled
    assert_same(robots_now(python), robots_now(compiled), "robots")


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_a_copy_goes_on_as_the_original(how: str) -> None:
    scenario = fleet_scenario(6, chargers=2, charge_model="instant", seed=4, max_steps=300)
    python, compiled = twins(scenario)
    rng = np.random.default_rng(4)
    python.reset(seed=4), compiled.reset(seed=4)
    for _ in range(25):
        actions = random_actions(python, rng)
        python.step(actions), compiled.step(actions)
    copied = pickle.loads(pickle.dumps(compiled)) if how == "pickle" else copy.deepcopy(compiled)
    for t in range(60):
        if not python.agents:
            break
        actions = random_actions(python, rng)
        expected = python.step(actions)
        assert_same(expected, copied.step(actions), f"copy, step {t}")
        assert_same(expected, compiled.step(actions), f"original, step {t}")


def lifelong_scenario(n: int, seed: int, **kwargs: Any) -> dict[str, Any]:
    """:func:`fleet_scenario` in lifelong mode, robot 0 with a list of tasks (one of them on
    a station's cell), the others' drawn."""
    scenario = fleet_scenario(n, seed=seed, **kwargs)
    scenario["episode"] = {"mode": "lifelong", "horizon": 300, "task_seed": seed}
    robots, station = scenario["robots"], scenario["stations"][0]["position"]
    robots[0]["tasks"] = [robots[-1]["start"], station, robots[0]["start"]]
    return scenario


@pytest.mark.parametrize("discipline", DISCIPLINES)
@pytest.mark.parametrize("n", [2, 6, 16])
def test_lifelong_fleets_step_the_same(n: int, discipline: str) -> None:
    """A robot at D goes on from there to its next task, from its list, then drawn: the same
    tasks in both steps, its reward for the D reached, its inputs towards the next."""
    scenario = lifelong_scenario(n, seed=n, chargers=2, discipline=discipline, drain=1.5)
    scenario["agent"]["reward"] = {"depleted": -10.0, "reached": 5.0}
    infos = run_both(*twins(scenario), steps=700, seed=n, look_every=23)
    done = [info["tasks_done"] for step in infos for info in step.values()]
    assert max(done) >= 2  # (tasks after the first in one episode: the lifelong rule ran)


@pytest.mark.parametrize("lifelong", [False, True])
@pytest.mark.parametrize("n", [2, 6, 16])
def test_route_lengths_in_the_infos_are_the_python_steps(n: int, lifelong: bool) -> None:
    """With ``route_info`` a robot holds its routes to D and to its station every step, as
    ``Navigator.route`` holds them, and its infos say how long they are, and the one from D
    on to the station."""
    make = lifelong_scenario if lifelong else fleet_scenario
    scenario = make(n, seed=n, chargers=1, n_stations=2, drain=2.0)
    scenario["station_choice"] = "least_queued"
    infos = run_both(*twins(scenario, route_info=True), steps=400, seed=n, look_every=17)
    lengths = [info["routes"] for step in infos for info in step.values()]
    assert {type(moves) for row in lengths for moves in astuple(row)} == {int}
    assert max(row.to_destination for row in lengths) > 0


def test_a_route_to_a_cell_known_as_an_obstacle_is_none_in_the_infos() -> None:
    """A caller marking a robot's D (then its station) as a known obstacle: no route to it,
    nor from D on, in the infos of both steps."""
    python, compiled = twins(fleet_scenario(4, chargers=1, seed=4, max_steps=200), route_info=True)
    rng = np.random.default_rng(4)
    python.reset(seed=4), compiled.reset(seed=4)
    seen = set()
    for t in range(60):
        if t in (3, 30):
            for env in (python, compiled):
                nav = env.robots[env.agents[0]].navigator
                nav.known |= {nav.world.destination if t == 3 else nav.world.station}
        actions = random_actions(python, rng)
        out = compiled.step(actions)
        assert_same(python.step(actions), out, f"step {t}")
        seen |= {astuple(info["routes"]) for info in out[4].values()}
    assert (None, None, None) in seen and any(row[1] is not None for row in seen)


def test_a_next_task_a_caller_made_impossible_is_refused_as_by_the_python_step() -> None:
    """A task list changed by hand to send a robot to where it stands (which the schema
    refuses): both steps raise the World's error on reaching D."""
    scenario = lifelong_scenario(3, seed=1, size=8)
    errors = []
    for env in twins(scenario):
        env.reset(seed=1)
        robot = env.robots["robot_0"]
        robot.tasks = (robot.navigator.world.destination,)
        with pytest.raises(ValueError, match="is the start") as error:
            for _ in range(60):
                env.step(dict.fromkeys(env.agents, 0))
        errors.append((str(error.value), env.cycles))
    assert errors[0] == errors[1]


def test_a_station_set_by_hand_is_chosen_afresh_as_by_the_python_step() -> None:
    """A caller's ``robot.station`` (here -1: the only station, by Python's indexing) is
    replaced by the station chosen when the robot next heads for one, with one station too."""
    outs = []
    for env in twins(fleet_scenario(3, seed=1, max_steps=50)):
        env.reset(seed=1)
        env.step(dict.fromkeys(env.agents, 0))
        env.robots["robot_0"].station = -1
        outs.append(env.step(dict.fromkeys(env.agents, 1)))
    assert_same(*outs)
    assert outs[1][4]["robot_0"]["station"] == 0


def test_what_the_core_does_not_cover_steps_in_python() -> None:
    run_both(*twins(fleet_scenario(1, seed=1)), steps=60, seed=1, expect_core=False)


def test_bad_actions_are_refused_as_by_the_python_step() -> None:
    python, compiled = twins(fleet_scenario(3, seed=6))
    python.reset(seed=6), compiled.reset(seed=6)
    good = dict.fromkeys(python.agents, 0)
    for bad in ({**good, python.agents[0]: 2}, {python.agents[0]: 0}, {**good, "robot_0": 0.5}):
        errors = []
        for env in (python, compiled):
            with pytest.raises((KeyError, ValueError)) as error:
                env.step(bad)
            errors.append((error.type, str(error.value)))
        assert errors[0] == errors[1]
    mixed = {**good, python.agents[0]: np.int64(1), python.agents[1]: True}
    assert_same(python.step(mixed), compiled.step(mixed))


def test_the_kernels_square_root_is_math_dist_on_the_grids_it_covers() -> None:
    """Eq 10-11's distances: ``math.dist`` of two cells, the correctly rounded root the
    kernel takes, for every offset on a grid of :data:`fleet_core.MAX_SIZE` a side."""
    offsets = range(fleet_core.MAX_SIZE)
    assert all(
        math.dist((0, 0), (x, y)) == math.sqrt(x * x + y * y) for x in offsets for y in offsets
    )


def test_the_kernels_patience_is_the_envs() -> None:
    assert kernel.PATIENCE == env_module.PATIENCE


def test_a_fresh_process_steps_in_python_until_it_is_worth_loading_numba() -> None:
    """As the planner: a short run never loads numba; once this process's Python has worked
    for START_SECONDS, the next step loads it and steps compiled, with the same results."""
    import subprocess
    import sys
    from pathlib import Path

    script = (
        "import sys\n"
        "sys.path.insert(0, 'tests')\n"
        "import numpy as np\n"
        "from fleet_scenarios import fleet_scenario\n"
        "from arp_agent import compiled_routes\n"
        "from fleet.env import FleetEnv\n"
        "scenario = fleet_scenario(4, seed=8, max_steps=100)\n"
        "envs = FleetEnv(scenario), FleetEnv(scenario, compiled=False)\n"
        "outs = [[], []]\n"
        "for env, out in zip(envs, outs):\n"
        "    rng = np.random.default_rng(8)\n"
        "    env.reset(seed=8)\n"
        "    for t in range(40):\n"
        "        if t == 20 and env.compiled:\n"
        "            print('numba' in sys.modules, env._core is None)\n"
        "            compiled_routes.planned_in_python(compiled_routes.START_SECONDS)\n"
        "        if not env.agents:\n"
        "            break\n"
        "        acts = rng.integers(0, 2, len(env.agents)).tolist()\n"
        "        out.append(repr(env.step(dict(zip(env.agents, acts)))[1:]))\n"
        "print('numba' in sys.modules, envs[0]._core is not None, outs[0] == outs[1])\n"
    )
    root = Path(__file__).resolve().parents[1]
    done = subprocess.run([sys.executable, "-c", script], cwd=root, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["False", "True", "True", "True", "True"]


def shared_cells_scenario(seed: int) -> dict[str, Any]:
    """Destinations on station cells (the robots' own and others'), the rest random."""
    scenario = fleet_scenario(6, chargers=1, seed=seed, size=7, n_stations=2, drain=3.0)
    stations = [s["position"] for s in scenario["stations"]]
    for k, robot in enumerate(scenario["robots"][:4]):
        robot["destination"] = stations[k % 2]
    return scenario


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("choice", ["nearest", "least_queued"])
def test_destinations_on_station_cells_step_the_same(seed: int, choice: str) -> None:
    """With D on the station's cell a navigator holds one route for both actions (its routes
    are by cell): the compiled step keeps that one route too, read or not in between."""
    scenario = shared_cells_scenario(seed)
    scenario["station_choice"] = choice
    run_both(*twins(scenario), steps=200, seed=seed, look_every=1)  # (reads the robots often)
    run_both(*twins(scenario), steps=200, seed=seed)
    run_both(*twins(scenario, route_info=True), steps=200, seed=seed)


def test_a_lone_live_robot_is_granted_its_move() -> None:
    """One robot left: the Python step grants whatever it wants (nobody to run into), even a
    next cell that is where it stands (a caller's route)."""
    scenario = {
        "name": "lone",
        "grid": {"size": 5, "obstacles": []},
        "robots": [
            {"start": [0, 0], "destination": [4, 4]},
            {"start": [2, 2], "destination": [2, 3]},
        ],
        "stations": [{"position": [4, 0], "chargers": 1, "charge_model": {"model": "instant"}}],
        "training": {"max_steps": 80},
    }
    outs = []
    for env in twins(scenario):
        env.reset(seed=0)
        env.step({"robot_0": 0, "robot_1": 0})  # robot_1 reaches D
        nav = env.robots["robot_0"].navigator
        nav._routes = {(4, 4): [nav.position, *nav.route((4, 4))]}
        outs.append(env.step({"robot_0": 0}))
    assert_same(*outs)
    assert outs[1][4]["robot_0"]["step"] == "move"


def test_the_stations_see_the_same_visits() -> None:
    """What a station keeps of a visit (its levels as plain floats), and a status a caller
    set by hand, settled as the Python step settles it."""
    python, compiled = twins(fleet_scenario(6, chargers=1, seed=9, max_steps=200))
    rng = np.random.default_rng(9)
    python.reset(seed=9), compiled.reset(seed=9)
    for t in range(150):
        if not python.agents:
            break
        if t == 7:
            for env in (python, compiled):
                robot = env.robots[env.agents[0]]
                if robot.session is None:
                    robot.status = "charged"
        actions = random_actions(python, rng)
        assert_same(python.step(actions), compiled.step(actions), f"step {t}")
    visits = [
        [(s.robot, s.initial_level, s.capacity, s.level, s.state) for s in st.stats.sessions]
        for env in (python, compiled)
        for st in env.stations
    ]
    assert_same(visits[: len(visits) // 2], visits[len(visits) // 2 :])
