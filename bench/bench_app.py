"""App server: epsilon / sigma change latency, new scene to grasps drawn, memory after 100 steps.

    .venv/bin/python bench/bench_app.py [--checkpoint CKPT] [--steps 100]

Server side, with a real viser server (no browser needed for these figures).
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import table  # noqa: E402


def rss_mb() -> float:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS"):
                return int(line.split()[1]) / 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", default=None)
    ap.add_argument("--steps", type=int, default=100)
    args = ap.parse_args()
    from app.main import start

    argv = ["--port", "0"] + (["--checkpoint", args.checkpoint] if args.checkpoint else [])
    server, session, app = start(argv)
    lat = []
    for i in range(30):
        t = time.perf_counter()
        app.eps.value = 0.5 + 0.45 * (i % 10) / 10  # fires the same callback a browser change does
        app.sigma.value = 0.5 + (i % 5) * 0.3
        lat.append((time.perf_counter() - t) * 1000 / 2)
    scene = []
    for s in range(5):
        t = time.perf_counter()
        session.new_scene(seed=100 + s)
        app.redraw()
        scene.append((time.perf_counter() - t) * 1000)
    session.set_params(threshold=0.6)
    mem = [rss_mb()]
    steps = 0
    while steps < args.steps:
        if session.step() is None:
            session.new_scene()
        else:
            steps += 1
        app.redraw()
        if steps % 25 == 0:
            mem.append(rss_mb())
    mem.append(rss_mb())
    server.stop()
    table(
        "app server",
        [
            (
                "epsilon / sigma change -> grippers redrawn (median, p90)",
                f"{np.median(lat):6.1f} ms",
                f"{np.percentile(lat, 90):6.1f} ms",
            ),
            ("new scene -> scanned, detected, drawn (median)", f"{np.median(scene):6.0f} ms"),
            (
                f"server RSS before / after {args.steps} clutter-removal steps",
                f"{mem[0]:6.0f} MB",
                f"{mem[-1]:6.0f} MB",
                "samples: " + ", ".join(f"{m:.0f}" for m in mem),
            ),
            ("attempts kept in memory (bounded)", f"{len(session.attempts)}"),
        ],
    )


if __name__ == "__main__":
    main()
