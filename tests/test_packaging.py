"""The package as pip installs it: the wheel built from the source tree (by this
environment's setuptools, as ``pip install .`` builds it) holds every file of the package,
modules and any data read at run time, states its license as an SPDX expression (PEP 639)
and builds without a deprecation warning."""

import shutil
import subprocess
import sys
import zipfile
from email.parser import Parser
from pathlib import Path

import pytest

import brakevib

ROOT = Path(__file__).resolve().parents[1]


def _tracked_package_files() -> set[str]:
    """The files of the package under version control, as paths inside the wheel."""
    r = subprocess.run(["git", "-C", str(ROOT), "ls-files", "src/brakevib"], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.fail(f"git ls-files failed: {r.stderr.strip()}")
    return {line.removeprefix("src/") for line in r.stdout.splitlines()}


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    """Build in a copy of the tree, so that the build leaves nothing in the checkout."""
    tree = tmp_path_factory.mktemp("tree")
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, tree / name)
    for licence in ROOT.glob("LICEN[CS]E*"):
        shutil.copy(licence, tree / licence.name)
    shutil.copytree(ROOT / "src", tree / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "-v", "--no-deps", "--no-build-isolation", "-w", "dist",
                        "."], cwd=tree, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    (path,) = (tree / "dist").glob("brakevib-*.whl")
    return path, r.stdout + r.stderr


def test_the_wheel_states_its_license_as_an_spdx_expression(wheel):
    path, log = wheel
    with zipfile.ZipFile(path) as z:
        (name,) = [n for n in z.namelist() if n.endswith(".dist-info/METADATA")]
        meta = Parser().parsestr(z.read(name).decode())
    assert meta["License-Expression"] == "MIT"
    assert meta["License"] is None  # the deprecated free-text field
    assert tuple(int(x) for x in meta["Metadata-Version"].split(".")) >= (2, 4)
    assert meta["Version"] == brakevib.__version__
    warned = [line for line in log.splitlines() if "deprecat" in line.lower()]
    assert not warned, "\n".join(warned)


def test_the_wheel_holds_every_file_of_the_package(wheel):
    """Every tracked file under src/brakevib (modules and any data the package reads at
    run time), the console script, and no file that is not the package's."""
    path, _ = wheel
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        entry_points = next(z.read(n).decode() for n in names if n.endswith(".dist-info/entry_points.txt"))
    tracked = _tracked_package_files()
    assert "brakevib/cli/main.py" in tracked
    assert sorted(tracked - names) == []
    packaged = {n for n in names if not n.endswith("/") and ".dist-info/" not in n}
    assert sorted(n for n in packaged - tracked if not n.endswith(".py")) == []
    assert "brakevib = brakevib.cli.main:run" in entry_points
