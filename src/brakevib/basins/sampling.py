"""Initial states of a basin-of-attraction run: how disturbances of steady sliding are drawn.

A :class:`Sampler` says how the initial states around one parameter vector p are drawn,
all in SI state values (the states' units). With z_s the steady (sliding) state at p
(:meth:`~brakevib.model.system.System.steady_state`) and S = ``System.scale(p)`` the
per-state scales of the scaled norm |w|_S^2 = sum_i (w_i / S_i)^2:

* ``box``: each named state uniform in [LOW, HIGH] (absolute values, not offsets), the
  states not named at steady sliding. With ``grid`` = G > 0 and exactly two named states
  the states are instead the G x G *cell centres* of a regular image,
  LOW + (HIGH - LOW) (j + 1/2) / G, j = 0 .. G-1, the first named state fastest: row
  r = j1 G + j0, so ``states.reshape(G, G, dim)[j1, j0]`` is the image (rows: the second
  state, columns: the first); the grid spacing is (HIGH - LOW) / G.
* ``around``: Gaussian around steady sliding, z = z_s + S (R / sqrt(n)) g, g ~ N(0, I_n),
  n the number of states, so that the scaled distance has RMS value R = ``radius``
  (E |z - z_s|_S^2 = R^2).
* ``mode``: uniform in the disc of radius R (scaled norm) in the plane spanned by the real
  and the imaginary part of the least stable eigenvector of the Jacobian at steady
  sliding (:func:`brakevib.stability.modes.modal_analysis`), the two orthonormalised in
  the scaled norm (Gram-Schmidt); along the line of a real eigenvector, uniform in
  [-R, R].

Random states come from ``np.random.default_rng([seed, index])`` with ``index`` the
position of the parameter value in its sweep: a value's states do not depend on how the
sweep is cut into chunks or on a resume.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..model.system import System

SAMPLER_KINDS = ("box", "around", "mode")


@dataclass(frozen=True)
class Sampler:
    """How initial states are drawn around one parameter vector (module docstring)."""

    kind: str = "box"
    box: tuple[tuple[str, float, float], ...] = ()
    radius: float = math.nan
    grid: int = 0
    seed: int = 0

    def describe(self) -> str:
        """One line for a Dataset's attrs and the JSON summary."""
        if self.kind == "box":
            parts = " ".join(f"{name}={lo:g}:{hi:g}" for name, lo, hi in self.box)
            grid = f" grid {self.grid}x{self.grid}" if self.grid else ""
            return f"box {parts}{grid} seed {self.seed}"
        return f"{self.kind} radius {self.radius:g} (scaled norm) seed {self.seed}"

    def validate(self, system: System) -> None:
        """One-line :class:`ParameterError` naming what is wrong with this sampler for ``system``."""
        if self.kind not in SAMPLER_KINDS:
            raise ParameterError(f"unknown sampler {self.kind!r}; known: {', '.join(SAMPLER_KINDS)}")
        if self.kind == "box":
            if not self.box:
                raise ParameterError("--box: name at least one state, STATE=LOW:HIGH")
            names = [name for name, _, _ in self.box]
            for name, lo, hi in self.box:
                if name not in system.state_names:
                    raise ParameterError(f"--box {name}: unknown state; states of {system.name}: "
                                         f"{', '.join(system.state_names)}")  # fmt: skip
                if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                    raise ParameterError(f"--box {name}={lo:g}:{hi:g}: LOW must be below HIGH")
            if len(set(names)) != len(names):
                raise ParameterError(f"--box {[n for n in names if names.count(n) > 1][0]} given twice")
            if self.grid < 0:
                raise ParameterError(f"--grid {self.grid}: must be 0 (random samples) or positive")
            if self.grid > 0 and len(self.box) != 2:
                raise ParameterError(f"--grid {self.grid}: an image needs exactly two --box states, got {len(self.box)}")
        else:
            if not (self.radius > 0 and math.isfinite(self.radius)):
                raise ParameterError(f"--radius {self.radius!r}: must be a positive size in the scaled norm")
            if self.grid:
                raise ParameterError(f"--grid {self.grid}: an image needs --box with two states, not --around")


def parse_box(system: System, text: str) -> tuple[str, float, float]:
    """``"x2=-5mm:5mm"`` -> ``("x2", -0.005, 0.005)``: a state and its range in the state's
    unit (a bare number is taken in it; text with a unit is converted, as ``--perturb``)."""
    from ..units import to_si

    name, sep, rest = text.partition("=")
    name = name.strip()
    parts = rest.split(":")
    if not sep or not name or len(parts) != 2 or not all(s.strip() for s in parts):
        raise ParameterError(f"--box {text!r}: expected STATE=LOW:HIGH, e.g. x2=-5mm:5mm")
    if name not in system.state_names:
        raise ParameterError(f"--box {name}: unknown state; states of {system.name}: {', '.join(system.state_names)}")
    unit = system.state_unit(name)
    lo, hi = (to_si(s.strip(), name=f"--box {name}", si_unit=unit) for s in parts)
    if not lo < hi:
        raise ParameterError(f"--box {text!r}: LOW must be below HIGH")
    return name, lo, hi


def default_sampler(system: System, p: np.ndarray) -> Sampler:
    """The sampler of a run that names neither ``--box`` nor ``--around``: the system's
    ``disturbance_kind`` (:class:`~brakevib.model.system.RunSettings`) of size
    ``disturbance`` in the scaled norm: ``around`` (Gaussian of that RMS size around steady
    sliding) or ``mode`` (uniform in the disc of that radius in the least stable mode's
    plane; the brake's, whose isotropic disturbances large enough to reach the unstable
    cycle pull the pads off the disc)."""
    settings = system.settings
    return Sampler(kind=settings.disturbance_kind, radius=float(settings.disturbance))


def mode_plane(system: System, p: np.ndarray, z_s: np.ndarray | None = None) -> np.ndarray:
    """(2, n) or (1, n): the least stable mode's plane at steady sliding, as directions
    in the *scaled* coordinates (w / S), orthonormal there (module docstring)."""
    from ..stability.modes import modal_analysis

    z_s = system.steady_state(p) if z_s is None else z_s
    scale = system.scale(p)
    mode = modal_analysis(system.jac(0.0, z_s, p), system.state_names, z_s).least_stable
    basis: list[np.ndarray] = []
    for part in (mode.vector.real, mode.vector.imag):
        u = np.asarray(part, dtype=float) / scale
        for b in basis:
            u = u - (u @ b) * b
        size = np.linalg.norm(u)
        if size > 1e-12 * max(1.0, np.linalg.norm(mode.vector / scale)):
            basis.append(u / size)
    return np.array(basis)


def sample_states(system: System, p: np.ndarray, sampler: Sampler, n: int, index: int = 0) -> np.ndarray:
    """(n, dim) initial states around ``p`` drawn as ``sampler`` says; a ``box`` with a
    ``grid`` gives its grid**2 image points and ignores ``n`` (module docstring)."""
    sampler.validate(system)
    p = np.ascontiguousarray(p, dtype=float)
    if sampler.grid == 0 and n < 1:
        raise ParameterError(f"--samples {n}: must be at least 1")
    z_s = np.asarray(system.steady_state(p), dtype=float)
    dim = system.dimension
    if sampler.kind == "box" and sampler.grid > 0:
        g = sampler.grid
        (a, lo_a, hi_a), (b, lo_b, hi_b) = sampler.box
        centres = (np.arange(g) + 0.5) / g
        Z = np.tile(z_s, (g * g, 1))
        Z[:, system.state_names.index(a)] = np.tile(lo_a + (hi_a - lo_a) * centres, g)
        Z[:, system.state_names.index(b)] = np.repeat(lo_b + (hi_b - lo_b) * centres, g)
        return Z
    rng = np.random.default_rng([int(sampler.seed), int(index)])
    if sampler.kind == "box":
        Z = np.tile(z_s, (n, 1))
        u = rng.random((n, len(sampler.box)))
        for k, (name, lo, hi) in enumerate(sampler.box):
            Z[:, system.state_names.index(name)] = lo + (hi - lo) * u[:, k]
        return Z
    scale = system.scale(p)
    if sampler.kind == "around":
        g = rng.standard_normal((n, dim))
        return z_s + scale * (sampler.radius / math.sqrt(dim)) * g
    plane = mode_plane(system, p, z_s)
    if plane.shape[0] == 2:
        r = sampler.radius * np.sqrt(rng.random(n))
        theta = 2.0 * math.pi * rng.random(n)
        w = (r * np.cos(theta))[:, None] * plane[0] + (r * np.sin(theta))[:, None] * plane[1]
    else:
        w = (sampler.radius * (2.0 * rng.random(n) - 1.0))[:, None] * plane[0]
    return z_s + scale * w
