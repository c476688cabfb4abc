"""Clutter-removal speed: mean time per round with its breakdown (pile, 5 objects, one worker).

    .venv/bin/python bench/bench_round.py [--checkpoint CKPT] [--rounds 10] [--objects blocks]

Ours (the default ray-casting depth renderer, casting only the pixels that see the
workspace) beside the same harness with PyBullet's EGL plugin and with its TinyRenderer
(what the original used), in the same run, in separate processes.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from vgn.paths import DEFAULT_CHECKPOINT


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", default=str(DEFAULT_CHECKPOINT))
    ap.add_argument("--rounds", type=int, default=10)
    ap.add_argument("--objects", default="blocks")
    args = ap.parse_args()
    rows = []
    for renderer in ("raycast", "egl", "tiny"):
        out = Path(tempfile.mkdtemp()) / renderer
        cmd = [
            sys.executable,
            "-m",
            "vgn.cli",
            "benchmark",
            "--checkpoint",
            args.checkpoint,
            "--out",
            str(out),
            "--rounds",
            str(args.rounds),
            "--seed",
            "1",
            "--objects",
            args.objects,
            "--no-progress",
            "--no-save-attempts",
        ]
        subprocess.run(cmd, check=True, capture_output=True, env=dict(os.environ, VGN_RENDERER=renderer))
        s = json.loads((out / "summary.json").read_text())
        rows.append((renderer, s))
    print(f"\nclutter removal, pile / {args.objects}, 5 objects, {args.rounds} rounds, one worker")
    for renderer, s in rows:
        parts = ", ".join(f"{k} {v:.0f} ms" for k, v in s["mean_ms_per_round"].items())
        name = {"raycast": "ours (raycast)", "egl": "EGL plugin", "tiny": "TinyRenderer"}[renderer]
        print(
            f"  {name:<15} {s['mean_round_s']:.2f} s/round "
            f"({s['attempts'] / s['rounds']:.1f} attempts/round): {parts}"
        )


if __name__ == "__main__":
    main()
