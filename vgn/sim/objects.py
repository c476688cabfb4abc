"""Object sets: a registry of named sets plus any folder of URDFs given by path.

Registered sets (``vgn objects`` lists them):

- ``blocks``: the product's own primitive shapes (``scenes/blocks``), scaled x1.67 in
  scenes as the original did for its blocks;
- ``everyday/train``, ``everyday/test``: procedurally made everyday objects
  (``scenes/everyday``, made by ``scenes/make_objects.py``);
- ``random/train``, ``random/test``: ``pybullet_data``'s 1000 procedural objects with a
  fixed split (every fifth id is a test object), scaled by 0.5 to be graspable;
- ``original/pile/fit``, ``original/pile/heldout``, ``original/packed/fit``,
  ``original/packed/heldout``: the original release's ``pile/train`` and ``packed/train``
  (``../shared/vgn-data/urdfs`` beside the checkout, or ``$VGN_ORIGINAL_URDFS``) split by the
  committed held-out list (:mod:`vgn.heldout`): ``fit`` may be trained on, ``heldout`` never.
  Unavailable (and not listed) where those files are absent: the product does not ship them.

Anything else is taken as a path to a folder of URDFs in the original release's layout
(``<dir>/*.urdf``, for example ``../shared/vgn-data/urdfs/pile/train``).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import pybullet_data

from vgn.errors import VGNError
from vgn.paths import REPO_DIR, SCENES_DIR

__all__ = ["ObjectSet", "get_object_set", "list_object_sets", "ObjectSetError", "REGISTRY", "is_urdf_file"]


class ObjectSetError(VGNError):
    """An unknown object set, or a folder without loadable URDFs."""


@dataclass(frozen=True)
class ObjectSet:
    """A named list of URDF files.

    ``global_scale`` multiplies the per-scene random scale (the original used 1.67 for
    its blocks).
    """

    name: str
    urdfs: tuple[Path, ...]
    global_scale: float = 1.0
    description: str = ""

    def __post_init__(self) -> None:
        if not self.urdfs:
            raise ObjectSetError(f"object set {self.name!r} has no URDF files")
        if self.global_scale <= 0:
            raise ObjectSetError(f"object set {self.name!r}: global_scale must be positive")

    def __len__(self) -> int:
        return len(self.urdfs)

    def sizes(self, max_objects: int = 24) -> np.ndarray:
        """Largest extents (m) of up to ``max_objects`` of the set (evenly picked), at the
        set's global scale times the middle of the scene scale range (0.9)."""
        from vgn.geometry import Transform
        from vgn.sim.world import World

        w = World(egl=False)
        try:
            pick = self.urdfs[:: max(1, len(self.urdfs) // max_objects)][:max_objects]
            out = []
            for u in pick:
                b = w.load_urdf(u, Transform(), scale=0.9 * self.global_scale)
                lo, hi = w.get_aabb(b.uid)
                out.append(float(np.max(hi - lo)))
            return np.asarray(out)
        finally:
            w.close()

    def choose(self, rng: np.random.Generator, n: int) -> list[Path]:
        idx = rng.integers(0, len(self.urdfs), size=n)
        return [self.urdfs[i] for i in idx]


def is_urdf_file(path: Path) -> bool:
    """Whether ``path`` parses as a URDF: XML with a ``robot`` root that has a link."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return False
    return root.tag == "robot" and root.find("link") is not None


def _from_dir(
    name: str, folder: Path, *, global_scale: float = 1.0, description: str = "", select=None
) -> ObjectSet:
    if not folder.is_dir():
        raise ObjectSetError(f"object set {name!r}: {folder} is not a directory")
    urdfs = sorted(folder.glob("*.urdf"))
    if select is not None:
        urdfs = [u for u in urdfs if select(u)]
    valid = tuple(u for u in urdfs if is_urdf_file(u))
    if not valid:
        raise ObjectSetError(f"object set {name!r}: no loadable URDF file in {folder}")
    return ObjectSet(name, valid, global_scale, description)


def _random_set(split: str) -> ObjectSet:
    root = Path(pybullet_data.getDataPath()) / "random_urdfs"
    if not root.is_dir():
        raise ObjectSetError(f"pybullet_data has no random_urdfs folder at {root}")
    urdfs: list[Path] = []
    for d in sorted(root.iterdir()):
        if not d.name.isdigit():
            continue
        is_test = int(d.name) % 5 == 0
        if is_test == (split == "test"):
            urdfs.extend(u for u in sorted(d.glob("*.urdf")) if is_urdf_file(u))
    if not urdfs:
        raise ObjectSetError(f"no URDF in {root}")
    return ObjectSet(
        f"random/{split}",
        tuple(urdfs),
        0.5,
        f"pybullet_data random_urdfs, {split} split (id % 5 {'==' if split == 'test' else '!='} 0), x0.5",
    )


def original_urdfs_dir() -> Path:
    """The original release's ``urdfs`` folder: ``$VGN_ORIGINAL_URDFS``, else
    ``../shared/vgn-data/urdfs`` beside the checkout."""
    env = os.environ.get("VGN_ORIGINAL_URDFS")
    return Path(env).expanduser() if env else REPO_DIR.parent / "shared" / "vgn-data" / "urdfs"


def _original_set(kind: str, part: str) -> ObjectSet:
    from vgn.heldout import heldout_names

    held = heldout_names()
    folder = original_urdfs_dir() / kind / "train"
    if not folder.is_dir():
        raise ObjectSetError(
            f"object set 'original/{kind}/{part}': {folder} is missing (the original release's "
            f"objects; set VGN_ORIGINAL_URDFS to its urdfs folder)"
        )
    keep = part == "heldout"
    return _from_dir(
        f"original/{kind}/{part}",
        folder,
        description=(
            f"the original release's {kind}/train, "
            + ("the held-out fifth: never trained on" if keep else "without the held-out fifth")
        ),
        select=lambda u: (u.stem in held) == keep,
    )


REGISTRY = {
    "blocks": lambda: _from_dir(
        "blocks",
        SCENES_DIR / "blocks",
        global_scale=1.67,
        description="primitive shapes of our own (cuboids, cylinders, prisms), x1.67",
    ),
    "everyday/train": lambda: _from_dir(
        "everyday/train",
        SCENES_DIR / "everyday" / "train",
        description="procedural everyday objects, train split",
    ),
    "everyday/test": lambda: _from_dir(
        "everyday/test",
        SCENES_DIR / "everyday" / "test",
        description="procedural everyday objects, test split",
    ),
    "random/train": lambda: _random_set("train"),
    "random/test": lambda: _random_set("test"),
    "original/pile/fit": lambda: _original_set("pile", "fit"),
    "original/pile/heldout": lambda: _original_set("pile", "heldout"),
    "original/packed/fit": lambda: _original_set("packed", "fit"),
    "original/packed/heldout": lambda: _original_set("packed", "heldout"),
}


@lru_cache(maxsize=64)
def _get(name: str) -> ObjectSet:
    if name in REGISTRY:
        return REGISTRY[name]()
    path = Path(name).expanduser()
    if path.exists():
        # The original's blocks folder gets the original's blocks scale.
        scale = 1.67 if path.resolve().name == "blocks" else 1.0
        return _from_dir(str(path), path.resolve(), global_scale=scale, description=f"URDF folder {path}")
    known = ", ".join(REGISTRY)
    raise ObjectSetError(f"unknown object set {name!r}: not one of [{known}] and not an existing folder")


def get_object_set(name: str | Path) -> ObjectSet:
    """Look up a registered set by name, or load a folder of URDFs by path."""
    return _get(str(name))


def list_object_sets() -> list[ObjectSet]:
    out = []
    for name in REGISTRY:
        try:
            out.append(get_object_set(name))
        except ObjectSetError:
            pass
    return out
