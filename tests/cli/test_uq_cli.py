"""``brakevib uq``: the probability of instability through the command, checked against
the closed form of the mode-coupling oscillator (mu uniform: the measure of mu above the
flutter value), the map against the point, the critical value of the nominal parameters
against ``brakevib stability --critical``, the NetCDF and figure it writes; bad input is
one line and exit status 2."""

from __future__ import annotations

import json

import numpy as np
import pytest

HOFFMANN = ("--model", "examples/hoffmann-2dof.toml")
FLUTTER_MU = 0.5810453109124398
"""The flutter friction coefficient of examples/hoffmann-2dof.toml (its closed form, tests/model)."""
BRAKE_POINT = ("--distribution", "mu_s=normal(0.57, 0.02)", "--distribution", "k12=uniform(3.5e7, 4.3e7)",
               "--pressure", "14000", "--speed", "40")  # fmt: skip


def _json(in_process, *args, cwd=None):
    r = in_process("uq", *args, "--json", cwd=cwd)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.mark.parametrize("args, culprit", [
    (("--distribution", "mu_s=gauss(0.57, 0.02)"), "gauss"),
    (("--distribution", "mu_q=normal(0.57, 0.02)"), "mu_q"),
    (("--distribution", "mu_s=normal(0.57)"), "normal takes 2 arguments"),
    ((), "no uncertain parameter"),
    (BRAKE_POINT[:2] + ("--map", "pressure=1000:30000:5"), "--map: give two"),
    (BRAKE_POINT[:2] + ("--map", "pressure=1000:30000", "--map", "speed=0:100:3"), "--map 'pressure=1000:30000'"),
    (BRAKE_POINT[:2] + ("--map", "pressure=1000:30000:4", "--map", "speed=0:100:3", "--critical", "pressure"),
     "--critical and --map"),
    (BRAKE_POINT[:2] + ("--range", "1000:2000"), "--range needs --critical"),
    (BRAKE_POINT[:2] + ("--samples", "1"), "--samples 1"),
    (BRAKE_POINT[:2] + ("--level", "95"), "--level 95"),
    (BRAKE_POINT[:2] + ("-o", "uq.txt"), "uq.txt"),
    (BRAKE_POINT[:2] + ("--plot", "uq.pdf"), "uq.pdf"),
    (BRAKE_POINT[:2] + ("--method", "halton"), "halton"),
    (BRAKE_POINT[:2] + ("--map", "pressure=1000:30000:4", "--map", "mu_s=0.5:0.6:3"), "mu_s"),
    (BRAKE_POINT[:2] + ("--critical", "mu_s"), "mu_s"),
])  # fmt: skip
def test_bad_input_is_one_line_naming_the_culprit(in_process, tmp_path, args, culprit):
    r = in_process("uq", *args, cwd=tmp_path)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("brakevib: error: ") and culprit in r.stderr, r.stderr


def test_a_bad_uncertain_table_in_a_config_names_its_key(in_process, tmp_path):
    (tmp_path / "uq.toml").write_text('pressure = 14000\n[uncertain]\nmu_s = "normal(0.57, -0.02)"\n')
    r = in_process("uq", "--config", "uq.toml", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "[uncertain] mu_s" in r.stderr, r.stderr
