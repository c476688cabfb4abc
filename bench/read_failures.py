"""Read a benchmark run's failures: why grasps slip and what the hand hits on the approach,
and how success follows the predicted quality (calibration).

    .venv/bin/python bench/read_failures.py RUN_DIR [RUN_DIR ...] [--threshold 0.9]

For the attempts of the runs given (``vgn benchmark`` directories; the runs are pooled):

- outcomes by reason, split into grasps at or above the threshold and the adaptive floor's
  (below it);
- calibration: success per bin of the executed grasp's predicted quality;
- slips: the finger gap at the close against the predicted width, how deep the fingers held
  (the close's contact points along the approach, in the grasp frame: the TCP at 0, the finger
  tips at the finger depth, 50 mm), how far the grasp's closing line passes from the held
  object's centre of mass, and the approach's angle from vertical;
- approach collisions: what the hand touched (the table, an object), which part (the
  contact's depth along the approach: at the palm, below 0, or along the fingers; and across
  the closing direction: between the fingers or outside them), and whether the scan had seen
  the voxel touched (from the attempt's saved grid; unobserved space is free to the
  collision check).

Attempts need contacts (record version 2); the "seen by the scan" column needs the attempts'
npz payloads (``vgn benchmark`` saves them by default; ``bench/gate.py`` does not).
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from vgn.attempts import Attempt, load_attempts  # noqa: E402
from vgn.collision import held_depths, occupied_points, surface_offsets  # noqa: E402
from vgn.sim.gripper import FINGER_DEPTH  # noqa: E402

BINS = (0.0, 0.5, 0.7, 0.8, 0.9, 0.95, 0.98, 1.0001)


def _in_grasp_frame(a: Attempt, point) -> np.ndarray:
    return a.grasp.pose.inverse().apply(np.asarray(point, dtype=float))


def _seen(a: Attempt, point) -> bool | None:
    """Whether the scan had observed the voxel holding ``point`` (None: no payload)."""
    try:
        payload = a.load_payload()
    except Exception:
        return None
    if payload is None:
        return None
    raw = np.asarray(payload.grid, dtype=np.float32)
    n = raw.shape[-1]
    grid = raw.reshape(n, n, n)
    idx = np.clip(np.floor(np.asarray(point) / (0.3 / n)).astype(int), 0, n - 1)
    return bool(grid[tuple(idx)] > 1e-3)


def _tilt(a: Attempt) -> float:
    z = a.grasp.pose.rotation.as_matrix()[:, 2]
    return float(np.degrees(np.arccos(np.clip(-z[2], -1.0, 1.0))))


def _pct(k: int, n: int) -> str:
    return f"{k} ({100.0 * k / n:.1f} %)" if n else "0"


def outcomes(attempts: list[Attempt], threshold: float) -> list[str]:
    above = [a for a in attempts if a.grasp.quality >= threshold]
    floor = [a for a in attempts if a.grasp.quality < threshold]
    reasons = ["success", "collision_pregrasp", "collision_approach", "nothing_grasped", "slipped"]
    out = ["| reason | all | at or above ε | floor (below ε) |", "| --- | --- | --- | --- |"]
    for r in reasons:
        cells = [_pct(sum(a.reason == r for a in x), len(x)) for x in (attempts, above, floor)]
        out.append(f"| {r} | " + " | ".join(cells) + " |")
    out.append(f"| attempts | {len(attempts)} | {len(above)} | {len(floor)} |")
    return out


def calibration(attempts: list[Attempt]) -> list[str]:
    out = ["| predicted quality | attempts | success % |", "| --- | --- | --- |"]
    q = np.array([a.grasp.quality for a in attempts])
    ok = np.array([a.success for a in attempts])
    for lo, hi in zip(BINS[:-1], BINS[1:]):
        m = (q >= lo) & (q < hi)
        if m.any():
            out.append(f"| [{lo:.2f}, {min(hi, 1.0):.2f}) | {int(m.sum())} | {100.0 * ok[m].mean():.1f} |")
    return out


def slips(attempts: list[Attempt]) -> list[str]:
    s = [a for a in attempts if a.reason == "slipped" and a.contacts is not None]
    won = [a for a in attempts if a.success and a.contacts is not None]
    if not s:
        return ["no slips with contacts recorded"]

    def stats(group: list[Attempt]) -> dict[str, float]:
        gap = [1000 * (a.close_width - a.grasp.width) for a in group if a.close_width is not None]
        depth, off = [], []
        for a in group:
            close = [c for c in a.contacts or [] if c["phase"] == "close" and c["body"] != "table"]
            if not close:
                continue
            local = np.array([_in_grasp_frame(a, c["point"]) for c in close])
            depth.append(
                1000 * (FINGER_DEPTH - float(local[:, 2].min()))
            )  # the deepest contact, from the tips
            obj = next((o for o in a.scene.get("objects", []) if o.get("name") == close[0]["body"]), None)
            if obj is not None:  # the centre of mass from the line through the contacts, across the fingers
                com, mid = _in_grasp_frame(a, obj["position"]), local.mean(axis=0)
                off.append(1000 * float(np.hypot(com[0] - mid[0], com[2] - mid[2])))
        held, offset = [], []
        for a in group:
            try:
                payload = a.load_payload()
            except Exception:
                payload = None
            if payload is not None:
                pts = occupied_points(payload.grid, 0.3 / payload.grid.shape[-1])
                held.append(1000 * float(held_depths([a.grasp.pose], [a.grasp.width], pts)[0]))
                offset.append(1000 * float(surface_offsets([a.grasp.pose], [a.grasp.width], pts)[0]))
        return {
            "held": float(np.median(held)) if held else float("nan"),
            "offset": float(np.median(offset)) if offset else float("nan"),
            "offset15": 100.0 * float(np.mean(np.asarray(offset) > 15.0)) if offset else float("nan"),
            "gap": float(np.median(gap)) if gap else float("nan"),
            "depth": float(np.median(depth)) if depth else float("nan"),
            "shallow": 100.0 * float(np.mean(np.asarray(depth) < 10.0)) if depth else float("nan"),
            "com": float(np.median(off)) if off else float("nan"),
            "tilt": float(np.median([_tilt(a) for a in group])),
            "n": len(group),
        }

    a, b = stats(s), stats(won)
    return [
        "| medians | slipped | succeeded |",
        "| --- | --- | --- |",
        f"| attempts | {a['n']} | {b['n']} |",
        f"| finger gap at the close − predicted width (mm) | {a['gap']:.1f} | {b['gap']:.1f} |",
        f"| the close's contacts: finger tips to the deepest (mm) | {a['depth']:.1f} | {b['depth']:.1f} |",
        f"| the deepest contact within 10 mm of the tips (%) | {a['shallow']:.1f} | {b['shallow']:.1f} |",
        f"| observed surface between the fingers, from the tips (mm) | {a['held']:.1f} | {b['held']:.1f} |",
        f"| centre of mass from the line through the contacts (mm) | {a['com']:.1f} | {b['com']:.1f} |",
        f"| observed surface between the fingers: its centre off the grasp along x (mm) | {a['offset']:.1f} | {b['offset']:.1f} |",
        f"| ... more than 15 mm off (%) | {a['offset15']:.1f} | {b['offset15']:.1f} |",
        f"| approach from vertical (°) | {a['tilt']:.0f} | {b['tilt']:.0f} |",
    ]


def collisions(attempts: list[Attempt]) -> list[str]:
    hits = [a for a in attempts if a.reason in ("collision_approach", "collision_pregrasp") and a.contacts]
    if not hits:
        return ["no approach collisions with contacts recorded"]
    what: Counter[str] = Counter()
    depth: Counter[str] = Counter()
    across: Counter[str] = Counter()
    seen: Counter[str] = Counter()
    for a in hits:
        cs = [c for c in a.contacts or [] if c["phase"] in ("pregrasp", "approach")]
        if not cs:
            what["nothing recorded"] += 1
            continue
        c = cs[0]
        closed_on = {x["body"] for x in a.contacts or [] if x["phase"] == "close"}
        what["the table" if c["body"] == "table" else
             "the object the fingers then closed on" if c["body"] in closed_on else "another object"] += 1  # fmt: skip
        p = _in_grasp_frame(a, c["point"])
        depth["behind the palm's face (z < 4 mm)" if p[2] < 0.004 else
              "along the fingers (4-45 mm)" if p[2] < 0.045 else "at the finger tips (z >= 45 mm)"] += 1  # fmt: skip
        y = abs(p[1])
        across["between the fingers (|y| < 30 mm)" if y < 0.03 else
               "at a finger's inner face (30-40 mm)" if y <= 0.04 else "outside the opening (|y| > 40 mm)"] += 1  # fmt: skip
        v = _seen(a, c["point"])
        seen["no payload" if v is None else "seen" if v else "not seen"] += 1
    n = len(hits)
    out = [f"approach collisions: {n}; the first contact (a point on the body touched, in the grasp frame:",
           "z along the approach from the TCP, y across the closing direction; the open fingers' inner faces at |y| = 40 mm)",
           "", "| first contact | attempts |", "| --- | --- |"]  # fmt: skip
    for title, counts in (
        ("touched", what),
        ("depth", depth),
        ("across", across),
        ("the voxel, by the scan", seen),
    ):
        out += [f"| {title}: {k} | {_pct(v, n)} |" for k, v in counts.most_common()]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--threshold", type=float, default=0.9)
    args = ap.parse_args(argv)
    attempts = [a for r in args.runs for a in load_attempts(r)]
    print(f"{len(attempts)} attempts from {len(args.runs)} runs\n")
    for title, lines in (
        ("Outcomes", outcomes(attempts, args.threshold)),
        ("Calibration: success by the executed grasp's predicted quality", calibration(attempts)),
        ("Slips", slips(attempts)),
        ("Approach collisions", collisions(attempts)),
    ):
        print(f"### {title}\n")
        print("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
