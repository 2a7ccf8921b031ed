"""The reservation planner against a plan worked out by hand, then in the fleet's commands."""

from __future__ import annotations

import pytest

from arp_agent.policies.base import RouteLengths
from fleet.env import FleetEnv
from fleet.experiments.evaluation import evaluate_method
from fleet.experiments.fleet_runs import FLEET_METHODS, train
from fleet.scheduling.reservation import Booking, ReservationPlanner

SCENARIO = {
    "name": "two-robots-one-charger",
    "grid": {"size": 10, "obstacles": []},
    "robots": [{"start": [0, 3], "destination": [0, 9]}, {"start": [3, 0], "destination": [9, 0]}],
    "stations": [
        {"position": [0, 0], "chargers": 1, "charge_model": {"model": "linear", "rate": 10.0}}
    ],
    "agent": {"battery": {"drain_per_step": 10.0}},
    "training": {"max_steps": 40},
}


def info(position, battery, routes, status="moving", step="move"):
    """A robot's info as the env gives it, with what the planner reads."""
    return {
        "position": position,
        "battery": battery,
        "inputs": (battery, 50.0, 50.0),
        "at_station": position == (0, 0),
        "drain_per_step": 10.0,
        "station": 0,
        "status": status,
        "step": step,
        "routes": RouteLengths(*routes),
    }


@pytest.fixture
def planner() -> ReservationPlanner:
    return ReservationPlanner(FleetEnv(SCENARIO, route_info=True))


def test_two_robots_are_booked_one_after_the_other(planner: ReservationPlanner) -> None:
    # Both need a charge: 100 - 10 * (6 to D + 9 back to the station) = -50 < 12 (1.2 x 10).
    # Each could wait until tick 6: (100 - 10) / 10 = 9 moves, 3 of them to the station.
    infos = {
        "robot_0": info((0, 3), 100.0, (6, 3, 9), step="reset"),
        "robot_1": info((3, 0), 100.0, (6, 3, 9), step="reset"),
    }
    assert planner(infos, infos) == {"robot_0": 1, "robot_1": 0}
    # robot_0 arrives at tick 3 with 70 %: 3 ticks at 10 % a tick, the charger free at 6;
    # robot_1's slot begins then, so it leaves at 6 - 3 moves = tick 3 at the latest.
    assert planner.bookings == {
        "robot_0": Booking(0, 0, 3, 6, departed=True),
        "robot_1": Booking(0, 0, 6, 9),
    }
    # Tick 1: robot_1 went on with its task, 4 moves from the station now: it must leave
    # at 6 - 4 = 2 (its latest, 1 + (90 - 10) / 10 - 4 = 5, is later).
    infos = {"robot_0": info((0, 2), 90.0, (7, 2, 9)), "robot_1": info((4, 0), 90.0, (5, 4, 9))}
    assert planner(infos, infos) == {"robot_0": 1, "robot_1": 0}
    # Tick 2: 5 moves away, it must leave at 6 - 5 = 1: it goes.
    infos = {"robot_0": info((0, 1), 80.0, (8, 1, 9)), "robot_1": info((5, 0), 80.0, (4, 5, 9))}
    assert planner(infos, infos) == {"robot_0": 1, "robot_1": 1}
    assert planner.replans == 0


def test_a_blocked_robot_is_booked_again(planner: ReservationPlanner) -> None:
    test_two_robots_are_booked_one_after_the_other(planner)
    # Tick 3: robot_0 charges; robot_1 was blocked, still 5 moves away: due at 3 + 5 = 8,
    # past its slot at 6 (+1 of slack). Booked again: it arrives at 8 with 80 - 50 = 30 %,
    # 7 ticks of charge, the charger free again at 6 (robot_0's slot): from 8 to 15.
    infos = {
        "robot_0": info((0, 0), 80.0, (9, 0, 9), status="charging"),
        "robot_1": info((5, 0), 80.0, (4, 5, 9)),
    }
    assert planner(infos, infos) == {"robot_0": 1, "robot_1": 1}
    assert planner.replans == 1
    assert planner.bookings["robot_1"] == Booking(0, 0, 8, 15, departed=True)
    # Full, robot_0's booking is over and it goes on (a1).
    infos["robot_0"] = info((0, 0), 100.0, (9, 0, 9), status="charged")
    assert planner(infos, infos)["robot_0"] == 0
    assert "robot_0" not in planner.bookings


def test_a_robot_passing_through_a_station_goes_on(planner: ReservationPlanner) -> None:
    infos = {
        "robot_0": info((0, 0), 90.0, (1, 0, 1), status="queued", step="reset"),
        "robot_1": info((3, 0), 100.0, (1, 3, 4), step="reset"),
    }
    assert planner(infos, infos) == {"robot_0": 0, "robot_1": 0}


def test_the_planner_needs_route_lengths() -> None:
    with pytest.raises(ValueError, match="route_info=True"):
        ReservationPlanner(FleetEnv(SCENARIO))


def test_reservation_runs_as_a_fleet_method() -> None:
    assert "reservation" in FLEET_METHODS
    run = train(SCENARIO, "reservation", seed=0)
    assert run.episodes == 1 and run.policies == {}
    assert set(run.last) == {"robot_0", "robot_1"}
    evaluation = evaluate_method(SCENARIO, "reservation", episodes=2, seed=0)
    assert evaluation.label == "reservation" and len(evaluation.episodes) == 2
