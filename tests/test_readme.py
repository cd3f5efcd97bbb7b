"""The README runs as printed: its Python examples and every command of its CLI tour (in a
scratch folder)."""

import os
import re
import runpy
import shlex
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_readme_has_python_examples():
    assert len(BLOCKS) >= 2


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_example_runs(index, tmp_path, capsys):
    script = tmp_path / f"example{index}.py"
    script.write_text(BLOCKS[index])
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        runpy.run_path(str(script), run_name="__main__")
    finally:
        os.chdir(cwd)
    assert capsys.readouterr().out.strip()


# -- the command-line tour: every command runs as printed (optional parts in [...] left out) --

TOUR = README.read_text().split("## The command line", 1)[1].split("```")[1].replace("\\\n", " ")
CONFIG = re.search(r"```toml\n(.*?)```", README.read_text(), flags=re.S).group(1)
# not run here: the explorer serves until stopped (tests/test_explorer.py drives it), a
# remote scheduler does not exist in a test (tests/test_ensemble_dask.py runs one on
# loopback), and the study is tests/test_study.py's
NOT_HERE = ("brakevib explore", "tcp://", "brakevib paper")
COMMANDS = [re.sub(r"\[[^\]]*\]", "", line.split("  #")[0]).strip()
            for line in TOUR.splitlines() if line.strip().startswith("brakevib ")]  # fmt: skip


def test_readme_tour_is_read():
    assert len(COMMANDS) >= 20 and any("--config run.toml" in c for c in COMMANDS)


@pytest.mark.parametrize("command", [c for c in COMMANDS if not any(k in c for k in NOT_HERE)])
def test_readme_command_runs(command, tmp_path, in_process):
    """Each command as the shell splits it, through the console script's own entry point
    in this process: the same parsing and exit code without an interpreter's start-up per
    command (tests/test_startup.py runs the installed script itself)."""
    (tmp_path / "run.toml").write_text(CONFIG)
    r = in_process(*shlex.split(command)[1:], cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "Traceback" not in r.stderr
