"""``brakevib paper``: the paper's study, regenerated."""

from __future__ import annotations

from pathlib import Path

import click

from .progress import progress_bar


@click.command()
@click.option("--out", type=click.Path(path_type=Path), default=Path("study"), show_default=True,
              help="folder for the figures, their data and the report")  # fmt: skip
@click.option("--quick", is_flag=True, help="shorter runs, coarser sweeps (a smoke test of the study)")
def paper(out: Path, quick: bool) -> None:
    """Regenerate the paper's figures (now: the single-run Figures 6-11 and 15-20)."""
    from ..study.paper import run_study
    from .console import console
    from .writable import check_writable

    check_writable(out=out, folder=True)

    with progress_bar("paper study") as progress:
        written = run_study(out, quick=quick, progress=progress)
    console = console()
    for path in written:
        console.print(str(path))
    console.print(f"{len(written)} files written to {out}")
