"""A progress display on stderr for long work, silent when stderr is not a terminal."""

from __future__ import annotations

import contextlib
import sys
from typing import Callable, Iterator


@contextlib.contextmanager
def progress_bar(label: str, enabled: bool = True) -> Iterator[Callable[[float], None] | None]:
    """Yield a callback taking the fraction done (0..1), or None when nothing is shown."""
    if not (enabled and sys.stderr.isatty()):
        yield None
        return
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    from .console import console
    with Progress(
        TextColumn(label), BarColumn(), TextColumn("{task.percentage:>3.0f}%"), TimeElapsedColumn(),
        TimeRemainingColumn(), console=console(stderr=True), transient=True,
    ) as bar:  # fmt: skip
        task = bar.add_task(label, total=1.0)
        yield lambda fraction: bar.update(task, completed=fraction)


@contextlib.contextmanager
def progress_bars(label: str, enabled: bool = True) -> Iterator[Callable[[str, float], None] | None]:
    """Yield a callback taking a part's name and its fraction done (0..1), one bar per
    part (``label`` before its name) as each part starts, or None when nothing is shown."""
    if not (enabled and sys.stderr.isatty()):
        yield None
        return
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    from .console import console
    with Progress(
        TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"), TimeElapsedColumn(),
        TimeRemainingColumn(), console=console(stderr=True), transient=True,
    ) as bar:  # fmt: skip
        tasks: dict[str, object] = {}

        def update(part: str, fraction: float) -> None:
            if part not in tasks:
                tasks[part] = bar.add_task(f"{label} {part}", total=1.0)
            bar.update(tasks[part], completed=fraction)

        yield update
