"""Files the page uploads and the server keeps (checkpoints): one temporary folder made at the
first, removed when the session closes."""

from __future__ import annotations

import hashlib
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from app.errors import AppError

__all__ = ["UploadFolder"]


class UploadFolder:
    """Uploaded files, each under a name made of its content's hash and its own (safe) name, so
    the same file uploaded twice is kept once."""

    def __init__(self, prefix: str) -> None:
        self.prefix = prefix
        self.root: Path | None = None

    def keep(self, name: str, data: bytes) -> tuple[Path, bool]:
        """Where ``data`` is kept (written there unless it already was) and whether it is new."""
        stem = "".join(c if c.isalnum() or c in "._-" else "_" for c in Path(name).name) or "upload"
        if self.root is None:
            self.root = Path(tempfile.mkdtemp(prefix=self.prefix))
        path = self.root / f"{hashlib.sha256(data).hexdigest()[:12]}-{stem}"
        new = not path.exists()
        if new:
            path.write_bytes(data)
        return path, new

    def load(self, name: str, data: bytes, use: Callable[[Path], object], *, what: str = "file") -> Path:
        """Keep ``data`` and ``use`` it (the file's path): where ``use`` refuses it (an
        :class:`AppError`), the error names the uploaded ``name`` and a file new here is not kept."""
        if not data:
            raise AppError(f"{name}: an empty file is not a {what}")
        path, new = self.keep(name, data)
        try:
            use(path)
        except AppError as exc:
            if new:
                path.unlink(missing_ok=True)
            raise AppError(str(exc).replace(str(path), name)) from None
        return path

    def close(self) -> None:
        if self.root is not None:
            shutil.rmtree(self.root, ignore_errors=True)
            self.root = None
