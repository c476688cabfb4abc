"""Triangle meshes of what a PyBullet world shows, for drawing (the app) and tests.

:func:`body_meshes` reads a body's visual shapes (meshes, boxes, cylinders, spheres) with
their scale and local frame, so a drawing matches PyBullet's own rendering. Meshes are
cached per (file, scale).
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pybullet
import trimesh

from vgn.geometry import Rotation, Transform

__all__ = ["VisualPart", "body_meshes", "gripper_parts"]


class VisualPart:
    """One visual shape: a mesh in the body's base frame, and its colour."""

    def __init__(self, mesh: trimesh.Trimesh, T_body_part: Transform, rgba) -> None:
        self.mesh = mesh
        self.T_body_part = T_body_part
        self.rgba = tuple(float(c) for c in rgba)


@lru_cache(maxsize=512)
def _load_mesh(path: str, sx: float, sy: float, sz: float) -> trimesh.Trimesh:
    m: Any = trimesh.load(path, force="mesh", process=False)  # a Trimesh, with force="mesh"
    m = trimesh.Trimesh(np.asarray(m.vertices) * np.array([sx, sy, sz]), np.asarray(m.faces), process=False)
    return m


def body_meshes(world, uid: int) -> list[VisualPart]:
    parts = []
    for v in world.p.getVisualShapeData(uid):
        if v[1] != -1:  # only the base link (objects are single-link)
            continue
        kind, dims = v[2], v[3]
        if kind == pybullet.GEOM_MESH:
            # (the file name field holds garbage for primitive shapes: read it for meshes only)
            fname = v[4].decode("utf-8", errors="replace") if isinstance(v[4], bytes) else v[4]
            path = Path(fname)
            if not path.is_absolute():
                path = path.resolve()
            mesh = _load_mesh(str(path), *map(float, dims))
        elif kind == pybullet.GEOM_BOX:
            mesh = trimesh.creation.box(extents=dims)
        elif kind == pybullet.GEOM_CYLINDER:
            mesh = trimesh.creation.cylinder(radius=dims[1], height=dims[0], sections=32)
        elif kind == pybullet.GEOM_SPHERE:
            mesh = trimesh.creation.icosphere(subdivisions=2, radius=dims[0])
        else:
            continue
        T = Transform(Rotation.from_quat(v[6]), v[5])
        parts.append(VisualPart(mesh, T, v[7]))
    return parts


@lru_cache(maxsize=4)
def gripper_parts(detail: str = "collision") -> dict[str, trimesh.Trimesh]:
    """The hand and the left finger as meshes in the grasp (TCP) frame, open at width 0.

    Place the left finger at +w/2 along y and the right finger (the left turned by pi
    about z) at -w/2 to draw a hand opened to width w. ``detail`` is ``collision``
    (few triangles, for many grasps) or ``visual``.
    """
    from vgn.sim.gripper import GRIPPER, hand_mesh_paths

    paths = hand_mesh_paths()
    suffix = "_collision" if detail == "collision" else ""
    hand: Any = trimesh.load(
        paths["hand" + suffix], force="mesh", process=False
    )  # Trimesh, with force="mesh"
    finger: Any = trimesh.load(paths["finger" + suffix], force="mesh", process=False)
    tcp = GRIPPER.T_body_tcp.translation[2]
    hand = trimesh.Trimesh(
        np.asarray(hand.vertices) + [0, 0, GRIPPER.mesh_z - tcp], hand.faces, process=False
    )
    finger = trimesh.Trimesh(
        np.asarray(finger.vertices) + [0, 0, GRIPPER.finger_joint_z - tcp], finger.faces, process=False
    )
    return {"hand": hand, "finger": finger}
