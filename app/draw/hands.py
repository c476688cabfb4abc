"""The schematic hands of many grasps (palm, stem and two fingers), as four batched meshes, so
that many grasps stay readable and a change of grasps costs the page little.

Frames and units: a grasp's pose is its TCP frame in the world frame (z the approach, y the
closing direction), metres; colours RGB uint8.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import trimesh
import viser

from vgn.geometry import Rotation, xyzw_to_wxyz
from vgn.grasp import Grasp
from vgn.sim.gripper import GRIPPER

__all__ = ["BatchedHands", "schematic_specs", "HAND_LENGTH"]

#: how far the schematic hand reaches behind its TCP (the stem's end, m)
HAND_LENGTH = 0.044


@functools.lru_cache(maxsize=1)
def _schematic_hand() -> tuple[trimesh.Trimesh, trimesh.Trimesh, trimesh.Trimesh]:
    """Palm (1 m long in y, scaled per grasp to its width), stem and one finger, in the
    grasp (TCP) frame; built once."""
    fd = GRIPPER.finger_depth
    palm = trimesh.creation.box(extents=(0.008, 1.0, 0.004)).apply_translation((0, 0, -0.002))
    stem = trimesh.creation.box(extents=(0.004, 0.004, HAND_LENGTH - 0.004)).apply_translation(
        (0, 0, -(HAND_LENGTH + 0.004) / 2)
    )
    finger = trimesh.creation.box(extents=(0.008, 0.004, fd)).apply_translation((0, 0.002, fd / 2))
    return palm, stem, finger


def schematic_specs(grasps: Sequence[Grasp], cap: int) -> list[tuple[str, trimesh.Trimesh, Any, Any, Any]]:
    """(name, mesh, wxyz, positions, scales) of the schematic hands of ``grasps``, padded to
    ``cap`` instances of scale 0 (not drawn, not clickable)."""
    n = len(grasps)
    rots = (
        Rotation.from_quat(np.array([g.pose.rotation.as_quat() for g in grasps]).reshape(-1, 4))
        if n
        else None
    )
    pos = np.zeros((cap, 3), np.float32)
    pos[:n] = np.array([g.pose.translation for g in grasps]).reshape(-1, 3)
    widths = np.zeros(cap, np.float32)
    widths[:n] = [g.width for g in grasps]
    wxyz = np.tile(np.array([1.0, 0.0, 0.0, 0.0], np.float32), (cap, 1))
    flip = wxyz.copy()
    y = np.zeros((cap, 3), np.float32)
    if rots is not None:
        wxyz[:n] = xyzw_to_wxyz(rots.as_quat())
        flip[:n] = xyzw_to_wxyz((rots * Rotation.from_euler("z", np.pi)).as_quat())
        y[:n] = rots.apply(np.array([0.0, 1.0, 0.0]))
    unit = np.zeros((cap, 3), np.float32)
    unit[:n] = 1.0
    palm_scale = unit.copy()
    palm_scale[:n, 1] = widths[:n] + 0.008
    palm, stem, finger = _schematic_hand()
    return [
        ("palm", palm, wxyz, pos, palm_scale),
        ("stem", stem, wxyz, pos, unit),
        ("finger_l", finger, wxyz, pos + y * widths[:, None] / 2, unit),
        ("finger_r", finger, flip, pos - y * widths[:, None] / 2, unit),
    ]


class BatchedHands:
    """Schematic hands under ``root`` (``/grasps``, ``/rejected``, ``/compare``). The batched
    meshes are made once for a capacity (a power of two, grown when needed, never shrunk) and
    then updated in place, the instances beyond the grasps shrunk to nothing: making a batched
    mesh anew costs the browser far more than updating it (``bench/bench_app.py``).

    ``opacity`` None draws them opaque and casting shadows; ``on_click(instance_index)`` is
    called when one of the first :attr:`count` instances is clicked."""

    def __init__(
        self,
        scene: viser.SceneApi,
        root: str,
        *,
        opacity: float | None = None,
        on_click: Callable[[int], None] | None = None,
    ) -> None:
        self.scene, self.root, self.opacity, self.on_click = scene, root, opacity, on_click
        self.handles: list[Any] = []
        self.cap = 0
        #: how many grasps are drawn (the instances beyond are empty)
        self.count = 0
        #: the instances' poses of the last update: (wxyz, positions) of the palms
        self.poses: tuple[np.ndarray, np.ndarray] | None = None

    def update(self, grasps: Sequence[Grasp], colors: np.ndarray) -> None:
        """Draw ``grasps`` in ``colors`` ((n, 3) uint8)."""
        n = len(grasps)
        self.count = n
        new_cap = max(16, 1 << max(n - 1, 0).bit_length(), self.cap)
        cols = np.zeros((new_cap, 3), np.uint8)
        cols[:n] = np.asarray(colors, np.uint8).reshape(-1, 3)[:n]
        specs = schematic_specs(grasps, new_cap)
        self.poses = (specs[0][2][:n], specs[0][3][:n])
        if len(self.handles) >= 4 and self.cap == new_cap:
            for h, (_, _, q, p, scale) in zip(self.handles, specs):
                h.batched_wxyzs, h.batched_positions, h.batched_scales, h.batched_colors = q, p, scale, cols
            return
        self.remove()
        self.cap = new_cap
        for name, mesh, q, p, scale in specs:
            h = self.scene.add_batched_meshes_simple(
                f"{self.root}/{name}",
                np.asarray(mesh.vertices, np.float32),
                np.asarray(mesh.faces, np.uint32),
                batched_wxyzs=q,
                batched_positions=np.asarray(p, np.float32),
                batched_scales=scale,
                batched_colors=cols,
                opacity=self.opacity,
                lod="off",
                cast_shadow=self.opacity is None,
            )
            if self.on_click is not None:
                h.on_click(self._clicked)
            self.handles.append(h)

    def recolor(self, colors: np.ndarray) -> None:
        """New colours for the drawn grasps, in place."""
        cols = np.zeros((self.cap, 3), np.uint8)
        cols[: self.count] = np.asarray(colors, np.uint8).reshape(-1, 3)[: self.count]
        for h in self.handles:
            h.batched_colors = cols

    def set_visible(self, visible: bool) -> None:
        for h in self.handles:
            h.visible = visible

    def remove(self) -> None:
        """Take the meshes off the scene (the next :meth:`update` makes them anew)."""
        for h in self.handles:
            h.remove()
        self.handles, self.cap = [], 0

    def forget(self) -> None:
        """The meshes were removed by their root's removal: make them anew next time."""
        self.handles, self.cap, self.count = [], 0, 0

    def _clicked(self, ev: Any) -> None:
        i = ev.instance_index
        if self.on_click is not None and i is not None and i < self.count:
            self.on_click(int(i))
