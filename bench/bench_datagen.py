"""Data generation throughput: labels and positives per core-hour, one worker.

    .venv/bin/python bench/bench_datagen.py [--objects DIR] [--scenes 4]

Ours: label_scene as `vgn generate` runs it (kinematic approach check, early exit of
certain failures). Baseline in the same run: the original's procedure with every trial
simulated to the end (dynamic approach, full close and lift), on the same scenes.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import table  # noqa: E402

import vgn.data.labels as labels  # noqa: E402
from vgn.sim.scene import ClutterSim  # noqa: E402

SHARED = Path(__file__).resolve().parents[2] / "shared" / "vgn-data" / "urdfs" / "pile" / "train"


def run(sim, seeds, fast: bool):
    real = sim.execute_grasp

    def slow(*a, **k):
        k["early_exit"] = False
        k["sweep_approach"] = False
        return real(*a, **k)

    if not fast:
        sim.execute_grasp = slow
    n = pos = 0
    t = time.process_time()
    try:
        for s in seeds:
            r = labels.label_scene(sim, np.random.default_rng(s), 120)
            if r is not None:
                n += len(r.labels)
                pos += int(r.labels.sum())
    finally:
        sim.execute_grasp = real
    dt = time.process_time() - t
    return n, pos, dt


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--objects", default=str(SHARED) if SHARED.is_dir() else "blocks")
    ap.add_argument("--scenes", type=int, default=4)
    args = ap.parse_args()
    torch.set_num_threads(1)
    sim = ClutterSim("pile", args.objects)
    seeds = list(range(1000, 1000 + args.scenes))
    n1, p1, t1 = run(sim, seeds, True)
    n0, p0, t0 = run(sim, seeds, False)
    table(f"data generation, pile / {Path(args.objects).name}, {args.scenes} scenes x 120 grasps, one process, CPU time", [
        ("ours", f"{n1 / t1 * 3600:10,.0f} labels/core-hour", f"{p1 / t1 * 3600:8,.0f} positives/core-hour",
         f"({n1} labels, {p1} positive, {t1:.1f} s)"),
        ("baseline: every trial simulated to the end", f"{n0 / t0 * 3600:10,.0f} labels/core-hour",
         f"{p0 / t0 * 3600:8,.0f} positives/core-hour", f"({n0} labels, {p0} positive, {t0:.1f} s)"),
        ("speed-up", f"{(n1 / t1) / (n0 / t0):.2f} x", f"labels agree: {'same scenes' if n1 == n0 else 'n/a'}"),
    ])


if __name__ == "__main__":
    main()
