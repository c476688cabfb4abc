"""A network's occupancy (GIGA's: the probability that a point lies inside an object): its
0.5 level surface as a translucent mesh, or its outline in the quality volume's slice, drawn
against the scan's surface so that a user sees where the network believes matter is.

Frames and units: the volume (M, M, M) indexed [x, y, z], the value of index i at position
``i * voxel_size`` in the workspace frame, metres; the surfaces are the library's
(:mod:`vgn.surfaces`).
"""

from __future__ import annotations

import numpy as np
import viser

from app.views import SLICE_AXES
from vgn.surfaces import level_outline, level_surface

__all__ = ["OccupancyLayer", "OCCUPANCY_COLOR", "OCCUPANCY_LEVEL"]

#: violet: not one of the grippers' or the quality's colours
OCCUPANCY_COLOR = (150, 90, 230)
OCCUPANCY_LEVEL = 0.5


class OccupancyLayer:
    """``/occupancy`` (the surface) or ``/occupancy_outline`` (segments in a slice plane)."""

    def __init__(self, scene: viser.SceneApi) -> None:
        self.scene = scene

    def clear(self) -> None:
        self.scene.remove_by_name("/occupancy")
        self.scene.remove_by_name("/occupancy_outline")

    def draw(
        self, occupancy: np.ndarray | None, voxel_size: float, *, mode: str, axis: str = "z", index: int = 0
    ) -> None:
        """Draw ``occupancy`` (None: nothing) as ``mode`` (``surface``, ``slice`` or ``off``); the
        slice is the plane ``axis = index`` (the occupancy grid's voxels)."""
        self.clear()
        if occupancy is None or mode == "off":
            return
        if mode == "slice":
            segments = level_outline(occupancy, SLICE_AXES.index(axis), index, voxel_size, OCCUPANCY_LEVEL)
            if len(segments):
                self.scene.add_line_segments(
                    "/occupancy_outline",
                    segments,
                    colors=OCCUPANCY_COLOR,
                    thickness=3.0,
                    thickness_units="screen",
                )
            return
        vertices, faces = level_surface(occupancy, voxel_size, OCCUPANCY_LEVEL)
        if len(faces):
            self.scene.add_mesh_simple(
                "/occupancy", vertices, faces, color=OCCUPANCY_COLOR, opacity=0.45, flat_shading=False,
                cast_shadow=False, receive_shadow=False,
            )  # fmt: skip
