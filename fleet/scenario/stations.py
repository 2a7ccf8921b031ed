"""The charging stations of a scenario: where, how many chargers, how fast (:mod:`stations`)."""

from __future__ import annotations

from typing import Annotated, Any, Literal, Self

from pydantic import Field, StrictFloat, StrictInt, field_validator, model_validator
from pydantic_core.core_schema import ValidatorFunctionWrapHandler

from fleet.scenario.base import Frozen, GridCell, Problem, raise_problems
from stations import CcCvCharge, ChargingStation, DisciplineName, InstantCharge, LinearCharge


class InstantChargeSpec(Frozen):
    """``{model: instant}``: the paper's recharge, full the moment a robot gets a charger."""

    model: Literal["instant"] = "instant"

    def build(self) -> InstantCharge:
        return InstantCharge()


class LinearChargeSpec(Frozen):
    """``{model: linear, rate: 10}``: a constant rate, in % per tick (``.inf`` is instant)."""

    model: Literal["linear"] = "linear"
    rate: StrictFloat = Field(gt=0)
    """Charge added per tick, in %."""

    def build(self) -> LinearCharge:
        return LinearCharge(self.rate)


class CcCvChargeSpec(Frozen):
    """``{model: cccv, fast_rate: 10, slow_rate: 2, knee: 80}``: fast up to the knee, then slow."""

    model: Literal["cccv"] = "cccv"
    fast_rate: StrictFloat = Field(gt=0)
    """Charge per tick below the knee, in %."""
    slow_rate: StrictFloat = Field(gt=0)
    """Charge per tick from the knee to full, in %; at most :attr:`fast_rate`."""
    knee: StrictFloat = Field(80.0, gt=0, lt=100)
    """Battery level (%) where the slow phase starts."""

    @model_validator(mode="after")
    def _check(self) -> Self:
        if self.slow_rate > self.fast_rate:
            bound = f"Input should be less than or equal to fast_rate ({self.fast_rate:g})"
            raise_problems([Problem(("slow_rate",), f"{bound}, got {self.slow_rate:g}")])
        return self

    def build(self) -> CcCvCharge:
        return CcCvCharge(self.fast_rate, self.slow_rate, self.knee)


ChargeModelSpec = Annotated[
    InstantChargeSpec | LinearChargeSpec | CcCvChargeSpec, Field(discriminator="model")
]
"""A station's charge model, chosen by its ``model`` key."""

_CHARGE_SPECS: dict[str, type[InstantChargeSpec | LinearChargeSpec | CcCvChargeSpec]] = {
    "instant": InstantChargeSpec,
    "linear": LinearChargeSpec,
    "cccv": CcCvChargeSpec,
}
"""Each charge model's spec, by the name its ``model`` key gives."""


class StationSpec(Frozen):
    """A battery charging station (BCS)."""

    position: GridCell
    chargers: StrictInt = Field(1, ge=1)
    """How many robots can charge there at once."""
    charge_model: ChargeModelSpec = Field(default_factory=InstantChargeSpec)
    """How fast a battery fills on a charger; the paper's instant recharge by default."""
    discipline: DisciplineName = "fifo"
    """Which waiting robot gets the next free charger (see :mod:`stations.disciplines`)."""
    critical: StrictFloat = Field(10.0, ge=0, le=100)
    """Charge under which a robot is critical, in % of its own battery's capacity (the share
    ``lowest_battery_first`` orders by; rates and knee are in BL points): under ``preemptive``
    it displaces a non-critical robot from a charger; the other disciplines ignore it."""

    def build(self, clock: Any, *, records: bool = True) -> ChargingStation:
        """This station on ``clock`` (an episode's :class:`~stations.clock.TickClock`), keeping
        every visit's record if ``records`` (else only their tallies)."""
        model, discipline = self.charge_model.build(), self.discipline
        return ChargingStation(
            clock,
            self.position,
            self.chargers,
            model,
            discipline,
            critical=self.critical,
            records=records,
        )

    @field_validator("charge_model", mode="wrap")
    @classmethod
    def _charge_model_by_name(cls, value: Any, handler: ValidatorFunctionWrapHandler) -> Any:
        """Validate a mapping as the spec its ``model`` names, so errors keep the file's paths
        (``charge_model.rate``, not the union's ``charge_model.linear.rate``)."""
        if not isinstance(value, dict):
            return handler(value)
        known = ", ".join(_CHARGE_SPECS)
        if "model" not in value:
            raise_problems([Problem(("model",), f"required field is missing (known: {known})")])
        name = value["model"]
        if not isinstance(name, str) or name not in _CHARGE_SPECS:
            message = f"unknown charge model {name!r} (known: {known})"
            raise_problems([Problem(("model",), message)])
        return _CHARGE_SPECS[name].model_validate(value)
