"""Helpers for the executed examples of the documentation (markdown-exec blocks)."""

from __future__ import annotations

import contextlib
import io
import shlex


def cli(command: str, fails: bool = False, cwd=None) -> str:
    """Run ``brakevib <command>`` in this process (in the folder ``cwd``, if given); its
    output as a console transcript. A command that fails (or, with ``fails``, one that
    succeeds) fails the docs build."""
    from brakevib.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    folder = contextlib.chdir(cwd) if cwd is not None else contextlib.nullcontext()
    with folder, contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(shlex.split(command))
    if (status != 0) != fails:
        raise RuntimeError(f"brakevib {command} exited with {status}: {err.getvalue()}")
    text = (out.getvalue() + err.getvalue()).rstrip()
    return f"$ brakevib {command}\n{text}" + (f"\n$ echo $?\n{status}" if fails else "")


def figure(fig, alt: str = "figure") -> str:
    """A matplotlib figure as an inline PNG ``<img>`` (the figure is closed)."""
    import base64

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    return f"<img alt='{alt}' src='data:image/png;base64,{base64.b64encode(buf.getvalue()).decode()}'>"


def image(path, alt: str = "figure") -> str:
    """A PNG file as an inline ``<img>``."""
    import base64
    from pathlib import Path

    data = base64.b64encode(Path(path).read_bytes()).decode()
    return f"<img alt='{alt}' src='data:image/png;base64,{data}'>"
