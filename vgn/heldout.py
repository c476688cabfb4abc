"""The held-out split of the original release's training objects.

``scenes/splits/original_family.json`` (drawn by ``scenes/make_split.py``, seed 33, committed
on 2026-12-16 before any run) names the objects of the original release's ``pile/train`` and
``packed/train`` that no checkpoint trained from then on may see. Objects are named by their
URDF stem (``GreenCup_800_tex``), which is the same object in both sets.

This module answers two questions: which objects are held out, and whether a dataset scene
(its recorded object list) holds one. ``vgn train`` uses the second to drop such scenes, and
``vgn.sim.objects`` the first for the ``original/*`` object sets.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

from vgn.errors import VGNError
from vgn.paths import SCENES_DIR

__all__ = ["SPLIT_FILE", "SplitError", "heldout_names", "scene_heldout_objects"]

SPLIT_FILE = SCENES_DIR / "splits" / "original_family.json"


class SplitError(VGNError):
    """The split file is missing or malformed."""


@lru_cache(maxsize=4)
def _read(path: Path) -> frozenset[str]:
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise SplitError(f"{path}: cannot read the held-out split ({e})") from e
    names = doc.get("heldout") if isinstance(doc, dict) else None
    if doc.get("format") != "vgn-object-split" or not isinstance(names, list) or not names:
        raise SplitError(f"{path}: not a vgn-object-split file with a non-empty 'heldout' list")
    if not all(isinstance(n, str) and n for n in names):
        raise SplitError(f"{path}: 'heldout' must list URDF stems (strings)")
    return frozenset(names)


def heldout_names(path: Path = SPLIT_FILE) -> frozenset[str]:
    """URDF stems of the held-out objects (both sets)."""
    return _read(Path(path))


def scene_heldout_objects(objects: Iterable[Mapping[str, Any]], path: Path = SPLIT_FILE) -> list[str]:
    """The held-out objects among a scene document's ``objects`` (each with a ``urdf`` path),
    by URDF stem, in the scene's order; empty when the scene holds none."""
    held = heldout_names(path)
    return [Path(str(o.get("urdf", ""))).stem for o in objects if Path(str(o.get("urdf", ""))).stem in held]
