"""The shipped checkpoint's quality gate: our clutter-removal benchmark for a checkpoint
beside the original one, over several seeds, with the verdict.

    .venv/bin/python bench/gate.py [--checkpoint checkpoints/vgn_ours.pt]
        [--reference ../shared/reference/vgn_conv.pth] [--seeds 1 2] [--out runs/gate]
        [--workers 2] [--rounds 100] [--held-out-rounds 50]

The gate rows (5 objects, ε 0.9, strategy random, 6 views, ``--rounds`` rounds): pile of
blocks, pile of pile/train objects, packed packed/train objects (from ../shared/vgn-data),
plus a pile of our held-out everyday/test objects (``--held-out-rounds``; 0 leaves it out),
reported but not part of the verdict. Each run is a ``vgn benchmark`` output directory
``OUT/<tag>_s<seed>_<row>``; a run whose summary.json is there with the same checkpoint
(sha256) and settings is read, not run again, so a stopped gate resumes.

The verdict is the gate's: over the gate rows and all seeds, the checkpoint's mean success
rate and mean percent cleared must each match or beat the reference's. One seed of 100 rounds
moves by up to 10 points on pile/train, so judge on two seeds or more.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from vgn.benchmark import BenchmarkConfig, run_benchmark  # noqa: E402
from vgn.network import file_sha256  # noqa: E402

SHARED = REPO.parent / "shared"
URDFS = SHARED / "vgn-data" / "urdfs"
#: (row name, scene kind, object set)
GATE_ROWS = [
    ("blocks", "pile", str(URDFS / "blocks")),
    ("pile", "pile", str(URDFS / "pile" / "train")),
    ("packed", "packed", str(URDFS / "packed" / "train")),
]
HELD_OUT_ROW = ("everyday", "pile", "everyday/test")
#: the settings of a run that must match for its summary to be reused
_SAME = ("scene", "objects", "rounds", "seed", "objects_per_round", "threshold", "sigma", "strategy", "views")


def run_row(
    tag: str, checkpoint: str, sha: str, row: tuple, seed: int, rounds: int, out: Path, workers: int
) -> tuple[dict, bool]:
    """The summary of one run, and whether it was reused from ``out``."""
    name, scene, objects = row
    cfg = BenchmarkConfig(
        checkpoint=checkpoint,
        out=str(out / f"{tag}_s{seed}_{name}"),
        scene=scene,
        objects=objects,
        rounds=rounds,
        seed=seed,
        workers=workers,
        progress=False,
        save_attempts=False,
    )
    summary_path = Path(cfg.out) / "summary.json"
    if summary_path.is_file():
        try:
            old = json.loads(summary_path.read_text())
            want = vars(cfg)
            if old.get("checkpoint_sha256") == sha and all(old["config"].get(k) == want[k] for k in _SAME):
                return old, True
        except (ValueError, KeyError, TypeError):
            pass  # unreadable or from another version: run it again
    return run_benchmark(cfg, print_table=False), False


def mean(summaries: list[dict]) -> tuple[float, float]:
    n = len(summaries)
    return (sum(s["success_rate"] for s in summaries) / n, sum(s["percent_cleared"] for s in summaries) / n)


def verdict(ours: list[dict], reference: list[dict]) -> tuple[bool, str]:
    """Whether ``ours`` matches or beats ``reference`` on mean success and mean cleared (the
    gate rows of every seed, one summary each), and a sentence saying so."""
    (s, c), (rs, rc) = mean(ours), mean(reference)
    parts = [
        f"success {s:.1f} against {rs:.1f} ({'met' if s >= rs else 'not met'})",
        f"cleared {c:.1f} against {rc:.1f} ({'met' if c >= rc else 'not met'})",
    ]
    ok = s >= rs and c >= rc
    return ok, f"gate {'MET' if ok else 'NOT MET'} over {len(ours)} runs: " + "; ".join(parts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--checkpoint", default=str(REPO / "checkpoints" / "vgn_ours.pt"))
    ap.add_argument(
        "--reference",
        default=str(SHARED / "reference" / "vgn_conv.pth"),
        help="the checkpoint to compare with; left out when the file is missing",
    )
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--out", default=str(REPO / "runs" / "gate"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=100)
    ap.add_argument("--held-out-rounds", type=int, default=50)
    args = ap.parse_args(argv)
    if not URDFS.is_dir():
        print(f"gate: {URDFS} is missing (the gate rows use ../shared's object sets)", file=sys.stderr)
        return 2
    out = Path(args.out)
    runs = [("ours", args.checkpoint)]
    if Path(args.reference).is_file():
        runs.append(("reference", args.reference))
    else:
        print(f"gate: no reference checkpoint at {args.reference}; ours alone, no verdict", file=sys.stderr)
    rows = list(GATE_ROWS) + ([HELD_OUT_ROW] if args.held_out_rounds > 0 else [])
    results: dict[tuple, dict] = {}
    for tag, ckpt in runs:
        sha = file_sha256(ckpt)
        for seed in args.seeds:
            for row in rows:
                rounds = args.held_out_rounds if row is HELD_OUT_ROW else args.rounds
                summary, reused = run_row(tag, ckpt, sha, row, seed, rounds, out, args.workers)
                results[(tag, seed, row[0])] = summary
                print(
                    f"{tag:9s} seed {seed} {row[0]:8s} {summary['success_rate']:5.1f} / "
                    f"{summary['percent_cleared']:5.1f}{'  (reused)' if reused else ''}",
                    flush=True,
                )

    tags = [t for t, _ in runs]
    print("\n| row | seed | " + " | ".join(tags) + " |")
    print("| --- | --- |" + " --- |" * len(tags))
    for row in rows:
        for seed in args.seeds:
            cells = [
                f"{results[(t, seed, row[0])]['success_rate']:.1f} / {results[(t, seed, row[0])]['percent_cleared']:.1f}"
                for t in tags
            ]
            print(
                f"| {row[0]}{' (held out)' if row is HELD_OUT_ROW else ''} | {seed} | "
                + " | ".join(cells)
                + " |"
            )
    gate = {t: [results[(t, seed, r[0])] for seed in args.seeds for r in GATE_ROWS] for t in tags}
    cells = [f"{m[0]:.1f} / {m[1]:.1f}" for m in (mean(gate[t]) for t in tags)]
    print("| **mean of the gate rows** | all | " + " | ".join(cells) + " |\n")
    if "reference" in gate:
        ok, text = verdict(gate["ours"], gate["reference"])
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
