"""A given speed profile of the disc for a braking stop (issue 7: "or a given speed
profile"): piecewise linear between knots (t_i, v_i), t increasing, v >= 0, held constant
before the first knot and after the last.

The profile travels with the brake's parameter vector, as extra entries after its named
parameters (:func:`brakevib.model.brake.pack`): ``[n, t_1 .. t_n, v_1 .. v_n]``. The
model's :func:`~brakevib.model.brake.disc_speed` reads them, so every integrator that
takes the brake's right-hand side (event-driven, RK4, DOP853) sees the same disc speed,
and the knots are the breakpoints of an event-driven run (kinks of v(t)).

A profile file is CSV: a header naming the two columns with their units, time and speed
(``t [s], v [km/h]``; units in brackets or parentheses, any time unit, a speed unit such
as m/s or km/h), then one knot per row; ``#`` starts a comment line.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numba as nb
import numpy as np

from ..errors import ParameterError
from ..units import to_si


@nb.njit(cache=True, inline="always")
def braking_speed(t, v0, a):
    """(v, dv/dt) at time ``t`` [m/s, m/s^2] of a speed ``v0`` that falls at the
    deceleration ``a`` to rest (a braking stop: v = max(v0 - a t, 0)); ``a`` = 0: ``v0``
    held. The brake's disc speed and a matrix model's sliding speed."""
    if a > 0.0:
        v = v0 - a * t
        if v > 0.0:
            return v, -a
        return 0.0, 0.0
    return v0, 0.0


@dataclass(frozen=True)
class SpeedProfile:
    """Knots ``times`` [s] (strictly increasing) and ``speeds`` [m/s] (>= 0) of a
    piecewise-linear disc speed; ``source`` names where it came from (for messages)."""

    times: np.ndarray
    speeds: np.ndarray
    source: str = field(default="the speed profile", compare=False)

    def __post_init__(self) -> None:
        t = np.array(self.times, dtype=float)
        v = np.array(self.speeds, dtype=float)
        where = self.source
        if t.ndim != 1 or t.shape != v.shape:
            raise ParameterError(f"{where}: times and speeds must be two lists of the same length")
        if t.size < 2:
            raise ParameterError(f"{where}: needs at least two knots (t, v), got {t.size}")
        for i in range(t.size):
            if not (math.isfinite(t[i]) and math.isfinite(v[i])):
                raise ParameterError(f"{where}, knot {i + 1}: t and v must be finite numbers")
            if v[i] < 0:
                raise ParameterError(f"{where}, knot {i + 1}: speed {v[i]!r} m/s is negative")
            if i and not t[i] > t[i - 1]:
                raise ParameterError(f"{where}, knot {i + 1}: time {t[i]!r} s does not increase "
                                     f"(previous {t[i - 1]!r} s)")  # fmt: skip
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "speeds", v)

    @property
    def initial_speed(self) -> float:
        """v at t = 0 [m/s]."""
        return float(np.interp(0.0, self.times, self.speeds))

    @property
    def stop_time(self) -> float:
        """From when on the disc is at rest [s] (inf if the profile ends above 0)."""
        if self.speeds[-1] > 0:
            return math.inf
        moving = np.nonzero(self.speeds > 0)[0]
        return 0.0 if moving.size == 0 else float(self.times[moving[-1] + 1])

    def packed(self) -> np.ndarray:
        """The entries appended to the brake's parameter vector: n, the times, the speeds."""
        return np.concatenate([[float(self.times.size)], self.times, self.speeds])

    @classmethod
    def from_packed(cls, tail: np.ndarray) -> "SpeedProfile":
        n = int(tail[0])
        return cls(tail[1 : 1 + n], tail[1 + n : 1 + 2 * n])

    @classmethod
    def from_csv(cls, path: str | Path) -> "SpeedProfile":
        """Read a profile file (module doc); a bad file raises a one-line
        :class:`ParameterError` naming the file and the row."""
        path = Path(path)
        try:
            lines = path.read_text().splitlines()
        except FileNotFoundError:
            raise ParameterError(f"speed profile {path}: no such file") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise ParameterError(f"speed profile {path}: cannot read it ({exc.__class__.__name__})") from None
        rows = [(i + 1, line) for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")]
        if not rows:
            raise ParameterError(f"speed profile {path}: empty (expected a header 't [s], v [km/h]' and knots)")
        row, header = rows[0]
        time_unit, speed_unit = _header_units(path, row, header)
        t_scale = to_si(f"1 {time_unit}", name=f"speed profile {path}, row {row}: time unit", si_unit="s")
        v_scale = to_si(f"1 {speed_unit}", name=f"speed profile {path}, row {row}: speed unit", si_unit="m/s")
        times, speeds = [], []
        for row, line in rows[1:]:
            cells = _cells(line)
            if len(cells) != 2:
                raise ParameterError(f"speed profile {path}, row {row}: expected two columns t, v, got {len(cells)}")
            try:
                t, v = float(cells[0]), float(cells[1])
            except ValueError:
                raise ParameterError(f"speed profile {path}, row {row}: {line.strip()!r} is not two numbers") from None
            if not (math.isfinite(t) and math.isfinite(v)):
                raise ParameterError(f"speed profile {path}, row {row}: t and v must be finite numbers")
            if v < 0:
                raise ParameterError(f"speed profile {path}, row {row}: speed {v:g} {speed_unit} is negative")
            if times and not t * t_scale > times[-1]:
                raise ParameterError(f"speed profile {path}, row {row}: time {t:g} {time_unit} does not increase")
            times.append(t * t_scale)
            speeds.append(v * v_scale)
        if len(times) < 2:
            raise ParameterError(f"speed profile {path}: needs at least two knots below the header, got {len(times)}")
        return cls(np.array(times), np.array(speeds), source=f"speed profile {path}")


def _cells(line: str) -> list[str]:
    sep = "," if "," in line else (";" if ";" in line else None)
    return [c.strip() for c in (line.split(sep) if sep else line.split())]


def _header_units(path: Path, row: int, header: str) -> tuple[str, str]:
    cells = _cells(header)
    units = [re.search(r"[\[(]\s*([^\])]+?)\s*[\])]", c) for c in cells]
    if len(cells) != 2 or not all(units):
        raise ParameterError(f"speed profile {path}, row {row}: expected a header naming t and v with their units, "
                             f"e.g. 't [s], v [km/h]'; got {header.strip()!r}")  # fmt: skip
    return units[0].group(1), units[1].group(1)
