"""The project's errors: a :class:`VGNError` names a problem with what the user gave (a
file, a setting, a request) and is shown to them as it is; any other exception is a bug.

The command line and the app catch :class:`VGNError` (and :class:`OSError`, which names the
file it is about) and report its message; everything else surfaces with its traceback.
Each module that reads user input has its own subclass (``SceneError``, ``DatasetError``,
``CheckpointError``, ...). They subclass :class:`ValueError`, so code written against the
earlier plain ``ValueError`` still catches them.
"""

from __future__ import annotations

__all__ = ["VGNError", "ConfigError", "WorkspaceError"]


class VGNError(ValueError):
    """A problem with the user's input; the message names it (the file, the field, the value)."""


class ConfigError(VGNError):
    """A configuration value that is unknown or out of range (a command-line option, a
    detection parameter, an object count)."""


class WorkspaceError(VGNError):
    """A workspace placement or a pose that cannot be used (not a rigid transform, no table
    seen); the message names it and the problem."""
