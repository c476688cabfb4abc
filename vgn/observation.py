"""Recorded observations: depth images with their cameras, and detection from them.

Two layouts are read:

1. an ``.npz`` observation: ``depth_imgs`` (n, H, W) float32 metres, ``intrinsic``
   [width, height, fx, fy, cx, cy], ``extrinsics`` (n, 4, 4) T_cam_world (OpenCV axes),
   and optionally ``size`` (workspace side, default 0.3 m);
2. the original VGN release's raw scenes: ``ROOT/setup.json`` ({size, intrinsic: {width,
   height, K}}) and ``ROOT/scenes/<id>.npz`` holding ``depth_imgs`` and ``extrinsics`` as
   (n, 7) [qx, qy, qz, qw, x, y, z] (world -> camera).
"""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vgn.camera import CameraIntrinsic
from vgn.detection import DetectionParams, Detector
from vgn.errors import ConfigError, VGNError
from vgn.files import write_atomic
from vgn.geometry import Transform
from vgn.grasp import Detections
from vgn.sim.scene import SceneKind
from vgn.tsdf import fuse_grid

__all__ = [
    "RecordConfig",
    "record_observation",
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
    cameras (T_cam_world, OpenCV axes) and the side of the workspace cube they look at (m,
    corner at the origin, within :data:`SIZE_RANGE`)."""

    depth_imgs: np.ndarray  # (n, H, W) float32 metres
    intrinsic: CameraIntrinsic
    extrinsics: list[Transform]  # T_cam_world
    size: float = 0.3
    source: str = ""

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

    def points_in_workspace(self) -> int:
        """How many valid depth pixels see a point inside the workspace cube."""
        h, w = self.depth_imgs.shape[1:]
        k = self.intrinsic
        u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
        rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u)], axis=-1).reshape(-1, 3)
        n = 0
        for depth, T_cam_world in zip(self.depth_imgs, self.extrinsics):
            z = depth.reshape(-1).astype(np.float64)
            ok = np.isfinite(z) & (z > 0)
            points = T_cam_world.inverse().apply(rays[ok] * z[ok, None])
            n += int(np.sum(np.all((points >= 0.0) & (points <= self.size), axis=1)))
        return n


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
    try:
        return np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise ObservationError(f"{path}: file not found") from None
    except (ValueError, OSError, zipfile.BadZipFile, EOFError) as exc:
        raise ObservationError(f"{path}: not a readable .npz file ({exc})") from None


def load_observation(path: str | Path, T_base_workspace: Transform | None = None) -> Observation:
    """Read either layout (see the module docstring). With ``T_base_workspace`` the file's
    cameras are in the robot's base frame and are carried into the workspace cube placed
    there (:func:`vgn.workspace.observation_in_workspace`)."""
    path = Path(path)
    src = str(path)
    setup = path.parent.parent / "setup.json"
    with _open_npz(path) as z:
        depth = _arr(z, "depth_imgs", src)
        ex = _arr(z, "extrinsics", src)
        if "intrinsic" in z.files:
            try:
                intrinsic = CameraIntrinsic.from_list(z["intrinsic"])
            except ValueError as exc:
                raise ObservationError(f"{src}: bad intrinsic ({exc})") from None
            size = float(z["size"]) if "size" in z.files else 0.3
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
    obs = Observation(depth.astype(np.float32), intrinsic, _extrinsics(ex, src), size, src)
    if T_base_workspace is not None:
        from vgn.workspace import observation_in_workspace

        obs = observation_in_workspace(obs, T_base_workspace)
    if obs.points_in_workspace() == 0:
        placed = "" if T_base_workspace is None else " placed by the workspace given"
        raise ObservationError(
            f"{src}: no valid depth pixel sees a point inside the {size} m workspace cube{placed} (check the "
            f"depth units, metres, and that the extrinsics are world -> camera)"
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
    )
    write_atomic(path, buf.getvalue())


def detect_observation(
    obs: Observation, detector: Detector, *, rng: np.random.Generator | None = None
) -> tuple[Detections, np.ndarray]:
    """Fuse an observation at the grid resolution and detect; returns (Detections, grid)."""
    fused = fuse_grid(obs.depth_imgs, obs.intrinsic, obs.extrinsics, size=obs.size)
    return detector.detect_fused(fused, rng=rng), fused.grid


@dataclass(frozen=True, kw_only=True)
class DetectConfig(DetectionParams):
    """Configuration of ``vgn detect`` (with the detection settings of
    :class:`~vgn.detection.DetectionParams`).

    Attributes:
        observation: an .npz observation (depth_imgs, intrinsic, extrinsics[, size]), or an
            original VGN raw scene file ROOT/scenes/<id>.npz next to ROOT/setup.json.
        checkpoint: checkpoint file (ours, or the original release's .pth).
        out: grasp JSON file to write.
        seed: seed of the random strategy.
        workspace: where the workspace cube lies in the robot's base frame, when the
            observation's cameras are given in the base frame: X,Y,Z,YAW_DEG (the cube's
            corner, m, and a rotation about the base's z axis through it, degrees) or a JSON
            file of a 4x4 rigid transform (vgn.workspace); left out, the cameras are in the
            workspace frame, which is then the base frame.
        tcp_offset: how far behind the TCP, along the approach, the hand's flange lies (m):
            each grasp's flange pose in the base frame is written beside its TCP pose.
    """

    observation: str
    checkpoint: str
    out: str
    seed: int = 0
    workspace: str | None = None
    tcp_offset: float = 0.0


def detect_file(cfg: DetectConfig, *, log=print) -> Detections:
    """``vgn detect``: observation file -> grasp JSON. Returns the detections written."""
    from vgn.grasp import export_grasps
    from vgn.network import load_network
    from vgn.workspace import parse_workspace

    T_base_workspace = None if cfg.workspace is None else parse_workspace(cfg.workspace)
    if not np.isfinite(cfg.tcp_offset) or abs(cfg.tcp_offset) > 1.0:
        raise ObservationError(f"tcp_offset: expected metres within 1 m, got {cfg.tcp_offset}")
    obs = load_observation(cfg.observation, T_base_workspace)
    net = load_network(cfg.checkpoint, device="auto")
    det, _ = detect_observation(
        obs, Detector(net, cfg.detection_params()), rng=np.random.default_rng(cfg.seed)
    )
    export_grasps(
        cfg.out,
        det,
        checkpoint_sha256=net.metadata["sha256"],
        scene={"observation": str(Path(cfg.observation).resolve())},
        T_base_workspace=T_base_workspace,
        tcp_offset=cfg.tcp_offset,
    )
    log(
        f"{cfg.out}: {len(det)} grasps (network {det.timings_ms['network']:.1f} ms, "
        f"post-processing {det.timings_ms['postprocess']:.1f} ms, collision check "
        f"{det.timings_ms.get('collision', 0.0):.1f} ms; {len(det.rejected)} rejected by it)"
    )
    return det


@dataclass(frozen=True)
class RecordConfig:
    """Configuration of ``vgn record``.

    Attributes:
        out: observation file to write (.npz, the layout ``vgn detect`` reads); the scene
            goes beside it as a scene JSON file (same name, ``.scene.json``).
        scene: ``pile`` or ``packed``.
        objects: object set name or folder of URDFs.
        n_objects: objects in the scene.
        seed: seed of the scene.
        views: depth images, on the benchmark's circle of views.
    """

    out: str
    scene: SceneKind = "pile"
    objects: str = "blocks"
    n_objects: int = 5
    seed: int = 0
    views: int = 6

    def __post_init__(self) -> None:
        if not 1 <= self.n_objects <= 20 or not 1 <= self.views <= 12:
            raise ConfigError("n_objects must be 1 to 20 and views 1 to 12")


def record_observation(cfg: RecordConfig, *, log=print) -> Observation:
    """``vgn record``: simulate a scene and write its depth images, whole, as a camera
    records them (an observation file), with the scene file beside it."""
    from vgn.sim.scene import ClutterSim

    sim = ClutterSim(cfg.scene, cfg.objects)
    try:
        sim.reset(cfg.n_objects, np.random.default_rng(cfg.seed), seed=cfg.seed)
        depth, views = sim.scan(cfg.views, grid_resolution=None)
        obs = Observation(depth, sim.intrinsic, views, sim.size, f"simulated {cfg.scene} / {cfg.objects}")
        save_observation(cfg.out, obs)
        scene_path = Path(cfg.out).with_suffix(".scene.json")
        sim.save(scene_path)
        log(
            f"{cfg.out}: {cfg.views} depth images of a {cfg.scene} of {sim.num_objects} objects "
            f"({cfg.objects}, seed {cfg.seed}); the scene: {scene_path}"
        )
        return obs
    finally:
        sim.close()
