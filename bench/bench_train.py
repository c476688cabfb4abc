"""Training throughput: labels per second, ours vs the one-label-per-sample, dense-head baseline.

    .venv/bin/python bench/bench_train.py [--data DIR ...] [--steps 5] [--threads 2]

Ours: one forward pass per scene, heads only at its labelled voxels, bf16 + channels_last_3d
on CPU, batch of 32 scenes. Baseline (the original's scheme): batch of 32 samples, each one
grid and one label, dense heads, fp32. Both on the same data, in the same run.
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

from vgn.network import ConvNet  # noqa: E402
from vgn.train import augment_scene, collate, load_scenes, scene_loss  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", nargs="+", default=[str(Path.home() / ".cache/vgn/data/pile_train")])
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    scenes = load_scenes(args.data, max_scenes=200)
    rng = np.random.default_rng(0)
    net = ConvNet()
    opt = torch.optim.Adam(net.parameters(), lr=3e-4)

    def ours_step():
        samples = [augment_scene(scenes[i], rng) for i in rng.integers(0, len(scenes), 32)]
        b = collate(samples, "cpu")
        loss, _ = scene_loss(net, b, pos_weight=10.0, width_weight=0.01, channels_last=True, bf16=True)
        opt.zero_grad()
        loss.backward()
        opt.step()
        return len(b["label"])

    def baseline_step():
        samples = []
        for i in rng.integers(0, len(scenes), 32):
            g, idx, q, w, lab = augment_scene(scenes[i], rng)
            k = rng.integers(len(idx))
            samples.append((g, idx[k : k + 1], q[k : k + 1], w[k : k + 1], lab[k : k + 1]))
        b = collate(samples, "cpu")
        qv, rv, wv = net(b["grid"])
        bi, (i, j, k) = b["batch"], b["index"].T
        qual = qv[bi, 0, i, j, k].clamp(1e-6, 1 - 1e-6)
        loss = (
            torch.nn.functional.binary_cross_entropy(qual, b["label"])
            + (
                b["label"]
                * (
                    1
                    - (rv[bi, :, i, j, k] * b["quat"]).sum(1).abs()
                    + 0.01 * (wv[bi, 0, i, j, k] - b["width"]) ** 2
                )
            ).mean()
        )
        opt.zero_grad()
        loss.backward()
        opt.step()
        return 32

    res = {}
    for name, fn in (("ours", ours_step), ("baseline", baseline_step)):
        fn()  # warm-up
        rates = []
        for _ in range(args.steps):
            t = time.perf_counter()
            n = fn()
            rates.append(n / (time.perf_counter() - t))
        res[name] = float(np.median(rates))
    table(
        f"training throughput, {args.threads} threads, median of {args.steps} steps, {len(scenes)} scenes",
        [
            ("ours (scene batches of 32, sparse heads, bf16)", f"{res['ours']:9.1f} labels/s"),
            ("baseline (32 single-label samples, dense heads, fp32)", f"{res['baseline']:9.1f} labels/s"),
            ("ratio", f"{res['ours'] / res['baseline']:9.1f} x"),
        ],
    )


if __name__ == "__main__":
    main()
