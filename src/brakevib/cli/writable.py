"""Output places checked before a command computes anything: a run of minutes must not
end in an error about the file it cannot write."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ..errors import BrakevibError


def check_writable(*, folder: bool = False, **options: Path | None) -> None:
    """Refuse, in one line naming the option and the place, an output that cannot be
    written: ``check_writable(output=output, plot=plot)`` (None: not asked for).

    A file (``-o run.nc``, ``--plot fig.png``) or a Zarr store (a folder ending in
    ``.zarr``) that exists must be replaceable; a new one needs its nearest existing
    folder to take a new file (the folders between are made when it is written). With
    ``folder``, each place is a folder that is made now (``paper --out DIR``). Each check
    creates and removes a probe file, since permissions alone do not tell (root, a
    read-only file system, ``/proc``).
    """
    for name, path in options.items():
        if path is None:
            continue
        path = Path(path)
        why = _why_not_folder(path) if folder else _why_not_writable(path)
        if why:
            raise BrakevibError(f"--{name.replace('_', '-')} {path}: cannot write there: {why}")


def _why_not_writable(path: Path) -> str | None:
    store = path.suffix == ".zarr"
    if path.is_dir():
        return _probe(path) if store else "it is a folder"
    if path.exists():
        if store:
            return "it is a file, not a Zarr store (a folder)"
        try:
            with open(path, "r+b"):  # opened for writing, left as it is
                pass
        except OSError as exc:
            return exc.strerror or str(exc)
        return None
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        return f"{parent} is a file, not a folder"
    return _probe(parent)


def _why_not_folder(path: Path) -> str | None:
    if path.exists() and not path.is_dir():
        return "it is a file, not a folder"
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return _blocking(path) or f"the folder cannot be made ({exc.strerror or exc})"
    return _probe(path)


def _blocking(path: Path) -> str | None:
    """The file that stands where a folder of ``path`` should be, as a phrase."""
    for parent in path.parents:
        if parent.exists():
            return None if parent.is_dir() else f"{parent} is a file, not a folder"
    return None


def _probe(folder: Path) -> str | None:
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".brakevib-probe-")
    except OSError as exc:
        return f"{folder} takes no new file ({exc.strerror or exc})"
    os.close(fd)
    os.unlink(probe)
    return None
