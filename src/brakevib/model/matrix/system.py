"""The :class:`~brakevib.model.system.System` of a matrix model (:mod:`.file`): what every
algorithm asks of it, from the model's matrices.

Quantities: ``speed`` (m/s, typed in km/h as the built-in brake's), ``pressure`` [N],
per contact s ``k_s``, ``c_s``, ``mu_s_s``, ``mu_m_s``, ``v_m_s``, ``delta_s``, and the
shared ``contact_stiffness``, ``contact_damping``, ``mu_s``, ``mu_m``, ``v_m``, ``delta``
that set every contact at once; ``deceleration`` [m/s^2] (the build option of a braking
stop, not a quantity, as the brake's: v(t) = max(speed - deceleration t, 0)). Each
contact keeps the friction law of its file unless the run's
:class:`~brakevib.model.friction.FrictionLaw` chose one
(:attr:`~brakevib.model.friction.FrictionLaw.law_given`); the law's treatment (sgn or
tanh; sgn under auto and event) and ``eps`` are the run's.

The entries of the matrices and of the load, ``stiffness[x1,x2]``, ``mass[x1,x1]``,
``load[y1]``, are quantities too, resolved by name and never listed
(:mod:`.entries`): the builder writes them into the packed vector's tail, and steady
sliding, the structural frequencies and the energies read the matrices back from it.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping

import numpy as np

from ...errors import ParameterError
from ..friction import FrictionLaw, law_name_of_code
from ..quantity import Quantity
from ..system import FastPath, Recorded, RunSettings, System
from . import layout
from .entries import Entries
from .file import MatrixModel, read_model
from .kernels import matrix_jacobian, matrix_rhs
from .modes import kinetic_and_potential, matrix_contacts

DEFAULT_EPS = 1e-3
"""The tanh treatment's eps [m/s] of a model's default vector (:class:`FrictionLaw`'s)."""

_CONTACT_QUANTITIES = (
    ("k", "contact_stiffness", "N/m", "contact stiffness", (0.0, math.inf)),
    ("c", "contact_damping", "N*s/m", "contact damping", (0.0, math.inf)),
    ("mu_s", "mu_s", "", "static friction coefficient", (0.0, math.inf)),
    ("mu_m", "mu_m", "", "minimum kinetic friction coefficient", (0.0, math.inf)),
    ("v_m", "v_m", "m/s", "sliding speed of the friction minimum", (1e-300, math.inf)),
    ("delta", "delta", "s/m", "decay rate of the decaying law", (0.0, math.inf)),
)
"""Per contact field: (field, shared quantity, SI unit, long name, bounds)."""


def _round_down(x: float) -> float:
    """The largest 1, 2 or 5 times a power of ten not above ``x``."""
    decade = 10.0 ** math.floor(math.log10(x))
    return max(m for m in (1.0, 2.0, 5.0, 10.0) if m * decade <= x * (1 + 1e-12)) * decade


def _round_up(x: float) -> float:
    """The smallest 1, 2 or 5 times a power of ten not below ``x``."""
    decade = 10.0 ** math.floor(math.log10(x))
    return min(m for m in (1.0, 2.0, 5.0, 10.0) if m * decade >= x * (1 - 1e-12)) * decade


def _friction_code(law: str, treatment: str) -> int:
    return FrictionLaw(law=law, treatment=treatment).code


class _Matrix:
    """The answers of one model (closures of its System)."""

    def __init__(self, model: MatrixModel):
        self.model = model
        names = tuple(c.name for c in model.contacts)
        self.names = layout.head_names(names)
        nc = len(model.contacts)
        codes = [_friction_code(c.law, "auto") for c in model.contacts]
        self.tail = layout.assemble(np.zeros(len(self.names)), layout.tail(
            model.mass, model.damping, model.stiffness, model.load, [c.normal for c in model.contacts],
            [c.tangential for c in model.contacts], codes, [c.unilateral for c in model.contacts],
        ))[len(self.names):]  # fmt: skip
        head = [model.speed, model.pressure, float(codes[0]) if nc else 0.0, DEFAULT_EPS]
        for c in model.contacts:
            head += [c.k, c.c, c.mu_s, c.mu_m, c.v_m, c.delta]
        head.append(0.0)  # deceleration: constant speed
        self.defaults = tuple(float(x) for x in head)
        self._scales: dict = {}
        self.entries = Entries(model)
        self.system: System | None = None  # the System these answers belong to (model_system sets it)

    def index(self, name: str) -> int:
        return self.names.index(name)

    # -- 7: the parameter vector ----------------------------------------------------------

    def build(self, values: Mapping[str, float], *, friction: FrictionLaw | str | None = None,
              deceleration: float = 0.0, speed_profile=None, **options) -> np.ndarray:  # fmt: skip
        """The packed vector for ``values`` (SI, by quantity name) over the file's, under
        the run's ``friction``; ``deceleration`` [m/s^2] > 0 makes it a braking stop from
        its speed (module docstring)."""
        system = self.system
        given = sorted(k for k, v in options.items() if v is not None)
        if given:
            raise ParameterError(f"{given[0]}: not a choice of model {system.name!r}")
        if speed_profile is not None:
            raise ParameterError(f"--speed-profile: model {system.name!r} brakes at a constant rate only "
                                 "(--deceleration), not along a speed profile")  # fmt: skip
        if not (math.isfinite(deceleration) and deceleration >= 0):
            raise ParameterError(f"deceleration = {deceleration!r}: must be a non-negative rate in m/s^2")
        law = FrictionLaw.named(friction) if isinstance(friction, str) else (friction or FrictionLaw())
        p = system.pack()
        p[layout.EPS] = law.eps
        contacts = self.model.contacts
        for j, contact in enumerate(contacts):
            p[layout.code_index(p, j)] = _friction_code(law.law if law.law_given else contact.law, law.treatment)
            if law.delta_given:
                p[layout.CONTACT0 + layout.CONTACT_BLOCK * j + layout.DELTA] = law.delta
        if contacts:
            p[layout.LAW] = p[layout.code_index(p, 0)]
        p[layout.deceleration_index(p)] = deceleration
        entries: dict[str, float] = {}
        for name, value in values.items():
            quantity = system.quantity(name)
            if quantity.tail:
                if quantity.name in entries:
                    raise ParameterError(f"{name}: {quantity.name} is given twice (one entry of a symmetric matrix)")
                entries[quantity.name] = quantity.check(float(value))
                continue
            for target in quantity.fields:  # the law's code and eps are no quantities (set_by_options)
                p[self.index(target)] = quantity.check(float(value))
        for j, contact in enumerate(contacts):
            b = layout.CONTACT0 + layout.CONTACT_BLOCK * j
            mu_s, mu_m = p[b + layout.MU_S], p[b + layout.MU_M]
            if law_name_of_code(int(p[layout.code_index(p, j)])) == "cubic" and mu_m > mu_s:
                raise ParameterError(f"mu_m_{contact.name} = {mu_m!r} must not exceed mu_s_{contact.name} = "
                                     f"{mu_s!r} (friction falls with speed)")  # fmt: skip
        return self.entries.write(p, entries)

    # -- 8: steady sliding ----------------------------------------------------------------

    def sliding_coefficients(self, p: np.ndarray) -> np.ndarray:
        """mu(-v) of every contact at ``p``: the kernels' law and arithmetic."""
        from ..friction import friction_coefficient

        mu = friction_coefficient.py_func
        v, eps = float(p[layout.SPEED]), float(p[layout.EPS])
        out = np.empty(len(self.model.contacts))
        for j in range(out.size):
            k, c, mu_s, mu_m, alpha, beta, delta = layout.friction_parameters.py_func(p, j)
            out[j] = mu(int(p[layout.code_index(p, j)]), -v, mu_s, mu_m, alpha, beta, eps, delta)
        return out

    def steady(self, p: np.ndarray) -> np.ndarray:
        """Steady sliding at ``p``: dq = 0, vr_j = -v, so mu_j = mu(-v) and
        (K + sum_j k_j (n_j - mu_j t_j) n_j^T) q = p l, a linear solve; a unilateral contact
        that would pull (N_j < 0) is open, its terms dropped, and the solve repeated
        (active set) until every closed contact presses and every open one is apart."""
        model = self.model
        p = np.asarray(p, dtype=float)
        arrays = self.entries.matrices(p)
        if p[layout.deceleration_index(p)] != 0:
            raise ParameterError("deceleration > 0: a braking stop has no steady sliding to linearise about")
        mu0 = self.sliding_coefficients(p)
        k = np.array([p[layout.CONTACT0 + layout.CONTACT_BLOCK * j + layout.K] for j in range(mu0.size)])
        active = np.ones(mu0.size, dtype=bool)
        seen = set()
        while True:
            A = arrays["stiffness"].copy()
            for j, contact in enumerate(model.contacts):
                if active[j]:
                    A += k[j] * np.outer(contact.normal - mu0[j] * contact.tangential, contact.normal)
            try:
                q = np.linalg.solve(A, p[layout.PRESSURE] * arrays["load"])
            except np.linalg.LinAlgError:
                raise ParameterError(f"steady sliding of {model.name!r}: the static stiffness with the contacts "
                                     "is singular (a free rigid-body motion?)") from None  # fmt: skip
            gaps = np.array([c.normal @ q for c in model.contacts])
            unilateral = np.array([c.unilateral for c in model.contacts], dtype=bool)
            wanted = ~unilateral | (gaps > 0) | (active & (gaps == 0))
            if np.array_equal(wanted, active):
                return np.concatenate([q, np.zeros(model.n)])
            seen.add(active.tobytes())
            active = wanted
            if active.tobytes() in seen:
                raise ParameterError(f"steady sliding of {model.name!r}: the unilateral contacts find no "
                                     "consistent set of closed ones")  # fmt: skip

    def far_states(self, p: np.ndarray, z_eq: np.ndarray) -> list[np.ndarray]:
        """Starts far from steady sliding: from rest (the load step), and steady sliding
        with the velocities that bring every contact to stick (t_j . dq = v, least norm)."""
        model = self.model
        kicked = np.array(z_eq, dtype=float)
        if model.contacts:
            T = np.array([c.tangential for c in model.contacts])
            v = np.full(len(model.contacts), float(p[layout.SPEED]))
            kicked[model.n:] = np.linalg.lstsq(T, v, rcond=None)[0]
        return [np.zeros(2 * model.n), kicked]

    # -- 9: norm scale --------------------------------------------------------------------

    def frequencies(self, p: np.ndarray) -> np.ndarray:
        """The undamped angular frequencies [rad/s] of the structure with its contact
        springs (no friction): sqrt of the eigenvalues of (K + sum_j k_j n_j n_j^T, M),
        symmetric parts; those of rigid motions (near zero) left out."""
        import scipy.linalg

        model = self.model
        k = tuple(float(p[layout.CONTACT0 + layout.CONTACT_BLOCK * j + layout.K]) for j in range(len(model.contacts)))
        key = (k, layout.overrides(p).tobytes())
        if key not in self._scales:
            arrays = self.entries.matrices(p)
            A, M = arrays["stiffness"].copy(), arrays["mass"]
            for kj, contact in zip(k, model.contacts):
                A += kj * np.outer(contact.normal, contact.normal)
            w2 = scipy.linalg.eigh(0.5 * (A + A.T), 0.5 * (M + M.T), eigvals_only=True)
            w2 = w2[w2 > 1e-9 * max(float(np.max(np.abs(w2))), 1e-300)]
            self._scales[key] = np.sqrt(w2) if w2.size else np.ones(1)
        return self._scales[key]

    def state_scale(self, p: np.ndarray) -> tuple[float, ...]:
        """Displacements 1 (dof unit), velocities omega (the slowest structural frequency,
        :meth:`frequencies`): an oscillating tangent vector keeps its length over a period
        (as the brake's)."""
        omega = float(np.min(self.frequencies(p)))
        return (1.0,) * self.model.n + (omega,) * self.model.n

    # -- 5, 13: run settings, records --------------------------------------------------------

    def run_settings(self, system: System) -> RunSettings:
        """Defaults from the steady-sliding Jacobian at the file's values: ``dt`` 0.2 over
        the largest |eigenvalue| (RK4's stability limit is about 2.8; the brake's 1e-5 s
        is 0.17 of its fastest mode), rounded down to 1, 2, 5 x 10^k; transient 100,
        duration 200 and a periodic-orbit window 10 periods of the slowest structural
        mode, rounded up so; a plain run its transient, sampled every 5th step; a Hopf
        guess 10 and the adaptive integrators' atol 1e-9 times the steady displacement,
        rounded down. For the paper's brake these are the built-in brake's. A file's
        ``[run]`` wins."""
        model = self.model
        p = system.pack()
        z = self.steady(p)
        lam = np.linalg.eigvals(system.jac(0.0, z, p))
        dt = model.run.get("dt") or _round_down(0.2 / max(float(np.max(np.abs(lam))), 1e-300))
        period = 2 * math.pi / float(np.min(self.frequencies(p)))
        transient = model.run.get("transient", _round_up(100 * period))
        duration = model.run.get("duration", _round_up(200 * period))
        scale = float(np.max(np.abs(z[:model.n]))) or 1e-4  # a model without load: 0.1 mm
        return RunSettings(dt=dt, duration=duration, transient=transient, initial=(0.0,) * (2 * model.n),
                           coordinate=model.observed, span=transient, sample_rate=1.0 / (5 * dt),
                           window=_round_up(10 * period), amplitude=_round_down(10 * scale), align=transient,
                           summarised=model.dofs, atol=_round_down(1e-9 * scale))  # fmt: skip

    def recorded(self, p: np.ndarray) -> Recorded:
        """The sliding velocities vr_NAME = t . dq - v(t) of the contacts; a braking stop's
        sliding speed v(t) (``disc_speed``, as the brake's), its stop time and the kink of
        v(t) there (a breakpoint of the event-driven integrator)."""
        model = self.model
        p = np.asarray(p, dtype=float)
        v0, a = float(p[layout.SPEED]), float(p[layout.deceleration_index(p)])

        def derived(t, states):
            v = np.maximum(v0 - a * np.asarray(t, dtype=float), 0.0) if a > 0 else v0
            out = {f"vr_{c.name}": (states[:, model.n:] @ c.tangential - v,
                                    {"units": "m/s", "long_name": f"sliding velocity of contact {c.name}"})
                   for c in model.contacts}  # fmt: skip
            if a > 0:
                out["disc_speed"] = (v, {"units": "m/s", "long_name": "sliding speed v of the braking stop"})
            return out

        if not a > 0:
            return Recorded(derived, tuple(f"vr_{c.name}" for c in model.contacts))
        stop = v0 / a
        return Recorded(derived, tuple(f"vr_{c.name}" for c in model.contacts), {"stop_time_s": stop}, (stop,))

    def energy(self, p: np.ndarray, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(kinetic, potential) energy [J] along ``states`` at ``p``
        (:func:`~.modes.kinetic_and_potential`, with the matrices of ``p``)."""
        import dataclasses

        arrays = self.entries.matrices(p)
        model = self.model
        if arrays["mass"] is not model.mass:
            model = dataclasses.replace(model, mass=arrays["mass"], stiffness=arrays["stiffness"])
        return kinetic_and_potential(model, p, states)

    # -- 6: quantities --------------------------------------------------------------------

    def quantities(self) -> tuple[Quantity, ...]:
        model = self.model
        p0 = model.pressure
        out = [Quantity("pressure", "N", "brake force p", bounds=(0.0, math.inf),
                        span=(p0 / 4, 25 * p0) if p0 > 0 else None),
               Quantity("speed", "m/s", "sliding speed v", user_unit="km/h", bounds=(0.0, math.inf),
                        span=(1.0, 100.0))]  # fmt: skip
        for field, shared, unit, long_name, bounds in _CONTACT_QUANTITIES:
            targets = tuple(f"{field}_{c.name}" for c in model.contacts)
            if targets:
                out.append(Quantity(shared, unit, f"{long_name}, every contact", targets=targets, bounds=bounds))
            out += [Quantity(f"{field}_{c.name}", unit, f"{long_name} of contact {c.name}", bounds=bounds)
                    for c in model.contacts]  # fmt: skip
        return tuple(out)

    def units(self) -> tuple[str, ...]:
        units = ["m/s", "N", "", "m/s"]
        for _ in self.model.contacts:
            units += [u for _, _, u, _, _ in _CONTACT_QUANTITIES]
        return tuple(units + ["m/s**2"])


def model_system(model: MatrixModel, origin: str = "") -> System:
    """The :class:`~brakevib.model.system.System` of ``model`` (module docstring);
    ``origin``: what :func:`brakevib.model.get_system` takes to give it back (the file's
    absolute path)."""
    import dataclasses

    m = _Matrix(model)
    dofs, unit = model.dofs, model.dof_units
    quantities = m.quantities()
    long = {q.name: q.long_name for q in quantities}
    system = System(
        name=model.name,
        state_names=dofs + tuple("d" + d for d in dofs),
        state_units=(unit,) * model.n + (f"{unit}/s",) * model.n,
        state_long_names=tuple(f"coordinate {d}" for d in dofs) + tuple(f"velocity of {d}" for d in dofs),
        parameter_names=m.names,
        defaults=m.defaults,
        rhs=matrix_rhs,
        jacobian=matrix_jacobian,
        description=model.description or f"matrix model of {model.n} dofs and {len(model.contacts)} friction contacts "
                                          f"({model.path.name})",
        parameter_units=m.units(),
        sliding_speed="speed",
        time_unit="s",
        parameter_long_names=tuple(long.get(n, n) for n in m.names),
        quantities=quantities,
        build=m.build,
        set_by_options={"friction_law": "--friction-law, --friction-model", "eps": "--eps"},
        steady=m.steady,
        far_states=m.far_states,
        state_scale=m.state_scale,
        contacts=matrix_contacts(model),
        fast_path=FastPath("brakevib.ensemble.matrix", "matrix_ensemble", "matrix_ensemble", "matrix_switching_ensemble"),
        origin=origin,
        recorded=m.recorded,
        tail=m.tail,
        energy=m.energy,
        resolve=m.entries,
    )
    m.system = system
    system = dataclasses.replace(system, run=m.run_settings(system))
    m.system = system
    return system


def load_model(path: str | Path) -> System:
    """The :class:`~brakevib.model.system.System` of the model file ``path``
    (:mod:`.file`); a bad file raises one :class:`ParameterError` line."""
    model = read_model(path)
    return model_system(model, origin=str(model.path))
