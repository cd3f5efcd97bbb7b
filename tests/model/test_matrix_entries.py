"""Entries of a model file's matrices as quantities (model/matrix/entries.py) against an
edited file: setting ``stiffness[x1,x2]`` (or a mass, damping or load entry) by name gives
the packed vector, steady state and eigenvalues of the file with that entry edited, bit for
bit; the stored pattern, and with it the vector's length, depends on which entries are set,
not on their values; bad entries are one line naming them. (The closed-form checks of
entries through the CEA: tests/uq/test_uq_matrix_entries.py.)"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from brakevib.errors import ParameterError
from brakevib.model import load_model
from brakevib.model.matrix import layout, read_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
HOFFMANN, PAPER = EXAMPLES / "hoffmann-2dof.toml", EXAMPLES / "paper-6dof.toml"


def edited(path: Path, tmp_path: Path, key: str, i: int, j: int, value: float, symmetric: bool) -> Path:
    """``path`` rewritten with entry (i, j) of matrix ``key`` (and (j, i)) set to ``value``:
    the matrix as an inline list of rows, everything else as it was."""
    model = read_model(path)
    matrix = getattr(model, key).copy()
    matrix[i, j] = value
    if symmetric:
        matrix[j, i] = value
    rows = "[" + ", ".join("[" + ", ".join(repr(float(x)) for x in row) + "]" for row in matrix) + "]"
    text = path.read_text()
    text = re.sub(rf"(?ms)^{key} = \[\[.*?\]\]\n", f"{key} = {rows}\n", text, count=1)
    out = tmp_path / path.name
    out.write_text(text)
    return out


def kernel_part(p: np.ndarray) -> np.ndarray:
    """``p`` without its override record (what the kernels read, and the footer)."""
    n, nc, T, V, SK, SC, SD = layout.offsets.py_func(p)
    return np.concatenate([p[:layout.load_start.py_func(p, n, SD) + n], p[-1:]])


CASES = [
    (HOFFMANN, "stiffness[y,x]", "stiffness", 1, 0, 2.5e5),  # the coupling, either name: both entries
    (PAPER, "damping[x1,x2]", "damping", 0, 2, 12.5),  # zero in the file: the stored pattern grows
    (PAPER, "mass[x2,x2]", "mass", 2, 2, 8.0),
    (PAPER, "M[x1, x2]", "mass", 0, 2, 0.01),  # couples two blocks of M: M^-1 fills in
    (PAPER, "K[y3,y3]", "stiffness", 5, 5, 1.5e6),
]


@pytest.mark.parametrize("path, name, key, i, j, value", CASES)
def test_an_entry_set_by_name_is_the_edited_file_bit_for_bit(tmp_path, path, name, key, i, j, value):
    system = load_model(path)
    quantity = system.quantity(name)
    p = system.vector({"pressure": 3000.0, name: value})
    other = load_model(edited(path, tmp_path, key, i, j, value, symmetric=True))
    q = other.vector({"pressure": 3000.0})
    assert np.array_equal(kernel_part(p), q)  # the kernels' data, bit for bit
    assert system.read(quantity, p) == value == system.read(quantity.name, p)
    z, w = system.steady_state(p), other.steady_state(q)
    assert np.array_equal(z, w)
    J, K = system.jac(0.0, z, p), other.jac(0.0, w, q)
    assert np.array_equal(J, K)
    assert np.array_equal(np.linalg.eigvals(J), np.linalg.eigvals(K))
    # the energies read the matrices back from the vector
    states = np.random.default_rng(0).normal(size=(3, system.dimension)) * 1e-4
    for a, b in zip(system.energy(p, states), other.energy(q, states)):
        assert np.array_equal(a, b)
    # the file's vector is untouched: no record, the file's pattern
    assert np.array_equal(system.pack(), system.vector({}))
    assert layout.overrides(system.pack()).shape == (0, 4)


def test_the_stored_pattern_depends_on_which_entries_are_set_not_on_their_values():
    system = load_model(PAPER)
    lengths = {system.vector({"damping[x1,x2]": v, "M[x1,x3]": m}).size for v in (0.0, 1.0, -3.0)
               for m in (0.0, 0.01)}  # fmt: skip
    assert len(lengths) == 1 and lengths.pop() > system.parameter_size
    p, q = system.vector({"damping[x1,x2]": 0.0}), system.pack()  # a zero set stays stored, an explicit zero
    assert p.size > q.size
    assert np.array_equal(system.steady_state(p), system.steady_state(q))
    assert np.array_equal(np.linalg.eigvals(system.jac(0.0, system.steady_state(p), p)),
                          np.linalg.eigvals(system.jac(0.0, system.steady_state(q), q)))  # fmt: skip


def test_symmetric_entries_are_one_quantity_and_asymmetric_ones_two(tmp_path):
    system = load_model(HOFFMANN)
    assert system.quantity("stiffness[y,x]").name == system.quantity("K[x, y]").name == "stiffness[x,y]"
    assert system.quantity("stiffness[x,y]").unit == "N/m" and system.quantity("mass[x,x]").unit == "kg"
    assert system.quantity("c[x,x]").unit == "N*s/m" and system.quantity("load[y]").unit == ""
    # the entries are resolved, never listed: the quantities are the file's parameters
    assert not any("[" in n for n in system.quantity_names())
    with pytest.raises(ParameterError, match=r"stiffness\[x,y\] is given twice"):
        system.vector({"stiffness[x,y]": 1.0, "K[y,x]": 2.0})
    # an asymmetric stiffness (a non-symmetric reduced model): each entry its own
    text = HOFFMANN.read_text().replace("[216506.35094610965, 375000.0]", "[200000.0, 375000.0]")
    (tmp_path / "asym.toml").write_text(text)
    asym = load_model(tmp_path / "asym.toml")
    assert asym.quantity("stiffness[y,x]").name == "stiffness[y,x]"
    p = asym.vector({"stiffness[y,x]": 1.5e5})
    K = asym.resolve.matrices(p)["stiffness"]
    assert K[1, 0] == 1.5e5 and K[0, 1] == 216506.35094610965


@pytest.mark.parametrize("sets, message", [
    (["stiffness[x,z]=1"], r"stiffness\[x,z\]: 'z' is not a dof \(dofs of 'hoffmann-2dof': x, y\)"),
    (["foo[x,y]=1"], r"no matrix 'foo' in model 'hoffmann-2dof'"),
    (["stiffness[x]=1"], r"an entry of stiffness is stiffness\[ROW,COL\]"),
    (["mass[x,y]=2"], r"mass\[x,y\] = 2: makes the mass matrix of 'hoffmann-2dof' not positive definite"),
    (["mass[x,x]=-1"], r"mass\[x,x\] = -1 kg: must be >= 0 kg"),
    (["K[x,y]=1e5", "stiffness[y,x]=2e5"], r"--set K\[x,y\] and --set stiffness\[y,x\]: both set stiffness\[x,y\]"),
])  # fmt: skip
def test_a_bad_entry_is_one_line_naming_it(in_process, sets, message):
    args = [a for s in sets for a in ("--set", s)]
    run = in_process("stability", "--model", str(HOFFMANN), *args, "--json")
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1 and re.search(message, run.stderr), run.stderr


def test_an_ensemble_over_an_entry_is_the_edited_files_runs(tmp_path):
    """``ensemble --vary stiffness[x,y]=...``: its rows differ in their tails, so they run
    on the generic kernels; each equals the run of the file edited so (on the model's own
    kernel), bit for bit."""
    from brakevib.ensemble import Reducer, run_ensemble
    from brakevib.model.friction import FrictionLaw
    from brakevib.sweep.ensemble import ensemble_sweep

    system = load_model(HOFFMANN)
    sgn = FrictionLaw.of(None, "sgn")  # the file's coulomb law, sgn as written
    values = np.array([1.0e5, 2.2e5, 3.0e5])
    spec, _ = ensemble_sweep(system, [(system.quantity("stiffness[x,y]"), values)], duration=0.02, dt=2e-5,
                             values={"mu_m": 0.7}, options={"friction": sgn})  # fmt: skip
    assert spec.P.shape[1] > system.parameter_size
    reducer = Reducer(samples="none", capacity=0, observables=((1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0)))
    together = run_ensemble(system, spec.P, spec.Z0, spec.dt, spec.n_steps, reducer)
    for k, value in enumerate(values):
        other = load_model(edited(HOFFMANN, tmp_path, "stiffness", 0, 1, value, symmetric=True))
        p = other.vector({"mu_m": 0.7}, friction=sgn)
        alone = run_ensemble(other, p[None, :], spec.Z0[k:k + 1], spec.dt, spec.n_steps, reducer)
        assert np.array_equal(together.final_state[k], alone.final_state[0])
        assert np.array_equal(together.ranges[k], alone.ranges[0])
