"""The Panda hand (its visual meshes) at one TCP pose, opened to a width: the selected grasp's
hand and the hand of a recorded motion. Its meshes are sent once, then moved.

Frames and units: the TCP pose in the world frame (z the approach, y the closing direction),
metres; the fingers sit at +-width / 2 along y.
"""

from __future__ import annotations

import numpy as np
import viser

from vgn.geometry import Transform
from vgn.sim.visual import gripper_parts

__all__ = ["PandaHand"]


class PandaHand:
    """The hand under ``name``, made on the first :meth:`show`."""

    def __init__(
        self, scene: viser.SceneApi, name: str, *, color: tuple[int, int, int], opacity: float | None = None
    ) -> None:
        self.scene, self.name, self.color, self.opacity = scene, name, color, opacity
        self.frame: viser.FrameHandle | None = None
        self._fingers: tuple[viser.MeshHandle, viser.MeshHandle] | None = None
        self._meshes: list[viser.MeshHandle] = []
        #: the opening shown last (m)
        self.width = 0.0

    def show(self, T_world_tcp: Transform, width: float) -> None:
        """The hand at ``T_world_tcp``, its fingers ``width`` apart (m)."""
        if self.frame is None:
            self._make()
        assert self.frame is not None and self._fingers is not None
        left, right = self._fingers
        self.frame.position, self.frame.wxyz = tuple(T_world_tcp.translation), tuple(T_world_tcp.quat_wxyz)
        left.position, right.position = (0.0, width / 2, 0.0), (0.0, -width / 2, 0.0)
        self.frame.visible = True
        self.width = width

    def set_opacity(self, opacity: float | None) -> None:
        """Draw the hand at ``opacity`` (None: opaque) from now on."""
        if opacity == self.opacity:
            return
        self.opacity = opacity
        if self.frame is not None:
            for h in self._meshes:
                h.opacity = opacity

    def hide(self) -> None:
        if self.frame is not None:
            self.frame.visible = False

    def remove(self) -> None:
        if self.frame is not None:
            self.frame.remove()
        self.forget()

    def forget(self) -> None:
        """The meshes were removed with their parent: make them anew on the next show."""
        self.frame, self._fingers, self._meshes = None, None, []

    def _make(self) -> None:
        sc = self.scene
        parts = gripper_parts("visual")
        # no axes: drawn at the fingers they read as contact normals ("Show grasp frames" draws them)
        self.frame = sc.add_frame(self.name, show_axes=False)

        def mesh(part: str, sub: str, **kw) -> viser.MeshHandle:
            h = sc.add_mesh_simple(
                f"{self.name}/{sub}",
                parts[part].vertices.astype(np.float32),
                parts[part].faces.astype(np.uint32),
                color=self.color,
                opacity=self.opacity,
                **kw,
            )
            self._meshes.append(h)
            return h

        mesh("hand", "hand")
        self._fingers = (mesh("finger", "finger_l"), mesh("finger", "finger_r", wxyz=(0.0, 0.0, 0.0, 1.0)))
