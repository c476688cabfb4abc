"""Helpers for the benchmarks: medians of repeated timings, and a table printer."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def timeit(fn, n: int = 20, warmup: int = 2) -> np.ndarray:
    for _ in range(warmup):
        fn()
    out = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        out.append((time.perf_counter() - t) * 1000)
    return np.asarray(out)


def table(title: str, rows: list[tuple]) -> None:
    print(f"\n{title}")
    w = max(len(str(r[0])) for r in rows)
    for r in rows:
        print(f"  {str(r[0]):<{w}}  " + "  ".join(str(x) for x in r[1:]))


# -- measuring the app beside a baseline revision (bench_app.py, bench_load.py) ------------------

REPO = Path(__file__).resolve().parents[1]


def headless():
    """This checkout's app/headless.py, loaded by path under its own name, so that the
    baseline's ``app`` package (which may not have it) is the one measured."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("_vgn_headless", REPO / "app" / "headless.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def rss_mb() -> float:
    """This process's resident memory (MB)."""
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS"):
                return int(line.split()[1]) / 1024
    return 0.0


def use_checkout(src: str) -> None:
    """In a child process: import vgn and app from ``src``, not from the editable install."""
    sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in repr(f).lower()]
    sys.path.insert(0, src)


def report(result: dict) -> None:
    """What a child process prints for :func:`beside_baseline`."""
    print("RESULT " + json.dumps(result), flush=True)


def beside_baseline(script: str, baseline: str, child_args: list[str]) -> tuple[dict, dict]:
    """Run ``script --child --src SRC *child_args`` for ``baseline`` (a git revision checked
    out into a temporary worktree, removed afterwards) and then for this checkout; returns
    their reports (:func:`report`), each with the tracebacks its stderr held."""
    tmp = Path(tempfile.mkdtemp(prefix="vgn-bench-")) / "baseline"
    subprocess.run(
        ["git", "worktree", "add", "--detach", str(tmp), baseline], cwd=REPO, check=True, capture_output=True
    )
    try:
        out = []
        for src in (tmp, REPO):
            cmd = [sys.executable, script, "--child", "--src", str(src), *child_args]
            r = subprocess.run(
                cmd,
                capture_output=True,
                text=True,
                cwd=src,
                timeout=3600,
                env=os.environ | {"PYTHONPATH": ""},
            )
            line = next((x for x in r.stdout.splitlines() if x.startswith("RESULT ")), None)
            if line is None:
                raise SystemExit(f"{src}: the measurement failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
            res = json.loads(line[len("RESULT ") :])
            res["tracebacks"] = r.stderr.count("Traceback")
            out.append(res)
        return out[0], out[1]
    finally:
        subprocess.run(["git", "worktree", "remove", "--force", str(tmp)], cwd=REPO, capture_output=True)


def displaced_placement():
    """Where the benches on displaced recordings put the simulated workspace in a base frame:
    raised 0.73 m, 0.6 m out, turned 37 deg and tilted 4 and -3 deg."""
    from vgn.geometry import Rotation, Transform

    return Transform(Rotation.from_euler("xyz", [4.0, -3.0, 37.0], degrees=True), [0.6, -0.2, 0.73])


def auto_truth(obs, T_base_workspace):
    """The rule of ``--workspace auto`` on the truth of a simulated scan ``obs`` (at the
    origin) carried to ``T_base_workspace``: the simulator's table plane, the noise-free points."""
    from dataclasses import replace

    from vgn.workspace import TABLE_HEIGHT, base_points, place_on_table

    normal = T_base_workspace.rotation.as_matrix()[:, 2]
    d = -float(normal @ T_base_workspace.apply(np.array([[0.0, 0.0, TABLE_HEIGHT]]))[0])
    points = base_points(replace(obs, T_base_workspace=T_base_workspace))
    return place_on_table(points, normal, d, obs.size, TABLE_HEIGHT)
