"""Matrix models (brakevib.model.matrix): the model file's every form and every fault, the
paper's brake written as a matrix model against the built-in brake (right-hand side,
Jacobian, steady sliding, critical pressures, eigenvalues, a run), and the flutter of
Hoffmann's two-DOF mode-coupling oscillator against its closed form."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from brakevib import BrakeParameters, FrictionLaw
from brakevib.errors import ParameterError
from brakevib.model import get_system, load_model
from brakevib.model.matrix import read_model
from brakevib.model.matrix.layout import unpack
from brakevib.simulation import simulate_system
from brakevib.stability.onset import critical_value
from brakevib.stability.problem import StabilityProblem
from brakevib.units import KMH
from matrix_fixtures import brake, paper  # noqa: F401 (fixtures)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PAPER = EXAMPLES / "paper-6dof.toml"
HOFFMANN = EXAMPLES / "hoffmann-2dof.toml"
RNG = np.random.default_rng(15)


def _rows(matrix) -> str:
    return "[" + ", ".join("[" + ", ".join(repr(float(x)) for x in row) + "]" for row in matrix) + "]"


def six_dof_toml(P: BrakeParameters) -> str:
    """The consistent 6-DOF brake (MODEL.md) of parameters ``P`` as a model file, written
    here from the equations: M, C, K diagonal, the contacts' springs and dampers in their
    blocks, load +p on y1 and -p on y3."""
    M = np.diag([P.m1, P.m1, P.m2, P.m2, P.m3, P.m3])
    C = np.diag([P.c1, 0.0, P.c2x, P.c2y, P.c3, 0.0])
    K = np.diag([P.k1, 0.0, P.k2x, P.k2y, P.k3, 0.0])
    friction = f'{{ law = "cubic", mu_s = {P.mu_s!r}, mu_m = {P.mu_m!r}, v_m = {P.v_m!r} }}'
    contacts = "".join(f"""
[[contact]]
name = "{name}"
normal = {{ {a} = 1.0, {b} = -1.0 }}
tangential = {{ {pad} = 1.0, x2 = -1.0 }}
stiffness = {k!r}
damping = {c!r}
friction = {friction}
""" for name, a, b, pad, k, c in (("12", "y1", "y2", "x1", P.k12, P.c12), ("23", "y2", "y3", "x3", P.k23, P.c23)))
    return f"""
name = "six"
dofs = ["x1", "y1", "x2", "y2", "x3", "y3"]
mass = {_rows(M)}
damping = {_rows(C)}
stiffness = {_rows(K)}
load = {{ y1 = 1.0, y3 = -1.0 }}
speed = {P.speed!r}
pressure = {P.pressure!r}
""" + contacts


DISTINCT = BrakeParameters(m1=0.11, m2=7.3, m3=0.16, k1=2.1e7, k3=2.9e7, k2x=2.3e7, k2y=3.1e7, k12=3.7e7, k23=4.3e7,
                           c1=250.0, c3=330.0, c2x=270.0, c2y=310.0, c12=450.0, c23=530.0, mu_s=0.6, mu_m=0.33,
                           v_m=21.0, pressure=5200.0, speed=13.0)  # fmt: skip
"""Values distinct everywhere, so that a swapped symbol or contact cannot hide."""

LAWS = [FrictionLaw.of("cubic", "sgn"), FrictionLaw.of("cubic", "tanh", eps=0.05), FrictionLaw.of("decaying", "sgn",
        delta=0.08), FrictionLaw.of("decaying", "tanh", eps=0.05, delta=0.08)]  # fmt: skip


@pytest.fixture(scope="module")
def distinct(tmp_path_factory):
    path = tmp_path_factory.mktemp("six") / "six.toml"
    path.write_text(six_dof_toml(DISTINCT))
    return load_model(path)


def _states(z_eq, count=4):
    """Random states about steady sliding: displacements of 0.1 mm, velocities of 0.3 m/s
    (each contact's vr stays away from zero at 40 km/h or so)."""
    return [z_eq + np.concatenate([RNG.normal(0, 1e-4, 6), RNG.normal(0, 0.3, 6)]) for _ in range(count)]


# -- the paper's brake ------------------------------------------------------------------


def test_the_shipped_paper_model_is_table_1_as_written_from_the_equations(tmp_path):
    path = tmp_path / "six.toml"
    path.write_text(six_dof_toml(BrakeParameters()))
    written, shipped = read_model(path), read_model(PAPER)
    for name in ("mass", "damping", "stiffness", "load"):
        assert np.array_equal(getattr(written, name), getattr(shipped, name)), name
    assert (written.speed, written.pressure) == (shipped.speed, shipped.pressure) == (40 * KMH, 4000.0)
    assert written.contacts[1].__dict__.keys() == shipped.contacts[1].__dict__.keys()
    for a, b in zip(written.contacts, shipped.contacts):
        assert all(np.array_equal(getattr(a, k), getattr(b, k)) for k in a.__dict__), a.name


@pytest.mark.parametrize("law", LAWS, ids=lambda law: f"{law.law}-{law.treatment}")
@pytest.mark.parametrize("which", ["paper", "distinct"])
def test_rhs_jacobian_and_steady_sliding_equal_the_built_in_brake(brake, paper, distinct, law, which):
    system, params = (paper, BrakeParameters()) if which == "paper" else (distinct, DISTINCT)
    p = system.vector({}, friction=law)
    pb = brake.vector(dict(params.model_dump()), friction=law)
    z_eq = brake.steady_state(pb)
    np.testing.assert_allclose(system.steady_state(p), z_eq, rtol=1e-12, atol=0)
    for z in [z_eq] + _states(z_eq):
        f, fb, Jb = system.f(0.0, z, p), brake.f(0.0, z, pb), brake.jac(0.0, z, pb)
        terms = np.abs(Jb) @ np.abs(z) + np.abs(fb)  # the size of the terms each entry sums (0 at steady sliding)
        assert np.all(np.abs(f - fb) <= 1e-12 * terms)
        np.testing.assert_allclose(system.jac(0.0, z, p), Jb, rtol=1e-12, atol=0)


@pytest.mark.parametrize("t", [0.3, 1.0, 2.0])
def test_a_braking_stop_equals_the_built_in_brakes_in_every_kernel(brake, paper, t):
    """At 5 m/s and 5 m/s^2 (at rest at 1 s): before, at and after the stop, the
    right-hand side, the Jacobian, every mode's right-hand side (the stick forces hold
    d vr/dt = t . ddq - dv/dt = 0), contact values and energy integrands are the brake's."""
    p = paper.vector({"speed": 5.0, "pressure": 16000.0}, friction=FrictionLaw.of("cubic", "event"),
                     deceleration=5.0)  # fmt: skip
    pb = brake.vector({"speed": 5.0, "pressure": 16000.0}, friction=FrictionLaw.of("cubic", "event"),
                      deceleration=5.0)  # fmt: skip
    assert paper.record(p).attrs == brake.record(pb).attrs == {"stop_time_s": 1.0}
    assert paper.record(p).breakpoints == brake.record(pb).breakpoints == (1.0,)
    z_eq = brake.steady_state(brake.vector({"speed": 5.0, "pressure": 16000.0}))
    ours, theirs = paper.contacts, brake.contacts
    for z in _states(z_eq, 2):
        np.testing.assert_allclose(paper.f(t, z, p), brake.f(t, z, pb), rtol=1e-9, atol=1e-9 * np.max(np.abs(
            brake.f(t, z, pb))))  # fmt: skip
        np.testing.assert_allclose(paper.jac(t, z, p), brake.jac(t, z, pb), rtol=1e-12, atol=0)
        for modes in itertools.product((-1, 0, 1), repeat=2):
            modes = np.array(modes, dtype=np.int64)
            results = []
            for cs, q in ((ours, p), (theirs, pb)):
                dz, power, out, grad = np.empty(12), np.empty(5), np.empty((2, 3)), np.empty((2, 3, 12))
                cs.rhs(t, z, q, modes, dz)
                cs.power(t, z, q, modes, power)
                cs.contact(t, z, q, modes, out, grad)
                results.append((dz, power, out))
            for a, b in zip(*results):
                np.testing.assert_allclose(a, b, rtol=0, atol=1e-9 * np.max(np.abs(b)))
            if modes[0] == 0:  # contact 12 holds: its vr does not change
                grad_vr = np.zeros(12)
                grad_vr[6], grad_vr[8] = 1.0, -1.0
                dv = -5.0 if t < 1.0 else 0.0
                assert abs(grad_vr @ results[0][0] - dv) < 1e-9 * np.max(np.abs(results[0][0]))


@pytest.mark.parametrize("speed_kmh", [10.0, 40.0, 80.0])
def test_critical_pressures_equal_the_built_in_brake(brake, paper, speed_kmh):
    onsets = [critical_value(StabilityProblem(s), "pressure", 1000.0, 100_000.0, fixed={"speed": speed_kmh})
              for s in (paper, brake)]  # fmt: skip
    assert onsets[1].critical_value is not None
    assert onsets[0].critical_value == pytest.approx(onsets[1].critical_value, rel=1e-9)
    assert onsets[0].frequency_hz == pytest.approx(onsets[1].frequency_hz, rel=1e-9)


def test_eigenvalues_at_4_kn_and_40_kmh_equal_the_built_in_brake(brake, paper):
    ours, theirs = (np.sort_complex(StabilityProblem(s).modes().eigenvalues) for s in (paper, brake))
    assert np.max(np.abs(ours - theirs)) <= 1e-9 * np.max(np.abs(theirs))


def test_the_run_defaults_from_the_modes_are_the_built_in_brakes(brake, paper):
    ours, theirs = paper.settings, brake.settings  # from the slowest and the fastest mode (system.run_settings)
    for name in ("dt", "transient", "duration", "span", "sample_rate", "window", "amplitude", "align", "atol"):
        assert getattr(ours, name) == pytest.approx(getattr(theirs, name), rel=1e-12), name


@pytest.mark.parametrize("treatment", ["sgn", "tanh"])
def test_a_run_equals_the_built_in_brake(brake, paper, treatment):
    """0.2 s of fixed-step RK4 from rest at 20 kN, 40 km/h, past the onset (13.9 kN): the
    flutter grows to x2 = 3.8 mm while both pads still slide."""
    law = FrictionLaw.of("cubic", treatment)
    z0 = np.zeros(12)  # the load step from rest
    runs = [simulate_system(s, s.vector({"pressure": 20_000.0}, friction=law), z0, duration=0.2, dt=1e-5,
                            sample_rate=10_000.0, states=[z0]) for s in (paper, brake)]  # fmt: skip
    ours, theirs = (np.stack([run[name].values for name in brake.state_names], axis=1) for run in runs)
    assert np.max(np.abs(theirs[:, 2])) > 3e-3  # grown from 0.28 mm at 4 kN
    assert np.all(np.abs(ours - theirs) <= 1e-9 * np.max(np.abs(theirs), axis=0))
    for ours_vr, theirs_vr in (("vr_12", "vr1"), ("vr_23", "vr3")):
        np.testing.assert_allclose(runs[0][ours_vr].values, runs[1][theirs_vr].values, rtol=1e-9)


# -- Hoffmann, Fischer & Gaul (2002) ------------------------------------------------------


def test_hoffmann_flutter_friction_coefficient_against_the_closed_form():
    """m q'' + c q' + K(mu) q = ..., K(mu) = [[k11, k12 - mu k3], [k21, k22 + k3]], M = m I,
    C = c I. With omega^2 the eigenvalues of K(mu)/m, each lambda solves
    lambda^2 + (c/m) lambda + omega^2 = 0. Past the merging of the two modes omega^2 =
    a +- i b with a = (k11 + k22 + k3)/2m, b = sqrt(-D)/2m, D = (k11 - k22 - k3)^2 +
    4 k21 (k12 - mu k3); lambda = -c/2m + s, s^2 = c^2/4m^2 - omega^2. Re s = c/2m (the
    onset) with s = x + i y needs x^2 - y^2 = c^2/4m^2 - a and 2 x y = -b: y^2 = a and
    b^2 = c^2 a / m^2, i.e. -D = 2 c^2 (k11 + k22 + k3) / m, so that

        mu_c = [k12 + ((k11 - k22 - k3)^2 + 2 c^2 (k11 + k22 + k3) / m) / (4 k21)] / k3,

    at the frequency sqrt(a) / 2 pi (lambda = +- i y). Undamped: the classic
    mu_c = [k12 + (k11 - k22 - k3)^2 / (4 k21)] / k3."""
    model = read_model(HOFFMANN)
    (k11, k12), (k21, k22) = model.stiffness
    m, c, k3 = model.mass[0, 0], model.damping[0, 0], model.contacts[0].k
    # the stiffness is the two inclined springs' (the file's comment): k1 = 1e6, k2 = 5e5 N/m at 30 and 150 deg
    e = [np.array([math.cos(math.radians(a)), math.sin(math.radians(a))]) for a in (30.0, 150.0)]
    np.testing.assert_allclose(model.stiffness, 1e6 * np.outer(e[0], e[0]) + 5e5 * np.outer(e[1], e[1]), rtol=1e-12)
    assert np.array_equal(model.mass, m * np.eye(2)) and np.array_equal(model.damping, c * np.eye(2))
    closed = (k12 + ((k11 - k22 - k3) ** 2 + 2 * c * c * (k11 + k22 + k3) / m) / (4 * k21)) / k3
    onset = critical_value(StabilityProblem(get_system(str(HOFFMANN))), "mu_m", 0.1, 1.0)
    assert onset.critical_value == pytest.approx(closed, rel=1e-9)
    assert onset.frequency_hz == pytest.approx(math.sqrt((k11 + k22 + k3) / (2 * m)) / (2 * math.pi), rel=1e-9)
    assert (k12 + (k11 - k22 - k3) ** 2 / (4 * k21)) / k3 == pytest.approx(1 / math.sqrt(3), rel=1e-12)


# -- the System of a model file -------------------------------------------------------------


def test_a_model_file_is_a_system_by_its_absolute_path(paper):
    assert paper.origin == str(PAPER.resolve()) and get_system(paper.origin) is paper
    assert paper.parameter_size == len(paper.pack()) == len(paper.vector({})) > len(paper.parameter_names)
    assert paper.state_names[:3] == ("x1", "y1", "x2") and paper.state_names[6] == "dx1"
    assert paper.quantity("speed").display_unit == "km/h" and paper.settings.coordinate == "x2"


@pytest.mark.parametrize("path", [PAPER, HOFFMANN], ids=["paper", "hoffmann"])
def test_the_default_step_is_stable_for_rk4_where_a_run_goes(path):
    from brakevib.integrate import check_step
    from brakevib.simulation import visited_states

    system = get_system(str(path))
    p = system.vector({})
    dt = system.settings.dt
    check_step(system, p, visited_states(system, p, np.zeros(system.dimension)), dt)  # raises StepSizeError if not
    lam = np.linalg.eigvals(system.jac(0.0, system.steady_state(p), p))
    assert 0.08 < dt * np.max(np.abs(lam)) <= 0.2  # 0.2 / |fastest eigenvalue| rounded down to 1, 2, 5 x 10^k


def test_each_contact_keeps_its_law_unless_one_is_chosen():
    system = get_system(str(HOFFMANN))
    codes = lambda law: unpack(system.vector({}, friction=law))["codes"].tolist()  # noqa: E731
    coulomb, coulomb_tanh, cubic = FrictionLaw.of("coulomb", "sgn").code, FrictionLaw.of("coulomb", "tanh").code, 0
    assert codes(None) == codes(FrictionLaw.of(treatment="auto")) == [coulomb]
    assert codes(FrictionLaw.of(treatment="tanh")) == [coulomb_tanh]
    assert codes(FrictionLaw.of("cubic", "sgn")) == [cubic]
    from brakevib.cli.options import friction_choice

    assert not friction_choice(None, "tanh", None, None, {}).law_given
    assert friction_choice("cubic", None, None, None, {}).law_given
    from brakevib.simulation import run_attrs

    attrs = run_attrs(system, system.vector({}), FrictionLaw.of(treatment="sgn"))  # what a run records
    assert (attrs["friction_law"], attrs["friction_model"]) == ("coulomb", "sgn")
    p = system.vector({"mu_m": 0.4, "contact_stiffness": 6e5})
    assert (p[system.parameter_names.index("mu_m_belt")], p[system.parameter_names.index("k_belt")]) == (0.4, 6e5)


def test_steady_sliding_opens_a_unilateral_contact_that_would_pull(tmp_path):
    (tmp_path / "m.toml").write_text("""
dofs = ["y", "x"]
mass = [[2.0, 0.0], [0.0, 1.0]]
stiffness = [[1000.0, 0.0], [0.0, 500.0]]
load = { y = 1.0 }
speed = 1.0
pressure = 30.0
[[contact]]
name = "a"
normal = { y = 1.0 }
tangential = { x = 1.0 }
stiffness = 2000.0
unilateral = true
friction = { law = "coulomb", mu_m = 0.5 }
[[contact]]
name = "b"
normal = { y = -1.0 }
tangential = { x = 1.0 }
stiffness = 4000.0
unilateral = true
friction = { law = "coulomb", mu_m = 0.5 }
""")
    system = load_model(tmp_path / "m.toml")
    p = system.vector({})
    z = system.steady_state(p)
    y = 30.0 / 3000.0  # contact b would pull: open, so (k + k_a) y = p
    np.testing.assert_allclose(z, [y, 0.5 * 2000.0 * y / 500.0, 0.0, 0.0], rtol=1e-14)
    assert np.max(np.abs(system.f(0.0, z, p))) < 1e-12
    moving = z + np.array([1e-4, 2e-4, 0.3, -0.2])  # b still open (N_b < 0), a pressed
    J = system.jac(0.0, moving, p)
    assert J[2, 0] == -(1000.0 + 2000.0) / 2.0  # the open contact adds no stiffness
    np.testing.assert_allclose(J, _numerical_jacobian(system, moving, p), rtol=1e-6, atol=1e-6 * np.max(np.abs(J)))


# -- the file's forms and faults ------------------------------------------------------------

INLINE = """
dofs = ["a", "b", "c"]
mass = [[2.0, 0.5, 0.0], [0.5, 3.0, 0.25], [0.0, 0.25, 1.5]]
damping = [[3.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.25]]
stiffness = [[4000.0, -1000.0, 0.0], [-1000.0, 3000.0, 0.0], [0.0, 0.0, 2500.0]]
load = [0.0, 1.0, 0.0]
speed = 2.0
[[contact]]
normal = { b = 1.0, c = -0.5 }
tangential = [1.0, 0.0, 0.75]
stiffness = 1e4
friction = { law = "cubic", mu_s = 0.5, mu_m = 0.3, v_m = 4.0 }
"""


def _write(directory: Path, text: str, name: str = "m.toml") -> Path:
    path = directory / name
    path.write_text(text)
    return path


@pytest.fixture
def forms(tmp_path):
    """The inline model's matrices and vectors as files of every kind."""
    import scipy.io
    import scipy.sparse

    model = read_model(_write(tmp_path, INLINE, "inline.toml"))
    np.save(tmp_path / "M.npy", model.mass)
    np.savez(tmp_path / "model.npz", C=model.damping, other=np.eye(3))
    scipy.io.mmwrite(tmp_path / "K.mtx", scipy.sparse.coo_matrix(model.stiffness), precision=17)
    np.save(tmp_path / "n.npy", model.contacts[0].normal)
    scipy.io.mmwrite(tmp_path / "t.mtx", model.contacts[0].tangential[:, None], precision=17)
    return tmp_path, model


def test_every_matrix_and_vector_form_reads_the_same_model(forms):
    directory, inline = forms
    text = (INLINE.replace('mass = [[2.0, 0.5, 0.0], [0.5, 3.0, 0.25], [0.0, 0.25, 1.5]]', 'mass = "M.npy"')
            .replace("damping = [[3.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.25]]", 'damping = "model.npz:C"')
            .replace("stiffness = [[4000.0, -1000.0, 0.0], [-1000.0, 3000.0, 0.0], [0.0, 0.0, 2500.0]]",
                     'stiffness = "K.mtx"')
            .replace("load = [0.0, 1.0, 0.0]", "load = { b = 1.0 }")
            .replace("normal = { b = 1.0, c = -0.5 }", 'normal = "n.npy"')
            .replace("tangential = [1.0, 0.0, 0.75]", 'tangential = "t.mtx"'))  # fmt: skip
    assert text.count('"') >= 12
    files = load_model(_write(directory, text, "files.toml"))
    ours = load_model(directory / "inline.toml")
    assert np.array_equal(files.vector({}), ours.vector({}))
    z = RNG.normal(size=6)
    assert np.array_equal(files.f(0.0, z, files.vector({})), ours.f(0.0, z, ours.vector({})))
    # the kernels' equations against M q'' + C q' + K q = p l - N n + mu N t, written out
    p = ours.vector({"pressure": 700.0})
    q, dq = z[:3], z[3:]
    c = inline.contacts[0]
    N = c.k * c.normal @ q
    vr = c.tangential @ dq - 2.0
    mu = -0.5 * np.sign(vr) + 1.5 * 0.2 / 4.0 * vr - 0.5 * 0.2 / 4.0**3 * vr**3
    force = 700.0 * inline.load - N * c.normal + mu * N * c.tangential - inline.damping @ dq - inline.stiffness @ q
    np.testing.assert_allclose(ours.f(0.0, z, p)[3:], np.linalg.solve(inline.mass, force), rtol=1e-12)
    J = ours.jac(0.0, z, p)
    assert np.max(np.abs(J - _numerical_jacobian(ours, z, p))) < 1e-5 * np.max(np.abs(J))


def _numerical_jacobian(system, z, p, h=1e-7):
    return np.array([(system.f(0, z + h * e, p) - system.f(0, z - h * e, p)) / (2 * h) for e in np.eye(z.size)]).T


def test_a_pickled_npy_is_refused(forms):
    directory, _ = forms
    np.save(directory / "evil.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    refused = r"^model file \S*m\.toml: mass: 'evil\.npy' holds pickled objects: refused"
    with pytest.raises(ParameterError, match=refused):
        read_model(_write(directory, INLINE.replace("mass = [[2.0, 0.5, 0.0], [0.5, 3.0, 0.25], [0.0, 0.25, 1.5]]",
                                                    'mass = "evil.npy"')))  # fmt: skip


BAD = [
    ("mass = [[2.0, 0.5, 0.0], [0.5, 3.0, 0.25], [0.0, 0.25, 1.5]]", "mass = [[2.0, 0.0], [0.0, 3.0]]",
     r"mass: the inline matrix has shape \(2, 2\), expected \(3, 3\) for the 3 dofs"),
    ("mass = [[2.0, 0.5, 0.0], [0.5, 3.0, 0.25], [0.0, 0.25, 1.5]]",
     "mass = [[2.0, 0.5, 0.0], [0.5, -3.0, 0.25], [0.0, 0.25, 1.5]]", r"mass: is not positive-definite"),
    ("mass = [[2.0, 0.5, 0.0], [0.5, 3.0, 0.25], [0.0, 0.25, 1.5]]",
     "mass = [[2.0, 0.4, 0.0], [0.5, 3.0, 0.25], [0.0, 0.25, 1.5]]", r"mass: is not symmetric"),
    ("normal = { b = 1.0, c = -0.5 }", "normal = { b = 1.0, z = -0.5 }",
     r"contact 'c1'.normal: 'z' is not in dofs \(a, b, c\)"),
    ("stiffness = [[4000.0, -1000.0, 0.0]", "stiffness = [[4000.0, nan, 0.0]",
     r"stiffness: the inline matrix has a non-finite entry nan at \(0, 1\)"),
    ('load = [0.0, 1.0, 0.0]', 'load = "missing.npz:l"', r"load: no file '.*missing\.npz'"),
    ('load = [0.0, 1.0, 0.0]', 'load = "model.npz:l"', r"load: 'model\.npz:l': no array 'l' in it; it holds C, other"),
    ('load = [0.0, 1.0, 0.0]', 'load = "junk.npy"', r"load: cannot read 'junk\.npy'"),
    ('load = [0.0, 1.0, 0.0]', 'load = "K.mtx"', r"load: 'K\.mtx' has shape \(3, 3\), expected \(3,\)"),
    ('dofs = ["a", "b", "c"]', 'dofs = ["a", "b", "da"]', r"dofs: 'da' is also the name of the velocity of 'a'"),
    ('dofs = ["a", "b", "c"]', 'dofs = ["a", "b", "a"]', r"dofs: 'a' is named twice"),
    ("speed = 2.0", "sped = 2.0", r"sped: unknown key; known: name, description"),
    ("speed = 2.0", "", r"speed: missing"),
    ("stiffness = 1e4", "stiffness = 1e4\nstifness = 3.0", r"contact\[0\].stifness: unknown key"),
    ('mu_m = 0.3, v_m = 4.0 }', 'mu_m = 0.3 }',
     r"contact 'c1'.friction.v_m: missing \(the cubic law needs mu_s, mu_m, v_m\)"),
    ('law = "cubic"', 'law = "stribeck"',
     r"contact 'c1'.friction.law: 'stribeck': expected one of cubic, decaying, coulomb"),
    ('stiffness = 1e4', 'stiffness = -1e4', r"contact 'c1'.stiffness: -10000.0 must be > 0"),
]  # fmt: skip


@pytest.mark.parametrize("old, new, message", BAD, ids=[m.split(":")[0] + f"-{i}" for i, (_, _, m) in enumerate(BAD)])
def test_a_bad_file_is_one_line_naming_the_key_file_and_matrix(forms, old, new, message):
    directory, _ = forms
    (directory / "junk.npy").write_bytes(b"not an array at all")
    assert old in INLINE
    with pytest.raises(ParameterError, match=r"^model file \S*m\.toml: " + message) as error:
        read_model(_write(directory, INLINE.replace(old, new, 1)))
    assert "\n" not in str(error.value)


def test_an_unreadable_or_missing_model_file_is_one_line(tmp_path):
    with pytest.raises(ParameterError, match=r"^model file \S*nothing\.toml: no such file$"):
        get_system(str(tmp_path / "nothing.toml"))
    with pytest.raises(ParameterError, match=r"^model file \S*m\.toml: not valid TOML"):
        read_model(_write(tmp_path, "dofs = [\n"))


def test_an_ensemble_runs_the_longer_parameter_vectors(paper):
    """The ensemble engine takes a matrix model's vectors (System.parameter_size long) and
    runs each trajectory as one run alone does."""
    from brakevib.ensemble.run import run_ensemble
    from brakevib.integrate import integrate

    P = np.stack([paper.vector({"pressure": f}) for f in (4000.0, 20_000.0)])
    Z0 = np.zeros((2, 12))
    result = run_ensemble(paper, P, Z0, 1e-5, 2000, threads=1)
    for p, final in zip(P, result.final_state):
        alone = integrate(paper, p, np.zeros(12), 0.02, dt=1e-5).states[-1]
        np.testing.assert_allclose(final, alone, rtol=1e-12, atol=1e-12 * np.max(np.abs(alone)))
    with pytest.raises(ParameterError, match=rf"expected \(2, {paper.parameter_size}\)"):
        run_ensemble(paper, P[:, :16], Z0, 1e-5, 10, threads=1)
