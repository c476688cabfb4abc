"""The clutter-removal benchmark of the VGN paper.

Each round builds a new scene of ``objects_per_round`` objects from the round's seed, then
repeats: scan (``views`` depth images on a circle), fuse, detect, execute the first grasp
(contacts on the approach allowed), until no object is left, nothing is visible, no grasp
is found, or two grasps in a row failed.

Output directory (an open format: JSON lines plus compressed npz)::

    DIR/summary.json     metrics, counts per outcome, timings, the full configuration
    DIR/rounds.jsonl     one line per round: round, seed, objects placed, removed, attempts,
                         why it ended (``end``, one of ROUND_ENDS), the depth renderer
    DIR/attempts.jsonl   one line per attempt: round, attempt, outcome, reason, width,
                         the executed grasp, number of detections, timings (ms), the scene
                         state before the attempt (objects, scales, poses) and its npz file
    DIR/attempts/rRRRR_aAA.npz
                         grid (1, 40, 40, 40) float16, extrinsics (n, 4, 4) T_cam_world,
                         detections: positions (K, 3), orientations_xyzw (K, 4), widths (K,)
                         in metres, qualities (K,), and executed (the index of the grasp run)

Success rate = successful grasps / executed grasps; percent cleared = objects removed /
objects placed, pooled over all rounds (both in percent). Rounds are seeded from
``SeedSequence([seed, round])``, so the same seed gives the same scenes, and the results do
not depend on ``workers``.
"""

from __future__ import annotations

import io
import json
import os
import time
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from vgn.detection import STRATEGIES, DetectionParams, Detector
from vgn.sim.scene import FAILURE_REASONS, SCENE_KINDS, ClutterSim, Outcome
from vgn.tsdf import fuse

#: why a round ended (``end`` in rounds.jsonl, counted in summary.json's ``round_ends``)
ROUND_ENDS = {
    "cleared": "no object left",
    "no_grasp": "no grasp reached the threshold",
    "two_failures": "two failures in a row",
    "nothing_visible": "nothing visible",
}

__all__ = ["ROUND_ENDS", "BenchmarkConfig", "run_benchmark", "run_round", "round_end", "load_attempts", "summarize"]


@dataclass(frozen=True)
class BenchmarkConfig:
    """Configuration of ``vgn benchmark``.

    Attributes:
        checkpoint: network checkpoint (ours or the original release's).
        out: output directory for summary.json, rounds.jsonl, attempts.jsonl, attempts/.
        scene: ``pile`` or ``packed``.
        objects: object set name or folder of URDFs.
        rounds: number of rounds.
        seed: base seed; round r uses SeedSequence([seed, r]).
        objects_per_round: objects placed per round.
        threshold: quality threshold epsilon.
        sigma: Gaussian smoothing of quality (voxels).
        strategy: grasp choice: random (the paper), quality or highest.
        views: views on the scan circle.
        workers: processes (rounds are shared out; results do not depend on it).
        threads: torch threads per worker.
        progress: show a progress bar.
        save_attempts: write the per-attempt npz files.
    """

    checkpoint: str
    out: str
    scene: str = "pile"
    objects: str = "blocks"
    rounds: int = 100
    seed: int = 1
    objects_per_round: int = 5
    threshold: float = 0.9
    sigma: float = 1.0
    strategy: str = "random"
    views: int = 6
    workers: int = 1
    threads: int = 1
    progress: bool = True
    save_attempts: bool = True

    def __post_init__(self) -> None:
        if self.scene not in SCENE_KINDS:
            raise ValueError(f"unknown scene {self.scene!r}: expected one of {SCENE_KINDS}")
        if self.strategy not in STRATEGIES:
            raise ValueError(f"unknown strategy {self.strategy!r}: expected one of {STRATEGIES}")
        if self.rounds < 1 or self.objects_per_round < 1 or self.views < 1 or self.workers < 1:
            raise ValueError("rounds, objects_per_round, views and workers must be positive")
        DetectionParams(threshold=self.threshold, sigma=self.sigma, strategy=self.strategy)


class _Runner:
    """One worker's simulator and detector."""

    def __init__(self, cfg: BenchmarkConfig) -> None:
        import torch

        from vgn.network import load_network

        torch.set_num_threads(cfg.threads)
        self.cfg = cfg
        self.sim = ClutterSim(cfg.scene, cfg.objects)
        self.net = load_network(cfg.checkpoint, device="auto")
        self.detector = Detector(self.net, DetectionParams(threshold=cfg.threshold, sigma=cfg.sigma,
                                                           strategy=cfg.strategy))

    def round(self, r: int) -> dict:
        return run_round(self.sim, self.detector, self.cfg, r)


def _npz_bytes(**arrays) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def round_end(num_objects: int, failures_in_row: int) -> str | None:
    """The end of a round that is known before the next scan: ``"cleared"`` when no object is
    left, ``"two_failures"`` after two failed grasps in a row, else None (the scan may still end
    it: ``"nothing_visible"``, ``"no_grasp"``)."""
    if num_objects == 0:
        return "cleared"
    if failures_in_row >= 2:
        return "two_failures"
    return None


def run_round(sim: ClutterSim, detector: Detector, cfg: BenchmarkConfig, r: int) -> dict:
    """Play round ``r``; returns its record with the attempts (npz payloads as bytes)."""
    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, r]))
    scene_seed = int(rng.integers(1 << 31))
    t = time.perf_counter()
    sim.reset(cfg.objects_per_round, np.random.default_rng(scene_seed), seed=scene_seed)
    t_scene = time.perf_counter() - t
    placed = sim.num_objects
    attempts = []
    failures_in_row = 0
    while True:
        end = round_end(sim.num_objects, failures_in_row)
        if end is not None:
            break
        state = sim.get_state()
        t = time.perf_counter()
        depth, views = sim.scan(cfg.views)
        t_render = time.perf_counter() - t
        t = time.perf_counter()
        grid = fuse(depth, sim.intrinsic, views, size=sim.size, resolution=40).grid()
        t_fuse = time.perf_counter() - t
        if not np.any(grid > 0):
            end = "nothing_visible"
            break
        det = detector.detect(grid, sim.size / 40, rng=rng, integration_ms=t_fuse * 1000)
        if len(det) == 0:
            end = "no_grasp"
            break
        grasp = det[0]
        t = time.perf_counter()
        res = sim.execute_grasp(grasp, allow_contact=True, remove=True)
        t_exec = time.perf_counter() - t
        failures_in_row = 0 if res.success else failures_in_row + 1
        a = len(attempts)
        rec = {
            "round": r,
            "attempt": a,
            "success": bool(res.success),
            "reason": res.reason,
            "width": float(res.width),
            "removed": res.removed,
            "grasp": grasp.to_dict(),
            "n_detections": len(det),
            "timings_ms": {
                "render": t_render * 1000,
                "integration": t_fuse * 1000,
                "network": det.timings_ms["network"],
                "postprocess": det.timings_ms["postprocess"],
                "planning": det.timings_ms["network"] + det.timings_ms["postprocess"],
                "execution": t_exec * 1000,
            },
            "scene": state,
            "file": f"attempts/r{r:04d}_a{a:02d}.npz",
        }
        if cfg.save_attempts:
            rec["_npz"] = _npz_bytes(
                grid=grid.astype(np.float16),
                extrinsics=np.stack([v.as_matrix() for v in views]).astype(np.float32),
                positions=det.positions.astype(np.float32),
                orientations_xyzw=np.array([g.pose.rotation.as_quat() for g in det], dtype=np.float32).reshape(-1, 4),
                widths=np.array([g.width for g in det], dtype=np.float32),
                qualities=det.qualities.astype(np.float32),
                executed=np.array(0),
            )
        attempts.append(rec)
    removed = sum(a["success"] for a in attempts)
    return {"round": r, "seed": scene_seed, "placed": placed, "removed": removed, "end": end,
            "attempts": attempts, "scene_ms": t_scene * 1000, "renderer": sim.renderer}


_RUNNER: _Runner | None = None


def _init_worker(cfg_dict: dict) -> None:
    global _RUNNER
    _RUNNER = _Runner(BenchmarkConfig(**cfg_dict))


def _worker_round(r: int) -> dict:
    assert _RUNNER is not None
    return _RUNNER.round(r)


def summarize(rounds: list[dict], cfg: BenchmarkConfig | None = None) -> dict:
    attempts = [a for rd in rounds for a in rd["attempts"]]
    n_success = sum(a["success"] for a in attempts)
    placed = sum(rd["placed"] for rd in rounds)
    removed = sum(rd["removed"] for rd in rounds)
    reasons = Counter(a["reason"] for a in attempts)
    ends = {k: {"rounds": 0, "objects_left": 0} for k in ROUND_ENDS}
    for rd in rounds:
        ends[rd["end"]]["rounds"] += 1
        ends[rd["end"]]["objects_left"] += rd["placed"] - rd["removed"]

    def mean(key):
        vals = [a["timings_ms"][key] for a in attempts]
        return float(np.mean(vals)) if vals else 0.0

    per_round = {
        "scene_generation": float(np.mean([rd["scene_ms"] for rd in rounds])) if rounds else 0.0,
        **{k: float(np.sum([a["timings_ms"][k] for a in attempts]) / max(len(rounds), 1))
           for k in ("render", "integration", "network", "postprocess", "execution")},
    }
    return {
        "success_rate": 100.0 * n_success / max(len(attempts), 1),
        "percent_cleared": 100.0 * removed / max(placed, 1),
        "planning_time_ms": mean("planning"),
        "integration_time_ms": mean("integration"),
        "rounds": len(rounds),
        "attempts": len(attempts),
        "successes": n_success,
        "objects_placed": placed,
        "objects_removed": removed,
        "outcomes": {k: reasons.get(k, 0) for k in (Outcome.SUCCESS, *FAILURE_REASONS)},
        "round_ends": ends,
        "mean_ms_per_round": per_round,
        "mean_round_s": sum(per_round.values()) / 1000.0,
        "config": asdict(cfg) if cfg else None,
    }


def run_benchmark(cfg: BenchmarkConfig, *, print_table: bool = True) -> dict:
    """Run the benchmark and write its output directory; returns the summary."""
    from vgn.network import read_checkpoint

    _, meta = read_checkpoint(cfg.checkpoint)  # fail early, with the file named, on a bad checkpoint
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "attempts").mkdir(exist_ok=True)
    t0 = time.perf_counter()
    results: dict[int, dict] = {}
    bar = None
    if cfg.progress:
        from tqdm import tqdm

        bar = tqdm(total=cfg.rounds, unit="round", dynamic_ncols=True)

    def collect(rd: dict) -> None:
        results[rd["round"]] = rd
        if bar is not None:
            s = summarize(list(results.values()))
            bar.set_postfix(success=f"{s['success_rate']:.1f}%", cleared=f"{s['percent_cleared']:.1f}%")
            bar.update(1)

    if cfg.workers == 1:
        runner = _Runner(cfg)
        for r in range(cfg.rounds):
            collect(runner.round(r))
        runner.sim.close()
    else:
        import multiprocessing as mp

        ctx = mp.get_context("spawn")
        with ctx.Pool(cfg.workers, initializer=_init_worker, initargs=(asdict(cfg),)) as pool:
            for rd in pool.imap_unordered(_worker_round, range(cfg.rounds)):
                collect(rd)
    if bar is not None:
        bar.close()
    rounds = [results[r] for r in sorted(results)]
    # write records in round order, so the output does not depend on the number of workers
    with open(out / "attempts.jsonl.tmp", "w") as fa, open(out / "rounds.jsonl.tmp", "w") as fr:
        for rd in rounds:
            fr.write(json.dumps({k: v for k, v in rd.items() if k != "attempts"} | {"attempts": len(rd["attempts"])}) + "\n")
            for a in rd["attempts"]:
                payload = a.pop("_npz", None)
                if payload is not None:
                    (out / a["file"]).write_bytes(payload)
                else:
                    a["file"] = None
                fa.write(json.dumps(a) + "\n")
    os.replace(out / "attempts.jsonl.tmp", out / "attempts.jsonl")
    os.replace(out / "rounds.jsonl.tmp", out / "rounds.jsonl")
    summary = summarize(rounds, cfg)
    summary["checkpoint_sha256"] = meta["sha256"]
    # what rendered (EGL falls back to TinyRenderer where it does not load)
    summary["renderer"] = ",".join(sorted({rd["renderer"] for rd in rounds}))
    summary["wall_time_s"] = time.perf_counter() - t0
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    if print_table:
        print(format_summary(summary))
    return summary


def format_summary(s: dict) -> str:
    c = s.get("config") or {}
    lines = [
        f"clutter removal: {c.get('scene')} / {c.get('objects')}, {s['rounds']} rounds, seed {c.get('seed')}",
        f"  success rate      {s['success_rate']:6.1f} %  ({s['successes']}/{s['attempts']})",
        f"  percent cleared   {s['percent_cleared']:6.1f} %  ({s['objects_removed']}/{s['objects_placed']})",
        f"  planning time     {s['planning_time_ms']:6.1f} ms (network + post-processing, mean)",
        f"  integration time  {s['integration_time_ms']:6.1f} ms (mean)",
        "  outcomes          " + ", ".join(f"{k} {v}" for k, v in s["outcomes"].items()),
        "  rounds ended      " + ", ".join(_format_end(k, v) for k, v in s.get("round_ends", {}).items()),
        f"  mean per round    {s['mean_round_s']:.2f} s: "
        + ", ".join(f"{k} {v:.0f} ms" for k, v in s["mean_ms_per_round"].items()),
    ]
    return "\n".join(lines)


def _format_end(key: str, counts: dict) -> str:
    left = f" ({counts['objects_left']} objects left)" if counts["objects_left"] else ""
    return f"{ROUND_ENDS[key]} {counts['rounds']}{left}"


def load_attempts(run_dir: str | Path) -> list[dict]:
    """Read a benchmark directory's attempt records (raises ValueError naming the problem)."""
    run_dir = Path(run_dir)
    path = run_dir / "attempts.jsonl"
    if not path.is_file():
        raise ValueError(f"{run_dir}: not a benchmark run (no attempts.jsonl)")
    out = []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError as exc:
            raise ValueError(f"{path}:{n}: not valid JSON ({exc})") from None
        for key in ("round", "attempt", "success", "reason", "grasp", "scene"):
            if key not in rec:
                raise ValueError(f"{path}:{n}: attempt record has no {key!r}")
        out.append(rec)
    return out
