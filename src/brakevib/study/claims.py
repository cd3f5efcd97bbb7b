"""The paper's claims as checks on measured numbers, each with a stated tolerance.

A :class:`Claim` is one statement of the paper (its figure, its words) and a list of
:class:`Check` s, each comparing one measured number with what the paper says under an
explicit rule. The verdict follows from the checks alone:

* ``reproduced``      every check passes;
* ``partly``          some pass, some fail;
* ``not reproduced``  none passes.

The measured numbers come from the data files written beside the figures; every check
names the file and the quantity it read, so a reader (and the test suite) can recompute it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

REPRODUCED, PARTLY, NOT_REPRODUCED = "reproduced", "partly", "not reproduced"


@dataclass
class Check:
    """One measured number against the paper, under ``rule``.

    Rules: ``near`` (|measured - target| <= rel_tol * |target|), ``above`` / ``below``
    (measured > target / measured < target), ``ratio`` (target / factor <= measured <=
    target * factor).
    """

    quantity: str
    measured: float
    rule: str
    target: float
    tolerance: float = 0.0
    unit: str = ""
    source: str = ""

    @property
    def passed(self) -> bool:
        m, t = self.measured, self.target
        if m is None or (isinstance(m, float) and math.isnan(m)):
            return False
        if self.rule == "near":
            return abs(m - t) <= self.tolerance * abs(t)
        if self.rule == "above":
            return m > t
        if self.rule == "below":
            return m < t
        if self.rule == "ratio":
            return t / self.tolerance <= m <= t * self.tolerance
        raise ValueError(f"unknown rule {self.rule!r}")

    @property
    def criterion(self) -> str:
        """The rule in words, with its tolerance."""
        u = f" {self.unit}" if self.unit else ""
        if self.rule == "near":
            return f"within {self.tolerance:.0%} of {self.target:.4g}{u}"
        if self.rule == "above":
            return f"> {self.target:.4g}{u}"
        if self.rule == "below":
            return f"< {self.target:.4g}{u}"
        return f"within a factor {self.tolerance:g} of {self.target:.4g}{u}"


@dataclass
class Claim:
    """One statement of the paper and the checks that test it."""

    key: str
    figures: str
    paper: str
    checks: list[Check]
    model: str = ""
    reading: str = "Table 1 as read in docs/model.md (m2 = 8.33 kg disc, mu_m = 0.35, v_m = 25 m/s)"
    alternative: str = ""
    images: list[str] = field(default_factory=list)

    @property
    def verdict(self) -> str:
        passed = [c.passed for c in self.checks]
        if passed and all(passed):
            return REPRODUCED
        return PARTLY if any(passed) else NOT_REPRODUCED

    def as_dict(self) -> dict:
        out = asdict(self)
        out["verdict"] = self.verdict
        for c, d in zip(self.checks, out["checks"]):
            d["passed"] = c.passed
            d["criterion"] = c.criterion
        return out
