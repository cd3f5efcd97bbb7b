"""Complex eigenvalue analysis (CEA) of a linearised system: modes, their frequency,
growth rate, damping ratio and participation by coordinate.

This is what commercial brake-squeal tools do (Abaqus ``*Complex Frequency``, Nastran
SOL 107): linearise about steady sliding, z' = J z, and read the eigenvalues
lambda = sigma + i omega of J. A mode grows as exp(sigma t) and oscillates at
omega / 2 pi Hz; its damping ratio is zeta = -sigma / |lambda| (negative when unstable).
Complex conjugate pairs are one mode (kept with omega >= 0); a real eigenvalue is a
non-oscillating mode of its own (frequency 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import xarray as xr

NEUTRAL_TOLERANCE = 1e-9
"""A mode counts as unstable when sigma > NEUTRAL_TOLERANCE * |lambda|: eigenvalues
of a neutral (undamped) mode come out with round-off of about 1e-15 |lambda| in sigma."""


@dataclass(frozen=True)
class Mode:
    """One mode of the linearised system: eigenvalue and normalised eigenvector.

    ``participation`` maps each coordinate to its share of the mode shape,
    |phi_i|^2 / sum_j |phi_j|^2 over the coordinates (displacements of a mechanical
    system, every state otherwise); the shares add up to one.
    """

    eigenvalue: complex
    vector: np.ndarray = field(repr=False)
    participation: dict[str, float]
    unstable: bool

    @property
    def growth_rate(self) -> float:
        """sigma = Re lambda [1/s]: the mode grows as exp(sigma t)."""
        return float(self.eigenvalue.real)

    @property
    def frequency_hz(self) -> float:
        """|Im lambda| / 2 pi [Hz]."""
        return abs(float(self.eigenvalue.imag)) / (2 * math.pi)

    @property
    def damping_ratio(self) -> float:
        """zeta = -Re lambda / |lambda| (negative for an unstable mode)."""
        magnitude = abs(self.eigenvalue)
        return -self.growth_rate / magnitude if magnitude > 0 else 0.0

    def dominant(self, count: int = 2) -> list[tuple[str, float]]:
        """The ``count`` coordinates with the largest participation, largest first."""
        return sorted(self.participation.items(), key=lambda kv: -kv[1])[:count]

    def to_dict(self) -> dict:
        return {
            "frequency_hz": self.frequency_hz,
            "growth_rate": self.growth_rate,
            "damping_ratio": self.damping_ratio,
            "unstable": self.unstable,
            "eigenvalue": [float(self.eigenvalue.real), float(self.eigenvalue.imag)],
            "participation": {k: float(v) for k, v in self.participation.items()},
        }


@dataclass(frozen=True)
class ModalAnalysis:
    """All modes of one linearisation, ordered by frequency (then growth rate)."""

    modes: tuple[Mode, ...]
    eigenvalues: np.ndarray = field(repr=False)
    state: np.ndarray = field(repr=False)
    coordinates: tuple[str, ...]

    @property
    def least_stable(self) -> Mode:
        """The mode with the largest growth rate."""
        return max(self.modes, key=lambda m: m.growth_rate)

    @property
    def max_real(self) -> float:
        """Largest real part of all eigenvalues [1/s]; positive: steady sliding is unstable."""
        return float(np.max(self.eigenvalues.real))

    @property
    def stable(self) -> bool:
        return not any(m.unstable for m in self.modes)

    @property
    def unstable_modes(self) -> list[Mode]:
        return [m for m in self.modes if m.unstable]

    def to_dict(self) -> dict:
        """A JSON-ready summary: ``max_real``, ``frequency_hz`` and ``damping_ratio`` of the
        least stable mode, ``stable``, and every mode."""
        worst = self.least_stable
        return {
            "max_real": self.max_real,
            "frequency_hz": worst.frequency_hz,
            "damping_ratio": worst.damping_ratio,
            "stable": self.stable,
            "unstable_modes": len(self.unstable_modes),
            "modes": [m.to_dict() for m in self.modes],
        }

    def to_dataset(self, attrs: dict | None = None, *, rate_unit: str = "1/s", frequency_unit: str = "Hz") -> xr.Dataset:
        """Modes as a Dataset: dimension ``mode``, participation over ``coordinate``;
        growth rates in ``rate_unit``, frequencies in ``frequency_unit`` (the system's)."""
        import xarray as xr

        coords = {"mode": np.arange(len(self.modes)), "coordinate": list(self.coordinates)}
        data = {
            "frequency": ("mode", [m.frequency_hz for m in self.modes],
                          {"units": frequency_unit, "long_name": "frequency"}),
            "growth_rate": ("mode", [m.growth_rate for m in self.modes],
                            {"units": rate_unit, "long_name": "growth rate (real part of the eigenvalue)"}),
            "damping_ratio": ("mode", [m.damping_ratio for m in self.modes],
                              {"units": "", "long_name": "damping ratio"}),
            "unstable": ("mode", np.array([m.unstable for m in self.modes], dtype=np.int8),
                         {"units": "", "long_name": "mode grows (1) or not (0)"}),
            "participation": (("mode", "coordinate"),
                              [[m.participation[c] for c in self.coordinates] for m in self.modes],
                              {"units": "", "long_name": "share of the coordinate in the mode shape"}),
        }  # fmt: skip
        return xr.Dataset(data, coords=coords, attrs=dict(attrs or {}))


def mechanical_coordinates(J: np.ndarray) -> int | None:
    """n when J has the first-order form of an n-DOF mechanical system (dq/dt = v:
    J[:n, :n] = 0 and J[:n, n:] = I), else None."""
    size = J.shape[0]
    if size % 2:
        return None
    n = size // 2
    if np.array_equal(J[:n, :n], np.zeros((n, n))) and np.array_equal(J[:n, n:], np.eye(n)):
        return n
    return None


def modal_analysis(
    J: np.ndarray,
    state_names: tuple[str, ...] | list[str],
    state: np.ndarray | None = None,
    *,
    neutral_tolerance: float = NEUTRAL_TOLERANCE,
) -> ModalAnalysis:
    """Modes of z' = J z. Participation is over the displacements when J is mechanical
    (:func:`mechanical_coordinates`), over all states otherwise."""
    J = np.asarray(J, dtype=float)
    lam, vectors = np.linalg.eig(J)
    n = mechanical_coordinates(J)
    picked = slice(0, n) if n is not None else slice(None)
    coordinates = tuple(state_names)[picked]
    modes = []
    for k in range(lam.size):
        if lam[k].imag < 0:
            continue  # the conjugate partner carries the same mode
        phi = vectors[:, k]
        shares = np.abs(phi[picked]) ** 2
        total = shares.sum()
        shares = shares / total if total > 0 else shares
        unstable = bool(lam[k].real > neutral_tolerance * abs(lam[k]))
        participation = dict(zip(coordinates, map(float, shares)))
        modes.append(Mode(complex(lam[k]), phi / np.linalg.norm(phi), participation, unstable))
    modes.sort(key=lambda m: (m.frequency_hz, -m.growth_rate))
    return ModalAnalysis(tuple(modes), lam, np.zeros(J.shape[0]) if state is None else np.asarray(state), coordinates)


def least_stable(lam: np.ndarray) -> tuple[float, float, float]:
    """(largest real part [1/s], frequency [Hz] and damping ratio of that eigenvalue) of
    the eigenvalues ``lam``."""
    k = int(np.argmax(lam.real))
    re, im = float(lam[k].real), float(lam[k].imag)
    return re, abs(im) / (2 * math.pi), -re / abs(lam[k]) if abs(lam[k]) > 0 else 0.0


def largest_real_part(J: np.ndarray) -> tuple[float, float]:
    """(max Re lambda [1/s], frequency [Hz] of that eigenvalue): the cheap core of maps."""
    growth, frequency, _ = least_stable(np.linalg.eigvals(J))
    return growth, frequency
