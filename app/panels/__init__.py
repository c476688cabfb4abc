"""The page's panels, one module each: a class that builds its tab's widgets, exposes their
typed values and takes its callbacks. They hold no state of their own beyond the widgets and
compute nothing: :class:`app.gui.GraspApp` wires them to the session.

Scene (:mod:`.scene`), Sensing (:mod:`.sensing`), Detection (:mod:`.detection`), Grasps
(:mod:`.grasps`), Execute (:mod:`.execute`), Clutter removal (:mod:`.rounds`), Failures
(:mod:`.failures`), Export (:mod:`.export`).
"""

from __future__ import annotations

from typing import Any

__all__ = ["set_content", "set_value"]


def set_content(handle: Any, text: str) -> None:
    """Set a markdown's text only when it changes (each assignment is sent)."""
    if handle.content != text:
        handle.content = text


def set_value(handle: Any, value: Any) -> None:
    """Set a widget's value only when it changes (viser's stubs call ``value`` read-only)."""
    if handle.value != value:
        handle.value = value
