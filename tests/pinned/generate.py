"""Write pinned.npz: the numbers of every case in cases.py, from the code as it is now.

Run once, on main before issue 13's refactor (the numbers must stay bit for bit after it):
    PYTHONPATH=$PWD/src .venv/bin/python tests/pinned/generate.py
It runs every case twice and refuses to write numbers that differ between the two runs."""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import cases  # noqa: E402


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        first, second = cases.run_all(Path(tmp) / "a"), cases.run_all(Path(tmp) / "b")
    assert first.keys() == second.keys()
    unstable = [k for k in first if first[k].shape != second[k].shape
                or not np.array_equal(first[k], second[k], equal_nan=first[k].dtype.kind in "fc")]  # fmt: skip
    assert not unstable, f"not deterministic run to run: {unstable}"
    for key in first:  # the resumed store holds the uninterrupted one's numbers
        if key.startswith("ensemble/nc:"):
            again = first[key.replace("ensemble/", "ensemble/resumed:", 1)]
            assert np.array_equal(first[key], again, equal_nan=True), key
    np.savez_compressed(HERE / "pinned.npz", **first)
    print(f"{len(first)} arrays, {sum(v.size for v in first.values())} numbers of {len(cases.CASES)} cases "
          f"-> {HERE / 'pinned.npz'} ({(HERE / 'pinned.npz').stat().st_size} bytes)")  # fmt: skip


if __name__ == "__main__":
    main()
