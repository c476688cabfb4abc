"""The post-processed quality volume, on its own colour map (not the grippers'): the voxels above
a lower bound as points, or one plane of the volume as a picture whose values below the bound
are transparent.

Frames and units: the volume (N, N, N) indexed [x, y, z], the value of index i at position
``i * voxel_size`` in the workspace frame (the world frame here), metres.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import viser

from app.views import slice_image, volume_colors

__all__ = ["QualityLayer", "QualityMode"]

#: how the volume is drawn
QualityMode = Literal["points", "slice", "off"]


class QualityLayer:
    """``/quality`` (points) or ``/quality_slice`` (a plane)."""

    def __init__(self, scene: viser.SceneApi) -> None:
        self.scene = scene

    def clear(self) -> None:
        self.scene.remove_by_name("/quality")
        self.scene.remove_by_name("/quality_slice")

    def draw(
        self,
        quality: np.ndarray | None,
        voxel_size: float,
        *,
        mode: QualityMode,
        lo: float,
        axis: str = "z",
        index: int = 0,
    ) -> None:
        """Draw ``quality`` (None: nothing) as ``mode``, the values above ``lo``; a slice is the
        plane ``axis = index``."""
        self.clear()
        if quality is None or mode == "off":
            return
        if mode == "slice":
            image, position, wxyz, (w, h) = slice_image(quality, axis, index, voxel_size, lo, 1.0)
            self.scene.add_image(
                "/quality_slice", image, w, h, format="png", position=tuple(position), wxyz=tuple(wxyz),
                cast_shadow=False, receive_shadow=False,
            )  # fmt: skip
            return
        idx = np.argwhere(quality > lo)
        if len(idx) == 0:
            return
        self.scene.add_point_cloud(
            "/quality",
            (idx * voxel_size).astype(np.float32),
            volume_colors(quality[tuple(idx.T)], lo, 1.0),
            point_size=voxel_size * 0.2,  # small: the objects stay readable between them
            point_shape="circle",
            precision="float32",
        )
