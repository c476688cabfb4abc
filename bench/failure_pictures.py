"""The README's failure pictures: one attempt of each kind, opened in the app's failure browser
from benchmark runs, framed on its hand and contacts, in headless Chromium.

.venv/bin/python bench/failure_pictures.py --pile RUN_DIR --packed RUN_DIR [--out-dir docs]

Writes ``failure_slip.png`` (a pile attempt that slipped), ``failure_clutter.png`` (a pile
attempt whose hand hit an object on the approach), ``failure_packed.png`` (the same in a
packed scene), ``failure_nothing.png`` (the fingers closed on nothing) and
``failure_rejected.png`` (a grasp the collision check rejected, with the boxes it swept and the
point they touched, on the pile run's first scene). Each is the first such attempt of its run
(the rejected one: the first rejected grasp of the scene's detections). The runs: any
``vgn benchmark`` output of record version 2 or later (contacts recorded).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from vgn.attempts import Attempt, load_attempts  # noqa: E402

#: picture -> (which run, what its attempt must be)
KINDS = {
    "failure_slip.png": ("pile", lambda a: a.reason == "slipped"),
    "failure_clutter.png": (
        "pile",
        lambda a: a.reason == "collision_approach" and _touched_objects(a) and len(a.scene["objects"]) >= 3,
    ),
    "failure_packed.png": ("packed", lambda a: a.reason == "collision_approach" and _touched_objects(a)),
    "failure_nothing.png": ("pile", lambda a: a.reason == "nothing_grasped"),
}


def _touched_objects(a: Attempt) -> bool:
    """The hand touched an object (not the table) before the fingers closed."""
    return any(c["phase"] in ("pregrasp", "approach") and c["body"] != "table" for c in a.contacts or [])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--pile", type=Path, required=True)
    ap.add_argument("--packed", type=Path, required=True)
    ap.add_argument("--out-dir", type=Path, default=Path(__file__).resolve().parents[1] / "docs")
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    from app.headless import open_picture_page
    from app.main import start

    runs = {"pile": args.pile, "packed": args.packed}
    chosen: dict[str, tuple[str, int]] = {}
    for name, (run, want) in KINDS.items():
        k = next((i for i, a in enumerate(load_attempts(runs[run])) if want(a)), None)
        if k is None:
            print(f"{runs[run]}: no attempt for {name}")
            continue
        chosen[name] = (run, k)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    server, session, app = start(
        ["--port", "0", "--data-root", str(args.pile.parent), "--run", str(args.pile)]
    )
    with sync_playwright() as p:
        ctx, page = open_picture_page(p, server.get_port())

        def shot(name: str) -> None:
            page.get_by_role("tab", name="Failures").click()
            time.sleep(3)
            page.screenshot(path=str(args.out_dir / name))
            print(f"wrote {args.out_dir / name}")

        app.panels.detection.grasp_colour.value = "outcome"  # the executed grasp red, the others grey
        for name, (run, k) in chosen.items():
            session.load_run(runs[run])
            a = session.open_attempt(k)
            app.panels.failures.attempt_info.content = f"**{name}** ({runs[run].name} {a.where})"
            app.redraw()
            app.frame_attempt()
            shot(name)
        # a rejected grasp: the first scene of the pile run, detected with the collision check
        session.load_run(args.pile)
        session.open_attempt(0)
        session.set_params(collision="reject")
        if session.detections.rejected:
            app.panels.detection.grasp_colour.value = "quality"
            app._other_clicked("rejected", 0)
            g = session.detections.rejected[0]
            app.cameras.frame_attempt(g, [] if g.collision_point is None else [{"point": g.collision_point}])
            shot("failure_rejected.png")
        else:
            print("no rejected grasp on the pile run's first scene: no failure_rejected.png")
        ctx.close()
    server.stop()


if __name__ == "__main__":
    main()
