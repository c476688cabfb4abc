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
from dataclasses import dataclass, field, fields, replace
from typing import TYPE_CHECKING, Any, Literal, get_args

import numpy as np
from scipy import ndimage

from vgn.collision import check_grasps, held_depths, occupied_points, unseen_points
from vgn.errors import ConfigError
from vgn.geometry import Rotation, Transform
from vgn.grasp import Detections, Grasp, point3
from vgn.planners.base import GraspPlanner, Prediction, Scan, identity_of

if TYPE_CHECKING:
    from vgn.tsdf import FusedGrid

__all__ = [
    "DetectionParams",
    "ORIGINAL",
    "NetworkVolumes",
    "Detector",
    "predict",
    "process",
    "select",
    "surface_mask",
    "STRATEGIES",
    "Strategy",
    "CollisionMode",
    "COLLISION_MODES",
    "UnseenMode",
    "UNSEEN_MODES",
    "DEFAULT_BORDER",
    "TTA_CHOICES",
    "order_grasps",
]

#: the order of the grasps: at random (the paper's benchmark), by quality, or by height
Strategy = Literal["random", "quality", "highest"]
STRATEGIES: tuple[str, ...] = get_args(Strategy)
#: what the collision check (:mod:`vgn.collision`) does with a grasp whose hand would hit the
#: observed surface: nothing (``off``, the original), order it after every clear grasp
#: (``rank``), or leave it out (``reject``)
CollisionMode = Literal["off", "rank", "reject"]
COLLISION_MODES: tuple[str, ...] = get_args(CollisionMode)
#: what the collision check counts the space no camera saw as (:func:`vgn.collision.unseen_points`):
#: free (the default), occupied, or occupied within ``unseen_near`` voxels of the observed surface
UnseenMode = Literal["free", "occupied", "near"]
UNSEEN_MODES: tuple[str, ...] = get_args(UnseenMode)


#: test-time augmentations: the grid turned about z by these quarter turns, mirrored (in x)
#: or not, for ``tta`` = 1, 2, 4, 8
_AUGMENTATIONS = {
    1: [(0, False)],
    2: [(0, False), (2, False)],
    4: [(0, False), (1, False), (2, False), (3, False)],
    8: [(k, m) for m in (False, True) for k in range(4)],
}
TTA_CHOICES = tuple(_AUGMENTATIONS)
#: the side border this project's planner drops (voxels; README "Planner")
DEFAULT_BORDER = 3


@dataclass(frozen=True)
class DetectionParams:
    """Post-processing and selection settings. The defaults are the original's for epsilon,
    sigma, the widths and NMS, and this project's planner for the rest (the collision check
    rejecting, the side border, the adaptive floor at 0.5: chosen on the benchmark's held-out
    rows, README "Planner"); :data:`ORIGINAL` is the original's post-processing.

    Voxel-valued settings (sigma, the widths, NMS, the border) are in the scan grid's voxels
    (7.5 mm for 40³ over 0.3 m), also where a planner predicts on a finer grid: they mean the
    same metres at every resolution.

    Attributes:
        threshold: quality threshold epsilon in [0, 1].
        sigma: Gaussian smoothing of the quality volume, in voxels (0 = none).
        min_width, max_width: allowed predicted widths, in voxels.
        nms_size: size of the maximum filter of non-maximum suppression, in voxels.
        strategy: order of the grasps: ``random`` (the paper's benchmark), ``quality``
            (descending), ``highest`` (by height, descending, as in its robot experiments).
        top_k: keep at most this many grasps (None = all).
        collision: the collision check's use (:data:`CollisionMode`); ``off`` is the
            original's.
        collision_margin: how much the hand's boxes grow for the check, in metres.
        border: grasps in the outermost ``border`` voxels of the grid's sides are dropped
            (0 = none, the original). The network sees zero padding beyond the grid, and
            there it scores the bare table (README, "Planner").
        floor: the adaptive threshold: when no grasp reaches ``threshold`` (after the
            collision check's rejections), the grasps at or above ``floor`` are returned,
            best first, and with the collision check on only those it finds clear (None =
            off, the original's protocol: nothing above epsilon, no grasp; a floor at or
            above epsilon changes nothing).
        tta: test-time augmentation (:func:`predict`): 1 (off), 2, 4 or 8 network passes.
            Used when the network runs: :meth:`Detector.redetect` with another ``tta``
            runs it again.
        finger_clearance: the collision check's open fingers moved this much (m) inward: an
            observed surface closer than this inside a finger's inner face counts as hit (the
            finger would land on the object it should close around; 0 = the fingers as they are).
        min_depth: the depth check, with the collision check on: a grasp whose fingers would
            hold less than this depth (m) of the observed surface between them
            (:func:`vgn.collision.held_depths`: finger tips on an edge, or nothing seen between
            the fingers) is treated as one that would collide (None = off).
        surface_threshold: the surface mask's level (:func:`surface_mask`): grasps lie in
            voxels whose TSDF is above it, and within two voxels of them (0.5 in VGN's
            release, 0.1 in GIGA's).
        min_height: grasps in the voxels below ``int(min_height / voxel)`` are dropped, as
            GIGA's release counts them (0 = none; GIGA's 0.055 m drops z < 0.0525 m on the 40³
            grid, the table top being at 0.05).
        unseen: what the collision check counts the space no camera saw (TSDF weight 0) as
            (:data:`UnseenMode`): ``free``, ``occupied``, or ``near``: occupied within
            ``unseen_near`` voxels of the observed surface. Needs a scan that knows what was
            seen (a fusion; a bare grid does not, and then it counts as free).
        unseen_near: the reach of ``near``, in voxels.
    """

    threshold: float = 0.9
    sigma: float = 1.0
    min_width: float = 1.33
    max_width: float = 9.33
    nms_size: int = 4
    strategy: Strategy = "random"
    top_k: int | None = None
    collision: CollisionMode = "reject"
    collision_margin: float = 0.0
    border: int = DEFAULT_BORDER
    floor: float | None = 0.5
    tta: int = 1
    min_depth: float | None = None
    finger_clearance: float = 0.0
    surface_threshold: float = 0.5
    min_height: float = 0.0
    unseen: UnseenMode = "free"
    unseen_near: int = 2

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
        if self.collision not in COLLISION_MODES:
            raise ConfigError(f"unknown collision mode {self.collision!r}: expected one of {COLLISION_MODES}")
        if self.tta not in TTA_CHOICES:
            raise ConfigError(f"tta must be one of {TTA_CHOICES}, got {self.tta}")
        if not 0 <= self.border <= 8:
            raise ConfigError(f"border must be in [0, 8] voxels, got {self.border}")
        if self.floor is not None and not 0.0 <= self.floor <= 1.0:
            raise ConfigError(f"floor must be in [0, 1] or unset, got {self.floor}")
        if not 0.0 <= self.finger_clearance <= 0.02:
            raise ConfigError(f"finger_clearance must be in [0, 0.02] m, got {self.finger_clearance}")
        if self.min_depth is not None and not 0.0 <= self.min_depth <= 0.05:
            raise ConfigError(f"min_depth must be in [0, 0.05] m or unset, got {self.min_depth}")
        if not 0.0 < self.surface_threshold < 1.0:
            raise ConfigError(f"surface_threshold must be in (0, 1), got {self.surface_threshold}")
        if not 0.0 <= self.min_height <= 0.3:
            raise ConfigError(f"min_height must be in [0, 0.3] m, got {self.min_height}")
        if not -0.01 <= self.collision_margin <= 0.02:
            raise ConfigError(f"collision_margin must be in [-0.01, 0.02] m, got {self.collision_margin}")
        if self.unseen not in UNSEEN_MODES:
            raise ConfigError(f"unknown unseen mode {self.unseen!r}: expected one of {UNSEEN_MODES}")
        if not 1 <= self.unseen_near <= 8:
            raise ConfigError(f"unseen_near must be in [1, 8] voxels, got {self.unseen_near}")

    def to_dict(self) -> dict[str, Any]:
        """The settings by field name (what a grasp file's ``params`` holds)."""
        return {f.name: getattr(self, f.name) for f in fields(DetectionParams)}

    def detection_params(self) -> DetectionParams:
        """These settings alone: a command's configuration (a subclass, such as
        :class:`vgn.benchmark.BenchmarkConfig`) without its other fields."""
        return DetectionParams(**self.to_dict())


#: the original release's post-processing and protocol: no collision check, grasps at the
#: grid's sides kept, no adaptive threshold, one network pass (the baseline of bench/gate.py)
ORIGINAL = DetectionParams(collision="off", border=0, floor=None, tta=1)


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


def surface_mask(
    grid: np.ndarray, threshold: float = 0.5, *, shape: tuple[int, ...] | None = None
) -> np.ndarray:
    """Voxels where grasps may be: "outside" voxels (grid > ``threshold``) dilated twice
    through voxels that are not "inside" (1e-3 < grid < ``threshold``). With ``shape`` (a finer
    grid's), the mask is resampled to it (nearest voxel)."""
    g = np.asarray(grid).reshape(np.asarray(grid).shape[-3:])
    outside = g > threshold
    inside = (g > 1e-3) & (g < threshold)
    mask = ndimage.binary_dilation(outside, iterations=2, mask=~inside)
    if shape is not None and tuple(shape) != mask.shape:
        idx = [np.minimum(np.rint(np.arange(m) * mask.shape[a] / m).astype(int), mask.shape[a] - 1)
               for a, m in enumerate(shape)]  # fmt: skip
        mask = mask[np.ix_(*idx)]
    return mask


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


def _in_voxels(vol: NetworkVolumes, n: float) -> int:
    """``n`` scan voxels in the prediction grid's voxels (at least 1 where ``n`` >= 1)."""
    return max(int(round(n * vol.scale)), 1 if n >= 1 else 0)


def process(vol: NetworkVolumes, params: DetectionParams, *, mask: np.ndarray | None = None) -> np.ndarray:
    """The post-processed quality volume (a new array; ``vol`` is not changed): smoothed,
    masked to the surface (``mask``, else :func:`surface_mask` of the scan), widths outside
    the limits dropped, the side border and what lies below ``min_height`` dropped."""
    q = vol.quality.astype(np.float32, copy=True)
    if params.sigma > 0:
        q = ndimage.gaussian_filter(q, params.sigma * vol.scale, mode="nearest")
    if mask is None:
        mask = surface_mask(
            vol.grid if vol.mask_grid is None else vol.mask_grid, params.surface_threshold, shape=q.shape
        )
    q[~mask] = 0.0
    width_m = vol.width * vol.voxel_size
    svs = vol.scan_voxel_size
    q[(width_m < params.min_width * svs) | (width_m > params.max_width * svs)] = 0.0
    if params.border > 0:
        b = _in_voxels(vol, params.border)
        q[:b], q[-b:], q[:, :b], q[:, -b:], q[:, :, :b], q[:, :, -b:] = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if params.min_height > 0:
        q[:, :, : int(params.min_height / vol.voxel_size)] = 0.0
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
    q = np.where(q == ndimage.maximum_filter(q, size=_in_voxels(vol, params.nms_size)), q, 0.0)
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
    return order_grasps(grasps, params, rng)


def order_grasps(
    grasps: list[Grasp], params: DetectionParams, rng: np.random.Generator | None
) -> list[Grasp]:
    """``grasps`` in the strategy's order, at most ``top_k``."""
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


def _check_candidates(grasps: list[Grasp], name: str) -> None:
    """A planner's candidate grasps as the records need them: finite poses, qualities in
    [0, 1], widths within the hand's opening; a :class:`ConfigError` names the planner."""
    from vgn.hands import MAX_OPENING_WIDTH

    for i, g in enumerate(grasps):
        ok = np.all(np.isfinite(g.pose.translation)) and np.all(np.isfinite(g.pose.rotation.as_quat()))
        if not ok or not 0.0 <= g.quality <= 1.0 or not 0.0 < g.width <= MAX_OPENING_WIDTH + 1e-9:
            raise ConfigError(
                f"planner {name!r} gave candidate {i} with a pose that is not finite, a quality outside "
                f"[0, 1] or a width outside (0, {MAX_OPENING_WIDTH}] m (quality {g.quality}, width {g.width})"
            )


def _as_planner(planner: Any, fast: bool | None) -> GraspPlanner:
    """A :class:`GraspPlanner`; a bare :class:`vgn.network.ConvNet` is taken as VGN on it."""
    if isinstance(planner, GraspPlanner):
        return planner
    from vgn.planners.vgn import VGNPlanner

    return VGNPlanner(planner, fast=fast)


class Detector:
    """The shared post-processing of every planner (:mod:`vgn.planners.base`): runs a
    planner on a scan, keeps its prediction, and turns it into :class:`Detections`, so that
    parameter changes only redo the post-processing.

    Args:
        planner: a :class:`vgn.planners.GraspPlanner` (or a :class:`vgn.network.ConvNet`,
            taken as the VGN planner on it).
        params: initial parameters.
        fast: for a bare ConvNet: bf16 + channels_last_3d inference on CPU; None (default):
            where that is this CPU's faster path (:func:`vgn.precision.cpu_precision`).
    """

    def __init__(
        self, planner: Any, params: DetectionParams | None = None, *, fast: bool | None = None
    ) -> None:
        self.planner: GraspPlanner = _as_planner(planner, fast)
        self.params = params or DetectionParams()
        self.prediction: Prediction | None = None
        self._scan: Scan | None = None
        self._mask: tuple | None = None  # (volumes, surface threshold, mask)
        self._processed: tuple | None = None  # (volumes, (sigma, widths, ...), processed quality)
        self._surface: tuple | None = None  # (grid, unseen setting, observed points, all points)
        self.integration_ms = 0.0

    @property
    def net(self):
        """The network of a network planner (None for others)."""
        return getattr(self.planner, "net", None)

    @property
    def volumes(self) -> NetworkVolumes | None:
        """The last prediction's grasp volumes (None before a detection or for a planner of
        candidate grasps)."""
        return None if self.prediction is None else self.prediction.volumes

    @property
    def extra_volumes(self) -> dict[str, np.ndarray]:
        """The last prediction's other volumes (GIGA's ``occupancy``), by name."""
        return {} if self.prediction is None else self.prediction.extra

    @property
    def extra_voxel_size(self) -> float:
        """The voxel size (m) of :attr:`extra_volumes`."""
        if self.volumes is not None:
            return self.volumes.voxel_size
        return 0.0 if self._scan is None else self._scan.fused.voxel_size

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
        """:meth:`detect_scan` on a bare grid (1, N, N, N) of ``voxel_size`` m voxels."""
        from vgn.tsdf import FusedGrid

        grid = np.asarray(grid, dtype=np.float32)
        if grid.ndim != 4 or grid.shape[0] != 1 or len(set(grid.shape[1:])) != 1:
            raise ValueError(f"expected a grid of shape (1, N, N, N), got {grid.shape}")
        fused = FusedGrid(grid, voxel_size * grid.shape[-1], integration_ms)
        return self.detect_scan(Scan(fused), rng=rng, params=params)

    def detect_fused(
        self,
        fused: FusedGrid,
        *,
        rng: np.random.Generator | None = None,
        params: DetectionParams | None = None,
    ) -> Detections:
        """:meth:`detect_scan` on a scan fused by :func:`vgn.tsdf.fuse_grid` (its voxel size and
        integration time go with it), without its depth images."""
        return self.detect_scan(Scan(fused), rng=rng, params=params)

    def detect_scan(
        self, scan: Scan, *, rng: np.random.Generator | None = None, params: DetectionParams | None = None
    ) -> Detections:
        """Run the planner on ``scan`` and post-process; ``rng`` drives the planner's draws and
        the random strategy (a fresh generator if None)."""
        params = params or self.params
        rng = rng if rng is not None else np.random.default_rng()
        prediction = self.planner.predict(scan, rng=rng, tta=params.tta)  # (an error changes nothing)
        if prediction.candidates is not None:
            _check_candidates(prediction.candidates, self.planner.name)
        self.params, self._scan, self.prediction = params, scan, prediction
        self.integration_ms = float(scan.fused.integration_ms)
        return self.redetect(rng=rng)

    def redetect(
        self, params: DetectionParams | None = None, *, rng: np.random.Generator | None = None
    ) -> Detections:
        """Post-process the kept prediction again: no planner, unless ``params`` asks a
        network for another test-time augmentation (``tta``)."""
        if self.prediction is None or self._scan is None:
            raise RuntimeError("redetect() needs a detect() first")
        if params is not None:
            self.params = params
        vol = self.prediction.volumes
        if vol is not None and vol.tta != self.params.tta:  # another augmentation: the network again
            self.prediction = self.planner.predict(
                self._scan, rng=np.random.default_rng(0), tta=self.params.tta
            )
        if self.prediction.volumes is not None:
            return self._from_volumes(self.prediction.volumes, rng)
        return self._from_candidates(self.prediction, rng)

    def _from_candidates(self, pred: Prediction, rng: np.random.Generator | None) -> Detections:
        t = time.perf_counter()
        grasps = [replace(g) for g in pred.candidates or []]
        if self.params.strategy == "highest":  # random and quality keep the planner's order (best first)
            grasps = order_grasps(grasps, replace(self.params, top_k=None), rng)
        post_ms = (time.perf_counter() - t) * 1000
        t = time.perf_counter()
        rejected: list[Grasp] = []
        if not pred.checked:
            grasps, rejected = self._check_collisions(grasps, self._scan_grid(), self._scan_voxel())
        collision_ms = (time.perf_counter() - t) * 1000
        if self.params.top_k is not None:
            grasps = grasps[: self.params.top_k]
        timings = dict(pred.timings_ms)
        timings["postprocess"] = timings.get("postprocess", 0.0) + post_ms
        timings["collision"] = timings.get("collision", 0.0) + collision_ms
        applied = {
            k: self.params.to_dict()[k] for k in ("strategy", "top_k", "collision", "collision_margin")
        }
        return self._detections(grasps, timings, applied, rejected)

    def _from_volumes(self, vol: NetworkVolumes, rng: np.random.Generator | None) -> Detections:
        t = time.perf_counter()
        if self._mask is None or self._mask[0] is not vol or self._mask[1] != self.params.surface_threshold:
            src = vol.grid if vol.mask_grid is None else vol.mask_grid
            mask = surface_mask(src, self.params.surface_threshold, shape=vol.quality.shape)
            self._mask = (vol, self.params.surface_threshold, mask)
        # the processed volume depends on sigma, the width limits, the border, the height and
        # the mask only: an epsilon (or NMS, strategy, top-k, collision) change keeps it, the
        # same array (the app then does not redraw it)
        p = self.params
        key = (p.sigma, p.min_width, p.max_width, p.border, p.min_height, p.surface_threshold)
        if self._processed is None or self._processed[0] is not vol or self._processed[1] != key:
            self._processed = (vol, key, process(vol, p, mask=self._mask[2]))
        q = self._processed[2]
        grasps = select(vol, q, replace(p, top_k=None), rng)
        post_ms = (time.perf_counter() - t) * 1000
        t = time.perf_counter()
        grid, svs = vol.grid, vol.scan_voxel_size
        grasps, rejected = self._check_collisions(grasps, grid, svs)
        collision_ms = (time.perf_counter() - t) * 1000
        if not grasps and p.floor is not None:
            # the adaptive threshold: the grasps between the floor and epsilon, best first
            t = time.perf_counter()
            low = select(vol, q, replace(p, threshold=p.floor, strategy="quality", top_k=None))
            low = [g for g in low if g.quality < p.threshold]
            post_ms += (time.perf_counter() - t) * 1000
            t = time.perf_counter()
            # below epsilon only clear grasps are worth trying: with the check on, those the
            # check flags are left out whatever the mode (README, "Planner")
            grasps, low_rejected = self._check_collisions(low, grid, svs, reject=True)
            rejected += low_rejected
            collision_ms += (time.perf_counter() - t) * 1000
        if p.top_k is not None:
            grasps = grasps[: p.top_k]
        assert self.prediction is not None
        timings = {**self.prediction.timings_ms, "network": vol.network_ms}
        timings |= {"postprocess": post_ms, "collision": collision_ms}
        return self._detections(grasps, timings, p.to_dict() | self._units(vol), rejected)

    def _detections(
        self, grasps: list[Grasp], timings: dict[str, float], params: dict[str, Any], rejected: list[Grasp]
    ) -> Detections:
        assert self.prediction is not None
        timings = {"integration": self.integration_ms, "network": 0.0, **timings}
        params = params | {"precision": self.prediction.precision}
        return Detections(grasps, timings, params, rejected, planner=identity_of(self.planner))

    def _scan_grid(self) -> np.ndarray:
        assert self._scan is not None
        return self._scan.fused.grid

    def _scan_voxel(self) -> float:
        assert self._scan is not None
        return self._scan.fused.voxel_size

    def _units(self, vol: NetworkVolumes) -> dict[str, Any]:
        """Beside the settings: the scan's voxel size (m), the predictions' grid and the width
        limits (voxels, as the commands take them) in metres, as the grasps' widths are."""
        vs = float(vol.scan_voxel_size)
        return {
            "voxel_size": vs,
            "prediction_resolution": int(vol.quality.shape[0]),
            "min_width_m": self.params.min_width * vs,
            "max_width_m": self.params.max_width * vs,
        }

    def grasp_view(self, grasp: Grasp, detections: Detections | None = None) -> dict[str, Any] | None:
        """The network's view of one of the last detection's grasps: its voxel's quality as
        the network gave it and after the post-processing, the predicted width (m), and its
        rank among ``detections`` (by quality, 1 = best); None without volumes or voxel."""
        vol = self.volumes
        if vol is None or grasp.voxel_index is None:
            return None
        i, j, k = grasp.voxel_index
        processed = self.processed_quality
        out: dict[str, Any] = {
            "raw_quality": float(vol.quality[i, j, k]),
            "processed_quality": None if processed is None else float(processed[i, j, k]),
            "predicted_width": float(vol.width[i, j, k]) * vol.voxel_size,
            "sigma": self.params.sigma,
        }
        if detections is not None and len(detections):
            q = detections.qualities
            out["rank"] = int(np.sum(q > grasp.quality)) + 1
            out["of"] = len(detections)
        return out

    def _check_collisions(
        self, grasps: list[Grasp], grid: np.ndarray, voxel_size: float, *, reject: bool = False
    ) -> tuple[list[Grasp], list[Grasp]]:
        """The grasps in the order the collision mode gives (or, with ``reject``, as if it
        were "reject"), and those it left out; each checked grasp's ``collision`` names what
        its hand would hit (None when clear)."""
        if self.params.collision == "off" or not grasps:
            return grasps, []
        observed = None if self._scan is None else self._scan.fused.observed
        if grid is not self._scan_grid() or self.params.unseen == "free":
            observed = None  # (what was seen is known on the scan's own grid)
        unseen = (self.params.unseen, self.params.unseen_near) if observed is not None else None
        if self._surface is None or self._surface[0] is not grid or self._surface[1] != unseen:
            seen = occupied_points(grid, voxel_size)
            points = seen
            if observed is not None:
                near = self.params.unseen_near if self.params.unseen == "near" else None
                points = np.concatenate([seen, unseen_points(observed, grid, voxel_size, near=near)])
            self._surface = (grid, unseen, seen, points)
        report = check_grasps(
            [g.pose for g in grasps],
            self._surface[3],
            self.params.collision_margin,
            clearance=self.params.finger_clearance,
        )
        for n, g in enumerate(grasps):
            what = "the observed surface"
            if report.hit[n] and observed is not None:
                cell = np.clip(np.floor(report.point[n] / voxel_size).astype(int), 0, observed.shape[0] - 1)
                if not observed[cell[0], cell[1], cell[2]]:
                    what = "space no camera saw"
            g.collision = report.reason(n, what)
            g.collision_point = point3(report.point[n]) if report.hit[n] else None
        if self.params.min_depth is not None:
            depths = held_depths([g.pose for g in grasps], [g.width for g in grasps], self._surface[2])
            for g, d in zip(grasps, depths):
                if g.collision is None and d < self.params.min_depth:
                    g.collision = f"the fingers would hold only {1000 * d:.0f} mm of the observed surface"
        clear = [g for g in grasps if g.collision is None]
        hit = [g for g in grasps if g.collision is not None]
        return (clear + hit, []) if self.params.collision == "rank" and not reject else (clear, hit)
