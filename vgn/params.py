"""The detection settings (:class:`DetectionParams`): the post-processing and selection that
turn a planner's prediction into grasps (:mod:`vgn.detection`), and :data:`ORIGINAL`, the
original release's. Below the planners, which name their own original settings."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Literal, get_args

from vgn.errors import ConfigError
from vgn.volumes import TTA_CHOICES

__all__ = [
    "DetectionParams",
    "ORIGINAL",
    "STRATEGIES",
    "Strategy",
    "CollisionMode",
    "COLLISION_MODES",
    "UnseenMode",
    "UNSEEN_MODES",
    "DEFAULT_BORDER",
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
