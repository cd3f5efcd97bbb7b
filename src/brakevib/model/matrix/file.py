"""The model file: an N-DOF friction-contact model from matrices, read and checked.

A model file is TOML, SI units, and data only: it never runs code (``.npy``/``.npz`` are
read with pickles refused, MatrixMarket with scipy's reader). The equations it describes,

    M q'' + C q' + K q = p l + sum over contacts j of (-N_j n_j + mu_j(vr_j) N_j t_j),

    g_j = n_j . q (compression positive),   N_j = k_j g_j + c_j n_j . q'
          (unilateral: N_j = max(0, k_j g_j + c_j n_j . q'), contact loss),
    vr_j = t_j . q' - v,

with q the generalised coordinates named by ``dofs``, p the brake force, l the ``load``
(generalised force per unit p), v the sliding ``speed``. Keys::

    name = "my-brake"                       # default: the file's stem
    description = "..."                      # optional
    dofs = ["x1", "y1", ...]                 # names of q (n of them)
    dof_units = "m"                          # optional, default "m"
    mass = "M.npy"                           # n x n, symmetric positive-definite
    damping = "C.npy"                        # optional (zero)
    stiffness = "K.npy"                      # structure only: contact springs are in [[contact]]
    load = { y1 = 1.0, y3 = -1.0 }           # optional (zero)
    speed = 11.1                             # sliding speed v [m/s]
    pressure = 4000.0                        # optional brake force p [N], default 1000 N
    observed = "x2"                          # optional: the dof orbit diagrams sample
    [run]                                    # optional: dt, transient, duration [s]
    [[contact]]                              # one block per friction contact
    name = "12"                              # optional, default c1, c2, ... (letters, digits, _)
    normal = { y1 = 1.0, y2 = -1.0 }
    tangential = { x1 = 1.0, x2 = -1.0 }
    stiffness = 3.9e7                        # k [N/m] > 0
    damping = 495.0                          # c [N s/m] >= 0, default 0
    unilateral = false                       # default false
    friction = { law = "cubic", mu_s = 0.57, mu_m = 0.35, v_m = 25.0 }

Matrices are a file (``"M.npy"``, ``"model.npz:M"``, ``"M.mtx"``) or an inline list of
rows; vectors (``load``, ``normal``, ``tangential``) a ``{dof = value}`` table, a file of
the same kinds or an inline list. Paths are relative to the TOML file. Friction laws
(:mod:`brakevib.model.friction`): ``cubic`` (mu_s, mu_m, v_m), ``decaying`` (mu_s,
delta [s/m], default 0), ``coulomb`` (mu_m).

:func:`read_model` gives a :class:`MatrixModel`; every fault is one
:class:`~brakevib.errors.ParameterError` line naming the file, the key and the matrix.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import ParameterError
from ..friction import LAWS

DEFAULT_PRESSURE = 1000.0
"""The brake force p [N] of a model file without ``pressure``."""

_TOP_KEYS = ("name", "description", "dofs", "dof_units", "mass", "damping", "stiffness", "load", "speed", "pressure",
             "observed", "run", "contact")  # fmt: skip
_CONTACT_KEYS = ("name", "normal", "tangential", "stiffness", "damping", "unilateral", "friction")
_RUN_KEYS = ("dt", "transient", "duration")
_FRICTION_KEYS = {"cubic": ("mu_s", "mu_m", "v_m"), "decaying": ("mu_s", "delta"), "coulomb": ("mu_m",)}
_NAME = re.compile(r"^[A-Za-z0-9_]+$")


@dataclass(frozen=True)
class MatrixContact:
    """One friction contact: normal ``n`` and tangential ``t`` vectors over the dofs, its
    stiffness ``k`` [N/m] and damping ``c`` [N s/m], unilateral or not, and its friction
    law (``law`` and the coefficients; those the law does not use are set so that every
    law's kernel arithmetic stays finite)."""

    name: str
    normal: np.ndarray
    tangential: np.ndarray
    k: float
    c: float
    unilateral: bool
    law: str
    mu_s: float
    mu_m: float
    v_m: float
    delta: float


@dataclass(frozen=True)
class MatrixModel:
    """A model file, read and checked (module docstring): matrices dense, n x n."""

    path: Path
    name: str
    description: str
    dofs: tuple[str, ...]
    dof_units: str
    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    load: np.ndarray
    speed: float
    pressure: float
    contacts: tuple[MatrixContact, ...]
    observed: str
    run: dict

    @property
    def n(self) -> int:
        return len(self.dofs)


class _Reader:
    """Reads one file's entries; :meth:`fail` raises the one-line error."""

    def __init__(self, path: Path):
        self.path = path
        self.base = path.parent

    def fail(self, key: str, message: str):
        raise ParameterError(f"model file {self.path}: {key}: {message}")

    # -- numbers ----------------------------------------------------------------------

    def number(self, key: str, value, *, low: float = -math.inf, strict: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, f"{value!r} is not a number")
        value = float(value)
        if not math.isfinite(value):
            self.fail(key, f"{value!r} is not finite")
        if value < low or (strict and value == low):
            self.fail(key, f"{value!r} must be {'>' if strict else '>='} {low:g}")
        return value

    # -- arrays -----------------------------------------------------------------------

    def _file(self, key: str, spec: str) -> np.ndarray:
        name, _, member = spec.rpartition(":") if ".npz:" in spec else (spec, "", "")
        file = self.base / Path(name).expanduser()  # relative to the model file; an absolute path stays
        where = f"{spec!r}"
        if not file.is_file():
            self.fail(key, f"no file {str(file)!r}")
        suffix = file.suffix.lower()
        magic = {".npy": b"\x93NUMPY", ".npz": b"PK"}.get(suffix)
        if magic is not None:  # numpy would take any other file for a pickle, and refuse it as one
            with open(file, "rb") as handle:
                if handle.read(len(magic)) != magic:
                    self.fail(key, f"cannot read {where}: not a {suffix} file")
        try:
            if suffix == ".npy":
                return np.load(file, allow_pickle=False)
            if suffix == ".npz":
                if not member:
                    self.fail(key, f"{where}: name the array inside, as {name}:KEY")
                with np.load(file, allow_pickle=False) as archive:
                    if member not in archive.files:
                        self.fail(key, f"{where}: no array {member!r} in it; it holds {', '.join(archive.files)}")
                    return archive[member]
            if suffix == ".mtx":
                import scipy.io
                import scipy.sparse

                data = scipy.io.mmread(file)
                return data.toarray() if scipy.sparse.issparse(data) else np.asarray(data)
        except ParameterError:
            raise
        except ValueError as exc:
            if "pickle" in str(exc).lower():
                self.fail(key, f"{where} holds pickled objects: refused (a model file is data and never runs code)")
            self.fail(key, f"cannot read {where}: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}")
        except Exception as exc:  # a damaged or foreign file: its reader's complaint, in one line
            text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            self.fail(key, f"cannot read {where}: {text}")
        self.fail(key, f"{where}: expected a .npy, .npz (as FILE.npz:KEY) or .mtx (MatrixMarket) file")

    def _numeric(self, key: str, array, what: str) -> np.ndarray:
        array = np.asarray(array)
        if array.dtype == object or not (np.issubdtype(array.dtype, np.number) or array.dtype == bool):
            self.fail(key, f"{what} holds non-numbers (dtype {array.dtype})")
        if np.iscomplexobj(array):
            if np.any(np.imag(array) != 0):
                self.fail(key, f"{what} is complex; the model is real")
            array = np.real(array)
        array = np.asarray(array, dtype=float)
        bad = np.argwhere(~np.isfinite(array))
        if bad.size:
            where = tuple(int(i) for i in bad[0])
            self.fail(key, f"{what} has a non-finite entry {float(array[where])!r} at {where}")
        return array

    def matrix(self, key: str, value, n: int) -> np.ndarray:
        if isinstance(value, str):
            array, what = self._file(key, value), repr(value)
        elif isinstance(value, list):
            rows = value
            if not all(isinstance(r, list) for r in rows) or len({len(r) for r in rows}) > 1:
                self.fail(key, "an inline matrix is a list of rows of equal length")
            if any(isinstance(x, bool) or not isinstance(x, (int, float)) for r in rows for x in r):
                self.fail(key, "an inline matrix holds numbers only")
            array, what = np.array(rows, dtype=float), "the inline matrix"
        else:
            self.fail(key, f"expected a file name or a list of rows, got {type(value).__name__}")
        array = self._numeric(key, array, what)
        if array.shape != (n, n):
            self.fail(key, f"{what} has shape {array.shape}, expected ({n}, {n}) for the {n} dofs")
        return array

    def vector(self, key: str, value, dofs: tuple[str, ...]) -> np.ndarray:
        n = len(dofs)
        if isinstance(value, dict):
            out = np.zeros(n)
            for name, entry in value.items():
                if name not in dofs:
                    self.fail(key, f"{name!r} is not in dofs ({', '.join(dofs)})")
                out[dofs.index(name)] = self.number(f"{key}.{name}", entry)
            return out
        if isinstance(value, str):
            array, what = self._file(key, value), repr(value)
        elif isinstance(value, list):
            if any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in value):
                self.fail(key, "an inline vector is a list of numbers")
            array, what = np.array(value, dtype=float), "the inline vector"
        else:
            self.fail(key, f"expected a {{dof = value}} table, a file name or a list, got {type(value).__name__}")
        array = self._numeric(key, array, what)
        if array.ndim == 2 and 1 in array.shape:  # a MatrixMarket column or row
            array = array.reshape(-1)
        if array.shape != (n,):
            self.fail(key, f"{what} has shape {array.shape}, expected ({n},) for the {n} dofs")
        return array


def _check_keys(reader: _Reader, table: dict, known: tuple[str, ...], where: str) -> None:
    for key in table:
        if key not in known:
            reader.fail(f"{where}{key}", f"unknown key; known: {', '.join(known)}")


def _friction(reader: _Reader, key: str, table) -> dict:
    if not isinstance(table, dict):
        reader.fail(key, "expected a table such as { law = \"cubic\", mu_s = 0.57, mu_m = 0.35, v_m = 25.0 }")
    law = table.get("law")
    if law not in LAWS:
        reader.fail(f"{key}.law", f"{law!r}: expected one of {', '.join(LAWS)}")
    needed = _FRICTION_KEYS[law]
    _check_keys(reader, table, ("law",) + needed, f"{key}.")
    values = {}
    for name in needed:
        if name not in table:
            if name == "delta":
                values[name] = 0.0
                continue
            reader.fail(f"{key}.{name}", f"missing (the {law} law needs {', '.join(needed)})")
        low, strict = {"mu_s": (0.0, True), "mu_m": (0.0, False), "v_m": (0.0, True), "delta": (0.0, False)}[name]
        values[name] = reader.number(f"{key}.{name}", table[name], low=low, strict=strict)
    if law == "cubic" and values["mu_m"] > values["mu_s"]:
        reader.fail(f"{key}.mu_m", f"{values['mu_m']!r} must not exceed mu_s = {values['mu_s']!r}")
    mu_s = values.get("mu_s", values.get("mu_m"))
    return dict(law=law, mu_s=mu_s, mu_m=values.get("mu_m", mu_s), v_m=values.get("v_m", 1.0),
                delta=values.get("delta", 0.0))  # fmt: skip


def _contact(reader: _Reader, j: int, block, dofs: tuple[str, ...]) -> MatrixContact:
    where = f"contact[{j}]"
    if not isinstance(block, dict):
        reader.fail(where, "expected a [[contact]] table")
    _check_keys(reader, block, _CONTACT_KEYS, f"{where}.")
    name = block.get("name", f"c{j + 1}")
    if not isinstance(name, str) or not _NAME.match(name):
        reader.fail(f"{where}.name", f"{name!r}: letters, digits and _ only (it names parameters k_NAME, ...)")
    where = f"contact {name!r}"
    for key in ("normal", "tangential", "stiffness", "friction"):
        if key not in block:
            reader.fail(f"{where}.{key}", "missing")
    normal = reader.vector(f"{where}.normal", block["normal"], dofs)
    tangential = reader.vector(f"{where}.tangential", block["tangential"], dofs)
    for key, vector in (("normal", normal), ("tangential", tangential)):
        if not np.any(vector):
            reader.fail(f"{where}.{key}", "is zero")
    unilateral = block.get("unilateral", False)
    if not isinstance(unilateral, bool):
        reader.fail(f"{where}.unilateral", f"{unilateral!r}: expected true or false")
    return MatrixContact(
        name=name, normal=normal, tangential=tangential,
        k=reader.number(f"{where}.stiffness", block["stiffness"], low=0.0, strict=True),
        c=reader.number(f"{where}.damping", block.get("damping", 0.0), low=0.0),
        unilateral=unilateral, **_friction(reader, f"{where}.friction", block["friction"]),
    )  # fmt: skip


def _default_observed(dofs: tuple[str, ...], contacts: tuple[MatrixContact, ...]) -> str:
    """The first dof of the first contact's tangential vector with the largest |t|."""
    if not contacts:
        return dofs[0]
    t = np.abs(contacts[0].tangential)
    return dofs[int(np.argmax(t))]


def read_model(path: str | Path) -> MatrixModel:
    """The model file ``path`` (module docstring), checked: one :class:`ParameterError`
    line names the key, file or matrix at fault."""
    path = Path(path).expanduser()
    if not path.is_file():
        raise ParameterError(f"model file {path}: no such file")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"model file {path}: not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"model file {path}: cannot read it: {exc}") from None
    reader = _Reader(path)
    _check_keys(reader, data, _TOP_KEYS, "")
    for key in ("dofs", "mass", "stiffness", "speed"):
        if key not in data:
            reader.fail(key, "missing")
    dofs = data["dofs"]
    if not isinstance(dofs, list) or not dofs or not all(isinstance(d, str) and d.strip() for d in dofs):
        reader.fail("dofs", "expected a non-empty list of names")
    dofs = tuple(d.strip() for d in dofs)
    twice = sorted({d for d in dofs if dofs.count(d) > 1})
    if twice:
        reader.fail("dofs", f"{twice[0]!r} is named twice")
    clash = sorted(set(dofs) & {"d" + d for d in dofs})
    if clash:
        reader.fail("dofs", f"{clash[0]!r} is also the name of the velocity of {clash[0][1:]!r} (the states are the "
                            "dofs and d + each dof)")  # fmt: skip
    n = len(dofs)
    mass = reader.matrix("mass", data["mass"], n)
    if not np.allclose(mass, mass.T, rtol=1e-12, atol=1e-12 * np.max(np.abs(mass))):
        reader.fail("mass", "is not symmetric")
    try:
        np.linalg.cholesky(0.5 * (mass + mass.T))
    except np.linalg.LinAlgError:
        reader.fail("mass", "is not positive-definite")
    damping = reader.matrix("damping", data["damping"], n) if "damping" in data else np.zeros((n, n))
    stiffness = reader.matrix("stiffness", data["stiffness"], n)
    load = reader.vector("load", data["load"], dofs) if "load" in data else np.zeros(n)
    blocks = data.get("contact", [])
    if not isinstance(blocks, list):
        reader.fail("contact", "expected [[contact]] blocks")
    contacts = tuple(_contact(reader, j, block, dofs) for j, block in enumerate(blocks))
    names = [c.name for c in contacts]
    twice = sorted({s for s in names if names.count(s) > 1})
    if twice:
        reader.fail("contact", f"the name {twice[0]!r} is given twice")
    observed = data.get("observed", _default_observed(dofs, contacts))
    if observed not in dofs:
        reader.fail("observed", f"{observed!r} is not in dofs ({', '.join(dofs)})")
    run = data.get("run", {})
    if not isinstance(run, dict):
        reader.fail("run", "expected a [run] table")
    _check_keys(reader, run, _RUN_KEYS, "run.")
    run = {k: reader.number(f"run.{k}", v, low=0.0, strict=(k != "transient")) for k, v in run.items()}
    texts = {}
    for key, default in (("name", path.stem), ("description", ""), ("dof_units", "m")):
        value = data.get(key, default)
        if not isinstance(value, str):
            reader.fail(key, f"{value!r}: expected a string")
        texts[key] = value
    return MatrixModel(
        path=path.resolve(), dofs=dofs, mass=mass, damping=damping, stiffness=stiffness, load=load,
        speed=reader.number("speed", data["speed"], low=0.0),
        pressure=reader.number("pressure", data.get("pressure", DEFAULT_PRESSURE), low=0.0),
        contacts=contacts, observed=observed, run=run, **texts,
    )  # fmt: skip
