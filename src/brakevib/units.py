"""Units at the input boundary: turn "40", "11 m/s" or "4 kN" into an SI float.

Inside the package every number is SI (m, s, kg, N). Only text typed by a user (CLI
options, config files) carries units; this module converts it once, with pint, and
raises a :class:`ParameterError` naming the quantity when the unit does not fit.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Callable

from .errors import ParameterError

if TYPE_CHECKING:
    import numpy as np

KMH = 1.0 / 3.6
"""One km/h in m/s."""
_FACTORS = {("km/h", "m/s"): 1000.0 / 3600.0}
"""Default units converted without loading pint's registry (a second per process): the
float pint itself multiplies by (tests/test_units.py)."""


@functools.cache
def _registry():
    import pint

    return pint.UnitRegistry()


def to_si(value: object, *, name: str, si_unit: str, default_unit: str | None = None) -> float:
    """Convert ``value`` (a number, or text such as ``"4 kN"``) to a float in ``si_unit``.

    A bare number is taken in ``default_unit`` (``si_unit`` when None). Raises
    :class:`ParameterError` naming ``name`` for text that is not a number, or whose unit
    is not of the dimension of ``si_unit``.
    """
    unit = default_unit or si_unit
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ParameterError(f"{name}: expected a number, got {value!r}")
    if isinstance(value, str):
        text = value.strip()
        try:
            value = float(text)
        except ValueError:
            return _parse_with_unit(text, name, si_unit, unit)
    number = float(value)
    if unit == si_unit:
        return number
    return _convert(number, unit, si_unit, name)


def _parse_with_unit(text: str, name: str, si_unit: str, default_unit: str) -> float:
    try:
        quantity = _registry().Quantity(text)
    except Exception:
        raise ParameterError(f"{name}: cannot read {text!r} as a number with a unit (e.g. '1 {si_unit}')") from None
    if quantity.dimensionless:
        return _convert(float(quantity.to("").magnitude), default_unit, si_unit, name)
    try:
        return float(quantity.to(si_unit).magnitude)
    except Exception:
        raise ParameterError(f"{name}: {text!r} has the wrong unit; expected a quantity in {si_unit}") from None


def _convert(number: float, unit: str, si_unit: str, name: str) -> float:
    if unit == si_unit:
        return number
    if (unit, si_unit) in _FACTORS:
        return number * _FACTORS[unit, si_unit]
    try:
        return float(_registry().Quantity(number, unit).to(si_unit).magnitude)
    except Exception:
        raise ParameterError(f"{name}: {number} {unit} cannot be expressed in {si_unit}") from None


def reader(name: str, unit: str) -> Callable[[str], float]:
    """A reader of one value of ``name`` in ``unit``: a bare number is taken in that unit,
    text with a unit (``"4 kN"``, ``"36 km/h"``) is converted to it."""

    def number(item: str) -> float:
        try:
            return float(item)
        except ValueError:
            return to_si(item, name=name, si_unit=unit)

    return number


def split_vary(text: str) -> tuple[str, str]:
    """``"NAME=VALUES"`` of a ``--vary`` -> ``("NAME", "VALUES")``, for :func:`parse_grid`."""
    name, sep, values = text.partition("=")
    if not sep or not name.strip() or not values.strip():
        raise ParameterError(f"--vary {text!r}: expected NAME=START:STOP:COUNT or NAME=V1,V2,..., "
                             "e.g. pressure=4kN:6kN:3")  # fmt: skip
    return name.strip(), values.strip()


def parse_grid(text: str, what: str = "values", number: Callable[[str], float] = float) -> np.ndarray:
    """The values of a sweep: ``START:STOP:COUNT`` (COUNT values, both ends included) or a
    list ``V1,V2,...``, each read by ``number`` (bare numbers by default; a :func:`reader`
    takes units as well: ``4kN:6kN:3``). The one parser of every ``--vary``; bad text
    raises :class:`ParameterError` naming ``what``."""
    import numpy as np

    text = text.strip()
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            start, stop, count = number(parts[0].strip()), number(parts[1].strip()), int(parts[2])
            if count < 1:
                raise ValueError
            values = np.linspace(start, stop, count)
        else:
            values = np.array([number(v.strip()) for v in text.split(",") if v.strip()])
    except ParameterError:  # a value with the wrong unit: its own message names it
        raise
    except ValueError:
        raise ParameterError(f"{what} {text!r}: expected START:STOP:COUNT (e.g. 0:100:51) or a list 1000,2000") from None
    if values.size < 1 or not np.all(np.isfinite(values)):
        raise ParameterError(f"{what} {text!r}: expected finite numbers")
    return values
