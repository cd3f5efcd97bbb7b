"""The passes of a basin run, its runner and progress hooks, independence of how the
ensemble is cut, and the Dataset's schema (what the CLI, the store and the figures read)."""

from __future__ import annotations

import numpy as np
import pytest
from basin_fixtures import HOPF_SUBCRITICAL, hopf_radii, rk4_alone

from brakevib.basins import KINDS, Sampler, basin_settings, basins, identify, summary
from brakevib.ensemble.executor import run_sweep
from brakevib.model import get_system


@pytest.fixture(scope="module")
def hopf():
    return get_system("hopf")


@pytest.fixture(scope="module")
def settings(hopf):
    # 25 time units of record: at least 4 maxima of a cycle of period 2 pi (the rule needs min_samples = 4)
    return basin_settings(hopf, dt=0.05, duration=50.0, transient=25.0, max_duration=100.0)


def numerical_boundary(hopf, p, r_u, dt):
    """The radius of RK4's own unstable cycle at step dt (a circle: RK4 keeps the normal
    form's rotation symmetry), by bisection on where a start ends after 300 time units;
    it differs from r_u by O(dt^4)."""
    lo, hi = 0.9 * r_u, 1.1 * r_u
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        end = rk4_alone(hopf, p, [mid, 0.0], dt, int(300 / dt))
        lo, hi = (mid, hi) if np.hypot(*end) < r_u else (lo, mid)
    assert hi - lo < 1e-14 and abs(lo / r_u - 1) < 1e-4
    return lo


def starts(mu, boundary=None):
    r_u, _ = hopf_radii(mu)
    b = r_u if boundary is None else boundary
    radii = np.array([0.3 * r_u, b * (1 - 1e-10), b * (1 + 1e-10), 1.05, 0.9 * r_u, 1.3, 0.2, r_u * (1 + 1e-2), 0.7])
    angle = np.linspace(0.0, 2 * np.pi, radii.size, endpoint=False)
    angle[1:3] = 0.0
    return np.column_stack([radii * np.cos(angle), radii * np.sin(angle)])


def test_passes_runner_and_progress(hopf, settings):
    p = hopf.vector({**HOPF_SUBCRITICAL, "mu": -0.12})
    Z0 = starts(-0.12, numerical_boundary(hopf, p, hopf_radii(-0.12)[0], settings.dt))
    labels, fractions = [], []

    def runner(spec, label):
        labels.append((label, spec.size, spec.t0))
        return spec.run()

    members = identify(hopf, np.tile(p, (len(Z0), 1)), Z0, settings, runner=runner, progress=fractions.append)
    assert labels[0] == ("pass0", len(Z0), 0.0) and len({label for label, _, _ in labels}) == len(labels)
    passes = [(label, t0) for label, _, t0 in labels if not label.startswith("stability")]
    assert passes == [(f"extend{k}" if k else "pass0", k * settings.duration) for k in range(len(passes))]
    # after each pass one member of each new group of cycles checks the cycle's stability
    checks = [(label, size, t0) for label, size, t0 in labels if label.startswith("stability")]
    assert checks[0] == ("stability0", 2, settings.duration)  # the stable cycle; the two on the unstable one
    assert fractions[0] == 0.0 and fractions[-1] == 1.0 and fractions == sorted(fractions)
    kinds = [KINDS[k] for k in members.kind]
    # the two starts 1e-10 from the unstable cycle (23 e-folds of its growth rate 0.2, 115 time units) are still undecided after max_duration
    assert kinds[1] == kinds[2] == "undetermined"
    assert members.time[1] == members.time[2] == settings.max_duration
    assert [kinds[i] for i in (0, 4, 6)] == ["steady"] * 3 and [kinds[i] for i in (3, 5, 7, 8)] == ["periodic"] * 4


def test_the_split_does_not_matter(hopf, settings):
    """The members are the same, bit for bit, when every pass runs in chunks of 8."""
    p = hopf.vector({**HOPF_SUBCRITICAL, "mu": -0.12})
    Z0 = np.concatenate([starts(-0.12), starts(-0.12)[::-1] * 0.97])
    P = np.tile(p, (len(Z0), 1))
    whole = identify(hopf, P, Z0, settings)
    chunked = identify(hopf, P, Z0, settings, runner=lambda spec, label: run_sweep(spec, chunk_size=8)[0])
    for name in ("kind", "period", "amplitude", "features", "final_state", "time"):
        assert np.array_equal(getattr(whole, name), getattr(chunked, name), equal_nan=True), name


def test_dataset_schema(hopf, settings):
    mus = np.array([-0.2, -0.1])
    sampler = Sampler("box", (("x", -1.0, 1.0), ("y", -1.0, 1.0)), grid=3)
    ds = basins(hopf, (hopf.quantity("mu"), mus), HOPF_SUBCRITICAL, {}, sampler, 1, settings)
    assert dict(ds.sizes) == {"value": 2, "sample": 9, "state": 2, "attractor": 2}
    assert ds["value"].attrs == {"name": "mu", "units": "", "long_name": "bifurcation parameter mu"}
    for name in ("kind", "label", "period", "amplitude", "time"):
        assert ds[name].dims == ("value", "sample"), name
    for name in ("initial_state", "final_state"):
        assert ds[name].dims == ("value", "sample", "state")
    for name in ("fraction", "ci_low", "ci_high", "count", "attractor_period", "attractor_amplitude"):
        assert ds[name].dims == ("value", "attractor"), name
    assert ds["attractor_kind"].dims == ("attractor",)
    assert ds["kind"].dtype == np.int8 and ds["kind"].attrs["kinds"] == list(KINDS)
    assert ds.attrs["grid"] == 3 and ds.attrs["image_states"] == ["x", "y"] and ds.attrs["system"] == "hopf"
    # the 3 x 3 image's centre is the origin: steady at both values; the corners go to the cycle
    kinds = np.array(KINDS)[ds["kind"].values]
    assert kinds[:, 4].tolist() == ["steady", "steady"] and set(kinds[:, [0, 2, 6, 8]].ravel()) == {"periodic"}
    assert np.array_equal(ds["count"].sum("attractor").values, [9, 9])
    out = summary(ds)
    assert out["quantity"] == "mu" and [b["value"] for b in out["basins"]] == [-0.2, -0.1]
    ids = {a["kind"]: a["id"] for b in out["basins"] for a in b["attractors"]}
    assert ds["label"].values[0, 4] == ids["steady"] and ds["label"].values[1, 0] == ids["periodic"]
    single = basins(hopf, None, {**HOPF_SUBCRITICAL, "mu": -0.2}, {}, sampler, 1, settings)
    assert single.sizes["value"] == 1 and summary(single)["basins"][0]["value"] is None
    assert np.array_equal(single["kind"].values[0], ds["kind"].values[0])
