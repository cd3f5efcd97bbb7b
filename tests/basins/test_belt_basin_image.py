"""A 2-D basin image of the belt with the decaying law in its bistable range against the
unstable cycle that ``periodic-orbit`` shoots (issue 16): the boundary between steady
sliding's basin and the stick-slip cycle's lies on the cycle, within the grid spacing.

At 3.5 m/s (docs/periodic.md: Hopf point 2.24866 m/s, subcritical; the unstable sliding
cycle grazes at 4.9968 m/s) steady sliding and the stick-slip cycle coexist; the image is
a grid of starts over (q, dq) around steady sliding, run with the ``auto`` switching of
the contact's modes; the cycle is an independent computation (shooting, Floquet
multiplier 1.54 > 1: it repels)."""

from __future__ import annotations

import numpy as np
import pytest
from basin_fixtures import DECAYING_BELT

from brakevib.basins import KINDS, Sampler, basin_settings, basins
from brakevib.basins.cycles import unstable_cycle
from brakevib.model import get_system
from brakevib.model.friction import FrictionLaw
from brakevib.stability import StabilityProblem

SPEED = 3.5
GRID = 19
HALF = 4.2
"""The image: GRID x GRID cells over q_s +- HALF m, dq +- HALF m/s (the cycle's half-range is 3.14 m)."""


@pytest.fixture(scope="module")
def image():
    belt = get_system("belt")
    values = {**DECAYING_BELT, "belt_speed": SPEED}
    options = {"friction": FrictionLaw.of("decaying", "auto")}
    p = belt.vector(values, **options)
    q_s = belt.steady_state(p)[0]
    box = (("q", q_s - HALF, q_s + HALF), ("dq", -HALF, HALF))
    # steady sliding decays at 0.0137 1/s: records of 17.5 s halves see it decay (ratio 0.79 < 0.8); the cycle
    # repels at ln(1.54) / 6.29 s = 0.069 1/s, so starts near it need the extension passes. dt = 0.05 s: at 0.1 s
    # a step that crosses into positive slip evaluates the negative-slip law past its pole at vr = 1 / delta and
    # jumps (a start at (q_s + 2.85 m, -3.95 m/s) of a 41 x 41 image then decays to steady sliding)
    settings = basin_settings(belt, dt=0.05, duration=45.0, transient=10.0, max_duration=240.0)
    ds = basins(belt, None, values, options, Sampler("box", box, grid=GRID), 0, settings)
    cycle = unstable_cycle(StabilityProblem(belt, values, friction="decaying"))
    return ds, box, cycle


def cells(points, box):
    """States (n, 2) in the image's cell coordinates: cell (i, j) has its centre at (i, j)."""
    (_, q_lo, q_hi), (_, v_lo, v_hi) = box
    return np.column_stack([(points[:, 0] - q_lo) / (q_hi - q_lo) * GRID - 0.5,
                            (points[:, 1] - v_lo) / (v_hi - v_lo) * GRID - 0.5])  # fmt: skip


def distance_to_polyline(points, curve):
    """The distance of each point to the closed polyline ``curve`` (m, 2)."""
    a, b = curve, np.roll(curve, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("pmk,mk->pm", points[:, None, :] - a[None], ab) / np.einsum("mk,mk->m", ab, ab), 0.0, 1.0)
    nearest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - nearest, axis=2).min(axis=1)


def inside(points, curve):
    """Whether each point lies inside the closed polyline ``curve`` (crossing number)."""
    a, b = curve, np.roll(curve, -1, axis=0)
    x, y = points[:, :1], points[:, 1:]
    straddles = (a[None, :, 1] > y) != (b[None, :, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        at = a[None, :, 0] + (y - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (b[None, :, 1] - a[None, :, 1])
    return (straddles & (x < at)).sum(axis=1) % 2 == 1


def test_the_image_holds_steady_sliding_and_stick_slip(image):
    ds, _, cycle = image
    kinds = ds["kind"].values[0]
    steady, stick_slip, undetermined = (KINDS.index(k) for k in ("steady", "stick-slip", "undetermined"))
    assert set(kinds) <= {steady, stick_slip, undetermined}
    # a few starts far out (|dq| > 3.4 m/s, past the belt's speed) may be left undetermined by the engine (1 of 361
    # measured; 8 of 441 on a 21 x 21 image): no verdict, not a third attractor
    assert (kinds == undetermined).sum() <= 0.05 * kinds.size
    # the stick-slip cycle is larger than the unstable one it surrounds
    amplitude = ds["attractor_amplitude"].values[0][list(ds["attractor_kind"].values).index("stick-slip")]
    assert amplitude > cycle.amplitude("q")


def test_the_basin_boundary_is_the_unstable_cycle(image):
    ds, box, cycle = image
    kind = ds["kind"].values[0]
    centres = cells(ds["initial_state"].values[0], box)
    assert np.allclose(centres, np.column_stack([np.tile(np.arange(GRID), GRID), np.repeat(np.arange(GRID), GRID)]))
    curve = cells(cycle.states, box)
    # the image: +1 steady sliding's basin, -1 the stick-slip cycle's, 0 no verdict (undetermined)
    side = np.where(kind == KINDS.index("steady"), 1, np.where(kind == KINDS.index("stick-slip"), -1, 0))
    side = side.reshape(GRID, GRID)  # the first state (q) fastest: side[j_dq, i_q]
    # a boundary cell: decided, with a 4-neighbour decided the other way
    across = side[:, :-1] * side[:, 1:] < 0, side[:-1, :] * side[1:, :] < 0
    edge = np.zeros((GRID, GRID), dtype=bool)
    edge[:, :-1] |= across[0]
    edge[:, 1:] |= across[0]
    edge[:-1, :] |= across[1]
    edge[1:, :] |= across[1]
    edge = edge.ravel()
    # every boundary cell lies within one grid spacing of the cycle (its neighbour of the other basin lies across
    # it; measured 0.97 cells; 0.95 on a 21 x 21 image, where the cycle scaled by 1.05 or 0.95 about its centre gives
    # 1.27 and 1.31)
    assert distance_to_polyline(centres[edge], curve).max() <= 1.0
    # and the cycle passes through boundary cells all round: every point of it within a spacing of one (0.68)
    gaps = np.linalg.norm(curve[:, None, :] - centres[edge][None], axis=2).min(axis=1)
    assert gaps.max() <= 1.0
    # away from the cycle, inside is steady sliding's basin and outside is not (measured: every decided cell on
    # its side, the nearest 0.015 cells from the cycle; the undetermined ones far out)
    far = distance_to_polyline(centres, curve) > 1.0
    within = inside(centres, curve)
    assert np.all(side.ravel()[far & within] == 1)
    assert np.all(side.ravel()[far & ~within] <= 0)
    assert (far & within).sum() > 100 and (side.ravel()[far & ~within] == -1).sum() > 100
