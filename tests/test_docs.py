"""The documentation site builds with ``mkdocs build --strict`` (any warning fails it,
including an executed example that raises), and the generated pages hold what they
promise: every CLI command, the API reference, the measured validation values."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    if importlib.util.find_spec("mkdocs") is None:
        pytest.fail("mkdocs is not installed (pip install -e '.[docs]', or `make test`, which installs it)")
    out = tmp_path_factory.mktemp("site")
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    result = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--config-file",
                             str(ROOT / "mkdocs.yml"), "--site-dir", str(out)],
                            cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)  # fmt: skip
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-4000:]
    return out


def test_docs_build_strict(site):
    for page in ("index.html", "getting-started/index.html", "model/index.html", "validation/index.html",
                 "tutorials/simulate/index.html", "tutorials/spectrum-phase-plane/index.html",
                 "tutorials/stability/index.html", "tutorials/fe-disc-brake/index.html",
                 "tutorials/bifurcation/index.html", "tutorials/lyapunov/index.html",
                 "tutorials/stickslip/index.html", "tutorials/cluster/index.html", "tutorials/explorer/index.html",
                 "tutorials/uq/index.html", "uq/index.html",
                 "stickslip/index.html", "dynamics_findings/index.html", "performance/index.html", "model-files/index.html",
                 "reference/cli/index.html", "reference/api/index.html"):  # fmt: skip
        assert (site / page).stat().st_size > 1000, page


def test_cli_reference_lists_every_command(site):
    from brakevib.cli.main import _register, app

    _register()
    html = (site / "reference/cli/index.html").read_text()
    for name in app.commands:
        assert f"brakevib {name}" in html, name


def test_examples_ran(site):
    # outputs that exist only if the examples were executed during the build
    assert "steady sliding is UNSTABLE" in (site / "tutorials/explorer/index.html").read_text()
    assert "critical pressure" in (site / "tutorials/stability/index.html").read_text()
    fe = (site / "tutorials/fe-disc-brake/index.html").read_text()  # lock-in near mu = 0.4, then a limit cycle
    assert "stable->unstable at mu = 0.39" in fe and "of the amplitude: a limit cycle" in fe
    validation = (site / "validation/index.html").read_text()
    assert "test_rk4_converges_at_fourth_order" in validation and "Traceback" not in validation
    assert "data:image/png;base64," in (site / "tutorials/simulate/index.html").read_text()
    stickslip = (site / "tutorials/stickslip/index.html").read_text()
    assert "piecewise solution : period 12.00103" in stickslip and "From this run: stop at 0.200 s" in stickslip
    assert "\"computed\": 2, \"skipped\": 2" in (site / "tutorials/cluster/index.html").read_text()
    assert '"system": "duffing"' in (site / "systems/index.html").read_text()  # a system of one's own, via the CLI
    uq = (site / "tutorials/uq/index.html").read_text()
    assert "probability that steady sliding is unstable" in uq and "Sobol indices of the largest real part" in uq
    for test in ("test_energy_books_close", "test_belt_stick_slip_cycle_has_largest_exponent_zero"):
        assert test in validation, test
