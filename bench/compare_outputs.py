"""Compare two folders made by bench/behaviour_check.sh: the benchmark records (timings
aside), their attempt payloads, and the dataset shards, array for array.

    .venv/bin/python bench/compare_outputs.py BEFORE AFTER [--atol A]

Records and payloads equal bit for bit pass; with ``--atol`` the benchmark's numbers may also
differ by at most A where everything else (outcomes, counts, names, every other value) is the
same, and the largest difference is printed (a change that computes the network's outputs in
another order, equal within float rounding, moves its qualities by ~1e-7).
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


def _largest_difference(x, y) -> float:
    """The largest difference between the numbers of two JSON values of the same shape, or inf
    where anything else differs (a key, a length, a string, a bool, a number for a non-number)."""
    if isinstance(x, dict) and isinstance(y, dict):
        if x.keys() != y.keys():
            return float("inf")
        return max((_largest_difference(x[k], y[k]) for k in x), default=0.0)
    if isinstance(x, list) and isinstance(y, list):
        if len(x) != len(y):
            return float("inf")
        return max((_largest_difference(u, v) for u, v in zip(x, y)), default=0.0)
    numbers = (int, float)
    if (
        isinstance(x, numbers)
        and isinstance(y, numbers)
        and not isinstance(x, bool)
        and not isinstance(y, bool)
    ):
        return abs(float(x) - float(y))
    return 0.0 if x == y else float("inf")


def _arrays_close(u: np.ndarray, v: np.ndarray, atol: float) -> bool:
    if u.shape != v.shape or u.dtype != v.dtype:
        return False
    if u.dtype.kind in "fc":
        return bool(np.allclose(u, v, atol=atol, rtol=0, equal_nan=True))
    return bool(np.array_equal(u, v))


def main() -> int:
    args = sys.argv[1:]
    atol = 0.0
    if "--atol" in args:
        i = args.index("--atol")
        atol = float(args[i + 1])
        del args[i : i + 2]
    a, b = Path(args[0]), Path(args[1])
    ok = True
    for bench in ("bench_pile", "bench_packed"):
        for name in ("attempts.jsonl", "rounds.jsonl"):
            ra, rb = _records(a / bench / name), _records(b / bench / name)
            largest = _largest_difference(ra, rb)
            ok &= ra == rb or largest <= atol
            print(
                f"{bench}/{name}: {len(ra)} vs {len(rb)} records, equal: {ra == rb}"
                + ("" if ra == rb else f"; largest difference {largest:.2g} (allowed {atol:g})")
            )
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
            if not (b / bench / "attempts" / npz.name).is_file():
                ok = False
                print(f"{bench}/attempts/{npz.name}: only in {a}")
                continue
            with np.load(npz) as za, np.load(b / bench / "attempts" / npz.name) as zb:
                same = za.files == zb.files and all(_arrays_close(za[k], zb[k], atol) for k in za.files)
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
