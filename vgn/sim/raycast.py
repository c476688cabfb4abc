"""Depth images by ray casting the bodies' visual meshes (Open3D / Embree).

The same pinhole model and depth as PyBullet's renderers (depth along the optical axis,
pixels that see nothing hold the far plane), computed on the CPU without OpenGL: no
plugin, any number of worlds per process, and the same image in every process.

All views of one scan are cast in one call. :meth:`RaycastCamera.grid_pixels` lists the
pixels that a TSDF of the workspace at a given resolution reads (Open3D projects each voxel
centre to one pixel), and ``render_many(..., pixels=...)`` casts only those: the fused grid
is the same as from whole images (tests/test_sim.py checks it), from a fraction of the rays.
"""

from __future__ import annotations

import numpy as np
import open3d as o3d

from vgn.camera import FAR, CameraIntrinsic
from vgn.geometry import Transform
from vgn.sim.visual import body_meshes

__all__ = ["RaycastCamera"]


class RaycastCamera:
    """Renders depth from a :class:`~vgn.sim.world.World` by casting one ray per pixel
    centre against the visual meshes of the given bodies at their current poses."""

    def __init__(self, world, intrinsic: CameraIntrinsic, far: float = FAR) -> None:
        self.world = world
        self.intrinsic = intrinsic
        self.far = far
        k = intrinsic
        # ray directions with unit z in the camera frame: the hit distance is the depth
        self._xs = ((np.arange(k.width) + 0.5 - k.cx) / k.fx).astype(np.float32)
        self._ys = ((np.arange(k.height) + 0.5 - k.cy) / k.fy).astype(np.float32)
        self._geometry: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        self._pixels: dict[tuple, np.ndarray] = {}

    def grid_pixels(
        self, extrinsic: Transform, size: float, resolution: int, eps: float = 0.01
    ) -> np.ndarray:
        """Flat indices (v * W + u) of the pixels that integrating one view into a TSDF of
        the cube [0, size]^3 at ``resolution`` reads. Open3D takes voxel centre ``c`` to
        pixel ``int(f * x / z + c + 0.5)`` in float32; where that lies within ``eps`` of a
        pixel border both neighbours are kept, so rounding differences cannot miss one."""
        key = (extrinsic.as_matrix().tobytes(), float(size), int(resolution))
        hit = self._pixels.get(key)
        if hit is not None:
            return hit
        k = self.intrinsic
        c = (np.arange(resolution) + 0.5) * (size / resolution)
        pts = np.stack(np.meshgrid(c, c, c, indexing="ij"), -1).reshape(-1, 3)
        pc = extrinsic.apply(pts)
        pc = pc[pc[:, 2] > 0]
        uf = pc[:, 0] * k.fx / pc[:, 2] + k.cx + 0.5
        vf = pc[:, 1] * k.fy / pc[:, 2] + k.cy + 0.5
        u0, v0 = np.floor(uf).astype(np.int64), np.floor(vf).astype(np.int64)
        fu, fv = uf - u0, vf - v0
        near = {-1: (fu < eps, fv < eps), 0: (True, True), 1: (fu > 1 - eps, fv > 1 - eps)}
        idx = []
        for du in (-1, 0, 1):
            for dv in (-1, 0, 1):
                m = near[du][0] & near[dv][1]
                m = np.broadcast_to(m, uf.shape)
                u, v = u0[m] + du, v0[m] + dv
                ok = (u >= 0) & (u < k.width) & (v >= 0) & (v < k.height)
                idx.append(v[ok] * k.width + u[ok])
        out = np.unique(np.concatenate(idx))
        if len(self._pixels) > 256:
            self._pixels.clear()
        self._pixels[key] = out
        return out

    # geometry ---------------------------------------------------------------------------------
    def _body_geometry(self, uid: int) -> tuple[np.ndarray, np.ndarray]:
        """(vertices in the body frame, faces) of a body's visual shapes, cached by what
        PyBullet reports of them (file, scale, local frame)."""
        data = self.world.p.getVisualShapeData(uid)
        key = tuple((v[1], v[2], tuple(v[3]), v[4], tuple(v[5]), tuple(v[6])) for v in data)
        hit = self._geometry.get(key)
        if hit is not None:
            return hit
        verts, faces, n = [], [], 0
        for part in body_meshes(self.world, uid):
            V = part.T_body_part.apply(np.asarray(part.mesh.vertices, dtype=np.float64))
            verts.append(V)
            faces.append(np.asarray(part.mesh.faces, dtype=np.int64) + n)
            n += len(V)
        if verts:
            geom = (np.concatenate(verts), np.concatenate(faces))
        else:
            geom = (np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64))
        if len(self._geometry) > 4096:
            self._geometry.clear()
        self._geometry[key] = geom
        return geom

    def _scene(self, uids) -> o3d.t.geometry.RaycastingScene:
        verts, faces, n = [], [], 0
        for uid in uids:
            V, F = self._body_geometry(uid)
            if len(F) == 0:
                continue
            verts.append(self.world.get_pose(uid).apply(V))
            faces.append(F + n)
            n += len(V)
        scene = o3d.t.geometry.RaycastingScene()
        if verts:
            scene.add_triangles(
                # (copies; the stubs omit the numpy overload)
                o3d.core.Tensor(np.ascontiguousarray(np.concatenate(verts), dtype=np.float32)),  # type: ignore[call-overload]
                o3d.core.Tensor(np.ascontiguousarray(np.concatenate(faces), dtype=np.uint32)),  # type: ignore[call-overload]
            )
        return scene

    # rendering --------------------------------------------------------------------------------
    def render_many(self, extrinsics: list[Transform], uids, *, pixels=None) -> np.ndarray:
        """Depth images (n, H, W) float32 of the bodies ``uids`` for extrinsics T_cam_world.

        ``pixels``: None for whole images, or per view the flat pixel indices to cast (for
        example :meth:`grid_pixels`); the other pixels then hold the far plane."""
        k = self.intrinsic
        n_px = k.width * k.height
        out = np.full((len(extrinsics), n_px), self.far, dtype=np.float32)
        if not extrinsics:
            return out.reshape(-1, k.height, k.width)
        if pixels is None:
            pixels = [None] * len(extrinsics)
        if len(pixels) != len(extrinsics):
            raise ValueError(f"{len(pixels)} pixel lists for {len(extrinsics)} views")
        counts = [n_px if p is None else len(p) for p in pixels]
        rays = np.empty((sum(counts), 6), dtype=np.float32)
        i = 0
        for e, px, n in zip(extrinsics, pixels, counts):
            T_world_cam = e.inverse().as_matrix()
            R, c = T_world_cam[:3, :3].astype(np.float32), T_world_cam[:3, 3].astype(np.float32)
            if px is None:
                x = np.broadcast_to(self._xs[None, :], (k.height, k.width)).reshape(-1)
                y = np.broadcast_to(self._ys[:, None], (k.height, k.width)).reshape(-1)
            else:
                x, y = self._xs[px % k.width], self._ys[px // k.width]
            block = rays[i : i + n]
            block[:, :3] = c
            block[:, 3:] = np.outer(x, R[:, 0]) + np.outer(y, R[:, 1]) + R[:, 2]
            i += n
        scene = self._scene(uids)
        t = scene.cast_rays(o3d.core.Tensor.from_numpy(rays))["t_hit"].numpy()
        t = np.minimum(t, self.far)  # no hit (inf) and beyond the far plane: far
        i = 0
        for img, px, n in zip(out, pixels, counts):
            if px is None:
                img[:] = t[i : i + n]
            else:
                img[px] = t[i : i + n]
            i += n
        return out.reshape(-1, k.height, k.width)
