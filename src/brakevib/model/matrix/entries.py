"""The entries of a model file's matrices as quantities of its system, resolved on demand.

A user names an entry by the matrix and the dofs of its row and column, as the file names
them: ``stiffness[x1,x2]``, ``damping[y1,y1]``, ``mass[x2,x2]``, and an entry of the load
vector by its dof, ``load[y1]`` (spaces around the names, and ``M``, ``C``, ``K``, ``l``
for the matrices, in either case, are accepted; the canonical name is the long one without
spaces). Units are the file's: kg, N s/m, N/m for coordinates in m (``dof_units``), the
load per unit brake force dimensionless; for other coordinates no unit is stated (bare
numbers in the file's units). A mass entry's value must keep M positive definite. A
symmetric matrix (mass always; damping and stiffness where the file's are symmetric, to
the file reader's 1e-12) stays symmetric: its off-diagonal entry sets both [i, j] and
[j, i], and is one quantity by either name (canonical: the row first in file order), so
the two cannot be given different values. An asymmetric matrix's entries are each their
own.

The entries are not listed among the system's quantities (n^2 of them): the system's
:attr:`~brakevib.model.system.System.resolve` gives one by name (:class:`Entries`), a
:class:`~brakevib.model.quantity.Quantity` with ``tail`` set: it has no field in the
packed head, only the model's builder writes it (:meth:`Entries.write`), into the packed
vector's tail (:mod:`.layout`): the matrices the kernels read (M^-1 K, M^-1 C, C,
M^-1 l, M^-1 n_j, M^-1 t_j) recomputed from the file's with the entries set, stored on a
pattern that depends on which entries are set, never on their values (so the vectors of
every sample of a batch have one length), and the override record, from which the
matrices themselves are read back (:meth:`Entries.matrices`: steady sliding, energies).
"""

from __future__ import annotations

import math
import re

import numpy as np

from ...errors import ParameterError
from ..quantity import Quantity
from . import layout

NAMES = {"mass": "mass", "m": "mass", "damping": "damping", "c": "damping", "stiffness": "stiffness",
         "k": "stiffness", "load": "load", "l": "load"}  # fmt: skip
"""What a user may type for each array (lower-cased)."""
_ENTRY = re.compile(r"^\s*([A-Za-z]+)\s*\[(.*)\]\s*$", re.S)
_UNITS = {"mass": "kg", "damping": "N*s/m", "stiffness": "N/m", "load": ""}
_LONG = {"mass": "mass", "damping": "damping", "stiffness": "stiffness", "load": "load per unit brake force"}


def _symmetric(matrix: np.ndarray) -> bool:
    """Symmetric to the model file reader's test of the mass."""
    return bool(np.allclose(matrix, matrix.T, rtol=1e-12, atol=1e-12 * max(float(np.max(np.abs(matrix))), 1e-300)))


class Entries:
    """The entries of one model's matrices (module docstring): ``entries(name)`` is the
    :class:`Quantity` of the entry ``name`` (None for a name not written as an entry;
    :class:`ParameterError` for an entry of a matrix or dof the model does not have)."""

    def __init__(self, model):
        self.model = model
        a, b = model.dofs[0], model.dofs[-1]
        self.hint = f"and each entry of its matrices by dof name, e.g. stiffness[{a},{b}], mass[{a},{a}], load[{b}]"
        self.symmetric = {"mass": True, "damping": _symmetric(model.damping), "stiffness": _symmetric(model.stiffness),
                          "load": False}  # fmt: skip
        self._found: dict[str, Quantity] = {}
        self._kept: dict[bytes, tuple] = {}
        self.places: dict[str, tuple[str, int, int]] = {}
        """canonical name -> (array, row, column); the load's column is 0."""

    # -- names ----------------------------------------------------------------------------

    def __call__(self, name: str) -> Quantity | None:
        if name in self._found:
            return self._found[name]
        match = _ENTRY.match(str(name))
        if not match:
            return None
        array = NAMES.get(match.group(1).lower())
        model = self.model
        if array is None:
            raise ParameterError(f"{name}: no matrix {match.group(1)!r} in model {model.name!r}; its entries are "
                                 "mass[ROW,COL], damping[ROW,COL], stiffness[ROW,COL] and load[DOF]")  # fmt: skip
        index = self._dofs(name, array, match.group(2))
        quantity = self._quantity(name, array, *index)
        self._found[name] = quantity
        return quantity

    def _dofs(self, name: str, array: str, inside: str) -> tuple[int, int]:
        dofs = self.model.dofs
        known = f"dofs of {self.model.name!r}: {', '.join(dofs)}"
        if array == "load":
            dof = inside.strip()
            if dof not in dofs:
                raise ParameterError(f"{name}: {dof!r} is not a dof ({known}); the load is load[DOF]")
            return dofs.index(dof), 0
        cuts = [k for k, ch in enumerate(inside) if ch == ","]
        pairs = [(inside[:k].strip(), inside[k + 1:].strip()) for k in cuts]
        for row, col in pairs:  # a dof's name may hold a comma: the cut that names two dofs
            if row in dofs and col in dofs:
                return dofs.index(row), dofs.index(col)
        if not pairs:
            raise ParameterError(f"{name}: an entry of {array} is {array}[ROW,COL], two dof names ({known})")
        row, col = pairs[0]
        bad = row if row not in dofs else col
        raise ParameterError(f"{name}: {bad!r} is not a dof ({known})")

    def _quantity(self, typed: str, array: str, i: int, j: int) -> Quantity:
        model = self.model
        dofs = model.dofs
        symmetric = self.symmetric[array] and i != j
        if symmetric and i > j:
            i, j = j, i
        canonical = f"load[{dofs[i]}]" if array == "load" else f"{array}[{dofs[i]},{dofs[j]}]"
        self.places[canonical] = (array, i, j)
        unit = _UNITS[array] if model.dof_units == "m" else ""
        if array == "load":
            long = f"load on {dofs[i]} per unit brake force"
        else:
            both = f" = ({dofs[j]}, {dofs[i]}), symmetric" if symmetric else ""
            long = f"{_LONG[array]} entry ({dofs[i]}, {dofs[j]}){both}"
        bounds = (0.0, math.inf) if array == "mass" and i == j else (-math.inf, math.inf)
        aliases = (typed,) if typed != canonical else ()
        return Quantity(canonical, unit, long, bounds=bounds, aliases=aliases, tail=True)

    # -- values ---------------------------------------------------------------------------

    def arrays(self) -> dict[str, np.ndarray]:
        """Copies of the file's mass, damping, stiffness and load (n, 1)."""
        m = self.model
        return {"mass": m.mass.copy(), "damping": m.damping.copy(), "stiffness": m.stiffness.copy(),
                "load": m.load.reshape(-1, 1).copy()}  # fmt: skip

    def matrices(self, p: np.ndarray) -> dict[str, np.ndarray]:
        """The mass, damping, stiffness matrices and load vector (n,) of the packed vector
        ``p``: the file's with its override record applied (the file's own when it has
        none: no copy)."""
        record = layout.overrides(p)
        m = self.model
        if not record.size:
            return {"mass": m.mass, "damping": m.damping, "stiffness": m.stiffness, "load": m.load}
        out = self.arrays()
        arrays = {code: name for name, code in layout.MATRIX_CODES.items()}
        for code, i, j, value in record:
            out[arrays[int(code)]][int(i), int(j)] = value
        out["load"] = out["load"][:, 0]
        return out

    def read(self, quantity: Quantity, p: np.ndarray) -> float:
        """The SI value of entry ``quantity`` in the packed vector ``p``."""
        array, i, j = self.places[quantity.name]
        values = self.matrices(p)[array]
        return float(values[i] if array == "load" else values[i, j])

    def write(self, p: np.ndarray, values: dict[str, float]) -> np.ndarray:
        """The packed vector ``p`` (its head, friction codes and entries already set) with
        the entries ``values`` (SI, by canonical name) set in its tail (module docstring)."""
        if not values:
            return p
        model = self.model
        arrays = self.arrays()
        code_of = layout.MATRIX_CODES
        # every position an entry sets (or set before: they stay), whatever its value: the record and the pattern
        named = {name: np.zeros(array.shape, dtype=bool) for name, array in arrays.items()}
        places = [({v: k for k, v in code_of.items()}[int(code)], int(i), int(j), value)
                  for code, i, j, value in layout.overrides(p)]  # fmt: skip
        for name, value in values.items():
            array, i, j = self.places[name]
            places += [(array, i, j, value)] + ([(array, j, i, value)] if self.symmetric[array] else [])
        for array, i, j, value in places:
            arrays[array][i, j] = value
            named[array][i, j] = True
        mass = arrays["mass"]
        if named["mass"].any():
            try:
                np.linalg.cholesky(0.5 * (mass + mass.T))
            except np.linalg.LinAlgError:
                set_ = ", ".join(f"{n} = {v:g}" for n, v in values.items() if self.places[n][0] == "mass") or \
                    "the mass entries set before"  # fmt: skip
                raise ParameterError(f"{set_}: makes the mass matrix of {model.name!r} not positive definite") from None
        record = np.array([(code_of[name], i, j, arrays[name][i, j]) for name in code_of
                           for i, j in zip(*np.nonzero(named[name]))], dtype=float).reshape(-1, 4)  # fmt: skip
        contacts = model.contacts
        T = int(p[-1])
        codes = [p[layout.code_index(p, j)] for j in range(len(contacts))]
        data = layout.tail(mass, arrays["damping"], arrays["stiffness"], arrays["load"][:, 0],
                           [c.normal for c in contacts], [c.tangential for c in contacts], codes,
                           [c.unilateral for c in contacts], keep=self._patterns(named), record=record)  # fmt: skip
        return layout.assemble(p[:T], data)

    def _patterns(self, named: dict[str, np.ndarray]):
        """Where A_K = M^-1 K, A_C = M^-1 C and C are stored though zero, given the
        positions ``named`` (masks) that entries set: every position an entry's value may
        change, so that the stored pattern is the file's and these, whatever the values.
        M^-1 is taken full within each block of M (the connected parts of its pattern with
        the named mass positions); an entry (k, c) of K changes column c of A_K in the rows
        of k's block; a mass entry every row of its block, in the columns the block's rows
        of K (C) reach."""
        key = b"".join(np.packbits(named[name]).tobytes() for name in sorted(named))
        if key in self._kept:
            return self._kept[key]
        from scipy.sparse.csgraph import connected_components

        model = self.model
        n = model.n
        graph = (model.mass != 0) | named["mass"] | np.eye(n, dtype=bool)
        _, labels = connected_components(graph | graph.T, directed=False)
        block = labels[:, None] == labels[None, :]
        moved = np.isin(labels, labels[np.nonzero(named["mass"].any(axis=1))[0]])
        keep = []
        for name, matrix in (("stiffness", model.stiffness), ("damping", model.damping)):
            entry = (block.astype(int) @ named[name].astype(int)) > 0
            reach = (block.astype(int) @ ((matrix != 0) | named[name]).astype(int)) > 0
            keep.append(entry | (moved[:, None] & reach))
        keep.append(named["damping"].copy())
        self._kept[key] = tuple(keep)
        return self._kept[key]
