"""Queue disciplines: which waiting robot gets the next free charger.

Each makes the SimPy resource of a station's chargers and a robot's request for one; robots
arriving at one instant request in the order of :meth:`Discipline.admission_key`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal, Protocol

import simpy
from simpy.resources.resource import PriorityRequest, Request

DisciplineName = Literal["fifo", "lowest_battery_first", "preemptive"]
DISCIPLINES: tuple[DisciplineName, ...] = ("fifo", "lowest_battery_first", "preemptive")

PRIORITY_CRITICAL = 0
"""Priority of a critical robot under ``"preemptive"`` (smaller is served first)."""
PRIORITY_RESUMING = 0.5
"""Priority of a preempted robot queueing again under ``"preemptive"``."""
PRIORITY_NORMAL = 1


class Discipline(Protocol):
    """Makes the chargers' resource and a robot's request for one."""

    name: DisciplineName

    def make_resource(self, env: simpy.Environment, capacity: int) -> simpy.Resource:
        """The resource holding ``capacity`` chargers."""

    def request(self, resource: simpy.Resource, percent: float, resumed: bool) -> Request:
        """A request for a charger by a robot at ``percent`` % charge, ``resumed`` if it was
        preempted and queues again; call it inside the SimPy process that will use the charger."""

    def admission_key(self, percent: float) -> float:
        """Where a robot arriving at ``percent`` % stands among simultaneous arrivals, in the
        order the discipline serves them (smaller first; equal keys keep their order)."""


@dataclass(frozen=True, slots=True)
class Fifo:
    """First come, first served."""

    name: ClassVar[DisciplineName] = "fifo"

    def make_resource(self, env: simpy.Environment, capacity: int) -> simpy.Resource:
        return simpy.Resource(env, capacity)

    def request(self, resource: simpy.Resource, percent: float, resumed: bool) -> Request:
        return resource.request()

    def admission_key(self, percent: float) -> float:
        """The same for all: robots arriving together are served in the order they came."""
        return 0.0


@dataclass(frozen=True, slots=True)
class LowestBatteryFirst:
    """The lowest battery (%) gets the next free charger, as the priority of a PriorityResource
    (ties: request time, then order); nobody is preempted."""

    name: ClassVar[DisciplineName] = "lowest_battery_first"

    def make_resource(self, env: simpy.Environment, capacity: int) -> simpy.Resource:
        return simpy.PriorityResource(env, capacity)

    def request(self, resource: simpy.Resource, percent: float, resumed: bool) -> Request:
        return PriorityRequest(resource, priority=percent)  # type: ignore[arg-type]

    def admission_key(self, percent: float) -> float:
        return percent


@dataclass(frozen=True, slots=True)
class Preemptive:
    """Critical robots (under ``critical`` %, judged at the request) displace, of the
    non-critical robots on a charger, the one that requested last; a critical robot on a
    charger is never preempted. The others queue behind every critical robot (0.5 after a
    preemption, ahead of the other non-critical ones at 1) and never preempt."""

    critical: float = 10.0
    name: ClassVar[DisciplineName] = "preemptive"

    def __post_init__(self) -> None:
        _check_critical(self.critical)

    def make_resource(self, env: simpy.Environment, capacity: int) -> simpy.Resource:
        return simpy.PreemptiveResource(env, capacity)

    def request(self, resource: simpy.Resource, percent: float, resumed: bool) -> Request:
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
    """The discipline called ``name``; ``critical`` (%) always checked, used by preemptive only."""
    _check_critical(critical)
    if name == "fifo":
        return Fifo()
    if name == "lowest_battery_first":
        return LowestBatteryFirst()
    if name == "preemptive":
        return Preemptive(critical)
    known = ", ".join(DISCIPLINES)
    raise ValueError(f'unknown "discipline": {name!r} (known: {known}).')
