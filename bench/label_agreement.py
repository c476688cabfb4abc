"""Do the labels mean what the benchmark's execution does? Each labelled grasp of a dataset,
executed again from its scene as the benchmark executes grasps.

    .venv/bin/python bench/label_agreement.py DATASET [--scenes 20] [--seed 0]

For ``--scenes`` scenes of the dataset (drawn with ``--seed``), each scene is rebuilt from its
shard's metadata (the objects' poses the labels were made in) and every labelled grasp (its
stored yaw and position) is executed twice from that scene: with the benchmark's rule
(:func:`vgn.sim.execution.execute_grasp`, contacts on the approach allowed) and with the
data-generation rule (a contact on the approach fails), both with the full physics (no
isolation, no early exit). It prints how often each succeeds for the positive and the
negative labels: a positive label that fails in the benchmark's execution is a label more
lenient than the test.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from vgn.data.generate import read_manifest, read_shard  # noqa: E402
from vgn.geometry import Rotation, Transform  # noqa: E402
from vgn.sim.execution import execute_grasp  # noqa: E402
from vgn.sim.scene import ClutterSim  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dataset", type=Path)
    ap.add_argument("--scenes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    cfg = read_manifest(args.dataset)["config"]
    shards = sorted((args.dataset / "shards").glob("shard_*.npz"))
    rng = np.random.default_rng(args.seed)
    picks = [(f, i) for f in shards for i in range(cfg.get("scenes_per_shard", 4))]
    picks = [picks[k] for k in rng.permutation(len(picks))[: args.scenes]]
    sim = ClutterSim(cfg["scene"], cfg["objects"])
    counts = {(lab, rule): [0, 0] for lab in (0, 1) for rule in ("benchmark", "generation")}
    try:
        for f, i in picks:
            s = read_shard(f)
            scenes = s["meta"]["scenes"]
            if i >= len(scenes):
                continue
            doc = scenes[i]["scene"]
            for k in np.flatnonzero(s["scene_index"] == i):
                T = Transform(Rotation.from_quat(s["orientations"][k]), s["positions"][k].astype(np.float64))
                lab = int(s["labels"][k])
                for rule, allow in (("benchmark", True), ("generation", False)):
                    sim.set_state(doc)
                    res = execute_grasp(sim, T, allow_contact=allow, remove=False)
                    counts[(lab, rule)][0] += int(res.success)
                    counts[(lab, rule)][1] += 1
    finally:
        sim.close()
    print(f"{args.dataset.name}: {len(picks)} scenes ({cfg['scene']}, {cfg['objects']})\n")
    print("| label | executions | succeed, benchmark's rule | succeed, generation's rule |")
    print("| --- | --- | --- | --- |")
    for lab in (1, 0):
        (sb, nb), (sg, ng) = counts[(lab, "benchmark")], counts[(lab, "generation")]
        print(
            f"| {'positive' if lab else 'negative'} | {nb} | {sb} ({100 * sb / max(nb, 1):.1f} %) | "
            f"{sg} ({100 * sg / max(ng, 1):.1f} %) |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
