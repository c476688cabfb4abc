"""Grasp detection: predict -> process -> select.

- :func:`predict` runs the network once on a TSDF grid and keeps its volumes
  (:class:`NetworkVolumes`);
- :func:`process` smooths the quality volume (Gaussian, sigma in voxels, mode "nearest"),
  keeps only voxels near the observed surface and drops widths outside the limits;
- :func:`select` thresholds at epsilon, applies non-maximum suppression (maximum filter)
  and orders the grasps by a strategy.

Changing epsilon or sigma re-runs only :func:`process` and :func:`select` on the kept
volumes (see :meth:`Detector.redetect`): the app's sliders rely on that.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Literal, get_args

import numpy as np
from scipy import ndimage

from vgn.errors import ConfigError
from vgn.geometry import Rotation, Transform
from vgn.grasp import Detections, Grasp

if TYPE_CHECKING:
    from vgn.tsdf import FusedGrid

__all__ = [
    "DetectionParams",
    "NetworkVolumes",
    "Detector",
    "predict",
    "process",
    "select",
    "surface_mask",
    "STRATEGIES",
    "Strategy",
]

#: the order of the grasps: at random (the paper's benchmark), by quality, or by height
Strategy = Literal["random", "quality", "highest"]
STRATEGIES: tuple[str, ...] = get_args(Strategy)


@dataclass(frozen=True)
class DetectionParams:
    """Post-processing and selection settings (the original's defaults).

    Attributes:
        threshold: quality threshold epsilon in [0, 1].
        sigma: Gaussian smoothing of the quality volume, in voxels (0 = none).
        min_width, max_width: allowed predicted widths, in voxels.
        nms_size: size of the maximum filter of non-maximum suppression, in voxels.
        strategy: order of the grasps: ``random`` (the paper's benchmark), ``quality``
            (descending), ``highest`` (by height, descending, as in its robot experiments).
        top_k: keep at most this many grasps (None = all).
    """

    threshold: float = 0.9
    sigma: float = 1.0
    min_width: float = 1.33
    max_width: float = 9.33
    nms_size: int = 4
    strategy: Strategy = "random"
    top_k: int | None = None

    def __post_init__(self) -> None:
        if not 0.0 <= self.threshold <= 1.0:
            raise ConfigError(f"threshold must be in [0, 1], got {self.threshold}")
        if self.sigma < 0:
            raise ConfigError(f"sigma must be >= 0, got {self.sigma}")
        if self.min_width > self.max_width:
            raise ConfigError(f"min_width {self.min_width} > max_width {self.max_width}")
        if self.nms_size < 1:
            raise ConfigError(f"nms_size must be >= 1, got {self.nms_size}")
        if self.strategy not in STRATEGIES:
            raise ConfigError(f"unknown strategy {self.strategy!r}: expected one of {STRATEGIES}")
        if self.top_k is not None and self.top_k < 1:
            raise ConfigError(f"top_k must be >= 1 or None, got {self.top_k}")

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass
class NetworkVolumes:
    """What the network said about one grid: quality (N, N, N), rotation (4, N, N, N)
    quaternions xyzw, width (N, N, N) in voxels, plus the input grid (1, N, N, N)."""

    grid: np.ndarray
    quality: np.ndarray
    rotation: np.ndarray
    width: np.ndarray
    voxel_size: float
    network_ms: float = 0.0


def surface_mask(grid: np.ndarray) -> np.ndarray:
    """Voxels where grasps may be: "outside" voxels (grid > 0.5) dilated twice through
    voxels that are not "inside" (1e-3 < grid < 0.5)."""
    g = np.asarray(grid).reshape(np.asarray(grid).shape[-3:])
    outside = g > 0.5
    inside = (g > 1e-3) & (g < 0.5)
    return ndimage.binary_dilation(outside, iterations=2, mask=~inside)


def predict(net, grid: np.ndarray, voxel_size: float, *, fast: bool = True) -> NetworkVolumes:
    t = time.perf_counter()
    q, r, w = net.predict(grid, fast=fast)
    ms = (time.perf_counter() - t) * 1000
    return NetworkVolumes(np.asarray(grid, dtype=np.float32).reshape((1,) + q.shape), q, r, w, voxel_size, ms)


def process(vol: NetworkVolumes, params: DetectionParams, *, mask: np.ndarray | None = None) -> np.ndarray:
    """The post-processed quality volume (a new array; ``vol`` is not changed)."""
    q = vol.quality.astype(np.float32, copy=True)
    if params.sigma > 0:
        q = ndimage.gaussian_filter(q, params.sigma, mode="nearest")
    if mask is None:
        mask = surface_mask(vol.grid)
    q[~mask] = 0.0
    q[(vol.width < params.min_width) | (vol.width > params.max_width)] = 0.0
    return q


def select(
    vol: NetworkVolumes,
    quality: np.ndarray,
    params: DetectionParams,
    rng: np.random.Generator | None = None,
) -> list[Grasp]:
    """Threshold, non-maximum suppression and ordering. ``rng`` drives the ``random``
    strategy (a fresh default generator if None)."""
    q = np.where(quality < params.threshold, 0.0, quality)
    q = np.where(q == ndimage.maximum_filter(q, size=params.nms_size), q, 0.0)
    idx = np.argwhere(q > 0)
    grasps = []
    if len(idx):
        quats = vol.rotation[:, idx[:, 0], idx[:, 1], idx[:, 2]].T
        rots = Rotation.from_quat(quats)
        for n, (i, j, k) in enumerate(idx):
            pose = Transform(rots[n], np.array([i, j, k], dtype=np.float64) * vol.voxel_size)
            grasps.append(
                Grasp(
                    pose,
                    float(vol.width[i, j, k]) * vol.voxel_size,
                    float(q[i, j, k]),
                    (int(i), int(j), int(k)),
                )
            )
    if params.strategy == "random":
        rng = rng if rng is not None else np.random.default_rng()
        order = rng.permutation(len(grasps))
    elif params.strategy == "quality":
        order = np.argsort([-g.quality for g in grasps], kind="stable")
    else:
        order = np.argsort([-g.pose.translation[2] for g in grasps], kind="stable")
    grasps = [grasps[i] for i in order]
    if params.top_k is not None:
        grasps = grasps[: params.top_k]
    return grasps


class Detector:
    """Runs detection and keeps the last network volumes so that parameter changes only
    redo the post-processing.

    Args:
        net: a :class:`vgn.network.ConvNet` (``load_network``).
        params: initial parameters.
        fast: bf16 + channels_last_3d inference on CPU.
    """

    def __init__(self, net, params: DetectionParams | None = None, *, fast: bool = True) -> None:
        self.net = net
        self.params = params or DetectionParams()
        self.fast = fast
        self.volumes: NetworkVolumes | None = None
        self._mask: np.ndarray | None = None
        self._processed: tuple | None = None  # (volumes, (sigma, widths), processed quality)
        self.integration_ms = 0.0

    @property
    def processed_quality(self) -> np.ndarray | None:
        """The post-processed quality volume of the last :meth:`redetect` (the same array
        while sigma and the width limits stay), or None before any detection."""
        return None if self._processed is None else self._processed[2]

    def detect(
        self,
        grid: np.ndarray,
        voxel_size: float,
        *,
        rng: np.random.Generator | None = None,
        integration_ms: float = 0.0,
        params: DetectionParams | None = None,
    ) -> Detections:
        grid = np.asarray(grid, dtype=np.float32)
        if grid.ndim != 4 or grid.shape[0] != 1 or len(set(grid.shape[1:])) != 1:
            raise ValueError(f"expected a grid of shape (1, N, N, N), got {grid.shape}")
        self.volumes = predict(self.net, grid, voxel_size, fast=self.fast)
        self._mask = surface_mask(grid)
        self.integration_ms = integration_ms
        return self.redetect(params, rng=rng)

    def detect_fused(
        self,
        fused: FusedGrid,
        *,
        rng: np.random.Generator | None = None,
        params: DetectionParams | None = None,
    ) -> Detections:
        """:meth:`detect` on a scan fused by :func:`vgn.tsdf.fuse_grid` (its voxel size and
        integration time go with it)."""
        return self.detect(
            fused.grid, fused.voxel_size, rng=rng, integration_ms=fused.integration_ms, params=params
        )

    def redetect(
        self, params: DetectionParams | None = None, *, rng: np.random.Generator | None = None
    ) -> Detections:
        """Post-process the kept volumes again (no network)."""
        if self.volumes is None:
            raise RuntimeError("redetect() needs a detect() first")
        if params is not None:
            self.params = params
        t = time.perf_counter()
        # the processed volume depends on sigma and the width limits only: an epsilon (or NMS,
        # strategy, top-k) change keeps it, the same array (the app then does not redraw it)
        key = (self.params.sigma, self.params.min_width, self.params.max_width)
        if self._processed is None or self._processed[0] is not self.volumes or self._processed[1] != key:
            self._processed = (self.volumes, key, process(self.volumes, self.params, mask=self._mask))
        q = self._processed[2]
        grasps = select(self.volumes, q, self.params, rng)
        post_ms = (time.perf_counter() - t) * 1000
        return Detections(
            grasps,
            {"integration": self.integration_ms, "network": self.volumes.network_ms, "postprocess": post_ms},
            self.params.to_dict(),
        )
