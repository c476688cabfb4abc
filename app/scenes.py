"""What the page shows of a scene, made from the user's inputs: the scan's :class:`View`, a
scene document read from an upload, an observation read from a file or an upload.

Plain functions on plain data; the scan itself is the library's (:func:`vgn.tsdf.fuse_grid`,
:func:`vgn.tsdf.fuse_surface`). Errors are :class:`app.errors.AppError`, naming the input.
"""

from __future__ import annotations

import json
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np

from app.errors import AppError
from vgn.camera import circle_views
from vgn.geometry import Transform
from vgn.observation import Observation, ObservationError, load_observation
from vgn.sim.objects import ObjectSetError, get_object_set
from vgn.sim.scene import SCENE_KINDS, ClutterSim, SceneKind
from vgn.sim.scene_file import SceneError, validate_scene
from vgn.tsdf import FusedGrid, fuse_grid, fuse_surface

__all__ = [
    "View",
    "MAX_UPLOAD_BYTES",
    "parse_scene",
    "read_observation",
    "observation_view",
    "scan_view",
    "seed_text",
]

MAX_UPLOAD_BYTES = 64 * 1024 * 1024


@dataclass
class View:
    """What the page shows of the current scan (world frame, metres)."""

    grid: np.ndarray | None = None  # (1, 40, 40, 40) the network's input
    cloud: np.ndarray | None = None  # (P, 3) surface points (120^3 fusion)
    extrinsics: list[Transform] = field(default_factory=list)  # T_cam_world of each view
    size: float = 0.3  # the workspace's side
    integration_ms: float = 0.0
    render_ms: float = 0.0
    source: str = ""  # what was scanned, in words
    scene: dict | None = None  # the scene document scanned (simulated scenes)
    depth: np.ndarray | None = None  # (n, H, W) the scan's depth images, metres

    def fused(self) -> FusedGrid | None:
        """The scan as the planners take it (None: no scan)."""
        return None if self.grid is None else FusedGrid(self.grid, self.size, self.integration_ms)


def sim_for(current: ClutterSim | None, kind: str, objects: str) -> ClutterSim:
    """A simulator for scenes of ``kind`` and object set ``objects``: ``current`` if it fits,
    else a new one."""
    if kind not in SCENE_KINDS:
        raise AppError(f"unknown scene kind {kind!r}")
    try:
        object_set = get_object_set(objects)
    except ObjectSetError as exc:
        raise AppError(str(exc)) from None
    if current is not None and current.kind == kind and current.object_set.name == object_set.name:
        return current
    return ClutterSim(cast(SceneKind, kind), object_set)


def objects_of(scene: dict[str, Any], default: str) -> str:
    """The object set a scene document names when it loads here (an attempt of a run on
    another set is labelled with that set), else ``default``."""
    name = scene.get("object_set")
    if isinstance(name, str):
        try:
            return get_object_set(name).name
        except ObjectSetError:
            pass
    return default


def seed_text(seed: int | None) -> str:
    return "seed unknown (a loaded scene)" if seed is None else f"seed {seed}"


def parse_scene(data: bytes, name: str, object_dirs: Sequence[Path]) -> dict[str, Any]:
    """A scene document from JSON bytes, validated (object files only from ``object_dirs``)."""
    try:
        state = json.loads(data.decode("utf-8"))
        validate_scene(state, allowed_dirs=object_dirs)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise AppError(f"{name}: not a JSON scene file ({exc})") from None
    except SceneError as exc:
        raise AppError(f"{name}: {exc}") from None
    return state


def read_observation(data: bytes | Path, name: str) -> Observation:
    """An observation (the ``vgn detect`` format or an original raw scene) from a file, or from
    an upload's bytes (at most :data:`MAX_UPLOAD_BYTES`)."""
    if isinstance(data, Path):
        try:
            return load_observation(data)
        except ObservationError as exc:
            raise AppError(str(exc)) from None
    if len(data) > MAX_UPLOAD_BYTES:
        raise AppError(f"{name}: upload too large ({len(data)} bytes)")
    with tempfile.TemporaryDirectory(prefix="vgn-upload-") as tmpdir:
        path = Path(tmpdir) / "observation.npz"
        path.write_bytes(data)
        try:
            return load_observation(path)
        except ObservationError as exc:
            raise AppError(str(exc).replace(str(path), name)) from None


def observation_view(obs: Observation, source: str) -> View:
    """An observation's view: its depth images fused."""
    fused = fuse_grid(obs.depth_imgs, obs.intrinsic, obs.extrinsics, size=obs.size)
    cloud, _ = fuse_surface(obs.depth_imgs, obs.intrinsic, obs.extrinsics, size=obs.size)
    depth = np.asarray(obs.depth_imgs, np.float32)
    return View(
        fused.grid, cloud, list(obs.extrinsics), obs.size, fused.integration_ms, 0.0, source, None, depth
    )


def scan_view(sim: ClutterSim, n_views: int, source: str) -> View:
    """Render ``n_views`` views of ``sim`` on the benchmark circle and fuse them."""
    t = time.perf_counter()
    views = circle_views(sim.size, n_views)
    depth = sim.render(views)
    render_ms = (time.perf_counter() - t) * 1000
    fused = fuse_grid(depth, sim.intrinsic, views, size=sim.size)
    cloud, _ = fuse_surface(depth, sim.intrinsic, views, size=sim.size)
    return View(
        fused.grid, cloud, views, sim.size, fused.integration_ms, render_ms, source, sim.get_state(),
        np.asarray(depth, np.float32),
    )  # fmt: skip
