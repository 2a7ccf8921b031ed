"""Charge orders carried out to the end, dispatchers' orders checked, and what the episode's
metrics count when its fleet runs out early; hand-computed on small grids."""

from __future__ import annotations

from typing import Any

import pytest
from test_scheduling import jobs, stand_by, stream_scenario

from fleet.env import FleetEnv
from fleet.scenario.tasks import TaskArrivals
from fleet.scheduling import DISPATCHERS, Order, register_dispatcher


def linear(scenario: dict[str, Any], rate: float) -> dict[str, Any]:
    for station in scenario["stations"]:
        station["charge_model"] = {"model": "linear", "rate": rate}
    return scenario


def test_a_robot_sent_to_charge_stays_until_full() -> None:
    # robot_0 at (0, 6) with 20 %, 3 moves from the station (0, 9). The task (0, 0), released
    # at tick 1, is 6 moves away and 9 on to the station: 20 - 15 = 5 < 12 (1.2 x 10), so it
    # is sent to charge. It arrives at tick 4 with 17 % and charges 10 % a tick (27 at once,
    # then 37, ..., 97, 100 at tick 12) though it chooses a1 all along; its visit over (tick
    # 13), its order is done, and the task is its: 100 - 15 >= 12.
    tasks = [{"release": 1, "destination": [0, 0]}]
    scenario = linear(stream_scenario([(0, 6)], tasks, "battery_aware", horizon=30), 10.0)
    env = FleetEnv(scenario)
    env.reset(seed=0)
    env.charge_robot("robot_0", 20.0)
    seen = []
    for _ in range(14):
        _, _, _, _, infos = env.step(stand_by(env))
        info = infos["robot_0"]
        seen.append((info["position"], info["status"], info["job"], round(info["battery"])))
    assert seen[0] == ((0, 6), "moving", "charge", 20)  # tick 1: the order, after the tick
    assert seen[1] == ((0, 7), "moving", "charge", 19)
    assert seen[3] == ((0, 9), "charging", "charge", 27)
    assert [s[3] for s in seen[3:12]] == [27, 37, 47, 57, 67, 77, 87, 97, 100]
    assert all(s[:3] == ((0, 9), "charging", "charge") for s in seen[3:12])
    assert seen[12] == ((0, 9), "charged", "task", 100)  # the order done, it takes the task
    assert seen[13][0] == (0, 8)  # and sets off


def test_the_charge_order_makes_the_robot_act_a2() -> None:
    tasks = [{"release": 1, "destination": [0, 0]}]
    env = FleetEnv(stream_scenario([(0, 6)], tasks, "battery_aware", horizon=30))
    env.reset(seed=0)
    env.charge_robot("robot_0", 20.0)
    env.step(stand_by(env))  # (the order is given after this tick)
    assert env.fleet["ordered"].tolist() == [True]
    _, _, _, _, infos = env.step(stand_by(env))
    assert infos["robot_0"]["position"] == (0, 7)  # towards the station, though a1 was chosen


def test_a_task_no_battery_could_do_sends_nobody_to_charge() -> None:
    # 9 moves to (9, 0)... every cell of the way and back costs 6 %: 100 - 6 * (9 + 18) < 12.
    tasks = [{"release": 0, "destination": [9, 0]}]
    env = FleetEnv(stream_scenario([(0, 0)], tasks, "battery_aware", drain=6.0, horizon=20))
    _, infos = env.reset(seed=0)
    env.charge_robot("robot_0", 50.0)
    for _ in range(5):
        _, _, _, _, infos = env.step(stand_by(env))
        assert jobs(infos) == {"robot_0": ("idle", None)}
    assert env.dispatching.board.waiting == [0]


class Wrong:
    orders: Any = None

    def dispatch(self, waiting, free, routes):
        return self.orders


@pytest.mark.parametrize(
    "orders", [[Order(0, True)], [Order(0.0, 0)], None, [(0, 0)], [Order(0, 0), Order(0, 0)]]
)
def test_a_dispatchers_bad_orders_are_refused(orders: Any) -> None:
    register_dispatcher("wrong")(Wrong)
    try:
        tasks = [{"release": 0, "destination": [0, 0]}, {"release": 0, "destination": [1, 1]}]
        Wrong.orders = orders
        env = FleetEnv(stream_scenario([(0, 6)], tasks, "wrong"))
        with pytest.raises(ValueError, match="dispatcher Wrong"):
            env.reset(seed=0)
    finally:
        DISPATCHERS.pop("wrong")


def test_a_streams_cells_do_not_depend_on_its_horizon() -> None:
    stream = TaskArrivals(rate=0.3, seed=1, destinations=[(1, 1), (2, 2), (4, 4), (6, 6)])
    short, long = stream.draw(100), stream.draw(400)
    assert [(t.release, t.legs) for t in long[: len(short)]] == [(t.release, t.legs) for t in short]


def test_a_fleet_that_runs_out_is_judged_over_the_horizon() -> None:
    # One robot, 30 % left after the reset at 10 % a move: it runs out at tick 3. Tasks come
    # at 0, 10 and 20 (of a 40-tick horizon): all three count, none done, throughput 0 / 40.
    tasks = [{"release": r, "destination": [0, 0], "deadline": r + 5} for r in (0, 10, 20)]
    env = FleetEnv(stream_scenario([(5, 5)], tasks, drain=10.0, horizon=40))
    env.reset(seed=0)
    env.charge_robot("robot_0", 30.0)
    while env.agents:
        env.step(stand_by(env))
    assert env.cycles == 3
    summary = env.dispatching.summary(40)
    assert summary["tasks_released"] == 3.0 and summary["deadline_misses"] == 3.0
    assert summary["tasks_waiting_at_end"] == 3.0  # (task 0 went back to the pool)
    assert summary["task_wait_mean"] == (40 + 30 + 20) / 3


def test_a_robot_home_again_is_not_done() -> None:
    # robot_0 takes (0, 2) from (0, 0), is there at tick 2 and back home at tick 4: moving,
    # never "done", the episode going on.
    tasks = [{"release": 0, "destination": [0, 2]}]
    env = FleetEnv(stream_scenario([(0, 0)], tasks, horizon=10))
    env.reset(seed=0)
    statuses = [env.step(stand_by(env))[4]["robot_0"]["status"] for _ in range(6)]
    assert statuses == ["moving"] * 6
