"""Silence PyBullet's console output, which it writes from C straight to the process's
standard output: its build banner at import, ``argv[0]=`` lines at every connection, and
``b3Error`` / ``b3Warning`` lines while it loads a file it cannot parse. What the project has
to say about such a file it says in its own errors."""

from __future__ import annotations

import contextlib
import os
import sys
import threading
from collections.abc import Iterator

__all__ = ["c_output_silenced"]

_LOCK = threading.Lock()


@contextlib.contextmanager
def c_output_silenced() -> Iterator[None]:
    """Send file descriptors 1 and 2 to /dev/null meanwhile (Python's buffers are flushed
    first, so nothing written before is lost). Process-wide: another thread's output in the
    meantime is dropped too, so keep it around PyBullet calls only. Where the descriptors
    cannot be duplicated (no real stdout), it does nothing."""
    with _LOCK:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
            saved = [os.dup(1), os.dup(2)]
        except (OSError, ValueError):
            yield
            return
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, 1)
            os.dup2(devnull, 2)
            yield
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in (*saved, devnull):
                os.close(fd)
