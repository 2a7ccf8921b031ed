"""What one visit to a charging station costs, against the bare SimPy cycle it is built on.

A visit here is what a robot does at the fleet env's station in the benchmark's fleets: it
arrives with half a charge at a station of two chargers with a linear charger of 10 % a tick,
the station's clock ticks six times (the robot's battery level and the visit's state read
after each tick, as the env's settling does), and it leaves, done. The bare cycle is SimPy
alone on the same clock: a process that requests a charger of a two-charger resource, holds it
for five ticks and releases it, and the same six ticks. The difference is the station's own
Python: the visit's bookkeeping (its session, the event log, the occupancy series, the
discipline's request) that the metrics are computed from. The issue quotes SimPy at about
5 us per request-charge-release cycle on its machine.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import simpy

from stations.charge_models import LinearCharge
from stations.clock import TickClock
from stations.station import ChargingStation

TICKS = 6
"""Ticks of the clock a visit lasts."""


@dataclass(frozen=True)
class VisitCost:
    """Microseconds a visit, ours and SimPy's alone, and the visits timed."""

    ours_us: float
    bare_us: float
    visits: int


def ours(visits: int) -> float:
    """Seconds for ``visits`` visits to one of our stations (four robots in turn)."""
    return visited(visits)[0]


def visited(visits: int) -> tuple[float, ChargingStation]:
    """:func:`ours`' seconds, and the station visited."""
    clock = TickClock()
    station = ChargingStation(clock, (0, 0), chargers=2, charge_model=LinearCharge(10.0))
    names = [f"robot_{k}" for k in range(4)]
    start = time.perf_counter()
    for k in range(visits):
        session = station.arrive(names[k % 4], 50.0, 100.0)
        for _ in range(TICKS):
            clock.tick()
            _ = session.level, session.state
        station.leave(names[k % 4])
    return time.perf_counter() - start, station


def bare(visits: int) -> float:
    """Seconds for ``visits`` bare SimPy cycles (request, five ticks held, release)."""
    clock = TickClock()
    chargers = simpy.Resource(clock, 2)

    def cycle():
        with chargers.request() as request:
            yield request
            yield clock.timeout(TICKS - 1)

    start = time.perf_counter()
    for _ in range(visits):
        clock.process(cycle())
        for _ in range(TICKS):
            clock.tick()
    return time.perf_counter() - start


def measure(visits: int = 20_000, repeats: int = 3) -> VisitCost:
    """The best of ``repeats`` runs of ``visits`` visits each, ours and bare."""
    ours(100), bare(100)  # (warm up)
    mine = min(ours(visits) for _ in range(repeats))
    theirs = min(bare(visits) for _ in range(repeats))
    return VisitCost(1e6 * mine / visits, 1e6 * theirs / visits, visits)


if __name__ == "__main__":
    cost = measure()
    print(
        f"a station visit: ours {cost.ours_us:.1f} us, bare SimPy {cost.bare_us:.1f} us "
        f"({cost.visits:,} visits, best of 3; python -m benchmarks.station_visit)"
    )
