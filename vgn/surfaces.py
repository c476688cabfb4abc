"""Level surfaces of a volume on a grid: a network's occupancy drawn as a mesh, and its
outline in one plane (a slice).

Frames and units: a volume (M, M, M) indexed [x, y, z], the value of index i at position
``i * voxel_size`` in the workspace frame, metres. The volume is padded with zeros (empty
space) so that a surface touching the grid's sides closes there.
"""

from __future__ import annotations

import numpy as np

__all__ = ["level_surface", "level_outline"]


def level_surface(volume: np.ndarray, voxel_size: float, level: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """The surface where ``volume`` crosses ``level`` (marching cubes): ``(vertices (V, 3)
    float32, m; faces (F, 3) int32)``, faces wound so their normals point to lower values
    (out of the occupied space); empty arrays when the volume never reaches ``level``."""
    from skimage.measure import marching_cubes

    v = np.asarray(volume, dtype=np.float32)
    if v.ndim != 3:
        raise ValueError(f"expected a volume (M, M, M), got shape {v.shape}")
    if not np.isfinite(v).all():
        raise ValueError("the volume contains NaN or inf values")
    if not v.max() > level:
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32)
    padded = np.pad(v, 1, constant_values=min(float(v.min()), level - 1.0))
    verts, faces, _, _ = marching_cubes(padded, level=level)
    verts = ((verts - 1.0) * voxel_size).astype(np.float32)
    return verts, faces[:, ::-1].astype(np.int32)  # skimage's normals point to higher values


def level_outline(
    volume: np.ndarray, axis: int, index: int, voxel_size: float, level: float = 0.5
) -> np.ndarray:
    """Where the plane ``axis = index`` of ``volume`` crosses ``level`` (marching squares), as
    line segments (S, 2, 3) in metres, lying in that plane."""
    from skimage.measure import find_contours

    v = np.asarray(volume, dtype=np.float32)
    if v.ndim != 3 or axis not in (0, 1, 2):
        raise ValueError(f"expected a volume (M, M, M) and an axis 0, 1 or 2, got {v.shape} and {axis}")
    index = int(np.clip(index, 0, v.shape[axis] - 1))
    plane = np.pad(np.take(v, index, axis=axis), 1, constant_values=min(float(v.min()), level - 1.0))
    u, w = [(1, 2), (0, 2), (0, 1)][axis]
    segments = []
    for c in find_contours(plane, level):
        c = c - 1.0
        pts = np.zeros((len(c), 3), np.float32)
        pts[:, u], pts[:, w], pts[:, axis] = c[:, 0], c[:, 1], index
        segments.append(np.stack([pts[:-1], pts[1:]], axis=1))
    if not segments:
        return np.zeros((0, 2, 3), np.float32)
    return (np.concatenate(segments) * voxel_size).astype(np.float32)
