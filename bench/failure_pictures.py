"""The README's failure pictures: one attempt of each kind, opened in the app's failure browser
from benchmark runs, framed on its hand and contacts, in headless Chromium.

.venv/bin/python bench/failure_pictures.py --pile RUN_DIR --packed RUN_DIR [--out-dir docs]

Writes ``failure_slip.png`` (a pile attempt that slipped), ``failure_clutter.png`` (a pile
attempt whose hand hit an object on the approach), ``failure_packed.png`` (the same in a
packed scene), ``failure_nothing.png`` (the fingers closed to 10 % of the opening or less) and
``failure_rejected.png`` (a grasp the collision check rejected, with the boxes it swept and the
point they touched, on the first new pile of original/pile/heldout, seeds 0-19, that has one).
Each attempt is the first of its kind among those the app browses of the run (its last 300).
The runs: any ``vgn benchmark`` output of record version 2 or later (contacts recorded).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from vgn.attempts import Attempt  # noqa: E402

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
    from app.texts import attempt_text

    runs = {"pile": args.pile, "packed": args.packed}
    args.out_dir.mkdir(parents=True, exist_ok=True)
    server, session, app = start(
        ["--port", "0", "--data-root", str(args.pile.parent), "--run", str(args.pile)]
    )
    with sync_playwright() as p:
        ctx, page = open_picture_page(p, server.get_port())

        def shot(name: str, tab: str = "Failures") -> None:
            page.get_by_role("tab", name=tab).click()
            time.sleep(3)
            page.screenshot(path=str(args.out_dir / name))
            print(f"wrote {args.out_dir / name}")

        # the executed grasp red, the others grey; the hand light and the quality volume off, so
        # that the objects and the contacts show
        app.panels.detection.comparison.grasp_colour.value = "outcome"
        app.panels.detection.volume.quality_view.value = "off"
        app.panels.grasps.hand_opacity.value = 0.35
        for name, (run, want) in KINDS.items():
            session.load_run(runs[run])  # (the app browses a run's last MAX_ATTEMPTS attempts)
            k = next((i for i, a in enumerate(session.attempts) if want(a)), None)
            if k is None:
                print(f"{runs[run]}: no attempt for {name}")
                continue
            app.panels.failures.attempt_info.content = attempt_text(session.open_attempt(k))  # as Open does
            app.redraw()
            app.frame_attempt()
            shot(name)
        # a rejected grasp: the first new pile of the held-out family whose detections have one
        app.panels.failures.attempt_info.content = ""
        session.set_params(collision="reject")
        for seed in range(20):
            session.new_scene(kind="pile", objects="original/pile/heldout", seed=seed)
            if session.detections.rejected:
                break
        if session.detections.rejected:
            app.panels.detection.comparison.grasp_colour.value = "quality"
            app._other_clicked("rejected", 0)
            g = session.detections.rejected[0]
            app.cameras.frame_attempt(g, [] if g.collision_point is None else [{"point": g.collision_point}])
            shot("failure_rejected.png", "Grasps")
        else:
            print("no rejected grasp on the pile run's first scene: no failure_rejected.png")
        ctx.close()
    server.stop()


if __name__ == "__main__":
    main()
