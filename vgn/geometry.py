"""Rigid transforms.

A :class:`Transform` is a rotation (``scipy.spatial.transform.Rotation``) plus a
translation in metres. ``T_a_b`` maps coordinates in frame ``b`` to frame ``a``:
``p_a = T_a_b.apply(p_b)`` and ``T_a_c = T_a_b * T_b_c``.

Quaternion order: everything in this project stores quaternions as **xyzw** (scipy,
checkpoints, JSON files). viser wants **wxyz**; :func:`xyzw_to_wxyz` and
:func:`wxyz_to_xyzw` here are the only place that converts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from vgn.errors import WorkspaceError

__all__ = ["Transform", "Rotation", "rigid", "xyzw_to_wxyz", "wxyz_to_xyzw"]

#: how far a matrix may be from rigid (orthonormal rotation, determinant +1, last row 0 0 0 1)
RIGID_TOLERANCE = 1e-6


def xyzw_to_wxyz(q: np.ndarray) -> np.ndarray:
    """Reorder quaternions (..., 4) from xyzw to wxyz."""
    q = np.asarray(q, dtype=np.float64)
    return q[..., [3, 0, 1, 2]]


def wxyz_to_xyzw(q: np.ndarray) -> np.ndarray:
    """Reorder quaternions (..., 4) from wxyz to xyzw."""
    q = np.asarray(q, dtype=np.float64)
    return q[..., [1, 2, 3, 0]]


@dataclass(init=False)
class Transform:
    """A rigid transform: ``x -> R x + t`` (metres). ``translation`` is any 3-vector
    (copied as float64)."""

    rotation: Rotation
    translation: np.ndarray

    def __init__(self, rotation: Rotation | None = None, translation: ArrayLike | None = None) -> None:
        self.rotation = Rotation.identity() if rotation is None else rotation
        self.translation = (
            np.zeros(3)
            if translation is None
            else (np.asarray(translation, dtype=np.float64).reshape(3).copy())
        )
        if not isinstance(self.rotation, Rotation):
            raise TypeError("rotation must be a scipy Rotation")

    # construction -----------------------------------------------------------------
    @classmethod
    def identity(cls) -> Transform:
        return cls(Rotation.identity(), np.zeros(3))

    @classmethod
    def from_matrix(cls, m: np.ndarray) -> Transform:
        """From a 4x4 homogeneous matrix."""
        m = np.asarray(m, dtype=np.float64)
        if m.shape != (4, 4):
            raise ValueError(f"expected a 4x4 matrix, got shape {m.shape}")
        return cls(Rotation.from_matrix(m[:3, :3]), m[:3, 3])

    @classmethod
    def from_list(cls, v) -> Transform:
        """From a 7-vector ``[qx, qy, qz, qw, x, y, z]``."""
        v = np.asarray(v, dtype=np.float64)
        if v.shape != (7,):
            raise ValueError(f"expected a 7-vector [qx, qy, qz, qw, x, y, z], got shape {v.shape}")
        return cls(Rotation.from_quat(v[:4]), v[4:])

    @classmethod
    def look_at(cls, eye, center, up=(0.0, 0.0, 1.0)) -> Transform:
        """The extrinsic ``T_cam_world`` of a camera at ``eye`` looking at ``center``.

        Camera axes follow OpenCV: +z forward, +x right, +y down in the image.
        """
        eye = np.asarray(eye, dtype=np.float64)
        center = np.asarray(center, dtype=np.float64)
        up = np.asarray(up, dtype=np.float64)
        forward = center - eye
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, up)
        if np.linalg.norm(right) < 1e-9:
            raise ValueError("look_at: 'up' is parallel to the viewing direction")
        right /= np.linalg.norm(right)
        down = np.cross(forward, right)
        m = np.eye(4)
        m[:3, 0] = right
        m[:3, 1] = down
        m[:3, 2] = forward
        m[:3, 3] = eye
        return cls.from_matrix(m).inverse()

    # conversion ---------------------------------------------------------------------
    def as_matrix(self) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = self.rotation.as_matrix()
        m[:3, 3] = self.translation
        return m

    def to_list(self) -> np.ndarray:
        """As a 7-vector ``[qx, qy, qz, qw, x, y, z]``."""
        return np.r_[self.rotation.as_quat(), self.translation]

    @property
    def quat_wxyz(self) -> np.ndarray:
        """The rotation as a quaternion [w, x, y, z] (viser's order)."""
        return xyzw_to_wxyz(self.rotation.as_quat())

    # algebra ---------------------------------------------------------------------------
    def __mul__(self, other: Transform) -> Transform:
        if not isinstance(other, Transform):
            return NotImplemented
        rotation = self.rotation * other.rotation
        translation = self.rotation.apply(other.translation) + self.translation
        return Transform(rotation, translation)

    def inverse(self) -> Transform:
        rotation = self.rotation.inv()
        return Transform(rotation, -rotation.apply(self.translation))

    def apply(self, points: np.ndarray) -> np.ndarray:
        """Transform points of shape (3,) or (N, 3)."""
        return self.rotation.apply(points) + self.translation

    def copy(self) -> Transform:
        return Transform(Rotation.from_quat(self.rotation.as_quat()), self.translation.copy())

    def __repr__(self) -> str:
        q = np.round(self.rotation.as_quat(), 4).tolist()
        t = np.round(self.translation, 4).tolist()
        return f"Transform(xyzw={q}, t={t})"


def rigid(m: np.ndarray, where: str, tolerance: float = RIGID_TOLERANCE) -> Transform:
    """The transform of a 4x4 matrix that is rigid to ``tolerance`` (else :class:`WorkspaceError`
    naming ``where``); the rotation is made exactly orthonormal (the nearest rotation)."""
    if m.shape != (4, 4):
        raise WorkspaceError(f"{where}: expected a 4x4 matrix, got shape {m.shape}")
    bad = np.argwhere(~np.isfinite(m))
    if len(bad):
        i, j = bad[0]
        raise WorkspaceError(
            f"{where}: the 4x4 matrix holds {len(bad)} value(s) that are not finite numbers "
            f"(row {i}, column {j} is {m[i, j]})"
        )
    R = m[:3, :3]
    if (
        np.abs(R @ R.T - np.eye(3)).max() > tolerance
        or abs(np.linalg.det(R) - 1.0) > tolerance
        or np.abs(m[3] - [0, 0, 0, 1]).max() > tolerance
    ):
        raise WorkspaceError(f"{where}: not a rigid transform (a rotation, a translation and 0 0 0 1 below)")
    return Transform.from_matrix(m)
