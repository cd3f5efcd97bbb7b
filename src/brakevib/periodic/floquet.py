"""Floquet multipliers of a periodic orbit and what they say.

The multipliers are the eigenvalues of the monodromy matrix M (the linearised return
after one period). An autonomous cycle always has the *trivial* multiplier 1 (a
perturbation along the orbit only shifts the phase); the others decide stability: the
cycle is asymptotically stable when all of them lie inside the unit circle (Floquet
theory; Seydel 2010, Sec. 7.4). Along a branch, a real multiplier through +1 marks a
fold (or a branch point), through -1 a period doubling, and a complex pair through the
unit circle a torus (Neimark-Sacker) bifurcation (Kuznetsov 2004, Ch. 5).

A stick phase forgets the perturbation of the sticking contact's velocity, so a
stick-slip cycle has multipliers exactly 0 (Leine & Nijmeijer 2004, Ch. 7).
"""

from __future__ import annotations

import numpy as np

REAL_TOLERANCE = 1e-7
"""A multiplier whose imaginary part is below this fraction of its modulus is real."""


def multipliers(monodromy: np.ndarray) -> np.ndarray:
    """The Floquet multipliers, largest modulus first."""
    mu = np.linalg.eigvals(np.asarray(monodromy, dtype=float))
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def split_trivial(mu: np.ndarray) -> tuple[complex, np.ndarray]:
    """(the trivial multiplier: the one nearest 1, the others in their order)."""
    mu = np.asarray(mu)
    k = int(np.argmin(np.abs(mu - 1.0)))
    return complex(mu[k]), np.delete(mu, k)


def is_stable(mu: np.ndarray, tolerance: float = 1e-6) -> bool:
    """All multipliers but the trivial one inside |mu| < 1 - tolerance."""
    _, others = split_trivial(mu)
    return bool(others.size == 0 or np.max(np.abs(others)) < 1.0 - tolerance)


def exponents(mu: np.ndarray, period: float) -> np.ndarray:
    """Floquet exponents log(mu) / T [1/time] (complex; -inf for a multiplier 0)."""
    with np.errstate(divide="ignore"):
        return np.log(np.asarray(mu, dtype=complex)) / period


def _is_real(m: complex) -> bool:
    return abs(m.imag) <= REAL_TOLERANCE * max(abs(m), 1e-300)


def counts(mu: np.ndarray) -> dict[str, int]:
    """How many nontrivial multipliers lie beyond the unit circle, by where they leave
    it: real above +1 (``fold``), real below -1 (``period-doubling``), complex pairs
    (``torus``). A change of a count between two points of a branch is a bifurcation."""
    _, others = split_trivial(mu)
    out = {"fold": 0, "period-doubling": 0, "torus": 0}
    for m in others:
        if abs(m) <= 1.0:
            continue
        if _is_real(m):
            out["fold" if m.real > 0 else "period-doubling"] += 1
        elif m.imag > 0:
            out["torus"] += 1
    return out


def test_value(mu: np.ndarray, kind: str) -> float:
    """A continuous test function that vanishes at the bifurcation ``kind``: |m| - 1 of
    the nontrivial multiplier of that kind (real positive, real negative, complex)
    nearest the unit circle; nan when there is none."""
    _, others = split_trivial(mu)
    if kind == "fold":
        pick = [m for m in others if _is_real(m) and m.real > 0]
    elif kind == "period-doubling":
        pick = [m for m in others if _is_real(m) and m.real < 0]
    else:
        pick = [m for m in others if not _is_real(m)]
    if not pick:
        return float("nan")
    gaps = [abs(m) - 1.0 for m in pick]
    return float(min(gaps, key=abs))


def as_pairs(mu: np.ndarray) -> list[list[float]]:
    """The multipliers as [re, im] pairs (strict JSON has no complex numbers)."""
    return [[float(m.real), float(m.imag)] for m in np.asarray(mu, dtype=complex)]
