"""A disc brake from finite elements, reduced to a brakevib model file.

    python examples/fe_disc_brake.py --out DIR [--mesh coarse|fine]

writes ``DIR/fe-disc-brake.toml`` and its matrices (``.npy``), a model that every brakevib
command takes (``--model DIR/fe-disc-brake.toml``). It takes a few seconds.

**The disc** is an annular Kirchhoff plate (scikit-fem, Morley triangles: the lowest
order plate element, non-conforming, its frequencies converge as h^2 from below),
clamped at the hub (r = b) and free at the outer edge (r = a), steel, solid:

    a = 150 mm, b = 75 mm, h = 12 mm, E = 210 GPa, nu = 0.3, rho = 7850 kg/m^3,

on a polar mesh (``--mesh coarse``: 6 x 48 cells of two triangles, ``fine``: 12 x 96).
The mesh is invariant under rotations by one cell, so the modes with n nodal diameters
(n below half the cells around) come in *doublets*, pairs of equal frequency, cos(n
theta) and sin(n theta) alike, to round-off. Damping is Rayleigh's, C = alpha M + beta K
(0.5 % of critical at 1.7 kHz, 0.25 % at 5 kHz: a disc on its hub joint).

**The pads** (0.35 kg, one each side, centred at theta = 0 on the friction radius r_c =
125 mm) are rigid blocks with three degrees of freedom each: the normal translation u_i,
the tilt phi_i about the radial axis and the circumferential translation x_i (on the
abutment springs k_t of the anchor bracket). A floating caliper (3 kg, normal translation
zc, on its guide pins k_g) holds the top pad with its fingers (k_s, as two springs k_s/2
at the pad's ends); the bottom pad sits on the piston. The brake force p is the
hydraulic force between piston and caliper: it pushes the bottom pad up and pulls the
caliper, and with it the top pad, down, so that each pad presses the disc with p (but
for the guide pins' share, k_g zc, 0.3 %).

**The contacts**: each pad touches the disc at its leading and trailing ends, theta =
-/+ delta (delta = 29 degrees, contact points at s = r_c theta along the pad), four
contacts in all, each a spring k_c = 5e8 N/m (unilateral: it lifts off) with Coulomb
friction mu = 0.42 (the lock-in is near 0.40).
For the top pad (on the +z face) at theta_j,

    g_j  = w(r_c, theta_j) - u_1 - s_j phi_1                       (compression positive)
    vr_j = x_1' + (h/2) (1/r_c) dw'/dtheta (r_c, theta_j) - v     (pad minus disc surface)

since the face z = +h/2 of a Kirchhoff plate moves circumferentially by -(h/2) dw/ds;
for the bottom pad (on the -z face) both signs flip: g_j = u_2 + s_j phi_2 - w,
vr_j = x_2' - (h/2) (1/r_c) dw'/dtheta - v. So the normal vector n_j of a contact holds
w, the tangential one t_j the slope of w, at the contact. Friction acting on the disc's
faces, off its mid-plane, bends it: this follower moment couples modes that the normal
springs alone leave apart, the cos and sin members of a doublet and, the contacts being
points, doublets of different n (North 1972; Mottershead & Chan 1995; Kinkaid, O'Reilly &
Papadopoulos 2003, section 6). Here two modes near 2.85 kHz, in which the disc holds most
of the kinetic energy (the stiff pads mix its doublets of 0 to 4 nodal diameters into
them), 30 Hz apart without friction, merge as mu grows and one of them grows:
mode-coupling squeal. Without the offset (no slope in t) friction changes no eigenvalue:
the pads' circumferential motion does not feed back. The disc's rotation enters only as
the sliding speed v: its gyroscopic and convective terms, of the order of the rotation
speed (25 rad/s) over the frequencies (10^4 rad/s), are left out.

**The reduction**: the disc's finite-element coordinates are replaced by its normal modes
up to ``keep`` (20 kHz, twice the band of interest below 10 kHz), augmented with the
static deflections under the contact loads (w and dw/dtheta at the four points:
residual flexibility, so that the stiff contact springs see the disc's local compliance;
the modal truncation augmentation of Dickens, Nakagawa & Wittbrodt 1997), orthonormalised
and re-diagonalised (Rayleigh-Ritz in that basis): the disc coordinates of the model file
are modal (M = I, K diagonal, C diagonal), the pads' and the caliper's seven stay physical.

In the model file, the equations are brakevib's (``brakevib.model.matrix``):
M q'' + C q' + K q = p l + sum_j (-N_j n_j + mu N_j t_j), N_j = max(0, k_c g_j + c_c g_j').
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as sla

MESHES = {"coarse": (6, 48), "fine": (12, 96)}
"""Polar meshes: (cells across the annulus, cells around it), two triangles per cell."""

RUN = {"dt": 2e-6, "transient": 0.5, "duration": 0.1}
"""The model file's ``[run]`` [s]: RK4's step (|lambda| dt about 0.9 for the fastest mode,
the static corrections near 70 kHz, inside RK4's stability limit 2.8; 175 steps per period
of the 2.85 kHz squeal), the growth and saturation from a small perturbation (about 10
e-folds at 20-50 1/s), and the limit cycle recorded after it."""


@dataclass(frozen=True)
class DiscBrake:
    """The brake's dimensions and materials, SI (module docstring)."""

    outer_radius: float = 0.150
    hub_radius: float = 0.075
    thickness: float = 0.012
    young: float = 210e9
    poisson: float = 0.3
    density: float = 7850.0
    rayleigh: tuple[float, float] = (100.0, 2 * 0.001 / (2 * math.pi * 5000.0))
    """(alpha [1/s], beta [s]) of the disc's damping C = alpha M + beta K: damping ratios
    alpha / (2 omega) + beta omega / 2, 0.5 % at 1.7 kHz, 0.4 % at 2.8 kHz, 0.25 % at 5 kHz."""
    contact_radius: float = 0.125
    pad_half_angle: float = math.radians(29.0)
    pad_mass: float = 0.35
    pad_inertia: float = 0.35 * (2 * 0.125 * math.radians(29.0)) ** 2 / 12
    """About the radial axis through the pad's centre [kg m^2] (a bar of the pad's length)."""
    support_stiffness: float = 1e9
    """The caliper's fingers behind the top pad [N/m]."""
    support_damping: float = 50.0
    caliper_mass: float = 3.0
    guide_stiffness: float = 1e6
    """The caliper's guide pins [N/m] (it floats)."""
    guide_damping: float = 100.0
    abutment_stiffness: float = 2e7
    abutment_damping: float = 50.0
    contact_stiffness: float = 5e8
    """Per contact point [N/m] (two per pad)."""
    contact_damping: float = 20.0
    friction: float = 0.42
    speed: float = 3.3
    """Sliding speed at the friction radius [m/s] (about 30 km/h on a 0.3 m wheel)."""
    brake_force: float = 2000.0
    keep: float = 20e3
    """Disc modes kept by the reduction: those below this frequency [Hz]."""

    @property
    def rigidity(self) -> float:
        """The plate's bending stiffness D = E h^3 / (12 (1 - nu^2)) [N m]."""
        return self.young * self.thickness**3 / (12 * (1 - self.poisson**2))

    @property
    def contact_angles(self) -> tuple[float, float]:
        """Leading and trailing contact points of a pad [rad] (the disc turns towards +theta)."""
        return (-self.pad_half_angle, self.pad_half_angle)


CALIPER_DOFS = ("u1", "phi1", "x1", "u2", "phi2", "x2", "zc")
"""The pads' and the caliper's coordinates: normal translation [m], tilt [rad],
circumferential translation [m] of the top (1, on the +z face) and bottom (2) pad; the
caliper's normal translation [m]."""


# -- the disc: finite elements ---------------------------------------------------------


def annulus_mesh(brake: DiscBrake, cells: tuple[int, int]):
    """A polar mesh of the annulus b <= r <= a: ``cells`` = (across, around), each cell cut
    into two triangles the same way, so that a rotation by one cell maps it to itself."""
    from skfem import MeshTri

    across, around = cells
    r = np.linspace(brake.hub_radius, brake.outer_radius, across + 1)
    theta = 2 * np.pi * np.arange(around) / around
    R, T = np.meshgrid(r, theta, indexing="ij")
    points = np.array([(R * np.cos(T)).ravel(), (R * np.sin(T)).ravel()])
    i, j = np.meshgrid(np.arange(across), np.arange(around), indexing="ij")
    i, j = i.ravel(), j.ravel()
    node = lambda i, j: i * around + j % around  # noqa: E731
    a, b, c, d = node(i, j), node(i + 1, j), node(i + 1, j + 1), node(i, j + 1)
    triangles = np.hstack([np.array([a, b, c]), np.array([a, c, d])])
    return MeshTri(points, triangles)


@dataclass(frozen=True)
class Disc:
    """The disc's finite-element model with the hub clamped: stiffness ``K`` and mass
    ``M`` (sparse) over the free degrees of freedom ``free`` of the Morley ``basis``."""

    brake: DiscBrake
    basis: object
    free: np.ndarray
    K: sp.csr_matrix
    M: sp.csr_matrix

    @property
    def size(self) -> int:
        return self.K.shape[0]

    def point_rows(self, angles) -> tuple[np.ndarray, np.ndarray]:
        """Rows (len(angles), size) mapping the free dofs to w and to dw/dtheta at the
        friction radius and ``angles`` [rad]: the Morley field's value and gradient in the
        triangle that holds each point (the field is continuous only at the vertices, so
        a point is read in one triangle; on both meshes r_c = 125 mm is a ring of
        vertices, whose chords the points on the arc lie just outside of)."""
        r = self.brake.contact_radius
        angles = np.asarray(angles, dtype=float)
        x = np.array([r * np.cos(angles), r * np.sin(angles)])
        basis = self.basis
        cells = basis.mesh.element_finder(mapping=basis.mapping)(*x)
        local = basis.mapping.invF(x[:, :, None], tind=cells)
        value = np.zeros((angles.size, basis.N))
        slope = np.zeros((angles.size, basis.N))
        tangent = np.array([-np.sin(angles), np.cos(angles)]) * r  # d x / d theta
        for k in range(basis.Nbfun):
            phi = basis.elem.gbasis(basis.mapping, local, k, tind=cells)[0]
            dofs = basis.element_dofs[k, cells]
            np.add.at(value, (np.arange(angles.size), dofs), np.asarray(phi)[:, 0])
            np.add.at(slope, (np.arange(angles.size), dofs), np.sum(phi.grad[:, :, 0] * tangent, axis=0))
        return value[:, self.free], slope[:, self.free]


def disc_model(brake: DiscBrake, cells: tuple[int, int]) -> Disc:
    """Assemble the clamped-free annular plate on an :func:`annulus_mesh` (Morley)."""
    from skfem import Basis, BilinearForm, ElementTriMorley, asm
    from skfem.helpers import dd, ddot, eye, trace

    E, nu, h, rho = brake.young, brake.poisson, brake.thickness, brake.density

    @BilinearForm
    def bending(u, v, w):
        # h^3/12 sigma(kappa) : kappa, plane stress: D [(1 - nu) kappa : kappa + nu (tr kappa)^2]
        def stress(T):
            return E / (1 + nu) * (T + nu / (1 - nu) * eye(trace(T), 2))

        return h**3 / 12 * ddot(stress(dd(u)), dd(v))

    @BilinearForm
    def inertia(u, v, w):
        return rho * h * u * v

    mesh = annulus_mesh(brake, cells)
    basis = Basis(mesh, ElementTriMorley())
    hub = mesh.facets_satisfying(lambda x: np.hypot(x[0], x[1]) < brake.hub_radius * (1 + 1e-9),
                                 boundaries_only=True)  # fmt: skip
    clamped = basis.get_dofs(hub).all()  # w at the hub's vertices, dw/dn at its edges' midpoints
    free = np.setdiff1d(np.arange(basis.N), clamped)
    K = asm(bending, basis)[free][:, free].tocsr()
    M = asm(inertia, basis)[free][:, free].tocsr()
    return Disc(brake, basis, free, K, M)


def disc_modes(disc: Disc, count: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``count`` lowest natural frequencies [Hz] and mass-normalised mode shapes
    (size, count) of the disc alone."""
    lam, X = sla.eigsh(disc.K.tocsc(), k=count, M=disc.M.tocsc(), sigma=0.0, which="LM")
    order = np.argsort(lam)
    return np.sqrt(np.abs(lam[order])) / (2 * np.pi), X[:, order]


def annular_plate_frequencies(brake: DiscBrake, nodal_diameters: int, count: int = 1) -> np.ndarray:
    """The exact natural frequencies [Hz] of the clamped-free annular Kirchhoff plate with
    ``nodal_diameters`` n, the ``count`` lowest (0, 1, ... nodal circles).

    W(r) cos(n theta), W = A J_n(kr) + B Y_n(kr) + C I_n(kr) + D K_n(kr), k^4 = rho h
    omega^2 / D; clamped at r = b (W = W' = 0), free at r = a (radial moment and
    Kirchhoff shear zero: W'' + nu (W'/r - n^2 W/r^2) = 0 and
    W''' + W''/r - (1 + (2 - nu) n^2) W'/r^2 + (3 - nu) n^2 W/r^3 = 0): the zeros in k of
    the 4 x 4 determinant (Leissa, Vibration of Plates, NASA SP-160, 1969, section 2.3),
    bracketed on a grid of k and refined by Brent's method."""
    from scipy import optimize, special

    n, a, b, nu = nodal_diameters, brake.outer_radius, brake.hub_radius, brake.poisson
    functions = (special.jvp, special.yvp, special.ivp, special.kvp)

    def determinant(k: float) -> float:
        rows = np.empty((4, 4))
        for col, f in enumerate(functions):
            W = lambda r, d: k**d * f(n, k * r, d)  # noqa: E731  the d-th derivative in r
            rows[0, col] = W(b, 0)
            rows[1, col] = W(b, 1)
            rows[2, col] = W(a, 2) + nu * (W(a, 1) / a - n * n * W(a, 0) / a**2)
            rows[3, col] = (W(a, 3) + W(a, 2) / a - (1 + (2 - nu) * n * n) * W(a, 1) / a**2
                            + (3 - nu) * n * n * W(a, 0) / a**3)  # fmt: skip
        # columns scaled by positive numbers: the same zeros and signs, no overflow
        return float(np.linalg.det(rows / np.abs(rows).max(axis=0)))

    roots: list[float] = []
    step = 0.02 / (a - b)
    k = step
    while len(roots) < count:
        if np.sign(determinant(k)) != np.sign(determinant(k + step)):
            roots.append(optimize.brentq(determinant, k, k + step, xtol=1e-14, rtol=1e-14))
        k += step
    return np.array(roots) ** 2 * math.sqrt(brake.rigidity / (brake.density * brake.thickness)) / (2 * math.pi)


# -- the brake: disc + pads + contacts ---------------------------------------------------


@dataclass(frozen=True)
class Contact:
    """One friction contact of the model file: its name and its vectors over the model's
    coordinates (sparse rows for the full-order model, arrays for the reduced one)."""

    name: str
    normal: object
    tangential: object


@dataclass(frozen=True)
class BrakeModel:
    """M q'' + C q' + K q = p l + sum_j (-N_j n_j + mu N_j t_j) over coordinates ``dofs``:
    the disc's (finite-element or modal) followed by :data:`CALIPER_DOFS`."""

    brake: DiscBrake
    dofs: tuple[str, ...]
    M: object
    C: object
    K: object
    load: np.ndarray
    contacts: tuple[Contact, ...]
    disc_frequencies: np.ndarray = field(default_factory=lambda: np.empty(0))
    """The reduced model's disc coordinates' frequencies [Hz] (modes, then augmentation)."""

    @property
    def size(self) -> int:
        return len(self.dofs)


def _caliper(brake: DiscBrake) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, damping and stiffness (7 x 7, over :data:`CALIPER_DOFS`) of the pads and the
    floating caliper: the top pad on the caliper's fingers (normal k_s, as two springs
    k_s/2 at its ends, so tilt k_s s^2), the bottom pad on the piston (a force source: no
    spring), both pads on the abutments (circumferential k_t, to the anchor bracket), the
    caliper on its guide pins (k_g, to the bracket)."""
    s = brake.contact_radius * brake.pad_half_angle
    m, J = brake.pad_mass, brake.pad_inertia
    M = np.diag([m, J, m, m, J, m, brake.caliper_mass])
    K = np.zeros((7, 7))
    C = np.zeros((7, 7))
    springs = ((K, brake.support_stiffness, brake.guide_stiffness, brake.abutment_stiffness),
               (C, brake.support_damping, brake.guide_damping, brake.abutment_damping))
    for matrix, normal, guide, abutment in springs:
        # fingers between the top pad's translation and the caliper; tilt on the fingers
        for i, j, value in ((0, 0, normal), (6, 6, normal), (0, 6, -normal), (6, 0, -normal)):
            matrix[i, j] += value
        matrix[1, 1] += normal * s * s
        matrix[2, 2] += abutment
        matrix[5, 5] += abutment
        matrix[6, 6] += guide
    return M, C, K


def _contact_vectors(brake: DiscBrake, value: np.ndarray, slope: np.ndarray) -> tuple[Contact, ...]:
    """The four contacts from the disc's rows at the contact points (``value``: w,
    ``slope``: dw/dtheta, one row per contact angle): normal and tangential vectors over
    [disc coordinates, :data:`CALIPER_DOFS`]."""
    n_disc = value.shape[1]
    arm = 0.5 * brake.thickness / brake.contact_radius  # (h/2) (1/r_c) d/dtheta = (h/2) d/ds
    contacts = []
    for side, pad, (u, phi, x) in ((1.0, "top", (0, 1, 2)), (-1.0, "bottom", (3, 4, 5))):
        for row, (end, angle) in enumerate(zip(("lead", "trail"), brake.contact_angles)):
            normal = np.zeros(n_disc + len(CALIPER_DOFS))
            tangential = np.zeros(n_disc + len(CALIPER_DOFS))
            normal[:n_disc] = side * value[row]
            normal[n_disc + u] = -side
            normal[n_disc + phi] = -side * brake.contact_radius * angle
            tangential[:n_disc] = side * arm * slope[row]
            tangential[n_disc + x] = 1.0
            contacts.append(Contact(f"{pad}_{end}", normal, tangential))
    return tuple(contacts)


def _load(n_disc: int) -> np.ndarray:
    """The brake force's generalised force per newton: the hydraulic force between the
    piston (bottom pad, pushed up onto the disc) and the caliper (pulled down, so that
    its fingers press the top pad)."""
    load = np.zeros(n_disc + len(CALIPER_DOFS))
    load[n_disc + 3], load[n_disc + 6] = 1.0, -1.0
    return load


def full_model(disc: Disc) -> BrakeModel:
    """The full-order model: every free finite-element dof of the disc, then the pads;
    sparse matrices (the contact vectors as dense arrays)."""
    brake = disc.brake
    alpha, beta = brake.rayleigh
    Mp, Cp, Kp = _caliper(brake)
    M = sp.block_diag([disc.M, Mp], format="csr")
    K = sp.block_diag([disc.K, Kp], format="csr")
    C = sp.block_diag([alpha * disc.M + beta * disc.K, Cp], format="csr")
    value, slope = disc.point_rows(brake.contact_angles)
    dofs = tuple(f"fe{i}" for i in range(disc.size)) + CALIPER_DOFS
    return BrakeModel(brake, dofs, M, C, K, _load(disc.size), _contact_vectors(brake, value, slope))


def reduced_model(disc: Disc, count: int | None = None, static_correction: bool = True) -> BrakeModel:
    """The reduced model (module docstring): the disc's modes below ``brake.keep`` (or the
    ``count`` lowest), augmented with the static deflections under the contacts' loads
    (unless not ``static_correction``: plain modal truncation), re-diagonalised; the pads
    and the caliper as they are. Dense matrices."""
    brake = disc.brake
    if count is None:
        count = _modes_below(disc, brake.keep)
    _, modes = disc_modes(disc, count)
    value, slope = disc.point_rows(brake.contact_angles)
    basis = modes
    if static_correction:
        loads = np.vstack([value, slope]).T  # the contact points' unit forces and moments
        static = sla.splu(disc.K.tocsc()).solve(loads)
        static -= modes @ (modes.T @ (disc.M @ static))  # what the modes miss of them
        basis = np.hstack([modes, static])
    k_r = basis.T @ (disc.K @ basis)
    m_r = basis.T @ (disc.M @ basis)
    lam, Y = la.eigh(0.5 * (k_r + k_r.T), 0.5 * (m_r + m_r.T))  # Rayleigh-Ritz: M-orthonormal
    ritz = basis @ Y
    alpha, beta = brake.rayleigh
    Mp, Cp, Kp = _caliper(brake)
    n = ritz.shape[1]
    M = la.block_diag(np.eye(n), Mp)
    K = la.block_diag(np.diag(lam), Kp)
    C = la.block_diag(np.diag(alpha + beta * lam), Cp)
    dofs = tuple(f"disc{i + 1}" for i in range(n)) + CALIPER_DOFS
    contacts = _contact_vectors(brake, value @ ritz, slope @ ritz)
    return BrakeModel(brake, dofs, M, C, K, _load(n), contacts, np.sqrt(lam) / (2 * np.pi))


def _modes_below(disc: Disc, frequency: float) -> int:
    count = 16
    while True:
        f, _ = disc_modes(disc, min(count, disc.size - 2))
        if f[-1] > frequency or count >= disc.size - 2:
            return int(np.sum(f < frequency))
        count *= 2


# -- complex eigenvalue analysis (numpy, independent of brakevib) -------------------------


def sliding_matrices(model: BrakeModel, mu: float):
    """Stiffness and damping of the linearisation about steady sliding with every contact
    closed and Coulomb friction mu: K + sum_j k_c (n_j - mu t_j) n_j^T (and C likewise)."""
    brake = model.brake
    dense = isinstance(model.K, np.ndarray)
    K, C = (model.K.copy(), model.C.copy()) if dense else (model.K.tolil(), model.C.tolil())
    for contact in model.contacts:
        n, t = contact.normal, contact.tangential
        rows = np.nonzero((n != 0) | (t != 0))[0]
        cols = np.nonzero(n)[0]
        block = np.outer(n[rows] - mu * t[rows], n[cols])
        K[np.ix_(rows, cols)] += brake.contact_stiffness * block
        C[np.ix_(rows, cols)] += brake.contact_damping * block
    return (K, C) if dense else (K.tocsc(), C.tocsc())


def state_matrix(model: BrakeModel, mu: float) -> np.ndarray:
    """The dense matrix A of z' = A z, z = [q, q'], linearised about steady sliding at
    ``mu`` (a reduced model)."""
    K, C = sliding_matrices(model, mu)
    n = model.size
    return np.block([[np.zeros((n, n)), np.eye(n)], [-la.solve(model.M, K), -la.solve(model.M, C)]])


def eigenvalues(model: BrakeModel, mu: float, count: int | None = None) -> np.ndarray:
    """Eigenvalues of steady sliding at friction coefficient ``mu`` (all contacts closed),
    upper half-plane (frequency >= 0), by increasing frequency: dense for a reduced model;
    for a full-order one the ``count`` of smallest magnitude, by shift-invert Arnoldi."""
    if isinstance(model.K, np.ndarray):
        lam = la.eigvals(state_matrix(model, mu))
    else:
        K, C = sliding_matrices(model, mu)
        n = model.size
        eye = sp.identity(n, format="csc")
        A = sp.bmat([[None, eye], [-K, -C]], format="csc")
        B = sp.bmat([[eye, None], [None, model.M]], format="csc")
        lam = sla.eigs(A, k=2 * count, M=B, sigma=0.0, which="LM", return_eigenvectors=False)
    lam = lam[lam.imag >= 0]
    return lam[np.argsort(lam.imag)]


# -- the model file ----------------------------------------------------------------------


def write_model(model: BrakeModel, out: Path, name: str = "fe-disc-brake") -> Path:
    """Write ``model`` (reduced, dense) as a brakevib model file ``out/NAME.toml`` with its
    matrices and vectors as ``.npy`` files beside it; the path of the TOML file."""
    brake = model.brake
    out.mkdir(parents=True, exist_ok=True)
    for key, matrix in (("M", model.M), ("C", model.C), ("K", model.K), ("l", model.load)):
        np.save(out / f"{key}.npy", np.asarray(matrix, dtype=float))
    lines = [
        f'name = "{name}"',
        'description = "scikit-fem annular Kirchhoff plate (Morley), clamped hub, modal + static-correction '
        'reduction, two rigid pads touching at their ends (examples/fe_disc_brake.py)"',
        "dofs = [" + ", ".join(f'"{d}"' for d in model.dofs) + "]",
        'mass = "M.npy"',
        'damping = "C.npy"',
        'stiffness = "K.npy"',
        'load = "l.npy"',
        f"speed = {brake.speed!r}",
        f"pressure = {brake.brake_force!r}",
        'observed = "x1"',
        "",
        "[run]",
        f"dt = {RUN['dt']!r}",
        f"transient = {RUN['transient']!r}",
        f"duration = {RUN['duration']!r}",
    ]
    for contact in model.contacts:
        np.save(out / f"n_{contact.name}.npy", contact.normal)
        np.save(out / f"t_{contact.name}.npy", contact.tangential)
        lines += [
            "",
            "[[contact]]",
            f'name = "{contact.name}"',
            f'normal = "n_{contact.name}.npy"',
            f'tangential = "t_{contact.name}.npy"',
            f"stiffness = {brake.contact_stiffness!r}",
            f"damping = {brake.contact_damping!r}",
            "unilateral = true",
            f'friction = {{ law = "coulomb", mu_m = {brake.friction!r} }}',
        ]
    path = out / f"{name}.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def build(mesh: str = "coarse", brake: DiscBrake | None = None) -> BrakeModel:
    """The reduced model of ``brake`` (default :class:`DiscBrake`) on the named mesh."""
    if mesh not in MESHES:
        raise SystemExit(f"--mesh {mesh}: one of {', '.join(MESHES)}")
    return reduced_model(disc_model(brake or DiscBrake(), MESHES[mesh]))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="folder of the model file (created)")
    parser.add_argument("--mesh", default="coarse", choices=sorted(MESHES), help="the disc's mesh")
    args = parser.parse_args(argv)
    model = build(args.mesh)
    path = write_model(model, args.out)
    print(f"{path}: {model.size} dofs ({model.size - len(CALIPER_DOFS)} disc, {len(CALIPER_DOFS)} pads and caliper), "
          f"{len(model.contacts)} contacts")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
