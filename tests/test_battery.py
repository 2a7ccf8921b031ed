"""The paper's linear battery: BL(t) = 100 - 1.8245 t, full again at the station."""

import pytest
from arp_agent.battery import LinearBattery, make_battery

from arp_agent.config import BatteryConfig


def test_level_follows_the_paper_line():
    battery = LinearBattery()
    for _ in range(14):
        battery.drain()
    # 100 - 1.8245 * 14, computed by hand: 74.457
    assert battery.level == pytest.approx(74.457, abs=1e-12)
    assert not battery.depleted


def test_depletes_after_55_moves_and_never_goes_negative():
    battery = LinearBattery()
    for _ in range(54):
        battery.drain()
    assert battery.level == pytest.approx(1.477, abs=1e-9)  # 100 - 54 * 1.8245
    assert not battery.depleted
    battery.drain()
    assert battery.level == 0.0
    assert battery.depleted


def test_recharge_fills_up_and_restarts_the_line():
    battery = LinearBattery(capacity=100.0, drain_per_step=3.0)
    for _ in range(10):
        battery.drain()
    battery.recharge()
    assert battery.level == 100.0
    battery.drain()
    assert battery.level == 97.0


@pytest.mark.parametrize(("capacity", "drain", "word"), [(0, 1, "capacity"), (100, 0, "drain")])
def test_bad_parameters_are_named(capacity, drain, word):
    with pytest.raises(ValueError, match=word):
        LinearBattery(capacity, drain)


def test_factory_reads_the_config():
    battery = make_battery(BatteryConfig(drain_per_step=2.5, capacity=50))
    battery.drain()
    assert battery.level == 47.5
