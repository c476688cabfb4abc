"""What a session shows a scene from: a simulated scene (:class:`app.simulated.SimulatedSource`)
or a recording (:class:`app.recorded.RecordedSource`), behind one small protocol."""

from __future__ import annotations

from typing import Literal, Protocol

from app.scenes import View
from vgn.geometry import Transform

__all__ = ["SceneSource", "Mode"]

#: what is on screen: a simulated scene, or a recorded observation (nothing to execute)
Mode = Literal["sim", "observation"]


class SceneSource(Protocol):
    """A scene source: what it shows (:attr:`mode`, :meth:`describe`), how it scans
    (:meth:`scan`), whether it can execute (:attr:`can_execute`), what it exports
    (:meth:`document`, :meth:`export_scene`)."""

    @property
    def mode(self) -> Mode: ...

    @property
    def can_execute(self) -> bool:
        """Whether grasps can be executed on it (a planner aside)."""
        ...

    def describe(self) -> str:
        """What it shows, in words (the shared view's caption)."""
        ...

    def scan(self, n_views: int | None = None, protocol: str | None = None) -> View:
        """A new scan of it (``n_views`` views, from ``protocol``'s cameras: None, as before)."""
        ...

    def document(self, view: View) -> tuple[dict | None, Transform | None]:
        """What the detections on ``view`` were made on, for the grasps' file: the scene's
        document and the workspace's pose in the robot's base frame (None: the world's)."""
        ...

    def export_scene(self) -> bytes:
        """Its scene document (JSON), which rebuilds it; an :class:`AppError` where it has none."""
        ...
