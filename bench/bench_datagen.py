"""Data generation throughput: labels and positives per core-hour, one worker.

    .venv/bin/python bench/bench_datagen.py [--objects DIR] [--scenes 4]

Ours: label_scene as `vgn generate` runs it (kinematic approach checks, early exit of
certain failures, only the yaws that can change the result simulated, and the objects a
trial cannot reach left out of its physics). Baseline in the same run: the original's
procedure, all six yaws of every grasp simulated to the end (dynamic approach, full close
and lift), on the same scenes and grasp points; the table also says how many of the labels
agree. Two more rows size what leaving objects out changes: ours with every object
simulated (``isolate=False``), and the same with the solver's convergence tolerance
tightened from 1e-7 to 1e-9 (``solverResidualThreshold``: physics at least as accurate), so
that its disagreement, the labels' sensitivity to the solver's tolerance, is the scale to
read the other against. Agreement counts labels, and among grasp points positive in both
rows, stored widths more than 1 mm apart.

``--physics NAME=VALUE ...`` adds a row for each PyBullet engine parameter given (for
example ``numSolverIterations=50`` or ``solverResidualThreshold=1e-3``): ours with that
parameter set for the grasp trials only (each scene is still made with the default
physics, so the scenes and grasp points are the same), and how many of its labels agree
with ours at the default. They change the physics FACTS.md fixes; the rows are there to
size what such a change would buy.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import torch
from scipy import signal

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import table  # noqa: E402

import vgn.data.labels as labels  # noqa: E402
from vgn.data.trials import GraspTrials  # noqa: E402
from vgn.geometry import Rotation, Transform  # noqa: E402
from vgn.sim.execution import execute_grasp  # noqa: E402
from vgn.sim.scene import ClutterSim  # noqa: E402

SHARED = Path(__file__).resolve().parents[2] / "shared" / "vgn-data" / "urdfs" / "pile" / "train"


def original_evaluate(trials, state, position, normal, n_yaws=labels.N_YAWS, **_):
    """The original's evaluation of a grasp point: every yaw simulated to the end."""
    sim = trials.sim
    R = labels.grasp_frame(normal)
    yaws = np.linspace(0.0, np.pi, n_yaws)
    outcomes, widths = [], []
    for yaw in yaws:
        sim.world.restore_state(state)
        res = execute_grasp(
            sim, Transform(R * Rotation.from_euler("z", yaw), position), allow_contact=False, remove=False
        )
        outcomes.append(res.success)
        widths.append(res.width)
    s = np.asarray(outcomes, dtype=float)
    if s.sum() == 0:
        return R * Rotation.from_euler("z", yaws[-1]), sim.gripper.max_opening_width, 0, n_yaws
    peaks, props = signal.find_peaks(np.r_[0.0, s, 0.0], height=1, width=1)
    i = peaks[np.argmax(props["widths"])] - 1
    return R * Rotation.from_euler("z", yaws[i]), float(widths[i]), 1, n_yaws


def run(trials, seeds, fast: bool, physics: dict | None = None, isolate: bool = True):
    sim = trials.sim
    real, reset = labels.evaluate_grasp_point, sim.reset
    if not fast:
        labels.evaluate_grasp_point = original_evaluate
    if physics:
        default = {"numSolverIterations": sim.world.solver_iterations, "solverResidualThreshold": 1e-7}

        def reset_then_set(*a, **kw):
            sim.world.p.setPhysicsEngineParameter(**default)
            reset(*a, **kw)
            sim.world.p.setPhysicsEngineParameter(**physics)

        sim.reset = reset_then_set
    out = []
    t = time.process_time()
    try:
        for s in seeds:
            r = labels.label_scene(trials, np.random.default_rng(s), 120, isolate=isolate)
            if r is not None:
                out.append((r.labels, r.widths))
    finally:
        labels.evaluate_grasp_point = real
        sim.reset = reset
        if physics:
            sim.world.p.setPhysicsEngineParameter(**default)
    dt = time.process_time() - t
    lab = np.concatenate([o[0] for o in out]) if out else np.zeros(0, np.uint8)
    wid = np.concatenate([o[1] for o in out]) if out else np.zeros(0, np.float32)
    return (lab, wid), dt


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--objects", default=str(SHARED) if SHARED.is_dir() else "blocks")
    ap.add_argument("--scenes", type=int, default=4)
    ap.add_argument(
        "--physics",
        nargs="*",
        default=[],
        metavar="NAME=VALUE",
        help="extra rows: ours with a PyBullet engine parameter changed for the grasp trials",
    )
    args = ap.parse_args()
    variants = []
    for item in args.physics:
        name, _, value = item.partition("=")
        if not value:
            ap.error(f"--physics {item!r}: expected NAME=VALUE, e.g. numSolverIterations=50")
        variants.append((item, {name: int(value) if name == "numSolverIterations" else float(value)}))
    torch.set_num_threads(1)
    trials = GraspTrials(ClutterSim("pile", args.objects))
    seeds = list(range(1000, 1000 + args.scenes))
    (l1, w1), t1 = run(trials, seeds, True)
    iso = dict(trials.isolation)
    (l0, w0), t0 = run(trials, seeds, False)
    (l2, w2), t2 = run(trials, seeds, True, isolate=False)
    (l3, w3), t3 = run(trials, seeds, True, {"solverResidualThreshold": 1e-9}, isolate=False)
    n1, p1, n0, p0 = len(l1), int(l1.sum()), len(l0), int(l0.sum())

    def agree(a: tuple, b: tuple, name: str) -> str:
        (la, wa), (lb, wb) = a, b
        if len(la) != len(lb):
            return "n/a"
        both = (la == 1) & (lb == 1)
        far = int(np.sum(np.abs(wa - wb)[both] > 1e-3))
        return (
            f"{np.mean(la == lb) * 100:.1f} % of labels as {name} ({int(np.sum(la != lb))} differ; "
            f"widths > 1 mm apart: {far} of {int(both.sum())})"
        )

    def row(name: str, lw: tuple, tv: float, note: str) -> tuple:
        lv = lw[0]
        return (
            name,
            f"{len(lv) / tv * 3600:10,.0f} labels/core-hour",
            f"{int(lv.sum()) / tv * 3600:8,.0f} positives/core-hour",
            f"{(len(lv) / tv) / (n1 / t1):.2f} x ours, {note}",
        )

    rows = [
        row("ours, every object simulated", (l2, w2), t2, agree((l2, w2), (l1, w1), "ours")),
        row(
            "ours, every object simulated, solver tolerance 1e-9 (scale)",
            (l3, w3),
            t3,
            agree((l3, w3), (l2, w2), "the row above"),
        ),
    ]
    for item, physics in variants:
        lw, tv = run(trials, seeds, True, physics)
        rows.append(row(f"ours, {item}", lw, tv, agree(lw, (l1, w1), "ours")))
    table(
        f"data generation, pile / {Path(args.objects).name}, {args.scenes} scenes x 120 grasps, one process, CPU time",
        [
            (
                "ours",
                f"{n1 / t1 * 3600:10,.0f} labels/core-hour",
                f"{p1 / t1 * 3600:8,.0f} positives/core-hour",
                f"({n1} labels, {p1} positive, {t1:.1f} s; objects left out of {iso['closes']} closes and "
                f"{iso['lifts_alone']} lifts, {iso['run_again']} trials run again in full)",
            ),
            (
                "baseline: every trial simulated to the end",
                f"{n0 / t0 * 3600:10,.0f} labels/core-hour",
                f"{p0 / t0 * 3600:8,.0f} positives/core-hour",
                f"({n0} labels, {p0} positive, {t0:.1f} s)",
            ),
            ("speed-up", f"{(n1 / t1) / (n0 / t0):.2f} x", agree((l1, w1), (l0, w0), "the baseline")),
            *rows,
        ],
    )


if __name__ == "__main__":
    main()
