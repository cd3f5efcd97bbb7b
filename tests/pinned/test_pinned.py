"""Bit for bit: every command, run small through the CLI, gives exactly the numbers pinned in
pinned.npz (written by generate.py from main before issue 13's refactor). The numbers are
not checked for truth here (other tests do that); they are checked for not changing: a
refactor keeps results identical, NaN where there was NaN, the sign of a zero included.

A failure names the case and the output. A missing key means an output (variable, JSON
key) was renamed: change its key in cases.py, never a pinned number.

One deliberate change since: issue 14 re-pinned ``continuation_brake``'s sliding margins
alone, when the margin of a cycle became its refined peak (the step's cubic, as the
amplitudes) instead of the largest of its samples: they then agree with an independent
dense DOP853 integration of each cycle (rtol 1e-13) to 3e-12 m/s, where the pinned ones
were up to 1.3e-6 m/s off. Every other number of the case is unchanged.

And one re-pin for the machine, not the code: the numbers were made where OpenBLAS chose
its SkylakeX kernels; on a machine whose environment names Haswell (OPENBLAS_CORETYPE), or
an AMD EPYC (Zen kernels), LAPACK's eigenvalues differ in the last digits (up to 1.4e-13
relative) and six cases with them (a continuation's step control carries it to 7e-6 in
its amplitudes). The code reproduced every pinned number under SkylakeX; the six cases
were re-pinned under Haswell, which tests/conftest.py now imposes wherever the CPU has
AVX2, so the pins hold on every such machine whatever its own setting."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
PINNED = HERE / "pinned.npz"

# cases.py by its path (whatever the test folders' import mode and packages)
_spec = importlib.util.spec_from_file_location("brakevib_pinned_cases", HERE / "cases.py")
cases = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cases)


@pytest.fixture(scope="module")
def pinned() -> dict[str, np.ndarray]:
    with np.load(PINNED) as data:
        return {key: data[key] for key in data.files}


def test_every_case_is_pinned(pinned):
    assert {key.split("/", 1)[0] for key in pinned} == set(cases.CASES)


@pytest.mark.parametrize("name", list(cases.CASES))
def test_case_gives_the_pinned_numbers(name, pinned, tmp_path):
    expected = {key: value for key, value in pinned.items() if key.startswith(name + "/")}
    actual = cases.compute(name, tmp_path)
    missing = sorted(set(expected) - set(actual))
    assert not missing, f"outputs gone (renamed? then rename the key in cases.py): {missing}"
    for key, want in expected.items():
        got = actual[key]
        assert got.shape == want.shape, f"{key}: shape {got.shape}, pinned {want.shape}"
        np.testing.assert_array_equal(got, want, err_msg=key)
        if want.dtype.kind == "f":
            np.testing.assert_array_equal(np.signbit(got), np.signbit(want), err_msg=f"{key}: sign of a zero")
