"""Friction laws mu(vr): the paper's Stribeck-type cubic law and its variants.

Eq. (8) of the paper, with the sign convention of MODEL.md (vr < 0 while the disc drags
the pad, so mu > 0 then)::

    mu(vr) = -mu_s s(vr) + alpha vr - beta vr^3

where ``s`` is the switching function of the law:

* ``sgn``      s = sgn(vr), the paper's form (sgn(0) = 0);
* ``tanh``     s = tanh(vr / eps), a regularised form, smooth, stiff as eps -> 0;
* ``coulomb``  mu = -mu_m sgn(vr): constant kinetic friction, no Stribeck slope (the
  model is then linear while the pads slide; used to check the integrators).

Each law is a compiled kernel identified by an integer code so that one compiled
right-hand side serves every law; :class:`FrictionLaw` is the user-facing description.
"""

from __future__ import annotations

import math
from typing import Literal

import numba as nb
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from ..errors import ParameterError

SGN, TANH, COULOMB = 0, 1, 2
LAW_CODES = {"sgn": SGN, "tanh": TANH, "coulomb": COULOMB}


@nb.njit(cache=True, inline="always")
def friction_mu(law: int, vr: float, mu_s: float, mu_m: float, alpha: float, beta: float, eps: float) -> float:
    """Friction coefficient at relative sliding velocity ``vr`` [m/s] for law code ``law``."""
    if law == COULOMB:
        return -mu_m * np.sign(vr)
    if law == TANH:
        switch = math.tanh(vr / eps)
    else:
        switch = np.sign(vr)
    return -mu_s * switch + alpha * vr - beta * vr * vr * vr


@nb.njit(cache=True, inline="always")
def friction_slope(law: int, vr: float, mu_s: float, mu_m: float, alpha: float, beta: float, eps: float) -> float:
    """d mu / d vr [s/m]; for ``sgn`` and ``coulomb`` the jump at vr = 0 is left out."""
    if law == COULOMB:
        return 0.0
    slope = alpha - 3.0 * beta * vr * vr
    if law == TANH:
        c = math.cosh(vr / eps)
        slope -= mu_s / (eps * c * c)
    return slope


class FrictionLaw(BaseModel):
    """Which friction law a run uses: ``sgn`` (the paper's), ``tanh`` (regularised) or ``coulomb``."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    kind: Literal["sgn", "tanh", "coulomb"] = "sgn"
    eps: float = Field(1e-3, gt=0, description="regularisation velocity of the tanh law [m/s]")

    @classmethod
    def named(cls, kind: str, eps: float | None = None) -> "FrictionLaw":
        """The law ``kind`` (with ``eps`` for tanh); an unknown name raises :class:`ParameterError`."""
        if kind not in LAW_CODES:
            raise ParameterError(f"unknown friction law {kind!r}; known: {', '.join(LAW_CODES)}")
        if eps is not None and not (math.isfinite(eps) and eps > 0):
            raise ParameterError(f"eps = {eps!r}: must be a positive regularisation velocity in m/s")
        return cls(kind=kind) if eps is None else cls(kind=kind, eps=eps)

    @property
    def code(self) -> int:
        return LAW_CODES[self.kind]

    def __call__(self, vr, mu_s: float, mu_m: float, v_m: float):
        """mu at ``vr`` (array or float, m/s) for the given friction parameters."""
        alpha, beta = 3 * (mu_s - mu_m) / (2 * v_m), (mu_s - mu_m) / (2 * v_m**3)
        vr = np.asarray(vr, dtype=float)
        out = np.vectorize(friction_mu.py_func)(self.code, vr, mu_s, mu_m, alpha, beta, self.eps)
        return float(out) if out.ndim == 0 else out
