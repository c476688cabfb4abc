"""The app's one error type."""

from __future__ import annotations

from vgn.errors import VGNError

__all__ = ["AppError"]


class AppError(VGNError):
    """A user-facing error: the message is shown in a notification and nothing changes."""
