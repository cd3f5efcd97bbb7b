"""Uncertain parameters: the distribution of each, their joint law, and samples of it.

A :class:`Distribution` is one uncertain quantity of a system, named as ``--set`` names
it (:meth:`~brakevib.model.system.System.quantity`: a declared quantity, an alias, or a
packed parameter), its arguments in SI. Users write it as text, in the units of
``--set`` (a bare number in the quantity's user unit, the brake's speed in km/h, every
other quantity SI; or a number with a unit)::

    mu_s=normal(0.57, 0.02)              normal(mean, std)
    k12=uniform(35 MN/m, 43 MN/m)        uniform(low, high)
    c12=lognormal(20, 0.1)               lognormal(median, sigma): log X ~ N(log median, sigma^2),
                                         sigma dimensionless (about the coefficient of variation)
    mu_m=truncnormal(0.4, 0.05, 0.3, 0.5)  truncnormal(mean, std, low, high): the normal(mean, std)
                                         restricted to [low, high]

(``--distribution SPEC`` on the command line, repeatable). A config file (``--config``)
holds the same specs in an ``[uncertain]`` table, and a correlation matrix in
``[uncertain.correlation]``::

    [uncertain]
    k1 = "normal(2.0e7, 1.0e6)"
    k3 = "normal(2.0e7, 1.0e6)"
    mu_s = "uniform(0.5, 0.65)"

    [uncertain.correlation]
    names = ["k1", "k3"]             # some of the uncertain quantities
    matrix = [[1.0, 0.6],
              [0.6, 1.0]]            # symmetric positive definite, unit diagonal

Pairs may also be given one at a time, ``k1,k3=0.6`` (:func:`joint_from`'s
``correlations``, the command line's ``--correlation``); pairs not given are
uncorrelated. Dependence is a Gaussian copula: the samples' standard normal scores are
correlated by the Cholesky factor of the matrix and mapped to each marginal through its
inverse CDF, so the matrix is exactly the correlation of normal marginals (for other
marginals, of their normal scores).

Every bad spec is one :class:`~brakevib.errors.ParameterError` naming the culprit: an
unknown quantity or kind, the wrong number of arguments, a std or sigma <= 0, low >= high,
a value outside the quantity's physical range (:attr:`~brakevib.model.quantity.Quantity.bounds`,
also a normal or lognormal law with more than :data:`OUTSIDE` of its probability outside
them: truncate it), a quantity given twice, a correlation matrix that is not symmetric
positive definite with a unit diagonal.

:meth:`Joint.sample` draws ``n`` samples, ``method="random"`` (independent, from
``np.random.default_rng(seed)``) or ``"sobol"`` (scrambled Sobol points,
``scipy.stats.qmc.Sobol(scramble=True, seed=seed)``; balanced for powers of two, any
other count warns and takes the first ``n`` points), through the marginals' inverse CDFs
(``scipy.stats``).
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import ParameterError

KINDS: dict[str, tuple[str, ...]] = {
    "normal": ("mean", "std"),
    "uniform": ("low", "high"),
    "lognormal": ("median", "sigma"),
    "truncnormal": ("mean", "std", "low", "high"),
}
"""The kinds of marginal and their arguments, in order."""
SCALES = {"std"}
"""Arguments that are a spread in the quantity's unit (not a value: no bounds check)."""
OUTSIDE = 1e-6
"""A law may put at most this probability outside its quantity's physical range (a sample
that falls outside is still refused, naming it)."""
METHODS = ("sobol", "random")
SOBOL_BITS = 30
_SPEC = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*\((.*)\)\s*$", re.S)


@dataclass(frozen=True)
class Distribution:
    """One uncertain quantity: ``name`` (the system's quantity name), ``kind`` (a key of
    :data:`KINDS`), ``args`` in SI (``sigma`` of the lognormal dimensionless), and the
    quantity's user unit and factor for :meth:`describe`."""

    name: str
    kind: str
    args: tuple[float, ...]
    unit: str = ""
    factor: float = 1.0

    def frozen(self):
        """The ``scipy.stats`` frozen distribution (SI)."""
        from scipy import stats

        a = self.args
        if self.kind == "normal":
            return stats.norm(loc=a[0], scale=a[1])
        if self.kind == "uniform":
            return stats.uniform(loc=a[0], scale=a[1] - a[0])
        if self.kind == "lognormal":
            return stats.lognorm(s=a[1], scale=a[0])
        if self.kind == "truncnormal":
            return stats.truncnorm((a[2] - a[0]) / a[1], (a[3] - a[0]) / a[1], loc=a[0], scale=a[1])
        raise ParameterError(f"distribution of {self.name}: unknown kind {self.kind!r}; known: {', '.join(KINDS)}")

    def ppf(self, u) -> np.ndarray:
        """The inverse CDF at probabilities ``u`` (SI)."""
        return np.asarray(self.frozen().ppf(np.asarray(u, dtype=float)), dtype=float)

    def describe(self) -> str:
        """``"mu_s ~ normal(0.57, 0.02)"`` in the quantity's user unit."""
        shown = [a if (k == "sigma") else a / self.factor for k, a in zip(KINDS[self.kind], self.args)]
        unit = f" [{self.unit}]" if self.unit else ""
        return f"{self.name} ~ {self.kind}({', '.join(f'{v:.6g}' for v in shown)}){unit}"

    def to_dict(self) -> dict:
        return {"name": self.name, "kind": self.kind, "args": list(self.args), "describe": self.describe()}


@dataclass(frozen=True)
class Joint:
    """Marginals and the correlation matrix of their normal scores (None: independent)."""

    marginals: tuple[Distribution, ...]
    correlation: np.ndarray | None = None

    def __post_init__(self):
        if not self.marginals:
            raise ParameterError("no uncertain parameters: give at least one distribution")
        if self.correlation is not None:
            object.__setattr__(self, "correlation", check_correlation(self.correlation, self.names))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.marginals)

    @property
    def dimension(self) -> int:
        return len(self.marginals)

    def uniforms(self, n: int, method: str = "sobol", seed: int | None = 0) -> np.ndarray:
        """``(n, d)`` points in the open unit cube (independent uniforms or scrambled
        Sobol points)."""
        n, d = int(n), self.dimension
        if n < 1:
            raise ParameterError(f"samples = {n}: must be at least 1")
        if seed is not None and not (isinstance(seed, (int, np.integer)) and seed >= 0):
            raise ParameterError(f"seed = {seed!r}: must be a non-negative integer (or None)")
        if method == "random":
            rng = np.random.default_rng(seed)
            return (rng.integers(0, 2**53, size=(n, d)) + 0.5) / 2.0**53  # strictly inside (0, 1)
        if method == "sobol":
            from scipy.stats import qmc

            sobol = qmc.Sobol(d, scramble=True, seed=seed, bits=SOBOL_BITS)
            m = int(math.ceil(math.log2(n)))
            if n == 2**m:
                u = sobol.random_base2(m)
            else:
                warnings.warn(f"Sobol sampling: {n} samples is not a power of two, so the points lose their "
                              f"balance; {2**m} would keep it", stacklevel=3)  # fmt: skip
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    u = sobol.random(n)
            return u + 2.0 ** -(SOBOL_BITS + 1)  # the middle of each point's cell: strictly inside (0, 1)
        raise ParameterError(f"sampling method {method!r}: known: {', '.join(METHODS)}")

    def transform(self, u: np.ndarray) -> np.ndarray:
        """Points ``u`` of the unit cube (n, d) to samples (n, d) of the joint law, SI."""
        u = np.asarray(u, dtype=float)
        if self.correlation is not None:
            from scipy.stats import norm

            L = np.linalg.cholesky(self.correlation)
            u = norm.cdf(norm.ppf(u) @ L.T)
        return np.column_stack([m.ppf(u[:, j]) for j, m in enumerate(self.marginals)])

    def sample(self, n: int, method: str = "sobol", seed: int | None = 0) -> np.ndarray:
        """``(n, d)`` samples (SI), column ``j`` of :attr:`marginals` ``[j]``."""
        return self.transform(self.uniforms(n, method, seed))

    def describe(self) -> list[str]:
        return [m.describe() for m in self.marginals]

    def to_dict(self) -> dict:
        corr = None if self.correlation is None else self.correlation.tolist()
        return {"marginals": [m.to_dict() for m in self.marginals], "correlation": corr}


def check_correlation(matrix: Any, names: Sequence[str]) -> np.ndarray:
    """``matrix`` as a float array if it is a correlation matrix of ``names`` (square of
    their number, finite, symmetric, unit diagonal, entries in [-1, 1], positive
    definite), else one :class:`ParameterError` naming the culprit."""
    names = list(names)
    try:
        C = np.array(matrix, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"correlation matrix of {', '.join(names)}: not a matrix of numbers") from None
    d = len(names)
    if C.shape != (d, d):
        raise ParameterError(f"correlation matrix of {', '.join(names)}: shape {C.shape}, expected ({d}, {d})")
    if not np.all(np.isfinite(C)):
        raise ParameterError(f"correlation matrix of {', '.join(names)}: entries must be finite")
    for i in range(d):
        if C[i, i] != 1.0:
            raise ParameterError(f"correlation matrix: diagonal entry of {names[i]} is {float(C[i, i])!r}, must be 1")
        for j in range(i + 1, d):
            if C[i, j] != C[j, i]:
                raise ParameterError(f"correlation matrix: not symmetric at ({names[i]}, {names[j]}): "
                                     f"{float(C[i, j])!r} != {float(C[j, i])!r}")  # fmt: skip
            if not -1.0 < C[i, j] < 1.0:
                raise ParameterError(f"correlation of {names[i]} and {names[j]} = {float(C[i, j])!r}: must be strictly "
                                     "between -1 and 1")  # fmt: skip
    for k in range(2, d + 1):  # the first leading block that is not positive definite names the culprits
        try:
            np.linalg.cholesky(C[:k, :k])
        except np.linalg.LinAlgError:
            smallest = float(np.linalg.eigvalsh(C[:k, :k])[0])
            raise ParameterError(f"correlation matrix of {', '.join(names[:k])}: not positive definite (smallest "
                                 f"eigenvalue {smallest:.3g})") from None  # fmt: skip
    return C


def _split_args(text: str) -> list[str]:
    return [part.strip() for part in text.split(",")] if text.strip() else []


def parse_distribution(system, text: str, *, what: str = "--distribution") -> Distribution:
    """``"mu_s=normal(0.57, 0.02)"`` as a :class:`Distribution` of ``system``'s quantity
    (module docstring); one :class:`ParameterError` naming the culprit for a bad spec."""
    name, sep, law = str(text).partition("=")
    name, law = name.strip(), law.strip()
    if not sep or not name or not law:
        raise ParameterError(f"{what} {text!r}: expected NAME=KIND(ARGS), e.g. mu_s=normal(0.57, 0.02)")
    return _distribution(system, name, law, f"{what} {text!r}")


def _distribution(system, name: str, law: str, where: str) -> Distribution:
    from ..units import to_si

    try:
        q = system.quantity(name)
    except ParameterError as exc:
        raise ParameterError(f"{where}: {exc}") from None
    match = _SPEC.match(law)
    if not match:
        raise ParameterError(f"{where}: expected KIND(ARGS), e.g. normal(0.57, 0.02); kinds: {', '.join(KINDS)}")
    kind, parts = match.group(1).lower(), _split_args(match.group(2))
    if kind not in KINDS:
        raise ParameterError(f"{where}: unknown distribution {kind!r}; known: {', '.join(KINDS)}")
    labels = KINDS[kind]
    if len(parts) != len(labels):
        raise ParameterError(f"{where}: {kind} takes {len(labels)} arguments ({', '.join(labels)}), got {len(parts)}")
    args = []
    for label, part in zip(labels, parts):
        at = f"{where}: {label}"
        if label == "sigma":
            value = to_si(part, name=at, si_unit="")
        elif label in SCALES:
            value = to_si(part, name=at, si_unit=q.unit, default_unit=q.user_unit)
        else:  # a value: its unit and the quantity's physical range
            value = to_si(part, name=at, si_unit=q.unit, default_unit=q.user_unit)
            try:
                q.check(value)
            except ParameterError as exc:
                raise ParameterError(f"{at}: {exc}") from None
        if not math.isfinite(value):
            raise ParameterError(f"{at} = {part!r}: must be a finite number")
        args.append(float(value))
    a = dict(zip(labels, args))
    for label in ("std", "sigma"):
        if label in a and not a[label] > 0:
            raise ParameterError(f"{where}: {label} = {a[label]!r} must be positive")
    if "low" in a and not a["low"] < a["high"]:
        raise ParameterError(f"{where}: low must be below high")
    dist = Distribution(q.name, kind, tuple(args), q.display_unit, q.factor)
    low, high = q.bounds
    frozen = dist.frozen()
    outside = (frozen.cdf(low) if low > -math.inf else 0.0) + (frozen.sf(high) if high < math.inf else 0.0)
    if outside > OUTSIDE:
        unit = f" {q.unit}" if q.unit else ""
        raise ParameterError(f"{where}: puts probability {outside:.3g} outside the physical range of {q.name} "
                             f"({low:g}{unit} to {high:g}{unit}); truncate it: truncnormal(mean, std, low, "
                             "high)")  # fmt: skip
    return dist


def _outside_brackets(text: str) -> list[str]:
    """``text`` split at the commas outside brackets (a matrix entry's name,
    ``stiffness[x1,x2]``, holds one)."""
    parts, depth, start = [], 0, 0
    for k, ch in enumerate(text):
        depth += (ch == "[") - (ch == "]")
        if ch == "," and depth == 0:
            parts.append(text[start:k])
            start = k + 1
    return parts + [text[start:]]


def parse_correlation(system, names: Sequence[str], text: str) -> tuple[str, str, float]:
    """``"k1,k3=0.6"`` as (name, name, correlation), both names among ``names`` (the
    uncertain quantities, by their canonical names)."""
    pair, sep, value = str(text).partition("=")
    parts = [p.strip() for p in _outside_brackets(pair)]
    if not sep or len(parts) != 2 or not all(parts) or not value.strip():
        raise ParameterError(f"--correlation {text!r}: expected NAME,NAME=VALUE, e.g. k1,k3=0.6")
    picked = []
    for part in parts:
        try:
            canonical = system.quantity(part).name
        except ParameterError as exc:
            raise ParameterError(f"--correlation {text!r}: {exc}") from None
        if canonical not in names:
            raise ParameterError(f"--correlation {text!r}: {part} has no distribution; uncertain: {', '.join(names)}")
        picked.append(canonical)
    if picked[0] == picked[1]:
        raise ParameterError(f"--correlation {text!r}: a quantity with itself")
    try:
        rho = float(value)
    except ValueError:
        raise ParameterError(f"--correlation {text!r}: {value.strip()!r} is not a number") from None
    return picked[0], picked[1], rho


def joint_from(system, specs: Sequence[str] = (), table: Mapping[str, Any] | None = None,
               correlations: Sequence[str] = ()) -> Joint:  # fmt: skip
    """The :class:`Joint` of ``system``'s uncertain quantities: a config's ``[uncertain]``
    ``table`` (its ``correlation`` sub-table a matrix, module docstring), then the
    command line's ``specs`` (``--distribution``, which win for the same quantity) and
    pairwise ``correlations`` (``k1,k3=0.6``)."""
    table = dict(table or {})
    corr_table = table.pop("correlation", None)
    marginals: dict[str, Distribution] = {}
    fields: dict[str, str] = {}

    def add(dist: Distribution, where: str, replace: bool) -> None:
        if dist.name in marginals and not replace:
            raise ParameterError(f"{where}: {dist.name} has a distribution already")
        marginals[dist.name] = dist
        q = system.quantity(dist.name)
        for field in () if q.tail else q.fields:  # an entry of the matrices: its name is its place
            other = fields.setdefault(field, dist.name)
            if other != dist.name:
                raise ParameterError(f"{where}: {dist.name} and {other} both set {field}")

    for key, value in table.items():
        where = f"[uncertain] {key}"
        if not isinstance(value, str):
            raise ParameterError(f'{where} = {value!r}: expected a string, e.g. {key} = "normal(0.57, 0.02)"')
        add(_distribution(system, key, value.strip(), f"{where} = {value!r}"), where, replace=False)
    from_table = set(marginals)
    given: set[str] = set()
    for text in specs:
        dist = parse_distribution(system, text)
        if dist.name in given:
            raise ParameterError(f"--distribution {text!r}: {dist.name} has a distribution already")
        given.add(dist.name)
        add(dist, f"--distribution {text!r}", replace=dist.name in from_table)
    if not marginals:
        raise ParameterError("no uncertain parameters: give --distribution NAME=KIND(ARGS) or an [uncertain] table")
    names = tuple(marginals)
    C = np.eye(len(names))
    correlated = False
    if corr_table is not None:
        if not isinstance(corr_table, Mapping) or set(corr_table) != {"names", "matrix"}:
            raise ParameterError("[uncertain.correlation]: expected names = [...] and matrix = [[...], ...]")
        picked = []
        for n in corr_table["names"]:
            try:
                canonical = system.quantity(str(n)).name
            except ParameterError as exc:
                raise ParameterError(f"[uncertain.correlation] names: {exc}") from None
            if canonical not in names:
                raise ParameterError(f"[uncertain.correlation] names: {n} has no distribution; uncertain: "
                                     f"{', '.join(names)}")  # fmt: skip
            picked.append(canonical)
        if len(set(picked)) != len(picked):
            raise ParameterError(f"[uncertain.correlation] names: {', '.join(picked)} repeats a quantity")
        block = check_correlation(corr_table["matrix"], picked)
        index = [names.index(n) for n in picked]
        C[np.ix_(index, index)] = block
        correlated = True
    for text in correlations:
        a, b, rho = parse_correlation(system, names, text)
        i, j = names.index(a), names.index(b)
        C[i, j] = C[j, i] = rho
        correlated = True
    return Joint(tuple(marginals.values()), C if correlated else None)
