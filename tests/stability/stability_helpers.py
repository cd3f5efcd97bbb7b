"""Measurements shared by the stability tests: the growth rate and frequency of a
decaying or growing oscillation, read from its interpolated peaks."""

from __future__ import annotations

import numpy as np


def peaks(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Times and heights of the local maxima of ``x``, refined by a parabola through each
    sampled maximum and its two neighbours."""
    i = np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:])) + 1
    a, b, c = x[i - 1], x[i], x[i + 1]
    shift = 0.5 * (a - c) / (a - 2 * b + c)
    dt = t[1] - t[0]
    return t[i] + shift * dt, b - 0.25 * (a - c) * shift


def rate_and_frequency(t: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    """(growth rate [1/s], frequency [Hz]) of an oscillation about zero: a straight line
    through log(peak height) against peak time, and the mean spacing of the peaks."""
    tp, hp = peaks(t, x)
    keep = hp > 0
    tp, hp = tp[keep], hp[keep]
    slope = np.polyfit(tp, np.log(hp), 1)[0]
    frequency = (tp.size - 1) / (tp[-1] - tp[0])
    return float(slope), float(frequency)
