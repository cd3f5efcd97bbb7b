"""Start-up: importing the package or asking for help loads none of the heavy libraries,
every command's help runs, compiled kernels are loaded on first use (nothing compiles at
import), and a cold cache is announced once. Each check runs in a fresh interpreter."""

import os
import pty
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from brakevib.cli.main import COMMANDS

HEAVY = ("xarray", "dask", "bokeh", "matplotlib", "zarr", "pandas", "scipy", "numba", "pint")
BRAKEVIB = Path(sys.executable).with_name("brakevib")


def _python(code: str, env: dict | None = None) -> subprocess.CompletedProcess:
    # a fresh command: without the mark that this process already said it compiles
    fresh = {k: v for k, v in os.environ.items() if k != "BRAKEVIB_SAID_COMPILING"}
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          env={**fresh, **(env or {})}, timeout=300)  # fmt: skip


def _loaded(code: str) -> list[str]:
    run = _python(textwrap.dedent(code) + f"\nimport sys; print(sorted(m for m in {HEAVY!r} if m in sys.modules))")
    assert run.returncode == 0, run.stderr
    return eval(run.stdout.strip().splitlines()[-1])


def test_import_brakevib_loads_no_heavy_library():
    assert _loaded("import brakevib") == []


def test_the_public_names_are_still_there():
    run = _python("""
        import brakevib
        from brakevib import BRAKE, PRESETS, BrakeParameters, FrictionLaw, System, simulate, steady_sliding
        from brakevib.model import SYSTEMS, get_system
        assert set(brakevib.__all__) <= set(dir(brakevib))
        missing = [name for name in brakevib.__all__ if getattr(brakevib, name, None) is None]
        assert not missing, missing
        assert get_system("brake") is BRAKE is SYSTEMS["brake"]
        print(sorted(SYSTEMS))
    """)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split("\n")[0] == "['belt', 'brake', 'coupled', 'hopf', 'lorenz', 'rossler']"


def test_help_lists_every_command_without_importing_one():
    code = """
        import contextlib, io, sys
        from brakevib.cli.main import main
        with contextlib.redirect_stdout(io.StringIO()):
            assert main(["--help"]) == 0
        print(sorted(m for m in sys.modules if m.startswith("brakevib.cli.") and m != "brakevib.cli.main"))
    """
    assert _loaded(code) == []
    run = _python(code)
    assert run.stdout.strip().splitlines()[-1] == "[]"


def test_help_listing_is_the_one_of_the_imported_commands():
    """The short help kept in COMMANDS is what the commands themselves give."""
    lazy = subprocess.run([str(BRAKEVIB), "--help"], capture_output=True, text=True, timeout=120)
    eager = _python("from brakevib.cli.main import _register, main; _register(); main(['--help'])")
    assert lazy.returncode == 0 and eager.returncode == 0, (lazy.stderr, eager.stderr)
    assert lazy.stdout == eager.stdout
    for name in COMMANDS:
        assert f"\n  {name} " in lazy.stdout, name


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_command_help_runs(name):
    run = subprocess.run([str(BRAKEVIB), name, "--help"], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith(f"Usage: brakevib {name} [OPTIONS]"), run.stdout[:200]
    assert run.stderr == ""


def test_importing_every_module_compiles_nothing():
    """Kernels are compiled (or loaded from the disk cache) on first use, not at import."""
    run = _python("""
        import importlib, pkgutil
        from numba.core import event
        compiled = []
        class Compiles(event.Listener):
            def on_start(self, ev):
                compiled.append(ev.data["dispatcher"].py_func.__qualname__)
            def on_end(self, ev):
                pass
        event.register("numba:compile", Compiles())
        import brakevib
        for module in pkgutil.walk_packages(brakevib.__path__, "brakevib."):
            importlib.import_module(module.name)
        from brakevib import BRAKE
        assert BRAKE.rhs.signatures == [], BRAKE.rhs.signatures
        print(compiled)
        BRAKE.f(0.0, [0.0] * 12, BRAKE.pack())
        assert len(BRAKE.rhs.signatures) == 1, BRAKE.rhs.signatures
    """)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip().splitlines()[0] == "[]"


def _on_a_terminal(code: str, env: dict) -> tuple[int, str, str]:
    """(status, stdout, stderr) of ``code`` in a fresh interpreter whose stderr is a terminal."""
    main, child = pty.openpty()
    fresh = {k: v for k, v in os.environ.items() if k != "BRAKEVIB_SAID_COMPILING"}
    run = subprocess.Popen([sys.executable, "-c", textwrap.dedent(code)], stdout=subprocess.PIPE, stderr=child,
                           text=True, env={**fresh, **env})  # fmt: skip
    os.close(child)
    err = b""
    while True:
        try:
            chunk = os.read(main, 4096)
        except OSError:  # the terminal closed with the process
            break
        if not chunk:
            break
        err += chunk
    os.close(main)
    out = run.stdout.read()
    return run.wait(timeout=300), out, err.decode()


def test_a_cold_cache_is_announced_once_on_a_terminal(tmp_path):
    """A kernel that is not in the disk cache says once that it compiles; a warm one is
    silent, and so is a cold one whose stderr is not a terminal (an error stays one line)
    (the docs' Duffing system, cached in a fresh directory)."""
    code = f"""
        import sys
        import numpy as np
        sys.path.insert(0, {str(Path(__file__).resolve().parents[1] / "docs" / "_hooks")!r})
        from duffing_example import DUFFING
        p, z = DUFFING.pack(), np.array([1.0, 0.5])
        print(DUFFING.f(0.0, z, p)[1], DUFFING.jac(0.0, z, p)[1, 0])
    """
    # the equations in plain Python at q = 1, q' = 0.5 (delta, alpha, beta = 0.1, -1, 1)
    expected = [repr(-0.1 * 0.5 - -1.0 * 1.0 - 1.0 * 1.0**3), repr(1.0 - 3.0 * 1.0 * 1.0**2)]
    piped = _python(code, {"NUMBA_CACHE_DIR": str(tmp_path / "piped")})
    assert piped.returncode == 0 and piped.stdout.split() == expected and piped.stderr == "", piped.stderr
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    runs = [_on_a_terminal(code, env) for _ in range(2)]
    for status, out, err in runs:
        assert status == 0, err
        assert out.split() == expected
    assert runs[0][2].count("compiling kernels, once per install...") == 1
    assert "compiling" not in runs[1][2]


def test_precompile_compiles_each_pending_kernel_once_into_the_cache(tmp_path):
    """``python -m brakevib.precompile`` (what make install runs): on an empty cache the
    kernels are pending, after it none is, and they load from the cache; run again it
    compiles nothing (0). Restricted to the Lorenz kernels to stay quick."""
    script = """
import sys
from brakevib import precompile
from brakevib.model.lorenz import LORENZ
precompile.KERNEL_MODULES = ("brakevib.model.lorenz",)
before = precompile.pending_kernels()
n = precompile.precompile(jobs=2)
after = precompile.pending_kernels()
print(sorted(name for _, name in before), n, after, precompile.precompile(jobs=2))
"""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split("\n")[0] == "['lorenz_jacobian', 'lorenz_rhs'] 2 [] 0"
    assert len(list(tmp_path.rglob("lorenz.lorenz_rhs-*.nbi"))) == 1


def test_precompile_knows_every_module_with_declared_kernels():
    """precompile.KERNEL_MODULES is a hand-kept list (ordered by compile time): every
    module of the package that declares a kernel must be on it, or make install would
    leave that kernel to be compiled on first use, and no other module; the kernels that
    precompile.ORDER puts first are declared kernels (not renamed away)."""
    run = _python("""
        import importlib, pkgutil
        import brakevib
        from brakevib.precompile import KERNEL_MODULES, ORDER
        found, kernels = set(), set()
        for info in pkgutil.walk_packages(brakevib.__path__, "brakevib."):
            module = importlib.import_module(info.name)
            for name, value in vars(module).items():
                if getattr(value, "declared_signature", None) is not None and value.__module__ == info.name:
                    found.add(info.name)
                    kernels.add((info.name, name))
        print(sorted(found ^ set(KERNEL_MODULES)), sorted(set(ORDER) - kernels))
    """)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[] []"  # none missing, none listed in vain
