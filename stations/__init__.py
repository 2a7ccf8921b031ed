"""Charging stations on SimPy: chargers, queue disciplines, charge models, statistics.

Robots ``arrive`` at a :class:`ChargingStation` with a battery level, get a session handle and
``leave`` when they want; the package knows nothing of the agents or the fleet env."""

from stations.charge_models import (
    CcCvCharge,
    ChargeModel,
    ChargeModelName,
    InstantCharge,
    LinearCharge,
    make_charge_model,
)
from stations.disciplines import (
    DISCIPLINES,
    Discipline,
    DisciplineName,
    Fifo,
    LowestBatteryFirst,
    Preemptive,
    make_discipline,
)
from stations.session import ChargingSession, SessionState
from stations.station import ChargingStation
from stations.stats import (
    OccupancySeries,
    SessionRecord,
    StationStats,
    StationSummary,
    nearest_rank,
    summarise,
)

__all__ = [
    "DISCIPLINES",
    "CcCvCharge",
    "ChargeModel",
    "ChargeModelName",
    "ChargingSession",
    "ChargingStation",
    "Discipline",
    "DisciplineName",
    "Fifo",
    "InstantCharge",
    "LinearCharge",
    "LowestBatteryFirst",
    "OccupancySeries",
    "Preemptive",
    "SessionRecord",
    "SessionState",
    "StationStats",
    "StationSummary",
    "make_charge_model",
    "make_discipline",
    "nearest_rank",
    "summarise",
]
