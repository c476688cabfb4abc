"""What a grid network says about one scan (:class:`NetworkVolumes`: quality, orientation and
width at every voxel of a grid) and running it (:func:`predict`, with test-time augmentation).
Below both the planners that give volumes (:mod:`vgn.planners`) and the shared
post-processing that turns them into grasps (:mod:`vgn.detection`)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from vgn.errors import ConfigError

__all__ = ["NetworkVolumes", "predict", "TTA_CHOICES"]

#: test-time augmentations: the grid turned about z by these quarter turns, mirrored (in x)
#: or not, for ``tta`` = 1, 2, 4, 8
_AUGMENTATIONS = {
    1: [(0, False)],
    2: [(0, False), (2, False)],
    4: [(0, False), (1, False), (2, False), (3, False)],
    8: [(k, m) for m in (False, True) for k in range(4)],
}
TTA_CHOICES = tuple(_AUGMENTATIONS)


@dataclass
class NetworkVolumes:
    """What a network said about one scan, on the grid of its predictions: quality (M, M, M),
    rotation (4, M, M, M) quaternions xyzw, width (M, M, M) in that grid's voxels, plus the
    scan's input grid (1, N, N, N), the predictions' voxel size (m), the network's time (ms),
    the test-time augmentation it was run with and its arithmetic (``fp32`` or ``bf16``,
    :mod:`vgn.precision`). M = N for VGN; a planner querying a finer grid (GIGA's 60³) has
    M > N, and ``mask_grid`` is then the scan fused at M³ for the surface mask (None: the
    input grid, resampled). ``extra`` holds other volumes on the M³ grid (GIGA's occupancy)."""

    grid: np.ndarray
    quality: np.ndarray
    rotation: np.ndarray
    width: np.ndarray
    voxel_size: float
    network_ms: float = 0.0
    tta: int = 1
    precision: str = "fp32"
    mask_grid: np.ndarray | None = None
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def scan_voxel_size(self) -> float:
        """The input grid's voxel size (m): the unit of the voxel-valued settings."""
        return self.voxel_size * self.quality.shape[0] / self.grid.shape[-1]

    @property
    def scale(self) -> float:
        """Prediction voxels per scan voxel (1 for VGN, 1.5 for GIGA's 60³)."""
        return self.quality.shape[0] / self.grid.shape[-1]

    def scan_index(self, voxel: tuple[int, int, int]) -> tuple[int, int, int]:
        """The scan grid's voxel nearest to prediction voxel ``voxel``."""
        n = self.grid.shape[-1] - 1
        return tuple(int(min(max(round(v / self.scale), 0), n)) for v in voxel)  # type: ignore[return-value]


def predict(
    net, grid: np.ndarray, voxel_size: float, *, fast: bool | None = None, tta: int = 1
) -> NetworkVolumes:
    """Run a grid network on ``grid`` (1, N, N, N) with voxel size ``voxel_size`` (m). ``net``
    has ``predict(grid, fast=) -> (quality, rotation, width)`` on an M³ grid (widths in its
    voxels) and ``precision_for(fast)``, as :class:`vgn.network.ConvNet` does. With ``tta`` > 1
    (test-time augmentation) it also runs on the grid turned by quarter turns about z (and
    mirrored in x, for 8), turns each output back, and averages the quality and width volumes;
    the orientations are the unturned pass's (an average of orientations is not one of them)."""
    if tta not in _AUGMENTATIONS:
        raise ConfigError(f"tta must be one of {TTA_CHOICES}, got {tta}")
    t = time.perf_counter()
    g = np.asarray(grid, dtype=np.float32)
    q, r, w = net.predict(g, fast=fast)
    if tta > 1:
        q, w = q.astype(np.float32, copy=True), w.astype(np.float32, copy=True)
        for k, mirror in _AUGMENTATIONS[tta][1:]:
            a = g[0, ::-1] if mirror else g[0]
            qa, _, wa = net.predict(np.ascontiguousarray(np.rot90(a, k, axes=(0, 1)))[None], fast=fast)
            qa, wa = np.rot90(qa, -k, axes=(0, 1)), np.rot90(wa, -k, axes=(0, 1))
            if mirror:
                qa, wa = qa[::-1], wa[::-1]
            q += qa
            w += wa
        q /= tta
        w /= tta
    ms = (time.perf_counter() - t) * 1000
    query_vs = voxel_size * g.shape[-1] / q.shape[0]
    return NetworkVolumes(g.reshape((1,) + g.shape[-3:]), q, r, w, query_vs, ms, tta, net.precision_for(fast))
