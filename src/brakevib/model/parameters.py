"""Parameters of the 6-DOF disc brake model, validated, with the paper's tables as presets.

Symbols follow the paper (Table 1, read as in ``shared/spec/MODEL.md``): body 1 is the
fixed (upper) pad, body 2 the disc, body 3 the movable (lower) pad. Every value is SI.

=========  ==========================================================  ========
symbol     meaning                                                     unit
=========  ==========================================================  ========
m1, m3     pad masses                                                  kg
m2         disc mass                                                   kg
k1, k3     pad tangential support stiffness                            N/m
k2x, k2y   disc support stiffness, tangential and normal               N/m
k12, k23   contact stiffness pad 1 - disc, disc - pad 3                N/m
c1, c3     pad tangential support damping                              N s/m
c2x, c2y   disc support damping, tangential and normal                 N s/m
c12, c23   contact damping                                             N s/m
mu_s       static friction coefficient                                 -
mu_m       minimum kinetic friction coefficient (at sliding speed v_m) -
v_m        sliding speed of the friction minimum                       m/s
pressure   brake force p on each pad, a step at t = 0                  N
speed      braking speed v of the disc surface                         m/s
=========  ==========================================================  ========
"""

from __future__ import annotations

import math
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from ..errors import ParameterError
from ..units import KMH, to_si


def _field(default: float, unit: str, description: str, **bounds: float) -> Any:
    """A parameter field whose unit travels in its schema (read back by :func:`unit_of`)."""
    return Field(default, description=f"{description} [{unit or '-'}]", json_schema_extra={"unit": unit}, **bounds)


class BrakeParameters(BaseModel):
    """Physical parameters and operating point of the disc brake, SI units.

    Defaults are Table 1 of the paper at p = 4000 N and v = 40 km/h. Build variants with
    :meth:`preset` and :meth:`with_`; both validate, so an instance is always physical.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    m1: float = _field(0.135, "kg", "fixed pad mass", gt=0)
    m2: float = _field(8.33, "kg", "disc mass", gt=0)
    m3: float = _field(0.135, "kg", "movable pad mass", gt=0)
    k1: float = _field(2.5e7, "N/m", "fixed pad tangential support stiffness", gt=0)
    k3: float = _field(2.5e7, "N/m", "movable pad tangential support stiffness", gt=0)
    k2x: float = _field(2.5e7, "N/m", "disc tangential support stiffness", gt=0)
    k2y: float = _field(2.5e7, "N/m", "disc normal support stiffness", gt=0)
    k12: float = _field(3.9e7, "N/m", "contact stiffness, fixed pad - disc", gt=0)
    k23: float = _field(3.9e7, "N/m", "contact stiffness, disc - movable pad", gt=0)
    c1: float = _field(295.0, "N s/m", "fixed pad tangential support damping", ge=0)
    c3: float = _field(295.0, "N s/m", "movable pad tangential support damping", ge=0)
    c2x: float = _field(295.0, "N s/m", "disc tangential support damping", ge=0)
    c2y: float = _field(295.0, "N s/m", "disc normal support damping", ge=0)
    c12: float = _field(495.0, "N s/m", "contact damping, fixed pad - disc", ge=0)
    c23: float = _field(495.0, "N s/m", "contact damping, disc - movable pad", ge=0)
    mu_s: float = _field(0.57, "", "static friction coefficient", gt=0)
    mu_m: float = _field(0.35, "", "minimum kinetic friction coefficient", ge=0)
    v_m: float = _field(25.0, "m/s", "sliding speed of the friction minimum", gt=0)
    pressure: float = _field(4000.0, "N", "brake force p on each pad", ge=0)
    speed: float = _field(40 * KMH, "m/s", "braking speed v", ge=0)

    @model_validator(mode="after")
    def _friction_falls(self) -> "BrakeParameters":
        if self.mu_m >= self.mu_s:
            raise ValueError(f"mu_m = {self.mu_m} must be below mu_s = {self.mu_s} (friction falls with speed)")
        return self

    # -- construction -------------------------------------------------------------------

    @classmethod
    def create(cls, **values: Any) -> "BrakeParameters":
        """Validate ``values`` into parameters; a bad one raises :class:`ParameterError`."""
        unknown = sorted(set(values) - set(cls.model_fields))
        if unknown:
            raise ParameterError(f"unknown parameter {unknown[0]!r}; known: {', '.join(cls.model_fields)}")
        try:
            return cls(**values)
        except ValidationError as exc:
            raise ParameterError(_one_line(exc, values)) from None

    @classmethod
    def preset(cls, name: str) -> "BrakeParameters":
        """Parameters of a named preset (:data:`PRESETS`): ``table1``, the paper's Table 1
        at p = 4000 N, v = 40 km/h; ``table2`` and ``table3`` are the same values, named
        for the base points of the paper's pad (k1 = k3) and disc (k2x = k2y) support
        stiffness studies, whose sweeps :data:`STIFFNESS_STUDIES` gives."""
        try:
            return cls.create(**PRESETS[name])
        except KeyError:
            raise ParameterError(f"unknown preset {name!r}; known: {', '.join(PRESETS)}") from None

    def with_(self, **changes: Any) -> "BrakeParameters":
        """A validated copy with ``changes`` applied (fields by symbol, SI values)."""
        return type(self).create(**{**self.model_dump(), **changes})

    def with_text(self, assignments: dict[str, str]) -> "BrakeParameters":
        """A copy with ``{"k2x": "1e7", "v_m": "90 km/h"}`` applied; units optional, SI default."""
        changes = {}
        for name, text in assignments.items():
            if name not in type(self).model_fields:
                raise ParameterError(f"unknown parameter {name!r}; known: {', '.join(type(self).model_fields)}")
            changes[name] = to_si(text, name=name, si_unit=unit_of(name))
        return self.with_(**changes)

    # -- derived quantities -------------------------------------------------------------

    @property
    def alpha(self) -> float:
        """Linear coefficient of the cubic friction law, 3 (mu_s - mu_m) / (2 v_m) [s/m]."""
        return 3.0 * (self.mu_s - self.mu_m) / (2.0 * self.v_m)

    @property
    def beta(self) -> float:
        """Cubic coefficient of the friction law, (mu_s - mu_m) / (2 v_m^3) [s^3/m^3]."""
        return (self.mu_s - self.mu_m) / (2.0 * self.v_m**3)


def unit_of(name: str) -> str:
    """The SI unit of a parameter field as pint reads it (``""`` for dimensionless)."""
    extra = BrakeParameters.model_fields[name].json_schema_extra or {}
    return str(extra.get("unit", "")).replace("N s/m", "N*s/m")


def _one_line(exc: ValidationError, values: dict[str, Any]) -> str:
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in err["loc"])
    if not loc:
        return err["msg"].removeprefix("Value error, ")
    value = values.get(loc, err.get("input"))
    msg = err["msg"]
    if isinstance(value, float) and not math.isfinite(value):
        msg = "must be a finite number"
    return f"{loc} = {value!r}: {msg}"


_TABLE1: dict[str, float] = BrakeParameters.model_construct().model_dump()

PRESETS: dict[str, dict[str, float]] = {
    # Table 1 as read in MODEL.md; operating point p = 4000 N, v = 40 km/h.
    "table1": dict(_TABLE1),
    # Table 2: the pad support stiffness study, k1 = k3 swept 1e7 ... 6e7 N/m around this.
    "table2": dict(_TABLE1, pressure=4000.0, speed=40 * KMH),
    # Table 3: the disc support stiffness study, k2x (and k2y) swept 1e7 ... 6e7 N/m.
    "table3": dict(_TABLE1, pressure=4000.0, speed=40 * KMH),
}
"""Named parameter sets. ``table2`` and ``table3`` equal ``table1``: the paper's Tables 2
and 3 list no other values, only the stiffness each study sweeps from this base point
(:data:`STIFFNESS_STUDIES`); the names are kept for the paper's studies and configs."""

PARAMETER_GROUPS: dict[str, tuple[tuple[str, ...], str]] = {
    "pad_stiffness": (("k1", "k3"), "pad support stiffness k1 = k3"),
    "disc_stiffness": (("k2x", "k2y"), "disc support stiffness k2x = k2y"),
}
"""Names that set several symbols together (the paper varies both pads, or the disc in
both directions, at once): name -> (symbols, long name)."""

STIFFNESS_STUDIES: dict[str, dict[str, Any]] = {
    "table2": {"fields": ("k1", "k3"), "range": (1e7, 6e7), "unit": "N/m"},
    "table3": {"fields": ("k2x", "k2y"), "range": (1e7, 6e7), "unit": "N/m"},
}
"""What the paper's Tables 2 and 3 vary, and over which range."""
