"""The grasp planner interface: what every planner (VGN, GIGA, the antipodal baseline, a
user's plugin) is given and what it returns.

A planner is given a :class:`Scan` (the fused 40³ TSDF grid always; the depth images with
their camera when there are some) and returns a :class:`Prediction`, one of two kinds:

- **volumes** (:class:`vgn.volumes.NetworkVolumes`): quality, orientation and width at the
  voxels of a grid (the scan's 40³ or a finer one). The shared post-processing
  (:class:`vgn.detection.Detector`: smoothing, the surface mask, the width limits, the border
  and floor, the threshold, non-maximum suppression, the order, the collision check and the
  adaptive threshold) turns them into grasps, the same for every planner of this kind, and
  the app's ε and σ sliders redo only that part.
- **candidates**: grasps already chosen and scored (quality in [0, 1], best first), as a
  geometric planner gives them. The shared part keeps the planner's order (re-ordered only by
  the ``highest`` strategy), runs the collision check unless the planner has tested its
  grasps' clearance itself (``checked``), and keeps ``top_k``.

Besides grasps a prediction may hold other volumes it can show (``extra``, e.g. GIGA's
occupancy probability), its timings (ms) and its arithmetic (``precision``).

Frames and units: the workspace frame of the scan (its cube's corner at the origin), metres;
grids indexed [x, y, z] with voxel ``i`` at ``i * voxel_size``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from vgn.errors import ConfigError

if TYPE_CHECKING:
    from vgn.camera import CameraIntrinsic
    from vgn.geometry import Transform
    from vgn.grasp import Grasp
    from vgn.tsdf import FusedGrid
    from vgn.volumes import NetworkVolumes

__all__ = ["Scan", "Prediction", "GraspPlanner", "identity_of"]


@dataclass(frozen=True)
class Scan:
    """What a planner plans on.

    Attributes:
        fused: the scan's fused TSDF grid (:func:`vgn.tsdf.fuse_grid`), in the workspace frame.
        depth: the depth images it was fused from, (V, H, W) metres, or None (a recorded grid).
        intrinsic: their camera's intrinsics (None without depth images).
        extrinsics: each image's ``T_cam_workspace`` (empty without depth images).
    """

    fused: FusedGrid
    depth: np.ndarray | None = None
    intrinsic: CameraIntrinsic | None = None
    extrinsics: tuple[Transform, ...] = ()

    def __post_init__(self) -> None:
        if self.depth is not None:
            d = np.asarray(self.depth)
            if d.ndim != 3 or self.intrinsic is None or len(self.extrinsics) != d.shape[0]:
                raise ConfigError(
                    f"a scan's depth images (V, H, W) need the camera and one extrinsic each: got "
                    f"depth {d.shape}, {len(self.extrinsics)} extrinsics"
                )


@dataclass
class Prediction:
    """What a planner said about one scan (see the module): ``volumes`` or ``candidates``
    (exactly one of them), the other volumes it can show (``extra``: name -> (N, N, N) array
    on the grid of ``volumes`` or, without volumes, on the scan's grid), its timings (ms; a
    ``network`` entry is shown as the network's time), its arithmetic, and for candidates
    whether the planner already tested their clearance (``checked``: the shared collision check
    is then not run on them)."""

    volumes: NetworkVolumes | None = None
    candidates: list[Grasp] | None = None
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    timings_ms: dict[str, float] = field(default_factory=dict)
    precision: str = "fp32"
    checked: bool = False

    def __post_init__(self) -> None:
        if (self.volumes is None) == (self.candidates is None):
            raise ConfigError("a prediction holds either volumes or candidate grasps, exactly one")


@runtime_checkable
class GraspPlanner(Protocol):
    """The interface every planner implements (see the module).

    ``name`` is its name in the registry (:mod:`vgn.planners.registry`); :meth:`identity` is
    what the records say about it (a grasp file's and an attempt's ``planner``): at least
    ``{"planner": name}``, and for a network its checkpoint's file name and sha256 and the
    settings that change its output. :meth:`predict` must not keep state that changes later
    predictions: the same scan and ``rng`` give the same prediction. The app may call it from
    two threads at once (a detection and a clutter-removal run) on one planner object."""

    name: str

    def identity(self) -> dict[str, Any]: ...

    def predict(self, scan: Scan, *, rng: np.random.Generator, tta: int = 1) -> Prediction: ...


def identity_of(planner: GraspPlanner) -> dict[str, Any]:
    """What the records say about ``planner``: its :meth:`~GraspPlanner.identity`, named by
    its ``name`` whatever the identity says."""
    return {"planner": planner.name, **planner.identity()}
