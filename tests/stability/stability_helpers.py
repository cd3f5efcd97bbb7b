"""Measurements shared by the stability tests: the growth rate and frequency of a
decaying or growing oscillation, read from its interpolated peaks; a large system's map
row by row against its dense map."""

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


def count_answers(monkeypatch) -> dict:
    """How many points the rows' families of a large system's maps answer from here on
    (:mod:`brakevib.stability.lowrank`), and how many they refuse (the dense path's)."""
    from brakevib.stability import lowrank

    count = {"answered": 0, "refused": 0}
    eigenvalues = lowrank.AffineFamily.eigenvalues

    def counted(self, *args):
        z = eigenvalues(self, *args)
        count["answered" if z is not None else "refused"] += 1
        return z

    monkeypatch.setattr(lowrank.AffineFamily, "eigenvalues", counted)
    return count


def dense_map(monkeypatch, *args):
    """:func:`~brakevib.stability.maps.stability_map` of ``args`` point by point, from the
    dense eigenvalues."""
    from brakevib.stability import maps, stability_map

    with monkeypatch.context() as m:
        m.setattr(maps, "STRUCTURED_DIMENSION", 10**9)  # every point alone, its dense eigenvalues
        return stability_map(*args)


def map_tolerance(problem, name1, name2, ds):
    """Per point: how far apart two backward-stable methods may put the least stable
    eigenvalue, relative to it: 1e-9, or more where its condition number kappa (left and
    right eigenvectors) times the rounding of the balanced Jacobian (LAPACK's eigenvalues
    balance it first) is more, as near a lock-in."""
    import scipy.linalg
    from brakevib.stability.lowrank import EPS

    out = np.empty(ds.max_real.shape)
    for j, b in enumerate(ds[name2].values):
        for i, a in enumerate(ds[name1].values):
            J = scipy.linalg.matrix_balance(problem.linearise({name1: a, name2: b})[0], permute=False)[0]
            lam, left, right = scipy.linalg.eig(J, left=True)
            k = int(np.argmax(lam.real))
            kappa = np.linalg.norm(left[:, k]) * np.linalg.norm(right[:, k]) / abs(left[:, k].conj() @ right[:, k])
            out[j, i] = max(1e-9, 100 * kappa * EPS * np.linalg.norm(J) / abs(lam[k]))
    return out


def assert_maps_agree(problem, structured, dense, name1, name2):
    """Two maps (``name1`` along, ``name2`` across) agree to :func:`map_tolerance` of
    ``problem``: the least stable mode, stability, the boundary and its frequency."""
    tol = map_tolerance(problem, name1, name2, dense)
    size = np.hypot(dense.max_real.values, 2 * np.pi * dense.frequency.values)
    assert np.all(np.abs(structured.max_real.values - dense.max_real.values) <= tol * size)
    assert np.all(np.abs(structured.frequency.values - dense.frequency.values) <= tol * size / (2 * np.pi))
    assert np.all(np.abs(structured.damping_ratio.values - dense.damping_ratio.values) <= 2 * tol)
    assert np.array_equal(structured.unstable.values, dense.unstable.values)
    found = np.isfinite(dense.boundary.values)
    assert np.array_equal(np.isfinite(structured.boundary.values), found) and found.any()
    np.testing.assert_allclose(structured.boundary.values[found], dense.boundary.values[found], rtol=1e-9)
    np.testing.assert_allclose(structured.boundary_frequency.values[found], dense.boundary_frequency.values[found],
                               rtol=1e-9)  # fmt: skip
