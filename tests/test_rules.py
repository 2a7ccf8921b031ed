"""The rule-based baselines' decisions, on hand-made percepts."""

import pytest
from pydantic import ValidationError

from arp_agent.config import AgentConfig
from arp_agent.core.navigation import A1, A2
from arp_agent.policies.base import Percept, RouteLengths
from arp_agent.policies.factory import make_policy
from arp_agent.policies.rules import Oracle, Reserve, Threshold


def _percept(bl: float, at_station: bool) -> Percept:
    return Percept(bl=bl, drd=50.0, drc=50.0, at_station=at_station, drain_per_step=2.0)


@pytest.mark.parametrize(
    ("bl", "at_station", "action"),
    [
        (29.9, False, A2),  # below the threshold: go charge
        (30.0, False, A1),  # at it: go on
        (31.0, True, A2),  # charging, above the threshold, short of charge_to: stay
        (79.9, True, A2),
        (80.0, True, A1),  # charged to charge_to: leave
        (95.0, False, A1),
    ],
)
def test_threshold_charges_from_threshold_to_charge_to(bl, at_station, action):
    assert Threshold(30.0, charge_to=80.0).act(_percept(bl, at_station)) == action


def test_threshold_without_hysteresis_leaves_at_the_threshold():
    policy = Threshold(30.0, charge_to=30.0)
    assert policy.act(_percept(30.5, True)) == A1
    assert policy.act(_percept(29.5, True)) == A2


def test_the_factory_passes_charge_to():
    agent = AgentConfig.model_validate({"policy": {"threshold": 20.0, "charge_to": 60.0}})
    policy = make_policy("threshold", agent, None)
    assert (policy.threshold, policy.charge_to) == (20.0, 60.0)


def test_charge_to_below_the_threshold_is_refused():
    with pytest.raises(ValidationError, match=r"charge_to .* is below threshold"):
        AgentConfig.model_validate({"policy": {"threshold": 40.0, "charge_to": 30.0}})


def _at(bl: float, at_station: bool, to_destination: int) -> Percept:
    routes = RouteLengths(to_destination=to_destination, to_station=0, destination_to_station=5)
    return _percept(bl, at_station)._replace(routes=routes)


@pytest.mark.parametrize(
    ("bl", "at_station", "action"),
    [
        (41.0, False, A1),  # 20 moves x 2 % = 40 < 41: D is in reach
        (40.0, False, A2),  # it would arrive empty: charge first
        (40.0, True, A2),  # on a slow charger: stay until D is in reach
        (100.0, True, A1),  # full and still short (a long route): go anyway
    ],
)
def test_the_oracle_charges_just_enough(bl, at_station, action):
    assert Oracle(capacity=100.0).act(_at(bl, at_station, 20)) == action


@pytest.mark.parametrize(
    ("bl", "at_station", "to_destination", "action"),
    [
        (62.5, False, 20, A1),  # 62.5 - 2 x (20 + 5) = 12.5 >= 1.2 x 10: go
        (61.5, False, 20, A2),  # 11.5 left after D and the station: below the reserve
        (61.5, True, 20, A2),  # at the station, not full: charge on
        (100.0, True, 60, A1),  # full and still short: charging more is impossible, go
        (100.0, False, None, A2),  # no known route to D: to the station
    ],
)
def test_reserve_keeps_a_reserve_after_d_and_the_station(bl, at_station, to_destination, action):
    routes = RouteLengths(to_destination=to_destination, to_station=3, destination_to_station=5)
    seen = _percept(bl, at_station)._replace(routes=routes)
    assert Reserve(10.0, safety=1.2, capacity=100.0).act(seen) == action


def test_the_route_rules_need_route_lengths():
    for policy in (Reserve(10.0), Oracle()):
        with pytest.raises(ValueError, match="route lengths"):
            policy.act(_percept(50.0, False))
