"""Outputs that cannot be written are refused in one line naming the option and the place,
exit 2, before the command computes: a folder under a regular file, a place even root
cannot create (/proc), an existing file where a folder is due and the other way round."""

import subprocess
import sys
from pathlib import Path

import pytest

from brakevib.cli.main import main
from brakevib.cli.writable import check_writable
from brakevib.errors import BrakevibError

BRAKEVIB = str(Path(sys.executable).with_name("brakevib"))


@pytest.fixture
def a_file(tmp_path):
    path = tmp_path / "notes.txt"
    path.write_text("a user's file\n")
    return path


@pytest.mark.parametrize("place", ["under a file", "a file", "proc"])
def test_paper_into_a_place_that_cannot_be_written(tmp_path, a_file, place):
    """Real CLI; the study takes minutes, so the 60 s guard fails it if it ran first."""
    out, why = {"under a file": (a_file / "study", f"{a_file} is a file, not a folder"),
                "a file": (a_file, "it is a file, not a folder"),
                "proc": (Path("/proc/brakevib-study"), "the folder cannot be made (")}[place]  # fmt: skip
    r = subprocess.run([BRAKEVIB, "paper", "--quick", "--out", str(out)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.splitlines() == [r.stderr.rstrip("\n")]
    assert r.stderr.startswith(f"brakevib: error: --out {out}: cannot write there: {why}"), r.stderr
    assert a_file.read_text() == "a user's file\n"


COMMANDS = {
    "simulate": ["simulate", "--duration", "0.01"],
    "stability": ["stability"],
    "bifurcation": ["bifurcation", "--vary", "speed=20:30:2"],
    "lyapunov": ["lyapunov"],
    "ensemble": ["ensemble", "--vary", "pressure=1000:2000:2"],
    "continuation": ["continuation", "--from-hopf", "--vary", "pressure"],
    "basins": ["basins", "--vary", "pressure=9000:11000:3"],
}
OUTPUTS = [("simulate", "--output"), ("simulate", "--plot"), ("simulate", "--spectrogram"), ("stability", "--output"),
           ("stability", "--plot"), ("bifurcation", "--output"), ("bifurcation", "--plot"), ("lyapunov", "--output"),
           ("lyapunov", "--plot"), ("ensemble", "--output"), ("continuation", "--output"),
           ("continuation", "--plot"), ("basins", "--output"), ("basins", "--plot")]  # fmt: skip


@pytest.mark.parametrize(("command", "option"), OUTPUTS)
def test_every_output_option_refuses_an_unwritable_place(command, option, a_file, capsys):
    suffix = ".zarr" if command in ("ensemble", "basins") and option == "--output" else \
        (".nc" if option == "--output" else ".png")  # fmt: skip
    for place, why in ((a_file / f"x{suffix}", f"{a_file} is a file, not a folder"),
                       (Path(f"/proc/brakevib-x{suffix}"), "/proc takes no new file (")):  # fmt: skip
        assert main(COMMANDS[command] + [option, str(place)]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"brakevib: error: {option} {place}: cannot write there: {why}"), err
        assert len(err.splitlines()) == 1


def test_an_existing_folder_is_no_file_and_a_file_no_store(tmp_path, a_file):
    with pytest.raises(BrakevibError, match=f"--plot {tmp_path}: cannot write there: it is a folder"):
        check_writable(plot=tmp_path)
    store = tmp_path / "s.zarr"
    store.write_text("")
    with pytest.raises(BrakevibError, match="it is a file, not a Zarr store"):
        check_writable(output=store)


def test_writable_places_pass_and_are_left_as_they_were(tmp_path, a_file):
    before = a_file.stat().st_mtime_ns
    check_writable(output=a_file, plot=tmp_path / "new" / "deeper" / "fig.png", spectrogram=None)
    assert a_file.read_text() == "a user's file\n" and a_file.stat().st_mtime_ns == before
    assert not (tmp_path / "new").exists()  # made when the figure is written, not by the check
    check_writable(out=tmp_path / "study" / "quick", folder=True)
    assert (tmp_path / "study" / "quick").is_dir()
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["notes.txt", "quick", "study"]  # no probe left
