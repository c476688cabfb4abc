"""``vgn-app``: the grasp inspection web app.

vgn-app [--host 127.0.0.1] [--port 8080] [--planner NAME] [--checkpoint CKPT ...] [--scene pile|packed]
        [--objects SET_OR_DIR] [--run BENCHMARK_DIR] [--data-root DIR]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

__all__ = ["main", "start"]


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="vgn-app", description="Inspect VGN grasps in the browser")
    p.add_argument(
        "--host", default="127.0.0.1", help="address to bind (default: 127.0.0.1, this machine only)"
    )
    p.add_argument("--port", type=int, default=8080, help="port (default: 8080; the next free one if taken)")
    p.add_argument(
        "--planner",
        default="vgn",
        help="the planner, by its registered name (vgn planners lists them: vgn, giga, antipodal and "
        "installed plugins; default: vgn)",
    )
    p.add_argument(
        "--checkpoint",
        nargs="+",
        default=None,
        help="checkpoint files for the picker, the first the planner loads is used (default: the shipped "
        "checkpoints/vgn_ours.pt; GIGA's: giga_pile.pt or giga_packed.pt of its release)",
    )
    p.add_argument(
        "--scene", choices=("pile", "packed"), default="pile", help="first scene kind (default: pile)"
    )
    p.add_argument("--objects", default="blocks", help="object set name or URDF folder (default: blocks)")
    p.add_argument("--n-objects", type=int, default=5, help="objects in the first scene (default: 5)")
    p.add_argument("--seed", type=int, default=0, help="seed of the first scene (default: 0)")
    p.add_argument("--run", default=None, help="a benchmark run directory to browse")
    p.add_argument(
        "--data-root", default=None, help="a folder whose scenes / observations / runs may be opened by path"
    )
    return p


def start(argv: list[str] | None = None):
    """Start the server; returns (server, session, app) without blocking."""
    import viser

    from app.gui import GraspApp
    from app.session import AppError, Session
    from vgn.paths import DEFAULT_CHECKPOINT

    args = _parser().parse_args(argv)
    ckpts = [Path(c) for c in args.checkpoint] if args.checkpoint else [DEFAULT_CHECKPOINT]
    roots = [r for r in (args.run, args.data_root) if r]
    from vgn.errors import VGNError
    from vgn.planners import planner_spec

    try:
        planner_spec(args.planner)
    except VGNError as exc:
        raise SystemExit(f"vgn-app: {exc}") from None
    session = Session(
        checkpoints=ckpts,
        planner=args.planner,
        scene=args.scene,
        objects=args.objects,
        n_objects=args.n_objects,
        seed=args.seed,
        roots=roots,
    )
    if session.detection.detector is None:  # the status says so too, in the page
        print(f"vgn-app: {session.checkpoint_error}; detection is off", file=sys.stderr)
    try:
        session.new_scene(seed=args.seed)
    except AppError as exc:
        session.problems.append(f"the first scene could not be made: {exc}")
    if args.run:
        try:
            session.load_run(args.run)
        except AppError as exc:
            session.problems.append(f"--run not loaded: {exc}")
    for problem in session.problems:
        print(f"vgn-app: {problem}", file=sys.stderr)
    server = viser.ViserServer(host=args.host, port=args.port, label="VGN grasp inspection", verbose=False)
    app = GraspApp(server, session)
    print(f"vgn-app: open http://{args.host}:{server.get_port()}/", flush=True)
    return server, session, app


def main(argv: list[str] | None = None) -> int:
    server, _, _ = start(argv)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        server.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
