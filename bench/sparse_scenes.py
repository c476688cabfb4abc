"""How confident checkpoints are on sparse piles: the same fresh scans for each checkpoint.

For piles of 1, 2 and 5 objects (benchmark scans: 6 views on the circle), the share of
scenes where no grasp reaches ε, the median number of detections, the median of the
highest post-processed quality (with σ and without smoothing) and the median number of
voxels above ε. It takes about a minute. On the checkpoints benchmarked so far it put those
that clear clearly fewer objects than the original checkpoint below it, but it did not
separate checkpoints whose mean cleared differ by 3-4 points: a screen, not a benchmark.

    python bench/sparse_scenes.py --checkpoint checkpoints/vgn_ours.pt ../shared/reference/vgn_conv.pth
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import table  # noqa: E402

from vgn.detection import process, select, surface_mask  # noqa: E402
from vgn.network import load_network  # noqa: E402
from vgn.params import DetectionParams  # noqa: E402
from vgn.sim.execution import execute_grasp  # noqa: E402
from vgn.sim.scene import ClutterSim  # noqa: E402
from vgn.tsdf import fuse_grid  # noqa: E402
from vgn.volumes import predict  # noqa: E402

SHARED = Path(__file__).resolve().parents[2] / "shared" / "vgn-data" / "urdfs" / "pile" / "train"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", nargs="+", required=True)
    ap.add_argument("--objects", default=str(SHARED) if SHARED.is_dir() else "blocks")
    ap.add_argument("--scenes", type=int, default=20, help="scenes per pile size")
    ap.add_argument("--sizes", type=int, nargs="+", default=[1, 2, 5])
    ap.add_argument("--threshold", type=float, default=0.9)
    ap.add_argument(
        "--execute",
        action="store_true",
        help="also execute each checkpoint's best grasp (any quality) in the benchmark's way",
    )
    args = ap.parse_args()
    torch.set_num_threads(1)
    names = [Path(c).name for c in args.checkpoint]
    if len(set(names)) < len(names):  # same file names: label them by their paths
        names = list(args.checkpoint)
    nets = {name: load_network(c) for name, c in zip(names, args.checkpoint)}
    sim = ClutterSim("pile", args.objects)
    smoothed, raw = (
        DetectionParams(threshold=args.threshold),
        DetectionParams(threshold=args.threshold, sigma=0.0),
    )
    best_params = DetectionParams(threshold=0.0, strategy="quality", top_k=1)
    rows: dict[str, list] = {k: [] for k in nets}
    tried: dict[str, list] = {k: [] for k in nets}
    for n in args.sizes:
        for s in range(args.scenes):
            sim.reset(n, np.random.default_rng(7000 + 100 * n + s))
            depth, views = sim.scan(6)
            fused = fuse_grid(depth, sim.intrinsic, views, size=sim.size)
            grid = fused.grid
            mask = surface_mask(grid)
            state = sim.world.save_state() if args.execute else None
            for name, net in nets.items():
                vol = predict(net, grid, fused.voxel_size)
                q, q0 = process(vol, smoothed, mask=mask), process(vol, raw, mask=mask)
                found = len(select(vol, q, smoothed, np.random.default_rng(0)))
                rows[name].append((n, found, q.max(), q0.max(), int((q >= args.threshold).sum())))
                if args.execute:
                    best = select(vol, q, best_params)
                    if best and state is not None:
                        sim.world.restore_state(state)
                        res = execute_grasp(sim, best[0], allow_contact=True, remove=False)
                        tried[name].append((n, best[0].quality, res.success, res.reason))
            if state is not None:
                sim.world.restore_state(state)
                sim.world.remove_state(state)
    for n in args.sizes:
        out: list[tuple[str, ...]] = []
        for name in nets:
            r = np.array([x for x in rows[name] if x[0] == n], dtype=float)
            out.append(
                (
                    name,
                    f"no grasp in {int(np.sum(r[:, 1] == 0)):2d}/{len(r)}",
                    f"median detections {np.median(r[:, 1]):4.1f}",
                    f"median max quality {np.median(r[:, 2]):.3f} (unsmoothed {np.median(r[:, 3]):.3f})",
                    f"median voxels >= ε {np.median(r[:, 4]):6.1f}",
                )
            )
        table(
            f"piles of {n} object(s) from {Path(args.objects).name}, ε {args.threshold}, {args.scenes} scans",
            out,
        )
    if args.execute:
        out = []
        for name in nets:
            t = tried[name]
            for lo, hi in ((0.0, args.threshold), (args.threshold, 1.01)):
                sel = [x for x in t if lo <= x[1] < hi]
                ok = sum(bool(x[2]) for x in sel)
                why = Counter(str(x[3]) for x in sel if not x[2])
                out.append(
                    (
                        name,
                        f"best grasp q in [{lo:.2f}, {min(hi, 1.0):.2f})",
                        f"{ok}/{len(sel)} succeeded" + (f" ({ok / len(sel) * 100:.0f} %)" if sel else ""),
                        ", ".join(f"{k} {v}" for k, v in sorted(why.items())),
                    )
                )
        table("each scan's best grasp (any quality), executed as the benchmark does, all pile sizes", out)


if __name__ == "__main__":
    main()
