"""Queue disciplines: which waiting robot gets the next free charger.

A discipline picks the SimPy resource a station's chargers are and how a robot requests one:

- ``"fifo"``: :class:`simpy.Resource`, first come first served.
- ``"lowest_battery_first"``: :class:`simpy.PriorityResource` with the battery level (%) as
  the priority, so the emptiest robot is served first; SimPy breaks ties by request time, then
  by request order.
- ``"preemptive"``: :class:`simpy.PreemptiveResource`. A robot under the ``critical`` level
  requests with priority 0 and ``preempt=True`` and displaces, of the non-critical robots on a
  charger, the one that requested last. Non-critical robots request with priority 1, or 0.5 when
  queueing again after a preemption (behind every critical robot, ahead of the other
  non-critical ones), and never preempt. Criticality is judged at the request; a critical
  robot on a charger is never preempted.

Among robots arriving at the same instant the first to request would take a free charger:
:meth:`ChargingStation.arrive_all <stations.station.ChargingStation.arrive_all>` makes their
requests in the order of :meth:`Discipline.admission_key`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal, Protocol

import simpy
from simpy.resources.resource import PriorityRequest, Request

DisciplineName = Literal["fifo", "lowest_battery_first", "preemptive"]
DISCIPLINES: tuple[DisciplineName, ...] = ("fifo", "lowest_battery_first", "preemptive")
"""The known discipline names."""

PRIORITY_CRITICAL = 0
"""Priority of a critical robot under ``"preemptive"`` (smaller is served first)."""
PRIORITY_RESUMING = 0.5
"""Priority of a preempted robot queueing again under ``"preemptive"``."""
PRIORITY_NORMAL = 1
"""Priority of any other robot under ``"preemptive"``."""


class Discipline(Protocol):
    """Makes the chargers' resource and a robot's request for one."""

    name: DisciplineName

    def make_resource(self, env: simpy.Environment, capacity: int) -> simpy.Resource:
        """The resource holding ``capacity`` chargers."""
        ...

    def request(self, resource: simpy.Resource, percent: float, resumed: bool) -> Request:
        """A request for a charger by a robot at ``percent`` % charge, ``resumed`` if it was
        preempted and queues again; call it inside the SimPy process that will use the charger."""
        ...

    def admission_key(self, percent: float) -> float:
        """Where a robot arriving at ``percent`` % stands among simultaneous arrivals, in the
        order the discipline serves them (smaller first; equal keys keep their order)."""
        ...


@dataclass(frozen=True, slots=True)
class Fifo:
    """First come, first served."""

    name: ClassVar[DisciplineName] = "fifo"

    def make_resource(self, env: simpy.Environment, capacity: int) -> simpy.Resource:
        """A plain :class:`simpy.Resource`."""
        return simpy.Resource(env, capacity)

    def request(self, resource: simpy.Resource, percent: float, resumed: bool) -> Request:
        """A plain request; the level plays no part."""
        return resource.request()

    def admission_key(self, percent: float) -> float:
        """The same for all: robots arriving together are served in the order they came."""
        return 0.0


@dataclass(frozen=True, slots=True)
class LowestBatteryFirst:
    """The robot with the lowest battery (%) gets the next free charger; nobody is preempted."""

    name: ClassVar[DisciplineName] = "lowest_battery_first"

    def make_resource(self, env: simpy.Environment, capacity: int) -> simpy.Resource:
        """A :class:`simpy.PriorityResource`."""
        return simpy.PriorityResource(env, capacity)

    def request(self, resource: simpy.Resource, percent: float, resumed: bool) -> Request:
        """A request whose priority is the battery level."""
        return PriorityRequest(resource, priority=percent)  # type: ignore[arg-type]

    def admission_key(self, percent: float) -> float:
        """The battery level: the emptiest robot first."""
        return percent


@dataclass(frozen=True, slots=True)
class Preemptive:
    """Critical robots (under ``critical`` %) displace non-critical ones from the chargers."""

    critical: float = 10.0
    """Battery level (%) under which a robot is critical."""
    name: ClassVar[DisciplineName] = "preemptive"

    def __post_init__(self) -> None:
        _check_critical(self.critical)

    def make_resource(self, env: simpy.Environment, capacity: int) -> simpy.Resource:
        """A :class:`simpy.PreemptiveResource`."""
        return simpy.PreemptiveResource(env, capacity)

    def request(self, resource: simpy.Resource, percent: float, resumed: bool) -> Request:
        """Priority 0 and preempting when critical, else 0.5 (resumed) or 1, not preempting."""
        if percent < self.critical:
            return PriorityRequest(resource, priority=PRIORITY_CRITICAL, preempt=True)
        priority = PRIORITY_RESUMING if resumed else PRIORITY_NORMAL
        return PriorityRequest(resource, priority=priority, preempt=False)  # type: ignore[arg-type]

    def admission_key(self, percent: float) -> float:
        """Critical robots first, so none takes a free charger only to be displaced from it."""
        return PRIORITY_CRITICAL if percent < self.critical else PRIORITY_NORMAL


def _check_critical(critical: float) -> None:
    if not 0 <= critical <= 100:
        raise ValueError(f'"critical" must be in [0, 100], got {critical}.')


def make_discipline(name: DisciplineName, critical: float = 10.0) -> Discipline:
    """The discipline called ``name``; ``critical`` (%) is checked always, used by
    ``"preemptive"`` only."""
    _check_critical(critical)
    if name == "fifo":
        return Fifo()
    if name == "lowest_battery_first":
        return LowestBatteryFirst()
    if name == "preemptive":
        return Preemptive(critical)
    known = ", ".join(DISCIPLINES)
    raise ValueError(f'unknown "discipline": {name!r} (known: {known}).')
