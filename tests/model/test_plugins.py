"""A user's system from outside the package, in the three forms ``--system`` takes
(``model.get_system``): a file (``path/file.py:NAME``), a module
(``package.module:NAME``) and an installed package's entry point (group
``brakevib.systems``, a real ``*.dist-info`` on PYTHONPATH, no mocks); and the one-line
errors for a file that is missing, not Python or raises, a missing NAME and an object
that is not a System. The plug-ins are ``tests/plugins/``."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from brakevib.errors import ParameterError
from brakevib.model import SYSTEM_HELP, System, get_system

TESTS = Path(__file__).resolve().parents[1]
PLUGINS = TESTS / "plugins"
DUFFING = f"{PLUGINS / 'duffing.py'}:DUFFING"
BRAKEVIB = Path(sys.executable).with_name("brakevib")
SRC = Path(__file__).resolve().parents[2] / "src"
COMMANDS_WITH_SYSTEM = ("simulate", "lyapunov", "bifurcation", "ensemble", "stability", "periodic-orbit",
                        "continuation")  # fmt: skip


def _brakevib(*args: str, pythonpath: tuple[Path, ...] = (), cwd: Path | None = None) -> subprocess.CompletedProcess:
    path = os.pathsep.join(str(p) for p in (SRC, *pythonpath))
    env = {**os.environ, "PYTHONPATH": path}
    return subprocess.run([str(BRAKEVIB), *args], capture_output=True, text=True, env=env, cwd=cwd, timeout=300)


def _one_line_error(run: subprocess.CompletedProcess) -> str:
    assert run.returncode == 2, (run.returncode, run.stderr)
    assert run.stderr.count("\n") == 1 and run.stderr.startswith("brakevib: error: "), run.stderr
    assert "Traceback" not in run.stderr and "internal error" not in run.stderr
    return run.stderr


def test_a_file_gives_its_system_and_the_spec_to_find_it_again():
    duffing = get_system(DUFFING)
    assert isinstance(duffing, System) and duffing.name == "duffing"
    assert duffing.spec == DUFFING  # what a worker process or a store's reader passes back
    assert get_system(DUFFING) is duffing
    # its own kernels run: at x = 0.1, v = 0 the force is -alpha x - beta x^3
    p = duffing.pack({"alpha": 2.0, "beta": 3.0})
    assert duffing.f(0.0, np.array([0.1, 0.0]), p)[1] == pytest.approx(-2.0 * 0.1 - 3.0 * 0.1**3, rel=1e-15)
    assert duffing.quantity("damping").name == "delta"  # an alias the plug-in declares


def test_a_module_on_the_path_gives_its_system(monkeypatch):
    monkeypatch.syspath_prepend(str(TESTS))
    system = get_system("plugins.friction2dof:FRICTION2DOF")
    assert system.name == "friction2dof" and system.contacts.system is system
    assert system.spec == "plugins.friction2dof:FRICTION2DOF"


def _entry_point_site(tmp_path: Path) -> Path:
    """A directory holding an installed distribution, module ``brakevib_duffing`` (a copy
    of tests/plugins/duffing.py) and its dist-info, that registers ``duffing`` in the
    ``brakevib.systems`` group.

    A copy, not tests/plugins itself on the path: numba caches a kernel by its source
    file, and a cached kernel names the module it was compiled in, so one file imported
    under two module names (``duffing.py:DUFFING`` elsewhere in these tests, ``duffing``
    here) would find the other's cache entries."""
    site = tmp_path / "site"
    info = site / "brakevib_duffing-1.0.dist-info"
    info.mkdir(parents=True)
    (site / "brakevib_duffing.py").write_text((PLUGINS / "duffing.py").read_text())
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: brakevib-duffing\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[brakevib.systems]\nduffing = brakevib_duffing:DUFFING\n")
    return site


def test_an_entry_point_registers_a_name(tmp_path):
    site = _entry_point_site(tmp_path)
    code = ("from brakevib.model import get_system, system_names; s = get_system('duffing'); "
            "print(system_names()[-1], s.name, s.spec, s.dimension)")  # fmt: skip
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(map(str, (SRC, site)))}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["duffing", "duffing", "duffing", "2"]


def test_an_entry_point_runs_in_a_command(tmp_path):
    """The CLI finds the registered name: the Lyapunov exponent of Duffing's damped
    equilibrium is the real part -delta/2 of its eigenvalues (delta = 0.2, alpha = 1)."""
    site = _entry_point_site(tmp_path)
    run = _brakevib("lyapunov", "--system", "duffing", "--method", "tangent", "--json", pythonpath=(site,))
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["system"] == "duffing"
    assert out["exponents"][0] == pytest.approx(-0.1, abs=1e-3)


@pytest.mark.parametrize("spec, culprit", [
    ("{tmp}/absent.py:DUFFING", "no file"),
    ("{tmp}/folder.py:DUFFING", "no file"),
    ("{tmp}/not_python.py:DUFFING", "SyntaxError"),
    ("{tmp}/raises.py:DUFFING", "RuntimeError: this plug-in fails on import"),
    ("{plugins}/duffing.py:ABSENT", "no 'ABSENT'"),
    ("{plugins}/duffing.py:NOT_A_SYSTEM", "NOT_A_SYSTEM is a dict, not a brakevib System"),
    ("{plugins}/duffing.py:not-a-name", "is not a Python name"),
    ("no_such_module_anywhere:DUFFING", "cannot import 'no_such_module_anywhere'"),
    ("no_such_system", "unknown system 'no_such_system'"),
])  # fmt: skip
def test_a_bad_plugin_is_one_line_naming_it(tmp_path, spec, culprit):
    (tmp_path / "folder.py").mkdir()
    (tmp_path / "not_python.py").write_bytes(b"\x00\xff this is not Python (\n")
    (tmp_path / "raises.py").write_text("raise RuntimeError('this plug-in fails on import')\n")
    spec = spec.format(tmp=tmp_path, plugins=PLUGINS)
    with pytest.raises(ParameterError) as error:
        get_system(spec)
    message = str(error.value)
    assert "\n" not in message and culprit in message, message
    assert spec.split(":")[0].split("/")[-1] in message


def test_a_bad_plugin_in_a_command_is_one_line_and_exit_2(tmp_path):
    (tmp_path / "bad.py").write_text("X = 42\n")
    (tmp_path / "raises.py").write_text("import no_such_dependency_of_the_plugin\n")
    for spec, culprit in ((f"{tmp_path}/bad.py:X", "X is a int, not a brakevib System"),
                          (f"{tmp_path}/raises.py:X", "ModuleNotFoundError"),
                          (f"{tmp_path}/absent.py:X", "no file")):  # fmt: skip
        stderr = _one_line_error(_brakevib("simulate", "--system", spec, cwd=tmp_path))
        assert culprit in stderr and spec in stderr, stderr


def test_a_file_that_raises_does_not_stay_half_imported(tmp_path):
    plugin = tmp_path / "flaky.py"
    plugin.write_text("raise ValueError('not yet')\n")
    with pytest.raises(ParameterError, match="not yet"):
        get_system(f"{plugin}:DUFFING")
    plugin.write_text((PLUGINS / "duffing.py").read_text())  # fixed: the same path loads now
    assert get_system(f"{plugin}:DUFFING").name == "duffing"


@pytest.mark.parametrize("command", COMMANDS_WITH_SYSTEM)
def test_help_says_a_plugin_is_python_that_brakevib_runs(command, capsys):
    """Every --system help is model.SYSTEM_HELP, which says so plainly."""
    from brakevib.cli.main import main

    assert "Python that brakevib imports and runs" in SYSTEM_HELP
    assert main([command, "--help"]) == 0
    flat = re.sub(r"\s+", " ", capsys.readouterr().out)
    assert re.sub(r"\s+", " ", SYSTEM_HELP) in flat, f"{command} --help lacks SYSTEM_HELP"


def test_one_file_as_a_file_and_as_a_module_keeps_two_caches(tmp_path):
    """numba caches a kernel by its source file, and the cached code names the module it
    was compiled in: loaded as ``file.py:NAME`` and as ``module:NAME`` by turns, in fresh
    processes, each form must find its own cache entries (not the other's, whose module
    it cannot import), and compute the same."""
    (tmp_path / "duffing_twice.py").write_text((PLUGINS / "duffing.py").read_text())
    code = ("import sys; from brakevib.model import get_system; s = get_system(sys.argv[1]); p = s.pack(); "
            "print(repr(float(s.f(0.0, s.steady_state(p) + 0.1, p)[1])))")  # fmt: skip
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(map(str, (SRC, tmp_path)))}
    outputs = []
    as_file = f"{tmp_path / 'duffing_twice.py'}:DUFFING"
    for spec in (as_file, "duffing_twice:DUFFING", as_file):  # each form after the other
        run = subprocess.run([sys.executable, "-c", code, spec], capture_output=True, text=True, env=env,
                             cwd=tmp_path, timeout=120)  # fmt: skip
        assert run.returncode == 0, run.stderr[-2000:]
        outputs.append(run.stdout.strip())
    # at x = v = 0.1: -delta v - alpha x - beta x^3 (0.2, 1, 1)
    assert set(outputs) == {repr(-0.2 * 0.1 - 1.0 * 0.1 - 1.0 * 0.1**3)}


def test_a_plugin_that_re_exports_a_builtin_leaves_its_spec_alone(tmp_path):
    (tmp_path / "again.py").write_text("from brakevib.model.lorenz import LORENZ\n")
    lorenz = get_system(f"{tmp_path / 'again.py'}:LORENZ")
    assert lorenz is get_system("lorenz") and lorenz.spec == "lorenz"
