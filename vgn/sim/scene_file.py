"""Scene files: the JSON form of a simulated scene, its validation, saving and loading.

A scene document (``format`` ``vgn-scene``, version 1) holds the scene kind, the object
set's name, the seed it was made from (None when unknown), the workspace size (m), the
table height (m) and, per object, its URDF file (relative to the repository when it lies
inside it), its scale and its base pose in the world frame (``position`` [x, y, z] m,
``orientation_xyzw`` a unit quaternion). :meth:`vgn.sim.scene.ClutterSim.get_state`
writes it and :meth:`~vgn.sim.scene.ClutterSim.set_state` rebuilds a scene from it.

Accepted values (:func:`validate_scene`): a workspace size in :data:`SIZE_RANGE`; object
positions at most :data:`POSITION_MARGIN` workspace sides outside the workspace cube; scales
within :data:`SCALE_RANGE` times the object set's own scale (when the set is known by name,
else times 1); URDF files that parse as URDF, and, where the caller names the folders object
files may come from (the app does), only files inside them.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vgn.errors import VGNError
from vgn.files import write_atomic
from vgn.geometry import Rotation, Transform
from vgn.paths import REPO_DIR
from vgn.sim.objects import ObjectSetError, get_object_set, is_urdf_file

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
#: workspace sizes (m) a scene may have: around the table's scale (0.3 m)
SIZE_RANGE = (0.1, 1.0)
#: how far (in workspace sides) an object may lie outside the workspace cube
POSITION_MARGIN = 0.5
#: scales an object may have, relative to its object set's scale (scenes draw 0.7 to 1.0)
SCALE_RANGE = (0.2, 5.0)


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


def _inside(path: Path, folders: Sequence[Path]) -> bool:
    return any(path == f or f in path.parents for f in folders)


def _set_scale(name: Any) -> float:
    """The scale of the object set a scene names (1 when it names none that loads)."""
    if not isinstance(name, str):
        return 1.0
    try:
        return get_object_set(name).global_scale
    except ObjectSetError:
        return 1.0


def validate_scene(state: Any, *, allowed_dirs: Sequence[str | Path] | None = None) -> list[PlacedObject]:
    """Check a scene document completely (the accepted values: the module's docstring);
    returns its objects. Raises :class:`SceneError` naming the first problem (the field and
    the object). With ``allowed_dirs``, an object file outside those folders is refused with
    the same message whether or not it exists."""
    if not isinstance(state, dict):
        raise SceneError("a scene must be a JSON object")
    if state.get("format") != SCENE_FORMAT:
        raise SceneError(f"format: expected {SCENE_FORMAT!r}, got {state.get('format')!r}")
    objs = state.get("objects")
    if not isinstance(objs, list):
        raise SceneError("objects: expected a list")
    try:
        size = float(state.get("size", 0.3))
    except (TypeError, ValueError):
        raise SceneError(f"size: expected a number, got {state.get('size')!r}") from None
    if not (np.isfinite(size) and SIZE_RANGE[0] <= size <= SIZE_RANGE[1]):
        raise SceneError(
            f"size: the workspace's side must be {SIZE_RANGE[0]} to {SIZE_RANGE[1]} m, got {size}"
        )
    folders = None if allowed_dirs is None else [Path(d).resolve() for d in allowed_dirs]
    set_scale = _set_scale(state.get("object_set"))
    out = []
    for i, o in enumerate(objs):
        where = f"objects[{i}]"
        if not isinstance(o, dict):
            raise SceneError(f"{where}: expected an object")
        for key in ("urdf", "scale", "position", "orientation_xyzw"):
            if key not in o:
                raise SceneError(f"{where}.{key}: missing")
        path = resolve_path(str(o["urdf"]))
        if folders is not None and not _inside(path.resolve(), folders):
            raise SceneError(
                f"{where}.urdf: {o['urdf']!r} is not a file of an object set's folder this server reads"
            )
        if not path.is_file():
            raise SceneError(f"{where}.urdf: file {path} not found")
        if not is_urdf_file(path):
            raise SceneError(f"{where}.urdf: {path} is not a URDF file")
        try:
            pos = np.asarray(o["position"], dtype=np.float64).reshape(3)
            q = np.asarray(o["orientation_xyzw"], dtype=np.float64).reshape(4)
            scale = float(o["scale"])
        except (TypeError, ValueError):
            raise SceneError(f"{where}: position, orientation_xyzw and scale must be numbers") from None
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(q)) and np.isfinite(scale)):
            raise SceneError(f"{where}: NaN or infinite value")
        lo, hi = SCALE_RANGE[0] * set_scale, SCALE_RANGE[1] * set_scale
        if not lo <= scale <= hi:
            raise SceneError(
                f"{where}.scale: {scale} is outside {lo:.3g} to {hi:.3g} ({SCALE_RANGE[0]} to "
                f"{SCALE_RANGE[1]} times the object set's scale {set_scale})"
            )
        if abs(np.linalg.norm(q) - 1.0) > 1e-3:
            raise SceneError(f"{where}.orientation_xyzw: not a unit quaternion")
        margin = POSITION_MARGIN * size
        if np.any(pos < -margin) or np.any(pos > size + margin):
            raise SceneError(
                f"{where}.position: {pos.tolist()} m lies more than {margin:.3g} m outside the "
                f"{size} m workspace"
            )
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
