"""Scene files: the JSON form of a simulated scene, its validation, saving and loading.

A scene document (``format`` ``vgn-scene``, version 1) holds the scene kind, the object
set's name, the seed it was made from (None when unknown), the workspace size (m), the
table height (m) and, per object, its URDF file (relative to the repository when it lies
inside it), its scale and its base pose in the world frame (``position`` [x, y, z] m,
``orientation_xyzw`` a unit quaternion). :meth:`vgn.sim.scene.ClutterSim.get_state`
writes it and :meth:`~vgn.sim.scene.ClutterSim.set_state` rebuilds a scene from it.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vgn.errors import VGNError
from vgn.files import write_atomic
from vgn.geometry import Rotation, Transform
from vgn.paths import REPO_DIR

__all__ = [
    "SCENE_FORMAT",
    "SceneError",
    "PlacedObject",
    "validate_scene",
    "read_scene_file",
    "write_scene_file",
    "portable_path",
    "resolve_path",
]

SCENE_FORMAT = "vgn-scene"


class SceneError(VGNError):
    """A malformed scene file or an impossible scene request."""


@dataclass(frozen=True)
class PlacedObject:
    """One object of a validated scene document: its URDF (absolute path), scale, name and
    base pose (world frame)."""

    path: Path
    scale: float
    name: str
    pose: Transform


def portable_path(path: str | Path) -> str:
    """``path`` relative to the repository when it lies inside it (scene files then move
    with the checkout), else absolute."""
    p = Path(path).resolve()
    try:
        return str(p.relative_to(REPO_DIR))
    except ValueError:
        return str(p)


def resolve_path(path: str | Path) -> Path:
    """The file a scene document's ``urdf`` names: relative paths are the repository's."""
    p = Path(path)
    return p if p.is_absolute() else REPO_DIR / p


def validate_scene(state: Any) -> list[PlacedObject]:
    """Check a scene document completely; returns its objects. Raises :class:`SceneError`
    naming the first problem (the field and the object)."""
    if not isinstance(state, dict):
        raise SceneError("a scene must be a JSON object")
    if state.get("format") != SCENE_FORMAT:
        raise SceneError(f"format: expected {SCENE_FORMAT!r}, got {state.get('format')!r}")
    objs = state.get("objects")
    if not isinstance(objs, list):
        raise SceneError("objects: expected a list")
    out = []
    for i, o in enumerate(objs):
        where = f"objects[{i}]"
        if not isinstance(o, dict):
            raise SceneError(f"{where}: expected an object")
        for key in ("urdf", "scale", "position", "orientation_xyzw"):
            if key not in o:
                raise SceneError(f"{where}.{key}: missing")
        path = resolve_path(str(o["urdf"]))
        if not path.is_file():
            raise SceneError(f"{where}.urdf: file {path} not found")
        try:
            pos = np.asarray(o["position"], dtype=np.float64).reshape(3)
            q = np.asarray(o["orientation_xyzw"], dtype=np.float64).reshape(4)
            scale = float(o["scale"])
        except (TypeError, ValueError):
            raise SceneError(f"{where}: position, orientation_xyzw and scale must be numbers") from None
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(q)) and np.isfinite(scale)):
            raise SceneError(f"{where}: NaN or infinite value")
        if scale <= 0:
            raise SceneError(f"{where}.scale: must be positive")
        if abs(np.linalg.norm(q) - 1.0) > 1e-3:
            raise SceneError(f"{where}.orientation_xyzw: not a unit quaternion")
        out.append(
            PlacedObject(path, scale, str(o.get("name", path.stem)), Transform(Rotation.from_quat(q), pos))
        )
    return out


def read_scene_file(path: str | Path) -> dict[str, Any]:
    """Read and validate a scene JSON file; raises :class:`SceneError` naming the file."""
    path = Path(path)
    try:
        state = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: not a readable scene JSON file ({exc})") from None
    try:
        validate_scene(state)
    except SceneError as exc:
        raise SceneError(f"{path}: {exc}") from None
    return state


def write_scene_file(path: str | Path, state: dict[str, Any]) -> None:
    """Write a scene document as JSON (atomically: see :func:`vgn.files.write_atomic`)."""
    write_atomic(path, json.dumps(state, indent=2))
