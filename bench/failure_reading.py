"""Failure pictures for a reading test: can a reader tell why an attempt failed from the
picture alone? One attempt of each failure kind from a pile run and a packed run (and a grasp
the collision check rejected, on a new scene of each kind), opened in the app's failure
browser and framed on its hand, with every word that names the cause taken off the page (the
attempt's text and the contacts' 3D labels; only the 3D view left of the control panel is captured, the cameras' frustums hidden),
in headless Chromium.

.venv/bin/python bench/failure_reading.py --pile RUN_DIR --packed RUN_DIR --out-dir DIR

Writes ``DIR/picture_NN.png`` in a shuffled order (seed 0), ``DIR/legend.md`` (what the
colours mean: all a reader is told) and ``DIR/key.json`` (which cause each picture shows: for
whoever marks the answers, not for the reader).
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

#: the causes a reader may name, with the words of the legend
CAUSES = {
    "collision_pregrasp": "the open hand already touched something where it appeared, before moving in",
    "collision_approach": "the hand hit something while moving in",
    "nothing_grasped": "the fingers closed on nothing (or too little to hold)",
    "slipped": "the fingers closed on the object, but it was not held when the hand lifted",
    "rejected": "not executed: the collision check rejected it before execution",
}

LEGEND = """You see a 3D view of a robot grasp attempt in a cluttered scene (objects on a table, a
translucent cube around the workspace). The executed grasp is drawn as a magenta gripper (a
Panda hand, translucent). Dots are contacts recorded during the attempt: red = touched while
the hand moved in (approach), orange = touched while the fingers closed, green = still touched
after the lift. A faded gripper with translucent boxes and one red dot is a grasp that was not
executed: the boxes are the volume the open hand would sweep moving in, the red dot what they
would hit. For each picture, name the one cause that fits best:
""" + "\n".join(f"- {k}: {v}" for k, v in CAUSES.items())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--pile", type=Path, required=True)
    ap.add_argument("--packed", type=Path, required=True)
    ap.add_argument("--out-dir", type=Path, required=True)
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    from app.headless import open_picture_page
    from app.main import start

    args.out_dir.mkdir(parents=True, exist_ok=True)
    server, session, app = start(
        ["--port", "0", "--data-root", str(args.pile.parent), "--run", str(args.pile)]
    )
    shots: list[tuple[str, str, Path]] = []  # (scene kind, cause, picture)
    tmp = args.out_dir / "unordered"
    tmp.mkdir(exist_ok=True)

    def clean() -> None:
        """Take every word that names the cause off the page."""
        app.panels.failures.attempt_info.content = ""
        for name in list(app.server.scene._handle_from_node_name):
            if name.startswith("/contacts/label_"):
                app.server.scene.remove_by_name(name)

    with sync_playwright() as p:
        ctx, page = open_picture_page(p, server.get_port())

        def shot(kind: str, cause: str, tab: str) -> None:
            page.get_by_role("tab", name=tab).click()
            time.sleep(3)
            path = tmp / f"{kind}_{cause}.png"
            # the 3D view left of the control panel (whose text names the attempt's reason)
            page.screenshot(path=str(path), clip={"x": 0, "y": 0, "width": 860, "height": 800})
            shots.append((kind, cause, path))
            print(f"{kind} {cause}: {path}")

        app.panels.detection.comparison.grasp_colour.value = "outcome"
        app.panels.detection.volume.quality_view.value = "off"
        app.panels.grasps.hand_opacity.value = 0.35
        app.panels.sensing.show_cams.value = False
        for kind, run in (("pile", args.pile), ("packed", args.packed)):
            session.load_run(run)
            for cause in ("collision_pregrasp", "collision_approach", "nothing_grasped", "slipped"):
                k = next((i for i, a in enumerate(session.attempts) if a.reason == cause), None)
                if k is None:
                    print(f"{run}: no {cause} attempt")
                    continue
                session.open_attempt(k)
                app.redraw()
                app.frame_attempt()
                clean()
                shot(kind, cause, "Failures")
        session.set_params(collision="reject")
        for kind in ("pile", "packed"):
            for seed in range(20):
                session.new_scene(kind=kind, objects=f"original/{kind}/heldout", seed=seed)
                if session.detections.rejected:
                    break
            if not session.detections.rejected:
                print(f"no rejected grasp on 20 new {kind} scenes")
                continue
            app.panels.detection.comparison.grasp_colour.value = "quality"
            app._other_clicked("rejected", 0)
            g = session.detections.rejected[0]
            app.cameras.frame_attempt(g, [] if g.collision_point is None else [{"point": g.collision_point}])
            clean()
            shot(kind, "rejected", "Grasps")
            app.panels.detection.comparison.grasp_colour.value = "outcome"
        ctx.close()
    server.stop()
    random.Random(0).shuffle(shots)
    key = {}
    for n, (kind, cause, path) in enumerate(shots, 1):
        name = f"picture_{n:02d}.png"
        path.rename(args.out_dir / name)
        key[name] = {"scene": kind, "cause": cause}
    tmp.rmdir()
    (args.out_dir / "legend.md").write_text(LEGEND + "\n")
    (args.out_dir / "key.json").write_text(json.dumps(key, indent=1) + "\n")
    print(f"{len(key)} pictures, legend and key in {args.out_dir}")


if __name__ == "__main__":
    main()
