"""Compare two folders made by bench/behaviour_check.sh: the benchmark records (timings
aside), their attempt payloads, and the dataset shards, array for array.

    .venv/bin/python bench/compare_outputs.py BEFORE AFTER
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np


def _records(path: Path) -> list[dict]:
    out = []
    for line in path.read_text().splitlines():
        rec = json.loads(line)
        rec.pop("timings_ms", None)
        rec.pop("scene_ms", None)
        out.append(rec)
    return out


def main() -> int:
    a, b = Path(sys.argv[1]), Path(sys.argv[2])
    ok = True
    for bench in ("bench_pile", "bench_packed"):
        for name in ("attempts.jsonl", "rounds.jsonl"):
            ra, rb = _records(a / bench / name), _records(b / bench / name)
            ok &= ra == rb
            print(f"{bench}/{name}: {len(ra)} vs {len(rb)} records, equal: {ra == rb}")
        sa, sb = (json.loads((x / bench / "summary.json").read_text()) for x in (a, b))
        same = all(
            sa[k] == sb[k] for k in ("success_rate", "percent_cleared", "attempts", "outcomes", "round_ends")
        )
        ok &= same
        print(
            f"{bench}: success {sa['success_rate']:.1f} / {sb['success_rate']:.1f}, cleared "
            f"{sa['percent_cleared']:.1f} / {sb['percent_cleared']:.1f}, summary equal: {same}"
        )
        for npz in sorted((a / bench / "attempts").glob("*.npz")):
            with np.load(npz) as za, np.load(b / bench / "attempts" / npz.name) as zb:
                same = za.files == zb.files and all(np.array_equal(za[k], zb[k]) for k in za.files)
            if not same:
                ok = False
                print(f"{bench}/attempts/{npz.name}: differs")
    for gen in ("gen_pile", "gen_packed"):
        for shard in sorted((a / gen / "shards").glob("*.npz")):
            with np.load(shard) as za, np.load(b / gen / "shards" / shard.name) as zb:
                same = all(np.array_equal(za[k], zb[k]) for k in za.files if k != "meta")
                ma, mb = json.loads(str(za["meta"])), json.loads(str(zb["meta"]))
                labels = (int(za["labels"].sum()), int(zb["labels"].sum()), len(za["labels"]))
            ma.pop("seconds"), mb.pop("seconds")
            same = same and ma == mb
            ok &= same
            print(f"{gen}/{shard.name}: {labels[0]} / {labels[1]} positives of {labels[2]}, equal: {same}")
    print("ALL EQUAL" if ok else "DIFFERENCES")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
