"""Recorded observations: depth images with their cameras, and detection from them.

Any layout of :mod:`vgn.formats` is read by :func:`load_observation`; this module reads the
two ``.npz`` layouts itself:

1. an ``.npz`` observation: ``depth_imgs`` (n, H, W) float32 metres, ``intrinsic``
   [width, height, fx, fy, cx, cy], ``extrinsics`` (n, 4, 4) T_cam_workspace (OpenCV axes),
   and optionally ``size`` (workspace side, default 0.3 m) and ``T_base_workspace`` (4, 4)
   (where the workspace lies in the robot's base frame; default the identity);
2. the original VGN release's raw scenes: ``ROOT/setup.json`` ({size, intrinsic: {width,
   height, K}}) and ``ROOT/scenes/<id>.npz`` holding ``depth_imgs`` and ``extrinsics`` as
   (n, 7) [qx, qy, qz, qw, x, y, z] (world -> camera).
"""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np

from vgn.camera import CameraIntrinsic
from vgn.detection import DetectionParams, Detector
from vgn.errors import VGNError, WorkspaceError
from vgn.files import write_atomic
from vgn.geometry import Transform, rigid
from vgn.grasp import Detections
from vgn.planners.base import Scan
from vgn.planners.registry import PlannerChoice
from vgn.tsdf import fuse_grid

if TYPE_CHECKING:
    from vgn.formats import ReadOptions

__all__ = [
    "Observation",
    "ObservationError",
    "DetectConfig",
    "load_observation",
    "save_observation",
    "detect_observation",
    "detect_file",
]


class ObservationError(VGNError):
    """A malformed observation file; the message names the file and the problem."""


#: the workspace sizes (m) an observation may give: around the table's scale (0.3 m), so
#: that the network's 40^3 grid has voxels of 2.5 to 25 mm
SIZE_RANGE = (0.1, 1.0)


@dataclass
class Observation:
    """Depth images (metres; NaN, inf and non-positive pixels are missing) with their
    cameras (``T_cam_workspace``, OpenCV axes), the side of the workspace cube they look at
    (m, corner at the workspace frame's origin, within :data:`SIZE_RANGE`) and where that
    cube lies in the robot's base frame (``T_base_workspace``; identity when the recording's
    world frame is taken as the workspace frame)."""

    depth_imgs: np.ndarray  # (n, H, W) float32 metres
    intrinsic: CameraIntrinsic
    extrinsics: list[Transform]  # T_cam_workspace
    size: float = 0.3
    source: str = ""
    T_base_workspace: Transform = field(default_factory=Transform.identity)

    def __post_init__(self) -> None:
        d = np.asarray(self.depth_imgs)
        if d.ndim != 3:
            raise ObservationError(
                f"{self.source or 'observation'}: depth_imgs must be (n, H, W), got shape {d.shape}"
            )
        if len(self.extrinsics) != d.shape[0]:
            raise ObservationError(
                f"{self.source or 'observation'}: {d.shape[0]} depth images but "
                f"{len(self.extrinsics)} extrinsics"
            )
        if d.shape[1:] != (self.intrinsic.height, self.intrinsic.width):
            raise ObservationError(
                f"{self.source or 'observation'}: depth images are {d.shape[2]}x{d.shape[1]} "
                f"but the intrinsic says {self.intrinsic.width}x{self.intrinsic.height}"
            )
        lo, hi = SIZE_RANGE
        if not (np.isfinite(self.size) and lo <= self.size <= hi):
            raise ObservationError(
                f"{self.source or 'observation'}: size (the workspace's side) must be {lo} to {hi} m, "
                f"got {self.size}"
            )
        self.depth_imgs = d.astype(np.float32, copy=False)

    def workspace_points(
        self, *, max_points: int | None = None, max_range: float = np.inf
    ) -> list[np.ndarray]:
        """The valid depth pixels back-projected into the workspace frame, one (P_i, 3) array a
        view: all of them, or every k-th so that at most about ``max_points`` come back, none
        farther than ``max_range`` m from its camera."""
        n_valid = int(np.sum(np.isfinite(self.depth_imgs) & (self.depth_imgs > 0)))
        step = 1 if max_points is None else max(1, int(np.ceil(n_valid / max_points)))
        h, w = self.depth_imgs.shape[1:]
        k = self.intrinsic
        u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
        rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u)], axis=-1).reshape(-1, 3)
        out = []
        for depth, T_cam_world in zip(self.depth_imgs, self.extrinsics):
            z = depth.reshape(-1).astype(np.float64)
            ok = np.flatnonzero(np.isfinite(z) & (z > 0) & (z < max_range))[::step]
            out.append(T_cam_world.inverse().apply(rays[ok] * z[ok, None]))
        return out

    def points_in_workspace(self) -> int:
        """How many valid depth pixels see a point inside the workspace cube."""
        return sum(
            int(np.sum(np.all((p >= 0.0) & (p <= self.size), axis=1))) for p in self.workspace_points()
        )


def _arr(z, key: str, src: str) -> np.ndarray:
    if key not in z.files:
        raise ObservationError(f"{src}: missing array {key!r} (has {sorted(z.files)})")
    try:
        return z[key]
    except ValueError:  # an array of Python objects, which is never read
        raise ObservationError(
            f"{src}: not an observation file ({key!r} is not an array of numbers)"
        ) from None


def _extrinsics(ex: np.ndarray, src: str) -> list[Transform]:
    ex = np.asarray(ex, dtype=np.float64)
    if ex.ndim == 3 and ex.shape[1:] == (4, 4):
        if not np.all(np.isfinite(ex)):
            raise ObservationError(f"{src}: extrinsics hold NaN or inf")
        out = []
        for i, m in enumerate(ex):
            r = m[:3, :3]
            if not np.allclose(r @ r.T, np.eye(3), atol=1e-4) or not np.allclose(m[3], [0, 0, 0, 1]):
                raise ObservationError(f"{src}: extrinsics[{i}] is not a rigid transform")
            out.append(Transform.from_matrix(m))
        return out
    if ex.ndim == 2 and ex.shape[1] == 7:
        if not np.all(np.isfinite(ex)):
            raise ObservationError(f"{src}: extrinsics hold NaN or inf")
        for i, v in enumerate(ex):
            if abs(np.linalg.norm(v[:4]) - 1.0) > 1e-3:
                raise ObservationError(f"{src}: extrinsics[{i}] quaternion is not unit length")
        return [Transform.from_list(v) for v in ex]
    raise ObservationError(
        f"{src}: extrinsics must be (n, 4, 4) matrices or (n, 7) [qx qy qz qw x y z], got {ex.shape}"
    )


def _open_npz(path: Path):
    if path.is_file() and not zipfile.is_zipfile(path):
        raise ObservationError(
            f"{path}: not a readable .npz file (an .npz is a zip archive of arrays; this is not one)"
        )
    try:
        return np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise ObservationError(f"{path}: file not found") from None
    except (ValueError, OSError, zipfile.BadZipFile, EOFError) as exc:
        raise ObservationError(f"{path}: not a readable .npz file ({exc})") from None


def read_npz(path: Path) -> Observation:
    """Read either ``.npz`` layout (see the module docstring), as written."""
    src = str(path)
    setup = path.parent.parent / "setup.json"
    T_base_workspace = Transform.identity()
    with _open_npz(path) as z:
        depth = _arr(z, "depth_imgs", src)
        ex = _arr(z, "extrinsics", src)
        if "intrinsic" in z.files:
            try:
                intrinsic = CameraIntrinsic.from_list(z["intrinsic"])
            except ValueError as exc:
                raise ObservationError(f"{src}: bad intrinsic ({exc})") from None
            size = float(z["size"]) if "size" in z.files else 0.3
            if "T_base_workspace" in z.files:
                try:
                    T_base_workspace = rigid(
                        np.asarray(z["T_base_workspace"], np.float64), f"{src}: T_base_workspace"
                    )
                except WorkspaceError as exc:
                    raise ObservationError(str(exc)) from None
        elif setup.is_file():
            try:
                s = json.loads(setup.read_text())
                intrinsic = CameraIntrinsic.from_dict(s["intrinsic"])
                size = float(s["size"])
            except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
                raise ObservationError(
                    f"{setup}: not a VGN setup.json ({type(exc).__name__}: {exc})"
                ) from None
            src = f"{src} (with {setup})"
        else:
            raise ObservationError(f"{src}: no 'intrinsic' array and no setup.json at {setup}")
    depth = np.asarray(depth)
    if depth.dtype.kind not in "fiu":
        raise ObservationError(f"{src}: depth_imgs must be numeric, got {depth.dtype}")
    return Observation(depth.astype(np.float32), intrinsic, _extrinsics(ex, src), size, src, T_base_workspace)


def load_observation(
    path: str | Path,
    T_base_workspace: Transform | Literal["auto"] | None = None,
    *,
    options: ReadOptions | None = None,
) -> Observation:
    """Read a recording of any layout :mod:`vgn.formats` knows, and place the workspace:

    - ``T_base_workspace`` left out: the recording's world frame is the workspace frame
      (or, for an observation file that saved one, its workspace as saved);
    - a transform: the recording's cameras are in the robot's base frame, and the cube is
      placed there (:func:`vgn.workspace.observation_in_workspace`);
    - ``"auto"``: the cube is placed on the table the depth sees
      (:func:`vgn.workspace.auto_workspace`).

    Raises :class:`ObservationError` when no valid depth pixel sees a point inside the cube."""
    from vgn.formats import read_recording
    from vgn.workspace import auto_workspace, observation_in_workspace

    obs = read_recording(path, options)
    src = obs.source or str(path)
    if isinstance(T_base_workspace, str):
        if T_base_workspace != "auto":
            raise ObservationError(f"workspace {T_base_workspace!r}: expected a transform or 'auto'")
        T_base_workspace = auto_workspace(obs)
    if T_base_workspace is not None:
        obs = observation_in_workspace(obs, T_base_workspace)
    if obs.points_in_workspace() == 0:
        placed = "" if T_base_workspace is None else " placed there"
        raise ObservationError(
            f"{src}: no valid depth pixel sees a point inside the {obs.size} m workspace cube{placed} (place "
            "the cube with --workspace auto or X,Y,Z,YAW_DEG; check the depth units and the cameras' "
            "poses' convention for the layout, docs/cli.md)"
        )
    return obs


def save_observation(path: str | Path, obs: Observation) -> None:
    """Write an observation as an ``.npz`` (layout 1; atomically)."""
    buf = io.BytesIO()
    np.savez_compressed(
        buf,
        depth_imgs=obs.depth_imgs,
        intrinsic=np.asarray(obs.intrinsic.to_list()),
        extrinsics=np.stack([e.as_matrix() for e in obs.extrinsics]),
        size=np.float64(obs.size),
        T_base_workspace=obs.T_base_workspace.as_matrix(),
    )
    write_atomic(path, buf.getvalue())


def detect_observation(
    obs: Observation, detector: Detector, *, rng: np.random.Generator | None = None
) -> tuple[Detections, np.ndarray]:
    """Fuse an observation at the grid resolution and detect; returns (Detections, grid)."""
    fused = fuse_grid(obs.depth_imgs, obs.intrinsic, obs.extrinsics, size=obs.size)
    scan = Scan(fused, np.asarray(obs.depth_imgs), obs.intrinsic, tuple(obs.extrinsics))
    return detector.detect_scan(scan, rng=rng), fused.grid


@dataclass(frozen=True, kw_only=True)
class DetectConfig(PlannerChoice, DetectionParams):
    """Configuration of ``vgn detect`` (with the detection settings of
    :class:`~vgn.detection.DetectionParams` and the planner of
    :class:`~vgn.planners.registry.PlannerChoice`).

    Attributes:
        observation: a recording, its layout told from the file (vgn.formats): an .npz
            observation, an original VGN raw scene ROOT/scenes/<id>.npz, a nerfstudio
            transforms.json (or its folder), a folder of depth images with an intrinsics
            JSON, a ROS 1 .bag, a ROS 2 bag folder, or an .mcap / .db3 file.
        out: grasp JSON file to write.
        seed: seed of the random strategy.
        workspace: where the workspace cube lies in the recording's world (the robot's base)
            frame: auto (on the table the depth sees, vgn.workspace.auto_workspace),
            X,Y,Z,YAW_DEG (the cube's corner, m, and a rotation about the base's z axis
            through it, degrees) or a JSON file of a 4x4 rigid transform; left out, the
            recording's world frame is the workspace frame (or, for an .npz that saved one,
            the workspace saved).
        tcp_offset: how far behind the TCP, along the approach, the hand's flange lies (m):
            each grasp's flange pose in the base frame is written beside its TCP pose.
        hand: a named hand whose flange pose is written instead (panda, robotiq-2f85;
            vgn.hands states their offsets).
        frames: use this many frames, spread evenly over the recording (all, up to 200, when
            left out).
        depth_topic: a bag's depth image topic (left out: its only one).
        base_frame: the tf frame a bag's camera poses are given in (left out: the tf tree's root).
        start: seconds after a bag's first message where reading starts.
        end: seconds after a bag's first message where reading ends.
    """

    observation: str
    out: str
    seed: int = 0
    workspace: str | None = None
    tcp_offset: float = 0.0
    hand: str | None = None
    frames: int | None = None
    depth_topic: str | None = None
    base_frame: str | None = None
    start: float | None = None
    end: float | None = None

    def read_options(self) -> ReadOptions:
        from vgn.formats import ReadOptions

        return ReadOptions(
            frames=self.frames,
            depth_topic=self.depth_topic,
            base_frame=self.base_frame,
            start=self.start,
            end=self.end,
        )


def detect_file(cfg: DetectConfig, *, log=print) -> Detections:
    """``vgn detect``: recording -> grasp JSON. Returns the detections written."""
    from vgn.grasp import export_grasps
    from vgn.hands import hand
    from vgn.workspace import parse_workspace

    placement: Transform | Literal["auto"] | None = None
    if cfg.workspace is not None:
        placement = "auto" if cfg.workspace.strip().lower() == "auto" else parse_workspace(cfg.workspace)
    if not np.isfinite(cfg.tcp_offset) or abs(cfg.tcp_offset) > 1.0:
        raise ObservationError(f"tcp_offset: expected metres within 1 m, got {cfg.tcp_offset}")
    if cfg.hand is not None:
        hand(cfg.hand)  # an unknown name fails before the work
        if cfg.tcp_offset:
            raise ObservationError(f"give --hand ({cfg.hand}) or --tcp-offset ({cfg.tcp_offset}), not both")
    obs = load_observation(cfg.observation, placement, options=cfg.read_options())
    if placement == "auto":
        log(
            f"{cfg.observation}: workspace placed on the table: T_base_workspace =\n{np.round(obs.T_base_workspace.as_matrix(), 4)}"
        )
    det, _ = detect_observation(
        obs, Detector(cfg.make_planner(), cfg.detection_params()), rng=np.random.default_rng(cfg.seed)
    )
    export_grasps(
        cfg.out,
        det,
        scene={
            "observation": str(Path(cfg.observation).resolve()),
            "workspace": cfg.workspace or "recording",
        },
        T_base_workspace=obs.T_base_workspace,
        tcp_offset=cfg.tcp_offset,
        hand=cfg.hand,
    )
    log(
        f"{cfg.out}: {len(det)} grasps (network {det.timings_ms['network']:.1f} ms, "
        f"post-processing {det.timings_ms['postprocess']:.1f} ms, collision check "
        f"{det.timings_ms.get('collision', 0.0):.1f} ms; {len(det.rejected)} rejected by it)"
    )
    return det
