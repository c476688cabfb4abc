import numpy as np
import open3d as o3d
import pytest

from vgn.camera import CameraIntrinsic
from vgn.geometry import Rotation, Transform
from vgn.tsdf import TSDFVolume, fuse, grid_from_tsdf_weight, sanitize_depth

K = CameraIntrinsic(160, 120, 140.0, 140.0, 80.0, 60.0)


def top_camera(height: float) -> Transform:
    # camera above the workspace centre, looking straight down (OpenCV axes)
    T_world_cam = Transform(Rotation.from_euler("x", np.pi), [0.15, 0.15, height])
    return T_world_cam.inverse()


def plane_depth(height_cam: float, plane_z: float) -> np.ndarray:
    return np.full((K.height, K.width), height_cam - plane_z, np.float32)


def test_plane_signed_distances():
    vol = TSDFVolume(0.3, 40)
    vol.integrate(plane_depth(1.0, 0.1), K, top_camera(1.0))
    tw = np.asarray(vol._volume.extract_volume_tsdf()).reshape(40, 40, 40, 2)
    vs = 0.3 / 40
    trunc = 4 * vs
    # voxel centres along z at the workspace centre column
    z = (np.arange(40) + 0.5) * vs
    sdf = np.clip((z - 0.1) / trunc, -1, 1)  # in front of the surface (towards the camera) is positive
    seen = tw[20, 20, :, 1] > 0
    np.testing.assert_allclose(tw[20, 20, seen, 0], sdf[seen], atol=0.02)
    # voxels more than one truncation behind the surface are never updated
    assert not seen[z < 0.1 - trunc - vs].any()


def test_box_on_plane():
    depth = plane_depth(1.0, 0.05)
    u, v = np.meshgrid(np.arange(K.width), np.arange(K.height))
    # a box of top height 0.12 in the image centre
    box = (abs(u - 80) < 20) & (abs(v - 60) < 20)
    depth[box] = 1.0 - 0.12
    vol = TSDFVolume(0.3, 40)
    vol.integrate(depth, K, top_camera(1.0))
    pts, normals = vol.surface_points()
    top = pts[np.abs(pts[:, 2] - 0.12) < 0.004]
    assert len(top) > 20
    # top-face points lie in the box's footprint (x, y within 20 px at depth 0.88)
    half = 20 * 0.88 / 140
    assert np.all(np.abs(top[:, :2] - 0.15) < half + 0.01)
    assert np.median(normals[np.abs(pts[:, 2] - 0.12) < 0.004][:, 2]) > 0.9


def test_grid_semantics_match_open3d_voxel_cloud():
    vol = TSDFVolume(0.3, 40)
    for h in (0.9, 1.1):
        vol.integrate(plane_depth(h, 0.1), K, top_camera(h) * Transform(Rotation.from_euler("y", 0.2)))
    grid = vol.grid()
    assert grid.shape == (1, 40, 40, 40) and grid.dtype == np.float32
    cloud = vol._volume.extract_voxel_point_cloud()
    ref = np.zeros((40, 40, 40), np.float32)
    ijk = np.floor(np.asarray(cloud.points) / (0.3 / 40)).astype(int)
    ref[ijk[:, 0], ijk[:, 1], ijk[:, 2]] = np.asarray(cloud.colors)[:, 0]
    np.testing.assert_allclose(grid[0], ref, atol=1e-6)
    assert (grid > 0).sum() == len(ijk)


def test_grid_from_tsdf_weight_rules():
    tw = np.zeros((8, 2), np.float32)
    tw[:, 0] = [0.0, 0.5, -0.5, 0.99, -0.99, 0.97, 0.2, 0.3]
    tw[:, 1] = [1, 1, 1, 1, 1, 1, 0, 2]
    g = grid_from_tsdf_weight(tw, 2)[0].reshape(-1)
    np.testing.assert_allclose(g, [0.5, 0.75, 0.25, 0.0, 0.0, 0.985, 0.0, 0.65], atol=1e-6)


def test_missing_depth_is_not_an_error():
    d = plane_depth(1.0, 0.1)
    d[:10] = np.nan
    d[10:20] = np.inf
    d[20:30] = -1.0
    d[30:40] = 0.0
    clean = sanitize_depth(d)
    assert np.all(clean[:40] == 0) and np.all(np.isfinite(clean))
    assert d[0, 0] != 0  # the input is not modified
    grid_a = fuse([d], K, [top_camera(1.0)]).grid()
    grid_b = fuse([np.where(np.isfinite(d) & (d > 0), d, 0)], K, [top_camera(1.0)]).grid()
    np.testing.assert_array_equal(grid_a, grid_b)


def test_bad_depth_shapes():
    vol = TSDFVolume()
    with pytest.raises(ValueError, match="2-D"):
        vol.integrate(np.zeros((2, 3, 4)), K, top_camera(1.0))
    with pytest.raises(ValueError, match="does not match the camera"):
        vol.integrate(np.ones((10, 10), np.float32), K, top_camera(1.0))
    with pytest.raises(ValueError, match="extrinsics"):
        fuse([plane_depth(1.0, 0.1)], K, [])


def test_open3d_is_real():
    assert o3d.__version__.startswith("0.20")
