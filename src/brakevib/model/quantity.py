"""A parameter quantity a user may set or vary: the one description of a swept or set
quantity that every command, sweep, store and the explorer reads.

A :class:`Quantity` names what a user types (``pressure``, ``speed``,
``pad_stiffness``), the entries of the packed parameter vector it sets together
(``pad_stiffness`` sets k1 and k3), its SI unit, the *user unit* a bare number is read
in (the braking speed in km/h), a long name for labels, the bounds of admissible values
and a default range for searches (continuation, onset scans). It parses ``--set`` and
``--vary`` text (:meth:`parse`, :meth:`parse_values`) with units
(:mod:`brakevib.units`).

Values cross the package in two units: SI inside (parameter vectors), user units at the
edges (what a user types, what a diagram's axis shows); :meth:`to_si` and
:meth:`from_si` convert.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..errors import ParameterError

if TYPE_CHECKING:
    import numpy as np


@dataclass(frozen=True)
class Quantity:
    """One settable, sweepable quantity of a :class:`~brakevib.model.system.System`.

    ``targets``: the packed parameters it sets (default: the one named ``name``);
    ``unit``: its SI unit as pint reads it ("" dimensionless); ``user_unit``: the unit
    of a bare number and of the values the algorithms exchange with users (default the SI
    unit); ``bounds``: admissible SI values, both ends included; ``span``: a default
    range in user units for scans and continuation (None: around the base value);
    ``aliases``: other names users may type for it; ``tail``: it lives in the packed
    vector's tail, not in a named parameter (an entry of a matrix model's matrices,
    :mod:`brakevib.model.matrix.entries`): only the system sets it (its builder,
    :meth:`~brakevib.model.system.System.vector`, and
    :meth:`~brakevib.model.system.System.write`) and
    :meth:`~brakevib.model.system.System.read` reads it; it has no :attr:`fields`.
    """

    name: str
    unit: str = ""
    long_name: str = ""
    targets: tuple[str, ...] = ()
    user_unit: str | None = None
    bounds: tuple[float, float] = (-math.inf, math.inf)
    span: tuple[float, float] | None = None
    aliases: tuple[str, ...] = ()
    tail: bool = False

    @property
    def fields(self) -> tuple[str, ...]:
        """The packed parameters this quantity sets; a :attr:`tail` quantity has none, and
        an analysis that writes packed parameters itself (orbit diagrams, continuation)
        cannot vary it: :class:`ParameterError` saying so."""
        if self.tail:
            raise ParameterError(f"{self.name} is an entry of the model's matrices, which only the model's builder "
                                 "sets: this analysis varies named parameters only (--set takes entries everywhere; "
                                 "stability, uq and ensemble vary them)")  # fmt: skip
        return self.targets or (self.name,)

    @property
    def display_unit(self) -> str:
        """The unit users read and type values in."""
        return self.unit if self.user_unit is None else self.user_unit

    @property
    def label(self) -> str:
        """``"long name [unit]"`` for axes and tables."""
        unit = f" [{self.display_unit}]" if self.display_unit else ""
        return f"{self.long_name or self.name}{unit}"

    @property
    def factor(self) -> float:
        """SI value of one user unit (1 when they agree)."""
        if self.user_unit is None or self.user_unit == self.unit:
            return 1.0
        from ..units import to_si

        return to_si(1.0, name=self.name, si_unit=self.unit, default_unit=self.user_unit)

    def to_si(self, value: float) -> float:
        """A value in user units, in SI."""
        return float(value) * self.factor

    def from_si(self, value: float) -> float:
        """An SI value, in user units."""
        return float(value) / self.factor

    def check(self, si_value: float) -> float:
        """``si_value`` if finite and within :attr:`bounds`, else :class:`ParameterError`."""
        low, high = self.bounds
        if not math.isfinite(si_value):
            raise ParameterError(f"{self.name} = {si_value!r}: must be a finite number")
        if not low <= si_value <= high:
            unit = f" {self.unit}" if self.unit else ""
            side = f">= {low:g}{unit}" if si_value < low else f"<= {high:g}{unit}"
            raise ParameterError(f"{self.name} = {self.from_si(si_value):g} {self.display_unit}".rstrip()
                                 + f": must be {side}")  # fmt: skip
        return si_value

    def parse(self, text: object, *, what: str | None = None) -> float:
        """A user's value (``40``, ``"40"``, ``"11 m/s"``, ``"4 kN"``) in SI, bare numbers
        in the user unit; checked against :attr:`bounds`."""
        from ..units import to_si

        si = to_si(text, name=what or self.name, si_unit=self.unit, default_unit=self.user_unit)
        return self.check(si)

    def parse_values(self, text: str, *, what: str | None = None) -> np.ndarray:
        """The values of a ``--vary``: ``START:STOP:COUNT`` or ``V1,V2,...``, in user
        units (each may carry a unit: ``4kN:6kN:3``); returned in user units."""
        from ..units import parse_grid, reader

        what = what or f"--vary {self.name}"
        number = reader(what, self.display_unit)
        values = parse_grid(text, what, number)
        for v in values:
            self.check(self.to_si(v))
        return values
