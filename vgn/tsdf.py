"""TSDF fusion with Open3D and the network's input grid.

The volume frame is the workspace frame: a cube of side ``size`` (metres) with its corner
at the origin, indexed ``[x, y, z]``. Depth images are float32 metres; NaN, inf and
non-positive pixels are missing data.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import open3d as o3d

from vgn.camera import CameraIntrinsic
from vgn.geometry import Transform

__all__ = [
    "TSDFVolume",
    "fuse",
    "fuse_grid",
    "fuse_surface",
    "FusedGrid",
    "grid_from_tsdf_weight",
    "observed_from_tsdf_weight",
    "sanitize_depth",
    "GRID_RESOLUTION",
    "SURFACE_RESOLUTION",
]

_DEPTH_TRUNC = 2.0
#: voxels per side of the network's input grid (the original's, which its checkpoints expect)
GRID_RESOLUTION = 40
#: voxels per side of the fusion whose surface points are sampled for labels and drawn
SURFACE_RESOLUTION = 120


@lru_cache(maxsize=8)
def _o3d_intrinsic(k: CameraIntrinsic) -> o3d.camera.PinholeCameraIntrinsic:
    return o3d.camera.PinholeCameraIntrinsic(k.width, k.height, k.fx, k.fy, k.cx, k.cy)


def sanitize_depth(depth: np.ndarray) -> np.ndarray:
    """A float32 copy of ``depth`` with NaN, inf and non-positive pixels set to 0 (missing)."""
    depth = np.asarray(depth)
    if depth.ndim != 2:
        raise ValueError(f"a depth image must be 2-D (H, W), got shape {depth.shape}")
    out = np.array(depth, dtype=np.float32, copy=True)
    out[~np.isfinite(out) | (out <= 0.0)] = 0.0
    return out


def grid_from_tsdf_weight(tsdf_weight: np.ndarray, resolution: int) -> np.ndarray:
    """Network input from Open3D's ``extract_volume_tsdf()`` array of (tsdf, weight).

    The grid holds ``(tsdf + 1) / 2`` where the voxel was observed (weight > 0) and lies in
    the truncation band (|tsdf| < 0.98), and 0 elsewhere: exactly the values that Open3D's
    ``extract_voxel_point_cloud()`` colours hold, which is what the original checkpoint
    was trained on. Returns float32 of shape (1, N, N, N).
    """
    tw = np.asarray(tsdf_weight).reshape(resolution, resolution, resolution, 2)
    tsdf, weight = tw[..., 0], tw[..., 1]
    keep = (weight != 0.0) & (tsdf < 0.98) & (tsdf >= -0.98)
    grid = np.where(keep, (tsdf + 1.0) * 0.5, 0.0).astype(np.float32)
    return grid[None]


def observed_from_tsdf_weight(tsdf_weight: np.ndarray, resolution: int) -> np.ndarray:
    """Which voxels some camera saw, (N, N, N) bool, from ``extract_volume_tsdf()``'s array: those
    with weight > 0. Open3D integrates a voxel only where it lies in a camera's frustum in front
    of the depth or less than the truncation behind it, so a voxel of weight 0 is one no camera
    saw: behind an observed surface, or outside every view (free space the cameras saw far
    from any surface has weight > 0 and a grid value of 0)."""
    tw = np.asarray(tsdf_weight).reshape(resolution, resolution, resolution, 2)
    return tw[..., 1] != 0.0


class TSDFVolume:
    """A uniform TSDF volume of side ``size`` metres and ``resolution`` voxels per side.

    The truncation distance is 4 voxels, as in the original release.
    """

    def __init__(self, size: float = 0.3, resolution: int = GRID_RESOLUTION) -> None:
        if size <= 0:
            raise ValueError(f"volume size must be positive, got {size}")
        if resolution < 2:
            raise ValueError(f"resolution must be at least 2, got {resolution}")
        self.size = float(size)
        self.resolution = int(resolution)
        self.voxel_size = self.size / self.resolution
        self.sdf_trunc = 4 * self.voxel_size
        self._volume = o3d.pipelines.integration.UniformTSDFVolume(
            length=self.size,
            resolution=self.resolution,
            sdf_trunc=self.sdf_trunc,
            color_type=o3d.pipelines.integration.TSDFVolumeColorType.NoColor,
        )
        self.n_images = 0

    def integrate(self, depth: np.ndarray, intrinsic: CameraIntrinsic, extrinsic: Transform) -> None:
        """Fuse one depth image taken by a camera with pose ``extrinsic`` (T_cam_world)."""
        depth = sanitize_depth(depth)
        if depth.shape != (intrinsic.height, intrinsic.width):
            raise ValueError(
                f"depth image shape {depth.shape} does not match the camera "
                f"({intrinsic.height}, {intrinsic.width})"
            )
        # what RGBDImage.create_from_color_and_depth(depth_scale=1, depth_trunc) did to the
        # depth, without building the colour image that a NoColor volume never reads
        depth[depth > _DEPTH_TRUNC] = 0.0
        rgbd = o3d.geometry.RGBDImage()
        rgbd.depth = o3d.geometry.Image(depth)  # type: ignore[call-overload]  # the stubs omit numpy arrays
        m = extrinsic.as_matrix() if isinstance(extrinsic, Transform) else np.asarray(extrinsic)
        self._volume.integrate(rgbd, _o3d_intrinsic(intrinsic), m)
        self.n_images += 1

    def grid(self) -> np.ndarray:
        """The (1, N, N, N) float32 network input (see :func:`grid_from_tsdf_weight`)."""
        return grid_from_tsdf_weight(np.asarray(self._volume.extract_volume_tsdf()), self.resolution)

    def grid_and_observed(self) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`grid` and which voxels were seen (:func:`observed_from_tsdf_weight`), from one
        extraction."""
        tw = np.asarray(self._volume.extract_volume_tsdf())
        return grid_from_tsdf_weight(tw, self.resolution), observed_from_tsdf_weight(tw, self.resolution)

    def point_cloud(self) -> o3d.geometry.PointCloud:
        """Surface points with normals (zero crossings of the TSDF), world frame."""
        return self._volume.extract_point_cloud()

    def surface_points(self) -> tuple[np.ndarray, np.ndarray]:
        """``(points, normals)`` as float64 (N, 3) arrays."""
        pc = self.point_cloud()
        return np.asarray(pc.points), np.asarray(pc.normals)


def fuse(
    depth_imgs: Sequence[np.ndarray] | np.ndarray,
    intrinsic: CameraIntrinsic,
    extrinsics: Sequence[Transform],
    *,
    size: float = 0.3,
    resolution: int = GRID_RESOLUTION,
) -> TSDFVolume:
    """Fuse ``n`` depth images with their extrinsics (T_cam_world) into a new volume."""
    if len(depth_imgs) != len(extrinsics):
        raise ValueError(f"{len(depth_imgs)} depth images but {len(extrinsics)} extrinsics")
    vol = TSDFVolume(size, resolution)
    for depth, extrinsic in zip(depth_imgs, extrinsics):
        vol.integrate(depth, intrinsic, extrinsic)
    return vol


@dataclass(frozen=True)
class FusedGrid:
    """The network's input from a scan: ``grid`` (1, N, N, N) float32 (see
    :func:`grid_from_tsdf_weight`) of a cube of side ``size`` metres, how long the fusion took
    (ms), and which voxels a camera saw (``observed``, (N, N, N) bool; None where unknown, as
    for a grid read from a file: :func:`observed_from_tsdf_weight`)."""

    grid: np.ndarray
    size: float
    integration_ms: float
    observed: np.ndarray | None = None

    @property
    def voxel_size(self) -> float:
        """Side of one voxel (m)."""
        return self.size / self.grid.shape[-1]

    @property
    def visible(self) -> bool:
        """Whether any voxel was observed near a surface (else there is nothing to grasp)."""
        return bool(np.any(self.grid > 0))


def fuse_grid(
    depth_imgs: Sequence[np.ndarray] | np.ndarray,
    intrinsic: CameraIntrinsic,
    extrinsics: Sequence[Transform],
    *,
    size: float = 0.3,
) -> FusedGrid:
    """Fuse depth images (extrinsics T_cam_world) at :data:`GRID_RESOLUTION`: the network's
    input, as the benchmark, data generation, observations and the app all make it."""
    t = time.perf_counter()
    grid, observed = fuse(
        depth_imgs, intrinsic, extrinsics, size=size, resolution=GRID_RESOLUTION
    ).grid_and_observed()
    return FusedGrid(grid, float(size), (time.perf_counter() - t) * 1000, observed)


def fuse_surface(
    depth_imgs: Sequence[np.ndarray] | np.ndarray,
    intrinsic: CameraIntrinsic,
    extrinsics: Sequence[Transform],
    *,
    size: float = 0.3,
) -> tuple[np.ndarray, np.ndarray]:
    """Surface points and normals (world frame, float64 (P, 3)) of a fusion at
    :data:`SURFACE_RESOLUTION`: the points labels are sampled from, and the page draws."""
    return fuse(depth_imgs, intrinsic, extrinsics, size=size, resolution=SURFACE_RESOLUTION).surface_points()
