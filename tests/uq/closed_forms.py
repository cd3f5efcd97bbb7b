"""Closed forms the uq tests check against (imported by the test files; a conftest.py
here would shadow tests/conftest.py)."""

from __future__ import annotations

import math

import numpy as np

A, B = 7.0, 0.1


def ishigami(X: np.ndarray) -> np.ndarray:
    return np.sin(X[:, 0]) + A * np.sin(X[:, 1]) ** 2 + B * X[:, 2] ** 4 * np.sin(X[:, 0])


def ishigami_indices() -> tuple[np.ndarray, np.ndarray]:
    """Exact S1, ST of the Ishigami function on [-pi, pi]^3 (Ishigami & Homma 1990; Sobol'
    & Levitan 1999): f = f1(x1) + f2(x2) + f13(x1, x3) with partial variances
    V1 = (1 + b pi^4 / 5)^2 / 2 (E[x^4] = pi^4 / 5, E[sin^2] = 1/2), V2 = a^2 / 8
    (Var sin^2 = 3/8 - 1/4), V13 = b^2 pi^8 (1/9 - 1/25) / 2 (E[x^8] = pi^8 / 9), V3 = 0."""
    pi4 = math.pi**4
    V1 = 0.5 * (1 + B * pi4 / 5) ** 2
    V2 = A * A / 8
    V13 = 0.5 * B * B * pi4 * pi4 * (1 / 9 - 1 / 25)
    V = V1 + V2 + V13
    return np.array([V1, V2, 0.0]) / V, np.array([V1 + V13, V2, V13]) / V
