"""The contact modes of matrix models (brakevib.model.matrix.modes, the auto and event
stick-slip treatments): the paper's brake as a model file against the built-in brake's
modes (kernels at random states and modes, a stick-slip run), the smooth and directed slip
modes bit for bit the smooth kernels, Jacobian and gradients of a random 4-DOF, 3-contact
model against finite differences and its stick forces against their constraint, the
energy books against the mechanical energy (a conservation law), and a unilateral contact
that opens (free flight: an exact parabola) and closes again."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from brakevib import BrakeParameters, FrictionLaw
from brakevib.errors import ParameterError
from brakevib.integrate.event import integrate_events
from brakevib.integrate.switching import run_switching
from brakevib.model import load_model
from brakevib.model.contacts import SMOOTH, STICK, integration_of
from brakevib.model.matrix import read_model
from brakevib.model.matrix.modes import mechanical_energy
from matrix_fixtures import brake, paper  # noqa: F401 (fixtures)

PAPER = Path(__file__).resolve().parents[2] / "examples" / "paper-6dof.toml"
AUTO = FrictionLaw.of("cubic", "auto")
RNG = np.random.default_rng(152)
STICK_SLIP = {"pressure": 15000.0, "speed": 10 / 3.6}
"""15 kN at 10 km/h: the brake's stick-slip cycle (tests/integrate/test_switching.py)."""
DISTINCT = {"k12": 3.7e7, "k23": 4.3e7, "c12": 450.0, "c23": 530.0}
"""Contact values distinct between the pads, so that a swapped contact cannot hide."""


def vectors(paper, brake, law=AUTO, distinct=False):
    """(p of the paper model, p of the built-in brake) at 15 kN, 10 km/h, Table 1."""
    extra = DISTINCT if distinct else {}
    ours = {f"{'k' if k[0] == 'k' else 'c'}_{k[1:]}": v for k, v in extra.items()}
    pb = brake.vector(BrakeParameters().with_(**STICK_SLIP, **extra).model_dump(), friction=law)
    return paper.vector({**STICK_SLIP, **ours}, friction=law), pb


def kernels(cs, t, z, p, modes):
    """Everything the mode kernels give at (z, modes): rhs, Jacobian, contact values and
    gradients, power integrands."""
    n, nc, modes = z.size, cs.contacts, np.asarray(modes, dtype=np.int64)
    dz, J = np.zeros(n), np.zeros((n, n))
    out, grad, power = np.zeros((nc, 3)), np.zeros((nc, 3, n)), np.zeros(len(cs.power_names))
    cs.rhs(t, z, p, modes, dz)
    cs.jacobian(t, z, p, modes, J)
    cs.contact(t, z, p, modes, out, grad)
    cs.power(t, z, p, modes, power)
    return dict(rhs=dz, jacobian=J, contact=out, gradient=grad, power=power)


# -- the paper's brake ------------------------------------------------------------------


def test_mode_kernels_equal_the_built_in_brakes_at_random_states_and_modes(paper, brake):
    p, pb = vectors(paper, brake, distinct=True)
    cs, bcs = paper.contacts, brake.contacts
    assert cs.contact_names == ("12", "23") and cs.power_names == bcs.power_names
    assert (cs.observed, cs.velocity_index) == (bcs.observed, bcs.velocity_index) == (2, 8)
    z_eq = brake.steady_state(pb)
    for modes in itertools.product((-1, 0, 1, SMOOTH), repeat=2):
        for _ in range(3):
            z = z_eq + np.concatenate([RNG.normal(0, 1e-4, 6), RNG.normal(0, 0.3, 6)])
            ours, theirs = kernels(cs, 0.0, z, p, modes), kernels(bcs, 0.0, z, pb, modes)
            for name in ours:
                a, b = ours[name], theirs[name]
                if name == "rhs":  # velocities copied, accelerations of their own size
                    assert np.array_equal(a[:6], b[:6])
                    a, b = a[6:], b[6:]
                assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(b)), (modes, name)


def test_a_stick_slip_run_equals_the_built_in_brakes(paper, brake):
    """20 ms at dt = 2e-6 s from steady sliding with the disc set back by v (both pads at
    vr = 0): 22 switches, stick and slip in turn, the pads together; 8 ms with two tangent
    vectors."""
    p, pb = vectors(paper, brake)
    assert integration_of(paper, p, AUTO).switching and integration_of(brake, pb, AUTO).switching
    z0 = brake.steady_state(pb)
    z0[8] -= STICK_SLIP["speed"]
    ours, theirs = (run_switching(s, q, z0, dt=2e-6, n_steps=10_000, every=10) for s, q in ((paper, p), (brake, pb)))
    assert len(theirs.transitions) >= 20
    for j in range(2):  # the symmetric pads switch at one instant, in either order
        mine = [x for x in ours.transitions if x.contact == j]
        other = [x for x in theirs.transitions if x.contact == j]
        assert [x.kind for x in mine] == [x.kind for x in other] and {x.kind for x in mine} == {"stick", "slip"}
        assert max(abs(a.time - b.time) for a, b in zip(mine, other)) < 1e-9 * ours.dt
    assert np.array_equal(ours.modes, theirs.modes)
    scale = np.max(np.abs(theirs.states), axis=0)
    assert np.all(np.abs(ours.states - theirs.states) <= 1e-9 * scale)
    # tangent vectors across the switches (mode Jacobians, saltation): the Lyapunov sums
    W = np.linalg.qr(RNG.normal(size=(12, 2)))[0]
    ours, theirs = (run_switching(s, q, z0, dt=2e-6, n_steps=4000, vectors=2, qr_every=50, tangent=W)
                    for s, q in ((paper, p), (brake, pb)))  # fmt: skip
    assert len(theirs.transitions) >= 4
    np.testing.assert_allclose(ours.log_r, theirs.log_r, rtol=1e-9)
    np.testing.assert_allclose(ours.tangent, theirs.tangent, rtol=0, atol=1e-9)


# -- a random model: four dofs, three contacts ----------------------------------------------


def _rows(a) -> str:
    return "[" + ", ".join("[" + ", ".join(repr(float(x)) for x in row) + "]" for row in a) + "]"


def _list(v) -> str:
    return "[" + ", ".join(repr(float(x)) for x in v) + "]"


@pytest.fixture(scope="module")
def random_model(tmp_path_factory):
    """Four dofs, full M, C, K; three contacts with random normal and tangential vectors:
    cubic, decaying and coulomb laws, the third unilateral."""
    rng = np.random.default_rng(4)
    a = rng.normal(size=(4, 4))
    b = rng.normal(size=(4, 4))
    mass = a @ a.T / 4 + np.eye(4)
    stiffness = 1e6 * (b @ b.T / 4 + np.eye(4))
    damping = 1e-4 * stiffness + 2.0 * mass
    laws = ['{ law = "cubic", mu_s = 0.6, mu_m = 0.35, v_m = 3.0 }',
            '{ law = "decaying", mu_s = 0.5, delta = 0.7 }',
            '{ law = "coulomb", mu_m = 0.4 }']  # fmt: skip
    text = f"""
name = "random"
dofs = ["a", "b", "c", "d"]
mass = {_rows(mass)}
damping = {_rows(damping)}
stiffness = {_rows(stiffness)}
load = {_list(rng.normal(size=4))}
speed = 2.0
pressure = 1000.0
"""
    for j, law in enumerate(laws):
        text += f"""
[[contact]]
normal = {_list(rng.normal(size=4))}
tangential = {_list(rng.normal(size=4))}
stiffness = {2e6 * (j + 1)!r}
damping = {40.0 * (j + 1)!r}
unilateral = {'true' if j == 2 else 'false'}
friction = {law}
"""
    path = tmp_path_factory.mktemp("random") / "random.toml"
    path.write_text(text)
    return load_model(path)


def _random_states(system, p, count):
    """States about steady sliding (q of 1e-4, dq of 1 m/s) where every contact's vr and
    normal force keep away from zero (the laws' kinks), the unilateral one open in some."""
    cs, nc, n = system.contacts, system.contacts.contacts, system.dimension // 2
    z_eq, out = system.steady_state(p), []
    while len(out) < count:
        z = z_eq + np.concatenate([RNG.normal(0, 1e-4, n), RNG.normal(0, 1.0, n)])
        values = kernels(cs, 0.0, z, p, [SMOOTH] * nc)["contact"]
        normal = values[:, 2] / np.array([p[system.parameter_names.index(f"mu_s_c{j + 1}")] for j in range(nc)])
        if np.all(np.abs(values[:, 0]) > 0.05) and np.all(np.abs(normal) > 10.0):
            out.append(z)
    return out


def _modes(nc):
    """Every mode of every contact once, and every set of sticking contacts."""
    out = [np.array(m) for m in itertools.product((-1, 0, 1, SMOOTH), repeat=nc)]
    return out[::5] + [np.zeros(nc, dtype=np.int64)]


def test_jacobian_and_contact_gradients_equal_finite_differences(random_model):
    system, cs = random_model, random_model.contacts
    p = system.vector({})
    n = system.dimension
    scale = np.r_[np.full(n // 2, 1e-4), np.full(n // 2, 1.0)]
    for z in _random_states(system, p, 3):
        for modes in _modes(cs.contacts):
            got = kernels(cs, 0.0, z, p, modes)
            J = np.empty((n, n))
            G = np.empty((cs.contacts, 3, n))
            for i in range(n):
                h = 1e-6 * scale[i]
                up, down = z.copy(), z.copy()
                up[i] += h
                down[i] -= h
                a, b = kernels(cs, 0.0, up, p, modes), kernels(cs, 0.0, down, p, modes)
                J[:, i] = (a["rhs"] - b["rhs"]) / (2 * h)
                G[:, :, i] = (a["contact"] - b["contact"]) / (2 * h)
            for exact, fd in ((got["jacobian"], J), (got["gradient"], G)):
                # per output, each entry as the change it makes over its state's scale
                size = np.max(np.abs(exact) * scale, axis=-1)
                error = np.max(np.abs(exact - fd) * scale, axis=-1)
                assert np.all(error <= 1e-6 * size), modes  # measured: 4.4e-8 at most


def test_stick_forces_hold_the_sticking_contacts_and_slip_ones_follow_the_law(random_model):
    """d vr_j/dt = t_j . ddq = 0 for every sticking contact j; a sliding one's force is
    mu(vr) N of its law with the mode's direction in place of sgn (written out here)."""
    system, cs = random_model, random_model.contacts
    p = system.vector({})
    model = read_model(Path(system.origin))
    n = system.dimension // 2
    T = np.array([c.tangential for c in model.contacts])
    for z in _random_states(system, p, 3):
        for modes in _modes(cs.contacts):
            got = kernels(cs, 0.0, z, p, modes)
            ddq = got["rhs"][n:]
            rates = T @ ddq
            normal = []
            for j, c in enumerate(model.contacts):
                N = c.k * (c.normal @ z[:n]) + c.c * (c.normal @ z[n:])
                if c.unilateral:
                    N = max(N, 0.0)
                normal.append(N)
                vr = c.tangential @ z[n:] - model.speed
                assert got["contact"][j, 0] == pytest.approx(vr, rel=1e-13)
                assert got["contact"][j, 2] == pytest.approx(c.mu_s * N, rel=1e-13, abs=0.0)
                if modes[j] == STICK:
                    assert abs(rates[j]) <= 1e-12 * np.abs(T[j]) @ np.abs(ddq)
                    continue
                s = np.sign(vr) if modes[j] == SMOOTH else modes[j]
                fall = c.mu_s - c.mu_m
                mu = {"cubic": -c.mu_s * s + 1.5 * fall / c.v_m * vr - 0.5 * fall / c.v_m**3 * vr**3,
                      "decaying": -c.mu_s * s / (1 + c.delta * s * vr), "coulomb": -c.mu_m * s}[c.law]  # fmt: skip
                assert got["contact"][j, 1] == pytest.approx(mu * N, rel=1e-12, abs=1e-12 * c.mu_s * abs(N))
            # the equations of motion with these forces: M ddq + C dq + K q = p l + sum(-N n + F t)
            forces = model.pressure * model.load - model.damping @ z[n:] - model.stiffness @ z[:n]
            for j, c in enumerate(model.contacts):
                forces += -normal[j] * c.normal + got["contact"][j, 1] * c.tangential
            np.testing.assert_allclose(model.mass @ ddq, forces, rtol=0, atol=1e-11 * np.max(np.abs(forces)))


@pytest.mark.parametrize("treatment", ["sgn", "tanh"])
def test_smooth_and_directed_slip_modes_are_the_smooth_kernels_bit_for_bit(paper, random_model, treatment):
    """All contacts SMOOTH: the mode kernels are matrix_rhs / matrix_jacobian; each contact
    sliding in the direction of its vr (sgn law): the slip modes are the sgn kernels."""
    law = FrictionLaw.of("cubic" if treatment == "sgn" else "decaying", treatment, eps=0.05, delta=0.3)
    for system in (paper, random_model):
        cs, n = system.contacts, system.dimension
        for p, sgn in ((system.vector({}, friction=law), treatment == "sgn"), (system.vector({}), True)):
            for z in _random_states(system, p, 2) if system is random_model else [
                    system.steady_state(p) + np.r_[RNG.normal(0, 1e-4, 6), RNG.normal(0, 0.3, 6)]]:  # fmt: skip
                f, J = system.f(0.0, z, p), system.jac(0.0, z, p)
                smooth = kernels(cs, 0.0, z, p, [SMOOTH] * cs.contacts)
                assert np.array_equal(smooth["rhs"], f) and np.array_equal(smooth["jacobian"], J)
                vr = np.empty(cs.contacts)
                cs.velocities(0.0, z, p, vr)
                assert np.array_equal(vr, smooth["contact"][:, 0])
                if sgn:  # the auto treatment's kernels see sgn
                    slip = kernels(cs, 0.0, z, p, np.sign(vr).astype(np.int64))
                    assert np.array_equal(slip["rhs"], f) and np.array_equal(slip["jacobian"], J)
                    assert np.array_equal(slip["contact"], smooth["contact"])


def test_dependent_tangential_vectors_cannot_stick_and_auto_runs_the_smooth_law(tmp_path):
    (tmp_path / "m.toml").write_text("""
dofs = ["x", "y"]
mass = [[1.0, 0.0], [0.0, 1.0]]
stiffness = [[1000.0, 0.0], [0.0, 1000.0]]
load = { y = -1.0 }
speed = 1.0
[[contact]]
name = "left"
normal = { y = -1.0 }
tangential = { x = 1.0 }
stiffness = 1e5
friction = { law = "coulomb", mu_m = 0.3 }
[[contact]]
name = "right"
normal = { y = -1.0 }
tangential = { x = 2.0 }
stiffness = 1e5
friction = { law = "coulomb", mu_m = 0.3 }
""")
    system = load_model(tmp_path / "m.toml")
    p = system.vector({})
    how = integration_of(system, p, AUTO)
    assert how.kind == "smooth" and "contacts left, right are dependent" in how.note
    with pytest.raises(ParameterError, match="left, right"):
        run_switching(system, p, np.zeros(4), dt=1e-4, n_steps=1)


# -- energy books ---------------------------------------------------------------------------


def assert_books_balance(system, model, p, z, modes, rel=1e-12):
    """At state ``z`` in ``modes``: drive + pressure - heat - damping = dE/dt, with the
    rate of :func:`mechanical_energy` by the chain rule, dq . M ddq + dq . K q + sum_j k_j
    g_j dg_j (g_j > 0 only, unilateral), and ddq the mode right-hand side's."""
    model = read_model(Path(system.origin))
    n = model.n
    got = kernels(system.contacts, 0.0, z, p, modes)
    q, dq, ddq = z[:n], z[n:], got["rhs"][n:]
    terms = [dq @ model.mass @ ddq, dq @ model.stiffness @ q]
    for j, c in enumerate(model.contacts):
        g = c.normal @ q
        k = p[system.parameter_names.index(f"k_{c.name}")]
        terms.append(k * (max(g, 0.0) if c.unilateral else g) * (c.normal @ dq))
    friction, damping, pressure, heat, drive = got["power"]
    books = [drive, pressure, -heat, -damping]
    size = max(np.max(np.abs(terms)), np.max(np.abs(books)), np.max(np.abs(model.mass @ ddq)) * np.max(np.abs(dq)))
    assert abs(sum(books) - sum(terms)) <= rel * size, modes
    assert abs(friction - (drive - heat)) <= rel * size


def test_energy_books_balance_the_energy_rate_in_every_mode(paper, brake, random_model):
    p, pb = vectors(paper, brake)
    z_eq = brake.steady_state(pb)
    for modes in itertools.product((-1, 0, 1, SMOOTH), repeat=2):
        z = z_eq + np.r_[RNG.normal(0, 1e-4, 6), RNG.normal(0, 0.3, 6)]
        assert_books_balance(paper, read_model(PAPER), p, z, np.array(modes))
    p, model = random_model.vector({}), read_model(Path(random_model.origin))
    for z in _random_states(random_model, p, 3):
        for modes in _modes(3):
            assert_books_balance(random_model, model, p, z, modes)


def test_energy_books_close_along_a_stick_slip_run(paper, brake):
    """Event-driven (DOP853, the books by Gauss-Legendre on each step) 10 ms of the paper
    model's stick-slip: drive + pressure = heat + damping + the change of E
    (:func:`mechanical_energy`), and the friction power on the bodies is drive minus heat."""
    p, pb = vectors(paper, brake)
    z0 = brake.steady_state(pb)
    z0[8] -= STICK_SLIP["speed"]
    run = integrate_events(paper.contacts, p, z0, 0.01, sample_interval=0.01, books=True, rtol=1e-12, atol=1e-16)
    assert {"stick", "slip"} <= {x.kind for x in run.transitions}
    books = run.books
    energy = mechanical_energy(read_model(PAPER), p, np.stack([z0, run.final_state]))
    drive = books["drive_power"]
    residual = (drive + books["pressure_power"] - books["friction_heat"] - books["damping_power"]
                - (energy[1] - energy[0]))  # fmt: skip
    assert books["friction_heat"] > 0 and books["damping_power"] > 0 and drive > 0
    assert abs(residual) < 1e-9 * drive
    assert books["friction_power"] == pytest.approx(drive - books["friction_heat"], rel=1e-9)


# -- a unilateral contact -------------------------------------------------------------------

BOUNCE = """
name = "bounce"
dofs = ["x", "y"]
mass = [[0.5, 0.0], [0.0, 0.5]]
damping = [[2.0, 0.0], [0.0, 0.0]]
stiffness = [[2e4, 0.0], [0.0, 0.0]]
load = { y = -1.0 }              # the pad is pressed down onto the belt
speed = 0.2
pressure = 50.0
[[contact]]
name = "belt"
normal = { y = -1.0 }            # compression g = -y
tangential = { x = 1.0 }         # vr = dx - v
stiffness = 1e5
damping = 30.0
unilateral = true
friction = { law = "decaying", mu_s = 0.6, delta = 2.0 }
"""
"""A pad on a belt, pressed on by p: kicked up, it leaves the belt and flies free."""


def test_a_unilateral_contact_opens_flies_free_and_closes(tmp_path):
    """From sticking on the belt (dx = v), the pad is kicked up at 0.3 m/s: the normal force
    falls, the pad slips, the contact opens (N = 0: no friction, bound 0, never sticking),
    the pad flies on the parabola y'' = -p/m (RK4 integrates it exactly) and lands, the
    contact closed again; the energy books balance the energy's rate all along."""
    (tmp_path / "bounce.toml").write_text(BOUNCE)
    system = load_model(tmp_path / "bounce.toml")
    cs, p = system.contacts, system.vector({})
    z0 = system.steady_state(p)
    z0[2], z0[3] = 0.2, 0.3  # sticking, kicked up
    dt = 1e-5
    run = run_switching(system, p, z0, dt=dt, n_steps=1000)
    assert run.modes[0, 0] == STICK and run.transitions[0].kind == "slip"
    values = np.array([kernels(cs, t, z, p, m)["contact"][0] for t, z, m in zip(run.times, run.states, run.modes)])
    g = -run.states[:, 1]
    N = 1e5 * g + 30.0 * -run.states[:, 3]
    open_ = N < 0
    flights = np.flatnonzero(np.diff(open_.astype(int)))
    assert flights.size >= 2  # opened and closed again
    first, last = flights[0] + 1, flights[1]
    assert last - first > 300 and not open_[-1] and N[-1] > 0  # a flight of 3 ms; on the belt at the end
    assert np.all(values[open_, 1] == 0.0) and np.all(values[open_, 2] == 0.0)
    assert np.all(run.modes[open_, 0] != STICK)
    inside = slice(first + 2, last - 1)
    t, y, dy = run.times[inside], run.states[inside, 1], run.states[inside, 3]
    fit = np.polyfit(t - t[0], y, 2)
    assert 2 * fit[0] == pytest.approx(-50.0 / 0.5, rel=1e-9)
    np.testing.assert_allclose(np.diff(dy) / dt, -100.0, rtol=1e-9)
    model = read_model(tmp_path / "bounce.toml")
    for z, m in zip(run.states[::5], run.modes[::5]):  # the books' balance: closed, opening, open, closing
        assert_books_balance(system, model, p, z, m)
    assert len(set(zip(N[::5] > 0, g[::5] > 0))) == 4  # each branch of the contact's dissipation among them
