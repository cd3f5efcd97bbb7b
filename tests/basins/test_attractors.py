"""Grouping, matching and the confidence intervals of basin fractions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from brakevib.analysis.proportions import wilson_interval
from brakevib.basins.attractors import CYCLE_RTOL, FEATURES, KINDS, Attractor, Members, group, match


def members(kinds, amplitude, period, reached=None):
    n = len(kinds)
    reached = np.zeros((n, 2)) if reached is None else np.asarray(reached, dtype=float)
    F = np.column_stack([amplitude, period, np.linalg.norm(reached, axis=1), np.ones(n), reached])
    assert F.shape[1] == len(FEATURES) + 2
    return Members(kind=np.array([KINDS.index(k) for k in kinds]), period=np.asarray(period, dtype=float),
                   amplitude=np.asarray(amplitude, dtype=float), features=F, final_state=reached,
                   time=np.ones(n))  # fmt: skip


def test_group_separates_cycles_equilibria_and_kinds():
    kinds = ["periodic"] * 4 + ["stick-slip"] * 2 + ["steady"] * 3 + ["divergent", "undetermined", "chaotic"]
    amplitude = [1.0, 1.01, 2.0, 2.02, 3.0, 3.0 * (1 + 0.5 * CYCLE_RTOL), 0.0, 0.0, 0.0, np.nan, 0.3, 1.5]
    period = [6.0, 6.02, 6.0, 6.01, 7.0, 7.0, np.nan, np.nan, np.nan, np.nan, np.nan, np.nan]
    reached = [[0, 0]] * 6 + [[0.0, 0.0], [0.0, 0.0], [0.5, 0.0]] + [[0, 0]] * 3
    m = members(kinds, amplitude, period, reached)
    labels, found = group(m, np.arange(len(kinds)))
    assert [a.kind for a in found] == ["steady", "steady", "periodic", "periodic", "stick-slip", "chaotic",
                                       "divergent", "undetermined"]  # fmt: skip
    assert [a.count for a in found] == [2, 1, 2, 2, 2, 1, 1, 1]
    assert labels.tolist() == [2, 2, 3, 3, 4, 4, 0, 0, 1, 6, 7, 5]
    assert sum(a.fraction for a in found) == pytest.approx(1.0)
    assert found[2].period_s == pytest.approx(6.01) and found[2].amplitude == pytest.approx(1.005)
    assert found[0].amplitude == 0.0 and math.isnan(found[0].period_s)
    assert found[4].ci == wilson_interval(2, 12)


def attractor(kind, amplitude=0.0, period=math.nan, reached=(0.0, 0.0), count=10):
    feature = (amplitude, period, float(np.linalg.norm(reached)), 1.0) + tuple(reached)
    return Attractor(-1, kind, count, count / 100, (0.0, 1.0), period, amplitude, feature)


def test_match_keeps_branches_through_grazing():
    """A hand-made sequence: steady sliding throughout; a periodic cycle that grazes into
    stick-slip (kind changes, id kept); a second equilibrium that appears (new id); the
    cycle vanishing and a different, far cycle appearing later (new id)."""
    values = [
        [attractor("steady"), attractor("periodic", 1.0, 6.0)],
        [attractor("periodic", 1.1, 6.05), attractor("steady")],
        [attractor("steady"), attractor("stick-slip", 1.2, 6.1), attractor("steady", reached=(0.8, 0.0))],
        [attractor("steady")],
        [attractor("periodic", 5.0, 2.0), attractor("steady")],
    ]
    ids = [[a.id for a in found] for found in match(values)]
    assert ids == [[0, 1], [1, 0], [0, 1, 2], [0], [3, 0]]


def test_match_keeps_an_id_across_a_value_where_the_attractor_is_missing():
    """An undetermined group (or a small basin no sample fell in) missing at one value
    keeps its id where it comes back; a cycle that comes back near its old features too."""
    values = [
        [attractor("steady"), attractor("undetermined"), attractor("stick-slip", 4.9, 3.6)],
        [attractor("steady"), attractor("stick-slip", 4.91, 3.6)],
        [attractor("undetermined"), attractor("stick-slip", 4.92, 3.6)],
        [attractor("stick-slip", 4.93, 3.6), attractor("steady")],
    ]
    ids = [[a.id for a in found] for found in match(values)]
    assert ids == [[0, 1, 2], [0, 2], [1, 2], [2, 0]]
