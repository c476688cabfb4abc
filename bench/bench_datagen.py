"""Data generation throughput: labels and positives per core-hour, one worker, and how the
labels agree with procedure 2's.

    .venv/bin/python bench/bench_datagen.py [--scene pile|packed] [--objects DIR] [--scenes 4]
        [--physics [PHASE:]NAME=VALUE ...] [--skip-original]

Rows, on the same scenes (seeds 1000, 1001, ...) and grasp points:

- ours: label_scene as `vgn generate` runs it (procedure 3: approaches tested without
  stepping the scene, certain failures stopped early, only the yaws that can change the
  result simulated, the objects a trial cannot reach left out of its physics);
- procedure 2: the same with every object simulated (``isolate=False``), the reference of
  the label-agreement rule below;
- the baseline: the original's procedure, all six yaws of every grasp simulated to the end
  (``--skip-original`` leaves it out: it is the slowest row);
- procedure 2 with the solver's convergence tolerance tightened from 1e-7 to 1e-9 (physics
  at least as accurate): its disagreement with procedure 2 is the labels' own sensitivity
  to the solver, the scale to read the others against;
- ``--physics [PHASE:]NAME=VALUE[,NAME=VALUE]`` adds a row for ours with PyBullet engine
  parameters changed (``numSolverIterations=75``, ``solverResidualThreshold=1e-4``) in the
  grasp trials, or only while the fingers close (``close:``) or only during the lift
  (``lift:``); each scene is still made with the default physics, so the scenes and grasp
  points are the same.

Speed is CPU time of one process; the rows run scene by scene in turn, so that a change in
the machine's load while the bench runs weighs on every row alike. Agreement with procedure
2: the share of labels equal, and of the grasps positive in both, the share whose stored
widths are within 1 mm. Only ``numSolverIterations`` and ``solverResidualThreshold`` may be
changed: they are the ones put back after each row. The rule a
change of the trials' physics must meet to become a generator version (RULE_LABELS,
RULE_WIDTHS): 99.5 % and 95 %; each row says whether it does.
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
from vgn.sim.gripper import Gripper  # noqa: E402
from vgn.sim.scene import ClutterSim  # noqa: E402

SHARED = Path(__file__).resolve().parents[2] / "shared" / "vgn-data" / "urdfs"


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


#: the label-agreement rule for a change of the trials' physics (against procedure 2, the same
#: scenes and grasp points): this share of labels equal, and of the grasps positive in both
#: this share with widths within WIDTH_TOLERANCE
RULE_LABELS, RULE_WIDTHS, WIDTH_TOLERANCE = 0.995, 0.95, 1e-3
PHASES = ("trial", "close", "lift")
#: the engine parameters a row may change (run() puts these back to the defaults after each row)
PARAMETERS = ("numSolverIterations", "solverResidualThreshold")


def parse_physics(item: str) -> tuple[str, dict]:
    """``[PHASE:]NAME=VALUE[,NAME=VALUE]``: the PyBullet engine parameters to set in the grasp
    trials (``trial``, the default), or only while the fingers close (``close``) or only
    during the lift (``lift``). Raises ValueError naming what is wrong."""
    phase, _, spec = item.rpartition(":")
    phase = phase or "trial"
    if phase not in PHASES:
        raise ValueError(f"--physics {item!r}: phase {phase!r} is not one of {', '.join(PHASES)}")
    params = {}
    for part in spec.split(","):
        name, _, value = part.partition("=")
        if not name or not value:
            raise ValueError(
                f"--physics {item!r}: expected [PHASE:]NAME=VALUE, e.g. close:numSolverIterations=75"
            )
        if name not in PARAMETERS:
            raise ValueError(f"--physics {item!r}: {name!r} is not one of {', '.join(PARAMETERS)}")
        params[name] = int(value) if name == "numSolverIterations" else float(value)
    return phase, params


def run(trials, seeds, fast: bool, physics: dict | None = None, isolate: bool = True, phase: str = "trial"):
    """Label ``seeds``' scenes (each made with the default physics) and time it (CPU time).
    ``physics``: engine parameters for the grasp trials (``phase`` ``trial``), or only for the
    close or the lift; the defaults are put back after each."""
    sim = trials.sim
    real, reset = labels.evaluate_grasp_point, sim.reset
    close, lift = Gripper.close, Gripper.move_tcp_xyz
    if not fast:
        labels.evaluate_grasp_point = original_evaluate
    default = {"numSolverIterations": sim.world.solver_iterations, "solverResidualThreshold": 1e-7}
    if physics and phase == "trial":

        def reset_then_set(*a, **kw):
            sim.world.p.setPhysicsEngineParameter(**default)
            reset(*a, **kw)
            sim.world.p.setPhysicsEngineParameter(**physics)

        sim.reset = reset_then_set
    elif physics:

        def during(f):
            def g(self, *a, **kw):
                self.world.p.setPhysicsEngineParameter(**physics)
                try:
                    return f(self, *a, **kw)
                finally:
                    self.world.p.setPhysicsEngineParameter(**default)

            return g

        # in a trial the hand's approach is simulated apart (GraspTrials.approach_collision),
        # so move_tcp_xyz is the lift
        setattr(
            Gripper,
            "close" if phase == "close" else "move_tcp_xyz",
            during(close if phase == "close" else lift),
        )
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
        Gripper.close = close  # type: ignore[method-assign]
        Gripper.move_tcp_xyz = lift  # type: ignore[method-assign]
        sim.world.p.setPhysicsEngineParameter(**default)
    dt = time.process_time() - t
    lab = np.concatenate([o[0] for o in out]) if out else np.zeros(0, np.uint8)
    wid = np.concatenate([o[1] for o in out]) if out else np.zeros(0, np.float32)
    return (lab, wid), dt


def agreement(a: tuple, b: tuple) -> tuple[float, float, int, int, int] | None:
    """How row ``a`` agrees with row ``b`` (each (labels, widths) on the same grasp points):
    (share of labels equal, share of the grasps positive in both with widths within
    WIDTH_TOLERANCE, labels that differ, widths farther apart, grasps positive in both)."""
    (la, wa), (lb, wb) = a, b
    if len(la) != len(lb):
        return None
    both = (la == 1) & (lb == 1)
    far = int(np.sum(np.abs(wa - wb)[both] > WIDTH_TOLERANCE))
    n_both = int(both.sum())
    return float(np.mean(la == lb)), 1.0 - far / max(1, n_both), int(np.sum(la != lb)), far, n_both


def describe_agreement(ag, name: str, rule: bool) -> str:
    if ag is None:
        return "n/a (not the same grasp points)"
    labels_equal, widths_within, differ, far, both = ag
    text = (
        f"{labels_equal * 100:.2f} % of labels as {name} ({differ} differ), widths within 1 mm "
        f"{widths_within * 100:.1f} % ({far} of {both} farther)"
    )
    if rule:
        ok = labels_equal >= RULE_LABELS and widths_within >= RULE_WIDTHS
        text += (
            f"; rule ({RULE_LABELS * 100:.1f} % / {RULE_WIDTHS * 100:.0f} %): {'met' if ok else 'NOT met'}"
        )
    return text


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", choices=["pile", "packed"], default="pile")
    ap.add_argument(
        "--objects", help="object set (default: ../shared/vgn-data/urdfs/SCENE/train, else blocks)"
    )
    ap.add_argument("--scenes", type=int, default=4)
    ap.add_argument(
        "--physics",
        nargs="*",
        default=[],
        metavar="[PHASE:]NAME=VALUE",
        help="extra rows: ours with PyBullet engine parameters changed in the grasp trials (or only "
        "in their close or lift), e.g. numSolverIterations=75 or lift:numSolverIterations=50",
    )
    ap.add_argument("--skip-original", action="store_true", help="leave out the original's procedure (slow)")
    args = ap.parse_args(argv)
    variants = []
    for item in args.physics:
        try:
            variants.append((item, *parse_physics(item)))
        except ValueError as e:
            ap.error(str(e))
    objects = args.objects or (str(SHARED / args.scene / "train") if SHARED.is_dir() else "blocks")
    torch.set_num_threads(1)
    trials = GraspTrials(ClutterSim(args.scene, objects))
    seeds = list(range(1000, 1000 + args.scenes))
    # (row, run's arguments); the rows run scene by scene, one after another, so that a change
    # in the machine's load while the bench runs weighs on every row alike
    procedures: list[tuple[str, dict]] = [
        ("ours", {"fast": True}),
        ("p2", {"fast": True, "isolate": False}),
        ("tight", {"fast": True, "physics": {"solverResidualThreshold": 1e-9}, "isolate": False}),
    ]
    if not args.skip_original:
        procedures.insert(2, ("original", {"fast": False}))
    procedures += [
        (item, {"fast": True, "physics": physics, "phase": phase}) for item, phase, physics in variants
    ]
    got: dict[str, list] = {name: [[], [], 0.0] for name, _ in procedures}
    iso = dict.fromkeys(trials.isolation, 0)
    for seed in seeds:
        for name, kw in procedures:
            before = dict(trials.isolation)
            (lv, wv), tv = run(trials, [seed], **kw)
            if name == "ours":
                iso = {k: iso[k] + trials.isolation[k] - before[k] for k in iso}
            got[name][0].append(lv)
            got[name][1].append(wv)
            got[name][2] += tv
    result = {name: ((np.concatenate(v[0]), np.concatenate(v[1])), v[2]) for name, v in got.items()}
    (l1, w1), t1 = result["ours"]
    p2, t2 = result["p2"]
    n1 = len(l1)

    def row(name: str, lw: tuple, tv: float, note: str) -> tuple:
        lv = lw[0]
        return (
            name,
            f"{len(lv) / tv * 3600:10,.0f} labels/core-hour",
            f"{int(lv.sum()) / tv * 3600:8,.0f} positives/core-hour",
            f"{(len(lv) / tv) / (n1 / t1):.2f} x ours ({tv:.1f} s); {note}",
        )

    def vs_p2(name: str, rule: bool = True) -> str:
        return describe_agreement(agreement(result[name][0], p2), "procedure 2", rule)

    rows = [
        row(
            "ours (procedure 3: objects out of reach left out)",
            (l1, w1),
            t1,
            vs_p2("ours") + f"; objects left out of {iso['closes']} closes and {iso['lifts_alone']} lifts, "
            f"{iso['run_again']} trials run again in full",
        ),
        row("procedure 2: every object simulated (the rule's reference)", p2, t2, f"{n1} grasp points"),
    ]
    if "original" in result:
        rows.append(
            row(
                "baseline: the original's procedure, every trial simulated to the end",
                *result["original"],
                vs_p2("original", rule=False),
            )
        )
    rows.append(
        row(
            "procedure 2, solver tolerance 1e-9 (the labels' own sensitivity to the solver)",
            *result["tight"],
            vs_p2("tight"),
        )
    )
    rows += [row(f"ours, {item}", *result[item], vs_p2(item)) for item, _, _ in variants]
    table(
        f"data generation, {args.scene} / {Path(objects).name}, {args.scenes} scenes x 120 grasps, one process, "
        f"CPU time; agreement with procedure 2 on the same grasp points",
        rows,
    )


if __name__ == "__main__":
    main()
