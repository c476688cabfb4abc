"""Grasps on a scene recorded away from the origin, the workspace placed by ``--workspace auto``,
against the same scene recorded at the origin: how far the cube lands from the rule's truth,
and whether the grasps, carried back into the simulator, succeed as often.

    .venv/bin/python bench/displaced_scene.py [--checkpoint checkpoints/vgn_ours.pt]
        [--scenes pile:original/pile/heldout packed:original/packed/heldout] [--seeds 1 2 3]
        [--count 10] [--noise none dexnet] [--out runs/displaced.json]

For each scene kind, seed and scene (SeedSequence([seed, i])): a scene of 5 objects is
simulated and scanned (6 views on the circle, whole images), then written twice as a camera
records it, 16-bit millimetre PNGs both times: as a folder of depth images at the origin, and as a
transforms.json whose base frame holds the workspace raised 0.73 m, 0.6 m out, turned 37 deg
and tilted 4 and -3 deg. Each is read back and detected on with the project's defaults and
the ``quality`` strategy; the first grasp found (the best one) is executed in the scene
(the benchmark's execution, :func:`vgn.replay.execute_recorded`): at the origin as found, and
the displaced one carried back through the truth, T_true^-1 T_auto. Reported: success of
each, the pairs that differ, and the placement's error against the truth of its rule (the
simulator's table plane and the noise-free points on it).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from common import auto_truth, displaced_placement  # noqa: E402

from vgn.detect import detect_observation, load_observation  # noqa: E402
from vgn.detection import Detector  # noqa: E402
from vgn.formats.folder import write_folder  # noqa: E402
from vgn.formats.nerfstudio import write_transforms  # noqa: E402
from vgn.geometry import Transform  # noqa: E402
from vgn.grasp import Grasp  # noqa: E402
from vgn.observation import Observation  # noqa: E402
from vgn.params import DetectionParams  # noqa: E402
from vgn.planners.vgn import VGNPlanner  # noqa: E402
from vgn.replay import execute_recorded  # noqa: E402
from vgn.sim.noise import apply_depth_noise, noise_generator  # noqa: E402
from vgn.sim.scene import ClutterSim  # noqa: E402
from vgn.workspace import TABLE_HEIGHT  # noqa: E402

T_TRUE = displaced_placement()


def truth(obs: Observation) -> Transform:
    return auto_truth(obs, T_TRUE)


def turned_as_true(T_auto: Transform, size: float) -> Transform:
    """The auto cube turned as the simulator's (its floor's middle kept): to tell the turn's part."""
    middle = np.array([[size / 2, size / 2, TABLE_HEIGHT]])
    centre = T_auto.apply(middle)[0]
    R = T_TRUE.rotation
    return Transform(R, centre - R.apply(middle[0]))


def first_grasp(path: Path, detector: Detector, placement) -> tuple[Grasp | None, Observation]:
    obs = load_observation(path, placement)
    det, _ = detect_observation(obs, detector, rng=np.random.default_rng(0))
    return (det.grasps[0] if len(det) else None), obs


def run(
    checkpoint: str,
    scenes: list[tuple[str, str]],
    seeds: list[int],
    count: int,
    noise: str,
    yaw: str = "auto",
) -> dict:
    from vgn.network import load_network

    detector = Detector(VGNPlanner(load_network(checkpoint)), DetectionParams(strategy="quality"))
    rows = []
    for kind, objects in scenes:
        sim = ClutterSim(kind, objects)  # type: ignore[arg-type]
        try:
            for seed in seeds:
                for i in range(count):
                    ss = np.random.SeedSequence([seed, i])
                    sim.reset(5, np.random.default_rng(ss), seed=seed * 1000 + i)
                    state = sim.get_state()
                    depth, views = sim.scan(6, grid_resolution=None)
                    clean = Observation(depth, sim.intrinsic, views, sim.size, f"{kind} {seed}/{i}")
                    noisy = replace(clean, depth_imgs=apply_depth_noise(depth, noise, noise_generator(ss)))  # type: ignore[arg-type]
                    with tempfile.TemporaryDirectory() as tmp:
                        at_origin = write_folder(Path(tmp) / "origin", noisy)
                        moved = write_transforms(Path(tmp) / "moved", replace(noisy, T_base_workspace=T_TRUE))
                        g0, _ = first_grasp(at_origin, detector, None)
                        if yaw == "auto":
                            g1, placed = first_grasp(moved, detector, "auto")
                        else:  # the auto cube's centre, the simulator's turn
                            T_turned = turned_as_true(
                                load_observation(moved, "auto").T_base_workspace, sim.size
                            )
                            g1, placed = first_grasp(moved, detector, T_turned)
                    T_auto = placed.T_base_workspace
                    err = T_auto.inverse() * truth(clean)
                    row = {
                        "kind": kind,
                        "seed": seed,
                        "scene": i,
                        "placement_error_m": float(np.linalg.norm(err.translation)),
                        "placement_error_deg": float(np.degrees(err.rotation.magnitude())),
                    }
                    for name, g, T in (("origin", g0, None), ("displaced", g1, T_TRUE.inverse() * T_auto)):
                        if g is None:
                            row[name] = "no grasp"
                            continue
                        if T is not None:
                            g = replace(g, pose=T * g.pose)
                        row[name] = str(execute_recorded(sim, state, g).reason)
                    rows.append(row)
                    print(json.dumps(row), flush=True)
        finally:
            sim.close()
    out: dict = {"noise": noise, "yaw": yaw, "rows": rows}
    for kind, _ in scenes:
        r = [x for x in rows if x["kind"] == kind]
        out[kind] = {
            "scenes": len(r),
            "success_origin": sum(x["origin"] == "success" for x in r),
            "success_displaced": sum(x["displaced"] == "success" for x in r),
            "outcomes_differ": sum(x["origin"] != x["displaced"] for x in r),
            "placement_error_m_median": float(np.median([x["placement_error_m"] for x in r])),
            "placement_error_m_max": float(np.max([x["placement_error_m"] for x in r])),
            "placement_error_deg_median": float(np.median([x["placement_error_deg"] for x in r])),
            "placement_error_deg_max": float(np.max([x["placement_error_deg"] for x in r])),
        }
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", default=str(REPO / "checkpoints" / "vgn_ours.pt"))
    ap.add_argument(
        "--scenes", nargs="+", default=["pile:original/pile/heldout", "packed:original/packed/heldout"]
    )
    ap.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3])
    ap.add_argument("--count", type=int, default=10)
    ap.add_argument("--noise", nargs="+", default=["none", "dexnet"], choices=["none", "dexnet"])
    ap.add_argument(
        "--yaw",
        default="auto",
        choices=["auto", "true"],
        help="true: the auto cube turned as the simulator's",
    )
    ap.add_argument("--out", default=str(REPO / "runs" / "displaced.json"))
    a = ap.parse_args()
    scenes = [(s.split(":", 1)[0], s.split(":", 1)[-1]) for s in a.scenes]
    results = [run(a.checkpoint, scenes, a.seeds, a.count, n, a.yaw) for n in a.noise]
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(results, indent=1))
    for res in results:
        for kind, _ in scenes:
            s = res[kind]
            print(
                f"noise {res['noise']:>6} yaw {res['yaw']} {kind:>6}: {s['scenes']} scenes, success at the origin "
                f"{s['success_origin']}, displaced + auto {s['success_displaced']} ({s['outcomes_differ']} differ); "
                f"placement error median {1000 * s['placement_error_m_median']:.1f} mm / "
                f"{s['placement_error_deg_median']:.2f} deg, max {1000 * s['placement_error_m_max']:.1f} mm / "
                f"{s['placement_error_deg_max']:.2f} deg"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
