"""Friction laws mu(vr) and how a run treats their jump at vr = 0.

Two separate choices (MODEL.md; issue 7):

The **law** (sign convention of MODEL.md: vr < 0 while the disc drags the pad, mu > 0 then):

* ``cubic``     mu = -mu_s s(vr) + alpha vr - beta vr^3, Eq. (8) of the paper, a Stribeck-type
  law with mu(0-) = mu_s and its minimum mu_m at |vr| = v_m;
* ``decaying``  mu = -mu_s s(vr) / (1 + delta |vr|), the classic falling law of the
  stick-slip literature (delta [s/m] sets how fast friction falls with sliding speed);
* ``coulomb``   mu = -mu_m s(vr): constant kinetic friction, no slope (the model is then
  linear while the pads slide; used to check the integrators).

The **treatment** of the switching function s(vr):

* ``auto``   (the default) fixed-step RK4 with the contacts' modes: while a contact slides s
  is its sliding direction, at vr = 0 it sticks while the force that holds it stays
  within mu_s N, each switch located inside the step (:mod:`brakevib.integrate.switching`);
  a system without contacts runs its smooth right-hand side as written;
* ``sgn``    s = sgn(vr), the paper's form (sgn(0) = 0), discontinuous;
* ``tanh``   s = tanh(vr / eps), regularised, smooth, stiff as eps -> 0;
* ``event``  event-driven stick-slip (:mod:`brakevib.stickslip`): while sliding s is the
  known sliding direction, at vr = 0 the contact sticks while the force that holds it
  stays within mu_s N, adaptive DOP853 (the reference). The right-hand side kernels see
  the ``sgn`` code under ``auto`` and ``event``.

Compiled kernels take an integer code (law and smooth treatment together) so that one
compiled right-hand side serves every law; :class:`FrictionLaw` is the user-facing
description. Codes 0, 1, 2 are the original ``sgn``, ``tanh``, ``coulomb`` (:data:`SGN`,
:data:`TANH`, :data:`COULOMB`); :func:`friction_mu` / :func:`friction_slope` keep their
signature (no ``delta``: the decaying codes then act with delta = 0); the full kernels are
:func:`friction_coefficient`, :func:`friction_coefficient_slope` and, for a sliding phase
of the event treatment, :func:`sliding_friction` / :func:`sliding_friction_slope`.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..errors import ParameterError

SGN, TANH, COULOMB = 0, 1, 2
COULOMB_TANH, DECAYING_SGN, DECAYING_TANH = 3, 4, 5
LAW_CODES = {"sgn": SGN, "tanh": TANH, "coulomb": COULOMB, "coulomb-tanh": COULOMB_TANH,
             "decaying-sgn": DECAYING_SGN, "decaying-tanh": DECAYING_TANH}  # fmt: skip
"""Kernel codes by legacy kind name (one name per code)."""

LAWS = ("cubic", "decaying", "coulomb")
TREATMENTS = ("auto", "sgn", "tanh", "event")
DEFAULT_TREATMENT = "auto"
"""The treatment of every command and of the library when none is given."""
_BASE = {"cubic": SGN, "coulomb": COULOMB, "decaying": DECAYING_SGN}
_TANH_OF = {SGN: TANH, COULOMB: COULOMB_TANH, DECAYING_SGN: DECAYING_TANH}
_KIND = {v: k for k, v in LAW_CODES.items()}
_LAW_OF_CODE = {SGN: "cubic", TANH: "cubic", COULOMB: "coulomb", COULOMB_TANH: "coulomb",
                DECAYING_SGN: "decaying", DECAYING_TANH: "decaying"}  # fmt: skip
_KERNELS: dict[str, Callable] = {}


def _kernel(func: Callable) -> Callable:
    """Mark ``func`` a compiled kernel (numba, inlined into its callers, cached). The
    kernels are made when first imported from this module (:func:`__getattr__`), not when
    it is imported: the command line reads the laws' names here without loading numba."""
    _KERNELS[func.__name__] = func
    return func


@_kernel
def _family(code):
    """0 cubic, 1 coulomb, 2 decaying."""
    if code == COULOMB or code == COULOMB_TANH:
        return 1
    if code == DECAYING_SGN or code == DECAYING_TANH:
        return 2
    return 0


@_kernel
def _is_tanh(code):
    return code == TANH or code == COULOMB_TANH or code == DECAYING_TANH


@_kernel
def friction_coefficient(code, vr, mu_s, mu_m, alpha, beta, eps, delta):
    """mu at sliding velocity ``vr`` [m/s] for kernel ``code`` (law and sgn/tanh treatment)."""
    s = math.tanh(vr / eps) if _is_tanh(code) else np.sign(vr)
    fam = _family(code)
    if fam == 1:
        return -mu_m * s
    if fam == 2:
        return -mu_s * s / (1.0 + delta * abs(vr))
    return -mu_s * s + alpha * vr - beta * vr * vr * vr


@_kernel
def friction_coefficient_slope(code, vr, mu_s, mu_m, alpha, beta, eps, delta):
    """d mu / d vr [s/m]; for the sgn treatment the jump at vr = 0 is left out."""
    fam = _family(code)
    tanh = _is_tanh(code)
    if tanh:
        c = math.cosh(vr / eps)
        ds = 1.0 / (eps * c * c)
        s = math.tanh(vr / eps)
    else:
        ds = 0.0
        s = np.sign(vr)
    if fam == 1:
        return -mu_m * ds
    if fam == 2:
        d = 1.0 + delta * abs(vr)
        return -mu_s * ds / d + mu_s * s * delta * np.sign(vr) / (d * d)
    return -mu_s * ds + alpha - 3.0 * beta * vr * vr


@_kernel
def friction_mu(law, vr, mu_s, mu_m, alpha, beta, eps):
    """Friction coefficient at ``vr`` [m/s] for code ``law`` (kept signature; delta = 0)."""
    return friction_coefficient(law, vr, mu_s, mu_m, alpha, beta, eps, 0.0)


@_kernel
def friction_slope(law, vr, mu_s, mu_m, alpha, beta, eps):
    """d mu / d vr [s/m] for code ``law`` (kept signature; delta = 0)."""
    return friction_coefficient_slope(law, vr, mu_s, mu_m, alpha, beta, eps, 0.0)


@_kernel
def sliding_friction(code, vr, direction, mu_s, mu_m, alpha, beta, delta):
    """mu while sliding in ``direction`` (+1 or -1, the sign of vr) for the law of ``code``:
    the sgn of the law replaced by the known direction, so that the phase starts at vr = 0
    with mu = -mu_s direction (-mu_m direction for coulomb), whatever the treatment."""
    fam = _family(code)
    if fam == 1:
        return -mu_m * direction
    if fam == 2:
        return -mu_s * direction / (1.0 + delta * direction * vr)
    return -mu_s * direction + alpha * vr - beta * vr * vr * vr


@_kernel
def sliding_friction_slope(code, vr, direction, mu_s, mu_m, alpha, beta, delta):
    """d mu / d vr of :func:`sliding_friction` [s/m]."""
    fam = _family(code)
    if fam == 1:
        return 0.0
    if fam == 2:
        d = 1.0 + delta * direction * vr
        return mu_s * delta / (d * d)
    return alpha - 3.0 * beta * vr * vr


def _parse_kind(kind: str) -> tuple[str, str]:
    """(law, treatment) of a kind name: legacy ``sgn``/``tanh``/``coulomb``, a law name
    (``cubic``, treatment sgn), or ``LAW-TREATMENT`` such as ``decaying-event``."""
    legacy = {"sgn": ("cubic", "sgn"), "tanh": ("cubic", "tanh"), "coulomb": ("coulomb", "sgn"),
              "event": ("cubic", "event"), "auto": ("cubic", "auto")}  # fmt: skip
    if kind in legacy:
        return legacy[kind]
    if kind in LAWS:
        return kind, "sgn"
    law, _, treatment = kind.partition("-")
    if law in LAWS and treatment in TREATMENTS:
        return law, treatment
    raise ParameterError(
        f"unknown friction law {kind!r}; laws: {', '.join(LAWS)}; treatments: {', '.join(TREATMENTS)} "
        "(or the legacy names sgn, tanh, coulomb)"
    )


class FrictionLaw(BaseModel):
    """A friction law and its treatment of the jump at vr = 0.

    ``law``: cubic (the paper's Eq. 8), decaying, coulomb; ``treatment``: auto (fixed-step
    RK4 with located stick-slip switches, the default), sgn, tanh (with ``eps``), event
    (adaptive event-driven stick-slip); ``delta`` [s/m] is the decaying law's rate.
    The legacy ``kind`` (``sgn``, ``tanh``, ``coulomb``, ...) is accepted on construction
    and read back by :attr:`kind`.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    law: Literal["cubic", "decaying", "coulomb"] = "cubic"
    treatment: Literal["auto", "sgn", "tanh", "event"] = DEFAULT_TREATMENT
    eps: float = Field(1e-3, gt=0, description="regularisation velocity of the tanh treatment [m/s]")
    delta: float = Field(0.0, ge=0, description="decay rate of the decaying law [s/m]")

    @model_validator(mode="before")
    @classmethod
    def _legacy_kind(cls, data: Any) -> Any:
        if isinstance(data, dict) and "kind" in data:
            data = dict(data)
            law, treatment = _parse_kind(str(data.pop("kind")))
            data.setdefault("law", law)
            data.setdefault("treatment", treatment)
        return data

    @classmethod
    def named(cls, kind: str, eps: float | None = None, delta: float | None = None) -> "FrictionLaw":
        """The law ``kind`` (legacy name, law name or ``LAW-TREATMENT``); an unknown name
        or a bad ``eps``/``delta`` raises :class:`ParameterError`."""
        law, treatment = _parse_kind(kind)
        return cls.of(law, treatment, eps, delta)

    @classmethod
    def of(cls, law: str | None = None, treatment: str = DEFAULT_TREATMENT, eps: float | None = None,
           delta: float | None = None) -> "FrictionLaw":  # fmt: skip
        """Validated law and treatment; a bad one raises :class:`ParameterError`. A law
        left None is the default ``cubic``, not chosen (:attr:`law_given`): a model with
        friction laws of its own keeps them."""
        if law is not None and law not in LAWS:
            raise ParameterError(f"unknown friction law {law!r}; known: {', '.join(LAWS)}")
        if treatment not in TREATMENTS:
            raise ParameterError(f"unknown friction model {treatment!r}; known: {', '.join(TREATMENTS)}")
        if eps is not None and not (math.isfinite(eps) and eps > 0):
            raise ParameterError(f"eps = {eps!r}: must be a positive regularisation velocity in m/s")
        if delta is not None and not (math.isfinite(delta) and delta >= 0):
            raise ParameterError(f"delta = {delta!r}: must be a non-negative decay rate in s/m")
        values: dict[str, Any] = {"treatment": treatment}
        if law is not None:
            values["law"] = law
        if eps is not None:
            values["eps"] = float(eps)
        if delta is not None:
            values["delta"] = float(delta)
        return cls(**values)

    @property
    def code(self) -> int:
        """Kernel code: the law with the smooth treatment the right-hand side uses (``auto``
        and ``event`` run the sgn code; their integrators handle stick themselves)."""
        base = _BASE[self.law]
        return _TANH_OF[base] if self.treatment == "tanh" else base

    @property
    def law_given(self) -> bool:
        """Whether the law was chosen, not left at its default: a model whose contacts
        have laws of their own (a matrix model) keeps them unless one was chosen."""
        return "law" in self.model_fields_set

    @property
    def delta_given(self) -> bool:
        """Whether ``delta`` was chosen, not left at its default (as :attr:`law_given`)."""
        return "delta" in self.model_fields_set

    @property
    def kind(self) -> str:
        """Legacy name of :attr:`code` (``sgn``, ``tanh``, ``coulomb``, ``decaying-sgn``, ...)."""
        return _KIND[self.code]

    def check_delta(self, delta: float) -> None:
        """A :class:`ParameterError` where a decay rate ``delta`` [s/m] other than 0 is
        given to a law that has none (it would be silently ignored): delta is the decaying
        law's."""
        if delta != 0.0 and self.law != "decaying":
            raise ParameterError(f"delta = {delta:g} s/m is the decaying law's rate, and the friction law is "
                                 f"{self.law}: choose --friction-law decaying, or leave delta at 0")  # fmt: skip

    @property
    def event_driven(self) -> bool:
        """Whether runs are adaptive event-driven (DOP853 between located transitions)."""
        return self.treatment == "event"

    @property
    def switching(self) -> bool:
        """Whether runs are fixed-step RK4 with located stick-slip switches (``auto``)."""
        return self.treatment == "auto"

    @property
    def uses_modes(self) -> bool:
        """Whether runs carry contact modes (stick, slip either way): ``auto`` and ``event``."""
        return self.treatment in ("auto", "event")

    def __call__(self, vr, mu_s: float, mu_m: float, v_m: float):
        """mu at ``vr`` (array or float, m/s) for the given friction parameters."""
        alpha, beta = 3 * (mu_s - mu_m) / (2 * v_m), (mu_s - mu_m) / (2 * v_m**3)
        vr = np.asarray(vr, dtype=float)
        mu = np.vectorize(_compiled("friction_coefficient").py_func)
        out = mu(self.code, vr, mu_s, mu_m, alpha, beta, self.eps, self.delta)
        return float(out) if out.ndim == 0 else out

    def describe(self) -> dict:
        """Attributes a run records: law, treatment, eps, delta (and the legacy kind)."""
        return {"friction_law": self.law, "friction_model": self.treatment, "eps": self.eps, "delta": self.delta}

    @classmethod
    def from_packed(cls, code: float, eps: float, delta: float = 0.0) -> "FrictionLaw":
        """The law of the entries ``friction_law`` (its kernel code), ``eps`` and ``delta``
        of a packed parameter vector."""
        kind = {c: name for name, c in LAW_CODES.items()}[int(code)]
        return cls.named(kind, float(eps), delta=float(delta))

    @classmethod
    def from_attrs(cls, attrs: dict) -> "FrictionLaw":
        """The law a run's attributes describe (:meth:`describe`, or the legacy kind)."""
        eps = float(attrs.get("eps", 1e-3))
        delta = float(attrs.get("delta", 0.0))
        if "friction_model" in attrs:
            return cls.of(str(attrs["friction_law"]), str(attrs["friction_model"]), eps, delta)
        return cls.named(str(attrs.get("friction_law", "sgn")), eps, delta)


def law_name_of_code(code: int) -> str:
    """The law family (cubic, decaying, coulomb) of a kernel code."""
    return _LAW_OF_CODE[int(code)]


for _name in _KERNELS:  # the kernels come from __getattr__, compiled
    del globals()[_name]


def _compiled(name: str) -> Callable:
    import numba as nb

    namespace = globals()
    for kernel, func in _KERNELS.items():  # all at once: they call each other by these names
        if kernel not in namespace:  # a dispatcher once (making one costs a millisecond)
            namespace[kernel] = nb.njit(cache=True, inline="always")(func)
    return namespace[name]


def __getattr__(name: str) -> Callable:
    if name not in _KERNELS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return _compiled(name)
