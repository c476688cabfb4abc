"""Planning time (network + post-processing + collision check), the slider path, and
fusion, at batch 1 on 40^3, for each arithmetic and each planner, in the same run.

    .venv/bin/python bench/bench_planning.py [--checkpoint CKPT] [--scenes 5] [--threads 2]
        [--repeats 15] [--bf16-repeats N] [--giga ../shared/reference/giga/giga_pile.pt]

Rows, all with the detection defaults (DetectionParams(): the collision check included)
unless said: the network in the arithmetic the product picks on this CPU (vgn.precision: bf16
+ channels_last_3d only where oneDNN runs bf16 natively and it measures faster), then each
path forced (bf16 + channels_last_3d; fp32); GIGA (vgn.planners.giga, fp32) on the 40³ and 60³
query grids, where its released checkpoint is (``--giga``); the antipodal baseline planner; and the baseline
measured in the same run, the plain fp32 layers (ConvNet.forward: the heads as three
convolutions, nothing folded) with the detection defaults and with the original's settings
(vgn.params.ORIGINAL: no collision check), as the original ran, and the original's Python
loop for grid extraction.
The chosen path must never be slower than plain fp32 (issue 31). Where bf16 is emulated (a CPU
without AVX512_BF16 or AMX) one bf16 pass takes tens of seconds: ``--bf16-repeats`` (default:
the repeats, or 2 there) bounds it. The collision check is also timed alone, on the scene's
candidates and on 100 of them.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import table, timeit  # noqa: E402

from vgn.collision import check_grasps, occupied_points  # noqa: E402
from vgn.detection import Detector  # noqa: E402
from vgn.network import load_network  # noqa: E402
from vgn.params import ORIGINAL, DetectionParams  # noqa: E402
from vgn.paths import DEFAULT_CHECKPOINT  # noqa: E402
from vgn.planners import Scan  # noqa: E402
from vgn.planners.antipodal import AntipodalPlanner  # noqa: E402
from vgn.planners.vgn import VGNPlanner  # noqa: E402
from vgn.precision import bf16_supported  # noqa: E402
from vgn.sim.scene import ClutterSim  # noqa: E402
from vgn.tsdf import TSDFVolume, fuse, fuse_grid  # noqa: E402


def loop_grid(vol: TSDFVolume) -> np.ndarray:
    """The original's grid extraction: a Python loop over the voxel point cloud."""
    cloud = vol._volume.extract_voxel_point_cloud()
    pts, d = np.asarray(cloud.points), np.asarray(cloud.colors)[:, 0]
    g = np.zeros((1, 40, 40, 40), np.float32)
    for p, v in zip(pts, d):
        i, j, k = np.floor(p / vol.voxel_size).astype(int)
        g[0, i, j, k] = v
    return g


class PlainLayers:
    """The network as it ran before the folded path: its plain layers (``ConvNet.forward``, the
    heads as three convolutions), fp32: the baseline each fast path is measured against."""

    def __init__(self, net) -> None:
        self.net = net

    def __getattr__(self, name):
        return getattr(self.net, name)

    def precision_for(self, fast):
        return "fp32"

    @torch.no_grad()
    def predict(self, grid, *, fast=None):
        q, r, w = self.net(torch.from_numpy(np.asarray(grid, np.float32).reshape(1, 1, *grid.shape[-3:])))
        return q[0, 0].numpy(), r[0].numpy(), w[0, 0].numpy()


class PlainGIGA:
    """GIGA's network on an R³ query grid as it ran before (issue 40): the voxel features
    scattered onto the planes by scatter_mean, every decoder layer at each of the R³ points;
    ``fast`` the path the planner runs now (GIGANet.encode, GIGANet.decode_grid)."""

    def __init__(self, net, resolution: int) -> None:
        from vgn.planners.giga_net import query_points

        self.net, self.r, self.points = net, resolution, query_points(resolution)

    @torch.no_grad()
    def plain(self, grid) -> torch.Tensor:
        from vgn.planners.giga_net import PLANE_RESOLUTION, PLANES, _normalize, scatter_mean

        enc = self.net.encoder
        f = torch.relu(
            enc.conv_in(torch.from_numpy(np.asarray(grid, np.float32).reshape(1, 1, *grid.shape[-3:])))
        )
        flat, p = f.reshape(1, f.shape[1], -1), enc.voxel_points(f.shape[-1])[None]
        planes = {}
        for name in PLANES:
            cell = (_normalize(p, name) * PLANE_RESOLUTION).long()
            index = cell[..., 0] + PLANE_RESOLUTION * cell[..., 1]
            fea = scatter_mean(flat, index, PLANE_RESOLUTION**2).reshape(
                1, -1, PLANE_RESOLUTION, PLANE_RESOLUTION
            )
            planes[name] = enc.unet(fea)
        return self.net.decode(self.points, planes)[0]

    @torch.no_grad()
    def fast(self, grid) -> torch.Tensor:
        planes = self.net.encode(torch.from_numpy(np.asarray(grid, np.float32).reshape(1, *grid.shape[-3:])))
        return self.net.decode_grid(self.r, planes)[0]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", default=str(DEFAULT_CHECKPOINT))
    ap.add_argument("--scenes", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--bf16-repeats", type=int, help="repeats of the forced bf16 path (default: see above)")
    ap.add_argument(
        "--giga",
        default=str(Path(__file__).resolve().parents[2] / "shared" / "reference" / "giga" / "giga_pile.pt"),
        help="GIGA's released checkpoint (its rows are left out where the file is missing)",
    )
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    bf16_repeats = args.bf16_repeats or (args.repeats if bf16_supported() else 2)
    net = load_network(args.checkpoint)
    sim = ClutterSim("pile", "blocks")
    chosen = net.precision_for(None)
    fast = Detector(VGNPlanner(net), DetectionParams())  # the product's choice
    bf16 = Detector(VGNPlanner(net, fast=True), DetectionParams())
    fp32 = Detector(VGNPlanner(net, fast=False), DetectionParams())
    slow = Detector(VGNPlanner(PlainLayers(net)), ORIGINAL)
    plain = Detector(VGNPlanner(PlainLayers(net)), DetectionParams())
    antipodal = Detector(AntipodalPlanner())
    gigas, giga_nets = {}, []
    if Path(args.giga).is_file():
        from vgn.planners import make_planner

        gigas = {r: Detector(make_planner("giga", args.giga, resolution=r)) for r in (40, 60)}
        giga_nets = [PlainGIGA(gigas[40].planner.net, 40)]  # type: ignore[attr-defined]
    plan_giga: dict[int, list[float]] = {r: [] for r in gigas}
    giga_fast, giga_plain, giga_diff = [], [], []
    plan_fast, plan_bf16, plan_fp32, plan_slow, plan_anti, post, fus, fus_loop, qdiff = ([] for _ in range(9))
    plan_plain, net_fast, net_plain, qdiff_plain = [], [], [], []
    coll, coll100, n_cand = [], [], []
    for s in range(args.scenes):
        sim.reset(5, np.random.default_rng(100 + s))
        depth, views = sim.scan(6)
        fused = fuse_grid(depth, sim.intrinsic, views, size=sim.size)
        grid = fused.grid
        plan_fast.append(np.median(timeit(lambda: fast.detect(grid, 0.3 / 40), args.repeats)))
        plan_bf16.append(np.median(timeit(lambda: bf16.detect(grid, 0.3 / 40), bf16_repeats)))
        plan_fp32.append(np.median(timeit(lambda: fp32.detect(grid, 0.3 / 40), args.repeats)))
        plan_slow.append(np.median(timeit(lambda: slow.detect(grid, 0.3 / 40), args.repeats)))
        plan_plain.append(np.median(timeit(lambda: plain.detect(grid, 0.3 / 40), args.repeats)))
        net_fast.append(np.median(timeit(lambda: net.predict(grid, fast=False), args.repeats)))
        net_plain.append(np.median(timeit(lambda: PlainLayers(net).predict(grid), args.repeats)))
        qdiff_plain.append(
            float(np.abs(net.predict(grid, fast=False)[0] - PlainLayers(net).predict(grid)[0]).max())
        )
        scan = Scan(fused, depth, sim.intrinsic, tuple(views))
        for r, d in gigas.items():
            plan_giga[r].append(
                np.median(
                    timeit(
                        lambda d=d: d.detect_scan(scan, rng=np.random.default_rng(0)),
                        max(3, args.repeats // 3),
                    )
                )
            )
        for g in giga_nets:
            n = max(3, args.repeats // 3)
            giga_fast.append(np.median(timeit(lambda g=g: g.fast(grid), n)))
            giga_plain.append(np.median(timeit(lambda g=g: g.plain(grid), n)))
            giga_diff.append(float((g.fast(grid) - g.plain(grid)).abs().max()))
        plan_anti.append(
            np.median(timeit(lambda: antipodal.detect_scan(scan, rng=np.random.default_rng(0)), args.repeats))
        )
        post.append(
            np.median(timeit(lambda: fast.redetect(DetectionParams(threshold=0.85, sigma=1.5)), args.repeats))
        )
        fast.redetect(DetectionParams())
        assert fast.volumes is not None
        cand = fast.redetect(replace(DetectionParams(), collision="rank"))
        poses = [g.pose for g in cand]
        n_cand.append(len(poses))
        coll.append(
            np.median(timeit(lambda: check_grasps(poses, occupied_points(grid, 0.3 / 40)), args.repeats))
        )
        many = (poses * (100 // max(len(poses), 1) + 1))[:100] if poses else []
        pts = occupied_points(grid, 0.3 / 40)
        coll100.append(np.median(timeit(lambda: check_grasps(many, pts), args.repeats)))
        fus.append(np.median(timeit(lambda: fuse(depth, sim.intrinsic, views).grid(), args.repeats)))
        fus_loop.append(
            np.median(timeit(lambda: loop_grid(fuse(depth, sim.intrinsic, views)), max(3, args.repeats // 3)))
        )
        from vgn.detection import surface_mask

        m = surface_mask(grid)
        assert bf16.volumes is not None and fp32.volumes is not None
        qdiff.append(float(np.abs(bf16.volumes.quality - fp32.volumes.quality)[m].max()))
    pf, ps, p16, p32 = np.median(plan_fast), np.median(plan_slow), np.median(plan_bf16), np.median(plan_fp32)
    table(
        f"planning at batch 1, 40^3, {args.threads} threads, median over {args.scenes} scenes x {args.repeats} "
        f"(bf16 forced: x {bf16_repeats}); bf16 native on this CPU: {bf16_supported()}",
        [
            (f"ours, the arithmetic picked here ({chosen}), scipy post, collision check", f"{pf:7.1f} ms"),
            ("ours, bf16 + channels_last_3d forced", f"{p16:7.1f} ms"),
            ("ours, fp32 forced", f"{p32:7.1f} ms"),
            ("the pick against fp32 (below 1: slower)", f"{p32 / pf:7.2f} x"),
            (
                "ours, the plain fp32 layers (three heads, no folding: the path replaced)",
                f"{np.median(plan_plain):7.1f} ms",
            ),
            ("the pick against the plain layers", f"{np.median(plan_plain) / pf:7.2f} x"),
            ("network alone: folded fp32 (ConvNet.predict)", f"{np.median(net_fast):7.1f} ms"),
            ("network alone: the plain fp32 layers", f"{np.median(net_plain):7.1f} ms"),
            ("max |quality folded - plain|, the whole grid", f"{max(qdiff_plain):.1e}"),
            *[
                (f"GIGA, {r}³ queries (fp32), the defaults", f"{np.median(t):7.1f} ms")
                for r, t in plan_giga.items()
            ],
            *(
                [
                    (
                        "GIGA's network, 40³: planes' first layers sampled at R² places (now)",
                        f"{np.median(giga_fast):7.1f} ms",
                    ),
                    (
                        "GIGA's network, 40³: scatter + decoders at every point (the path replaced)",
                        f"{np.median(giga_plain):7.1f} ms",
                    ),
                    (
                        "GIGA's network: the path replaced against now",
                        f"{np.median(giga_plain) / np.median(giga_fast):7.2f} x",
                    ),
                    ("max |GIGA quality now - replaced|", f"{max(giga_diff):.1e}"),
                ]
                if giga_fast
                else []
            ),
            ("antipodal baseline planner (no network)", f"{np.median(plan_anti):7.1f} ms"),
            ("baseline (the plain fp32 layers, scipy post, the original's settings)", f"{ps:7.1f} ms"),
            ("speed-up of ours over the baseline", f"{ps / pf:7.2f} x"),
            ("max |quality bf16 - fp32| on the surface mask", f"{max(qdiff):.4f}"),
            ("post-processing alone (slider path)", f"{np.median(post):7.2f} ms"),
            (
                f"collision check alone, the scene's candidates (median {np.median(n_cand):.0f}), surface included",
                f"{np.median(coll):7.2f} ms",
            ),
            ("collision check alone, 100 candidates", f"{np.median(coll100):7.2f} ms"),
            ("fuse 6 x 640x480 at 40^3 + grid (vectorised)", f"{np.median(fus):7.1f} ms"),
            ("fuse + grid with the original's Python loop", f"{np.median(fus_loop):7.1f} ms"),
        ],
    )


if __name__ == "__main__":
    main()
