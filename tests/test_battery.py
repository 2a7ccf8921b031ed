"""The paper's linear battery: BL(t) = 100 - 1.8245 t, full again at the station."""

import numpy as np
import pytest

from arp_agent.config import AgentConfig, BatteryConfig
from arp_agent.core.navigation import A1
from arp_agent.core.robots import ROBOT, charge_to, configure, drain
from arp_agent.single_robot import SingleRobot
from arp_agent.world import World


def battery(capacity: float = 100.0, drain_per_step: float = 1.8245) -> np.void:
    """A robot record with a full battery of ``capacity``, draining ``drain_per_step`` a move."""
    robot = np.zeros(1, ROBOT)[0]
    agent = AgentConfig(battery=BatteryConfig(capacity=capacity, drain_per_step=drain_per_step))
    configure(robot, agent, (0, 1, 2))
    charge_to(robot, capacity)
    return robot


def test_level_follows_the_paper_line():
    robot = battery()
    for _ in range(14):
        drain(robot)
    # 100 - 1.8245 * 14, computed by hand: 74.457; recomputed from the move count, so exactly
    # the product's rounding, not fourteen subtractions'
    assert robot["level"] == pytest.approx(74.457, abs=1e-12)
    assert robot["level"] == 100 - 14 * 1.8245
    assert robot["moves"] == 14


def test_depletes_after_55_moves_and_never_goes_negative():
    robot = battery()
    for _ in range(54):
        drain(robot)
    assert robot["level"] == pytest.approx(1.477, abs=1e-9)  # 100 - 54 * 1.8245
    drain(robot)
    assert robot["level"] == 0.0  # 100 - 55 * 1.8245 < 0: held at 0
    drain(robot)
    assert robot["level"] == 0.0


def test_recharge_fills_up_and_restarts_the_line():
    robot = battery(drain_per_step=3.0)
    for _ in range(10):
        drain(robot)
    assert robot["level"] == 70.0
    charge_to(robot, 100.0)
    assert robot["level"] == 100.0 and robot["moves"] == 0
    drain(robot)
    assert robot["level"] == 97.0
    charge_to(robot, 40.0)  # a charger may leave it part full: the line starts from there
    drain(robot)
    assert robot["level"] == 37.0


@pytest.mark.parametrize("level", [-1.0, 100.5])
def test_a_charge_outside_the_battery_is_refused(level):
    robot = battery()
    with pytest.raises(ValueError, match="capacity"):
        charge_to(robot, level)
    assert robot["level"] == 100.0


@pytest.mark.parametrize(
    ("capacity", "drain_per_step", "word"), [(0, 1, "capacity"), (100, 0, "drain")]
)
def test_bad_parameters_are_named(capacity, drain_per_step, word):
    with pytest.raises(ValueError, match=word):
        BatteryConfig(capacity=capacity, drain_per_step=drain_per_step)


def test_the_robot_reads_the_config():
    robot = battery(capacity=50.0, drain_per_step=2.5)
    drain(robot)
    assert robot["level"] == 47.5
    agent = AgentConfig(battery=BatteryConfig(drain_per_step=2.5, capacity=50))
    single = SingleRobot(World.build(5, [], (0, 0), (4, 0), (0, 4)), agent)
    assert single.level == 50.0
    single.step(A1)
    assert single.level == 47.5
