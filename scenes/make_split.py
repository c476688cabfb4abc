"""Draw the held-out split of the original release's training objects (issue 33).

    python scenes/make_split.py [--urdfs ../shared/vgn-data/urdfs] [--check]

Writes ``scenes/splits/original_family.json``: the objects of ``pile/train`` and
``packed/train`` (``../shared/vgn-data``) that no checkpoint trained from then on may see.
Every packed/train object also stands in pile/train under the same name (the same object,
meshed at another scale), so the draw is over names: a fifth of the 114 packed names and a
fifth of the 189 names only pile/train has, by ``numpy.random.default_rng(SEED)``. A name
held out is held out of both sets. The file names only are committed, never the files.

``--check`` redraws and exits 1 if the committed file differs (the draw is reproducible).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

SEED = 33
FRACTION = 0.2
OUT = Path(__file__).resolve().parent / "splits" / "original_family.json"
DEFAULT_URDFS = Path(__file__).resolve().parents[2] / "shared" / "vgn-data" / "urdfs"


def _names(folder: Path) -> list[str]:
    return sorted(p.stem for p in folder.glob("*.urdf"))


def draw(urdfs: Path) -> dict:
    pile = _names(urdfs / "pile" / "train")
    packed = _names(urdfs / "packed" / "train")
    if not pile or not packed:
        raise SystemExit(f"make_split: no URDFs under {urdfs}/pile/train or {urdfs}/packed/train")
    missing = sorted(set(packed) - set(pile))
    if missing:
        raise SystemExit(f"make_split: packed/train objects not in pile/train: {missing[:5]}")
    pile_only = sorted(set(pile) - set(packed))
    rng = np.random.default_rng(SEED)
    held_packed = sorted(rng.choice(packed, size=round(FRACTION * len(packed)), replace=False).tolist())
    held_pile_only = sorted(
        rng.choice(pile_only, size=round(FRACTION * len(pile_only)), replace=False).tolist()
    )
    held = sorted(held_packed + held_pile_only)
    return {
        "format": "vgn-object-split",
        "version": 1,
        "description": (
            "Objects of the original release's pile/train and packed/train held out of all training "
            "from 2026-12-16 (issue 33); names are URDF stems, held out of both sets."
        ),
        "seed": SEED,
        "fraction": FRACTION,
        "sets": {
            "pile/train": {"objects": len(pile), "heldout": [n for n in held if n in set(pile)]},
            "packed/train": {"objects": len(packed), "heldout": held_packed},
        },
        "heldout": held,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--urdfs", type=Path, default=DEFAULT_URDFS)
    p.add_argument("--check", action="store_true", help="exit 1 if the committed split differs")
    a = p.parse_args(argv)
    split = draw(a.urdfs)
    text = json.dumps(split, indent=1) + "\n"
    if a.check:
        same = OUT.is_file() and OUT.read_text() == text
        print("make_split: the committed split is the draw" if same else "make_split: the split differs")
        return 0 if same else 1
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(text)
    s = split["sets"]
    print(
        f"make_split: {len(s['pile/train']['heldout'])} of {s['pile/train']['objects']} pile/train, "
        f"{len(s['packed/train']['heldout'])} of {s['packed/train']['objects']} packed/train -> {OUT}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
