"""What the tests of resumable sweeps share: kill a sweep once some chunks are stored."""

from __future__ import annotations

import signal
import time

import numpy as np


def kill_after_chunks(proc, path, chunks: int, timeout: float = 120.0) -> int:
    """SIGKILL the sweep process ``proc`` once ``chunks`` chunks of its store at ``path``
    are marked done (or when it ends or ``timeout`` passes); returns the chunks done then."""
    import zarr

    deadline, done = time.time() + timeout, 0
    while time.time() < deadline and proc.poll() is None:
        time.sleep(0.02)
        try:
            done = int(np.sum(zarr.open_group(str(path), mode="r")["chunk_done"][...]))
        except Exception:  # not created yet, or being created
            continue
        if done >= chunks:
            break
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    return done
