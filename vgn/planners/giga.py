"""GIGA behind the planner interface: its network (:mod:`vgn.planners.giga_net`) queried at
the voxels of a grid over the workspace (the scan's 40³, or the finer 60³ its paper reports
as best), post-processed by the shared :class:`vgn.detection.Detector`, and its occupancy (the
scene as the network believes it is, which VGN cannot say) as an extra volume.

The input is the same 40³ TSDF grid as VGN's. A query point ``i`` of an R³ grid lies at
``i / R - 1/2`` in GIGA's normalised cube, ``i * size / R`` metres in the workspace, as VGN's
voxels do; widths come out in units of the cube's side and are turned into the query grid's
voxels. On the finer grid the surface mask is taken from the scan fused again at R³ when the
depth images are there (as GIGA's release does), else from the 40³ grid resampled.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from vgn.errors import ConfigError
from vgn.network import file_sha256
from vgn.planners.base import Prediction, Scan
from vgn.planners.giga_net import GIGANet, load_giga
from vgn.tsdf import fuse
from vgn.volumes import predict

__all__ = ["GIGAPlanner", "load_giga_planner", "RESOLUTIONS"]

#: the query grids offered: the scan's voxels, and the finer one of GIGA's paper
RESOLUTIONS = (40, 60)


class _GridQuery:
    """GIGA as a grid network for :func:`vgn.volumes.predict`: quality, orientation and width
    (in the R³ grid's voxels) at every point of the R³ grid (:meth:`GIGANet.decode_grid`)."""

    def __init__(self, net: GIGANet, resolution: int) -> None:
        self.net = net
        self.resolution = resolution

    def precision_for(self, fast: bool | None) -> str:
        return "fp32"

    @torch.no_grad()
    def predict(
        self, grid: np.ndarray, *, fast: bool | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        g = np.asarray(grid, dtype=np.float32).reshape((1,) + np.shape(grid)[-3:])
        if not np.all(np.isfinite(g)):
            raise ValueError("the grid contains NaN or inf values")
        r = self.resolution
        planes = self.net.encode(torch.from_numpy(np.ascontiguousarray(g)))
        q, rot, w = self.net.decode_grid(r, planes)
        quality = q.reshape(r, r, r).numpy()
        rotation = rot.reshape(r, r, r, 4).permute(3, 0, 1, 2).contiguous().numpy()
        width = (w.reshape(r, r, r) * r).numpy()  # cube sides -> the query grid's voxels
        return quality, rotation, width

    @torch.no_grad()
    def occupancy(self, grid: np.ndarray) -> np.ndarray:
        """The occupancy probability at every point of the R³ grid."""
        g = np.asarray(grid, dtype=np.float32).reshape((1,) + np.shape(grid)[-3:])
        planes = self.net.encode(torch.from_numpy(np.ascontiguousarray(g)))
        r = self.resolution
        return torch.sigmoid(self.net.occupancy_logits_grid(r, planes)).reshape(r, r, r).numpy()


class GIGAPlanner:
    """GIGA on a loaded network. ``resolution``: the query grid (40 or 60); ``occupancy``:
    also predict the occupancy on it (the app draws it; the benchmark does not need it)."""

    name = "giga"

    def __init__(
        self, net: GIGANet, *, checkpoint: Path, sha256: str, resolution: int = 40, occupancy: bool = False
    ) -> None:
        if isinstance(resolution, bool) or not isinstance(resolution, int) or resolution not in RESOLUTIONS:
            raise ConfigError(
                f"GIGA's query grid (resolution) must be one of {RESOLUTIONS}, got {resolution!r}"
            )
        if not isinstance(occupancy, bool):
            raise ConfigError(f"GIGA's occupancy option must be true or false, got {occupancy!r}")
        self.net = net
        self.checkpoint = Path(checkpoint)
        self.sha256 = sha256
        self.resolution = resolution
        self.occupancy = occupancy
        self._query = _GridQuery(net, resolution)

    def identity(self) -> dict[str, Any]:
        return {
            "planner": self.name,
            "checkpoint": self.checkpoint.name,
            "sha256": self.sha256,
            "resolution": self.resolution,
        }

    def predict(self, scan: Scan, *, rng: np.random.Generator, tta: int = 1) -> Prediction:
        fused = scan.fused
        if tta > 1 and self.resolution != fused.grid.shape[-1]:
            # the grid and the queries turn about centres 1.25 mm apart: the passes would not align
            raise ConfigError(
                f"test-time augmentation needs GIGA's {fused.grid.shape[-1]}³ query grid, not {self.resolution}³"
            )
        vol = predict(self._query, fused.grid, fused.voxel_size, tta=tta)
        timings = {"network": vol.network_ms}
        if self.resolution != fused.grid.shape[-1] and scan.depth is not None:
            assert scan.intrinsic is not None
            t = time.perf_counter()
            vol.mask_grid = fuse(
                scan.depth, scan.intrinsic, scan.extrinsics, size=fused.size, resolution=self.resolution
            ).grid()
            timings["integration_fine"] = (time.perf_counter() - t) * 1000
        if self.occupancy:
            t = time.perf_counter()
            vol.extra["occupancy"] = self._query.occupancy(fused.grid)
            timings["occupancy"] = (time.perf_counter() - t) * 1000
        return Prediction(volumes=vol, timings_ms=timings, extra=vol.extra, precision=vol.precision)


def load_giga_planner(checkpoint: Path, *, resolution: int = 40, occupancy: bool = False) -> GIGAPlanner:
    """GIGA on a released checkpoint (``giga_pile.pt``, ``giga_packed.pt``; a bad file gets an
    error naming it)."""
    net = load_giga(checkpoint)
    return GIGAPlanner(
        net, checkpoint=checkpoint, sha256=file_sha256(checkpoint), resolution=resolution, occupancy=occupancy
    )
