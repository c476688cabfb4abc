"""Writing files so that a reader never sees half of one."""

from __future__ import annotations

import os
import secrets
from pathlib import Path

__all__ = ["write_atomic", "TMP_SUFFIX"]

#: the suffix of the temporary files :func:`write_atomic` renames into place; a folder's
#: leftovers of a killed writer can be removed by it
TMP_SUFFIX = ".tmp"


def write_atomic(path: str | Path, data: bytes | str) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder, renamed into
    place: a reader sees the old file or the whole new one, never a part, and concurrent
    writers (processes or threads) do not share a temporary file. The folder is created if
    needed. A failed write leaves the old file as it was and no temporary file behind."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.{secrets.token_hex(4)}{TMP_SUFFIX}")
    try:
        if isinstance(data, str):
            tmp.write_text(data)
        else:
            tmp.write_bytes(data)
        tmp.replace(path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
