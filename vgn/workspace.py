"""The workspace placed in a robot's base frame, and grasps carried out to that frame.

VGN sees a cube of side ``size`` whose corner is the origin of the *workspace frame* (z up);
every grasp it finds is a TCP pose in that frame. On a real scene the cube lies somewhere in
the robot's *base frame*: ``T_base_workspace`` places it. :func:`parse_workspace` reads it
from ``X,Y,Z,YAW_DEG`` (the cube's corner in the base frame, metres, and a rotation about the
base's z axis through it, degrees) or from a JSON file holding a 4x4 rigid transform.

An observation whose cameras are given in the base frame (``T_cam_base``) is carried into the
workspace frame with :func:`observation_in_workspace`, and grasps back out with
:func:`grasp_in_base`; ``tcp_offset`` (m) is how far behind the TCP, along the approach (z),
the hand's flange lies, so that a robot is sent the flange's pose.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from vgn.errors import VGNError
from vgn.geometry import Rotation, Transform

if TYPE_CHECKING:
    from vgn.observation import Observation

__all__ = ["WorkspaceError", "parse_workspace", "observation_in_workspace", "grasp_in_base", "pose_dict"]

#: how far a matrix may be from rigid (orthonormal rotation, determinant +1, last row 0 0 0 1)
RIGID_TOLERANCE = 1e-6


class WorkspaceError(VGNError):
    """A workspace placement that cannot be used; the message names it and the problem."""


def parse_workspace(spec: str) -> Transform:
    """``T_base_workspace`` from ``X,Y,Z,YAW_DEG`` or from the path of a JSON 4x4 matrix;
    raises :class:`WorkspaceError` naming the problem."""
    parts = spec.split(",")
    if len(parts) == 4:
        try:
            x, y, z, yaw = (float(p) for p in parts)
        except ValueError:
            raise WorkspaceError(f"workspace {spec!r}: expected X,Y,Z,YAW_DEG (numbers)") from None
        if not np.all(np.isfinite([x, y, z, yaw])):
            raise WorkspaceError(f"workspace {spec!r}: NaN or infinite value")
        return Transform(Rotation.from_euler("z", yaw, degrees=True), [x, y, z])
    path = Path(spec)
    if not path.is_file():
        raise WorkspaceError(f"workspace {spec!r}: neither X,Y,Z,YAW_DEG nor a JSON file of a 4x4 matrix")
    try:
        m = np.asarray(json.loads(path.read_text()), dtype=np.float64)
    except (OSError, UnicodeDecodeError, ValueError, TypeError) as exc:
        raise WorkspaceError(f"{path}: not a JSON 4x4 matrix ({exc})") from None
    return rigid(m, str(path))


def rigid(m: np.ndarray, where: str) -> Transform:
    """The transform of a 4x4 matrix that is rigid (else :class:`WorkspaceError` naming ``where``)."""
    if m.shape != (4, 4) or not np.all(np.isfinite(m)):
        raise WorkspaceError(f"{where}: expected a 4x4 matrix of finite numbers, got shape {m.shape}")
    R = m[:3, :3]
    if (
        np.abs(R @ R.T - np.eye(3)).max() > RIGID_TOLERANCE
        or abs(np.linalg.det(R) - 1.0) > RIGID_TOLERANCE
        or np.abs(m[3] - [0, 0, 0, 1]).max() > RIGID_TOLERANCE
    ):
        raise WorkspaceError(f"{where}: not a rigid transform (a rotation, a translation and 0 0 0 1 below)")
    return Transform.from_matrix(m)


def observation_in_workspace(obs: Observation, T_base_workspace: Transform) -> Observation:
    """``obs`` with cameras given in the base frame (T_cam_base), its cameras carried into the
    workspace frame (T_cam_workspace = T_cam_base T_base_workspace), the cube VGN sees."""
    return replace(obs, extrinsics=[T * T_base_workspace for T in obs.extrinsics])


def grasp_in_base(
    T_workspace_grasp: Transform, T_base_workspace: Transform, tcp_offset: float = 0.0
) -> Transform:
    """A grasp's TCP pose in the base frame, moved ``tcp_offset`` metres back along its approach
    (the flange's pose for a hand whose flange is that far behind the TCP)."""
    back = Transform(Rotation.identity(), [0.0, 0.0, -float(tcp_offset)])
    return T_base_workspace * T_workspace_grasp * back


def pose_dict(T: Transform) -> dict[str, Any]:
    """A pose as the grasp JSON writes it: position (m) and orientation_xyzw."""
    return {
        "position": [float(v) for v in T.translation],
        "orientation_xyzw": [float(v) for v in T.rotation.as_quat()],
    }
