"""Central charge planning: the ``reservation`` planner, a joint policy over the fleet that reads
only the env's public API (its infos, with route lengths, and the scenario it was built from).

Each robot that will need a charge (the ``reserve`` policy's rule, Open-RMF's) is booked a
charger slot ahead: from its predicted arrival and charge time, the first slot free at its
nearest station (as ``station_choice: nearest`` picks it), among the other bookings and the
robots at the station without one (passing through, or sent by a dispatcher). It goes on with
its task until it must leave to arrive as its slot begins (or until it could not wait longer
without falling below its reserve threshold), so that robots arrive one after another instead
of queueing together. A booking whose robot will arrive late (blocked, detoured) is dropped and
booked again; one whose charge runs late has its end moved.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from arp_agent.policies.rules import Reserve

AT_STATION = ("queued", "charging")
"""Statuses of a robot whose charge has begun (its slot is in use)."""


@dataclass
class Booking:
    """A robot's charger slot: station ``station``'s charger ``charger`` from tick ``start``
    (its predicted arrival, or later) to ``end``."""

    station: int
    charger: int
    start: int
    end: int
    departed: bool = False
    """Whether the robot has left for the station (it keeps going, whatever it predicts)."""
    begun: bool = False
    """Whether its charge has begun (once it leaves the station, the booking is over)."""


class ReservationPlanner:
    """The ``reservation`` method: ``planner(observations, infos)`` gives every live robot's
    action (1 = go to the station) for one step; an info with ``step == "reset"`` begins an
    episode. Build it with the env it plans for, made with ``route_info=True``."""

    name = "reservation"

    def __init__(self, env: Any) -> None:
        scenario = env.scenario
        if not env.route_info:
            raise ValueError(
                "the reservation planner reads route lengths: build the env with route_info=True"
            )
        self.env, self.routes = env, env.routes
        """The env, and route lengths on the map of its episode (``env.routes``)."""
        self.models = [spec.charge_model.build() for spec in scenario.stations]
        self.chargers = [spec.chargers for spec in scenario.stations]
        agents = {name: view.config for name, view in env.robots.items()}
        self.capacity = {name: a.battery.capacity for name, a in agents.items()}
        self.floor = {name: a.policy.reserve_threshold for name, a in agents.items()}
        """The battery a robot must still have when it reaches its station."""
        self.rules = {
            name: Reserve(a.policy.reserve_threshold, a.policy.reserve_safety, a.battery.capacity)
            for name, a in agents.items()
        }
        """Each robot's ``reserve`` policy: when it needs a charge."""
        self.percept = env.percept
        self._unbooked: list[Booking] = []
        self.now = 0
        self.bookings: dict[str, Booking] = {}
        self.replans = 0
        """Bookings dropped and made again, since the planner was built."""

    def __call__(self, observations: dict, infos: dict[str, dict]) -> dict[str, int]:
        if any(info["step"] == "reset" for info in infos.values()):
            self.now, self.bookings, self.routes = 0, {}, self.env.routes  # (redrawn: anew)
        else:
            self.now += 1
        live = {name: info for name, info in infos.items() if name in observations}
        self._keep_sound(live)
        self._unbooked = [
            self._occupying(k, info, name)
            for k, (name, info) in enumerate(live.items())
            if info["status"] in AT_STATION and name not in self.bookings
        ]
        for name in sorted(live, key=lambda n: self._latest(n, live[n])):
            if name not in self.bookings and self._needs_charge(name, live[name]):
                self._book(name, live[name])
        return {name: self._action(name, info) for name, info in live.items()}

    def _to_station(self, info: dict) -> tuple[int, float]:
        """The robot's nearest station and its moves there: its own route if that is the
        station it charges at, else the route on the true map."""
        k, moves = self.routes.nearest_station(info["position"])
        routes = info.get("routes")
        if routes is not None and info["station"] == k and routes.to_station is not None:
            moves = float(routes.to_station)
        return k, moves

    def _needs_charge(self, name: str, info: dict) -> bool:
        """Whether the robot's ``reserve`` policy would go and charge, and it is not at a
        station already."""
        if info["status"] in (*AT_STATION, "charged"):
            return False
        return self.rules[name].act(self.percept(info)) == 1

    def _occupying(self, k: int, info: dict, name: str) -> Booking:
        """A robot at a station without a booking, as one: a charger (the ``k``-th's, round
        the station's) until it is full."""
        station = int(info["station"])
        length = self.models[station].ticks_to_full(info["battery"], self.capacity[name])
        return Booking(station, k % self.chargers[station], self.now, self.now + length)

    def _latest(self, name: str, info: dict) -> float:
        """The last tick the robot can leave for its station and still arrive above its
        reserve threshold."""
        _, moves = self._to_station(info)
        spare = (info["battery"] - self.floor[name]) / info["drain_per_step"] - moves
        return self.now + max(0.0, math.floor(spare))

    def _book(self, name: str, info: dict, departed: bool = False) -> None:
        """The first charger slot at the robot's nearest station from its earliest arrival."""
        k, moves = self._to_station(info)
        arrival = self.now + int(moves)
        level = max(0.0, info["battery"] - info["drain_per_step"] * moves)
        length = self.models[k].ticks_to_full(level, self.capacity[name])
        start, charger = self._first_slot(k, arrival, length, name)
        self.bookings[name] = Booking(k, charger, start, start + length, departed)

    def _first_slot(self, k: int, arrival: int, length: int, name: str) -> tuple[int, int]:
        """The earliest tick from ``arrival`` at which a charger of station ``k`` is free for
        ``length`` ticks, among the other robots' bookings, and that charger."""
        here = [b for other, b in self.bookings.items() if other != name and b.station == k]
        here += [b for b in self._unbooked if b.station == k]
        best = (math.inf, 0)
        for charger in range(self.chargers[k]):
            taken = sorted((b.start, b.end) for b in here if b.charger == charger)
            start = arrival
            for begin, end in taken:
                if start + length <= begin:
                    break
                start = max(start, end)
            best = min(best, (start, charger))
        return int(best[0]), best[1]

    def _keep_sound(self, live: dict[str, dict]) -> None:
        """Drop the bookings of robots gone or charged, and book again those that broke: a
        robot now due after its slot begins."""
        for name in list(self.bookings):
            info = live.get(name)
            booking = self.bookings[name]
            if (
                info is None
                or info["status"] == "charged"
                or (booking.begun and info["status"] not in AT_STATION)
            ):
                del self.bookings[name]
            elif info["status"] in AT_STATION:
                left = self.models[booking.station].ticks_to_full(
                    info["battery"], self.capacity[name]
                )
                booking.start, booking.begun = min(booking.start, self.now), True
                booking.end = max(booking.end, self.now + left)
            elif self.now + self._to_station(info)[1] > booking.start + 1:
                del self.bookings[name]
                self.replans += 1
                self._book(name, info, booking.departed)

    def _action(self, name: str, info: dict) -> int:
        """a2 when a booked robot must leave to be on time, and then at the station until
        full; a robot passing through a station's cell without a booking goes on."""
        booking = self.bookings.get(name)
        if booking is None:
            return 0
        if info["status"] in AT_STATION:
            return 1 if info["battery"] < self.capacity[name] else 0
        _, moves = self._to_station(info)
        booking.departed |= self.now >= min(booking.start - moves, self._latest(name, info))
        return 1 if booking.departed else 0
