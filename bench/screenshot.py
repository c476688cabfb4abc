"""Regenerate the README's pictures of the app on the shipped checkpoint, in headless Chromium.

.venv/bin/python bench/screenshot.py [--out-dir docs]

Writes ``screenshot.png`` (the default page: the Detection tab, the camera framing the pile),
``screenshot_slice.png`` (the quality volume as a slice, with its colour bar),
``screenshot_depth.png`` (one of the scan's depth images in the Sensing tab, grasps coloured
by rank), ``screenshot_failure.png`` (the first failed attempt of up to 30 steps on piles of
everyday/test objects, opened in the failure browser with its contacts) and, with ``--compare CKPT``, ``screenshot_compare.png``
(the second checkpoint's grasps beside the first's) and, with ``--giga CKPT`` (GIGA's
released giga_pile.pt), ``screenshot_giga.png`` (GIGA's grasps and its occupancy's 0.5 surface
on one side view, GIGA's own setting; VGN's grasps on the same scan in orange). The README's comparison picture uses an
earlier shipped checkpoint, c15: ``git show 5060ae0:checkpoints/vgn_ours.pt > /tmp/c15.pt``.

    .venv/bin/python bench/screenshot.py --giga ../shared/reference/giga/giga_pile.pt --only-giga
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out-dir", default=str(Path(__file__).resolve().parents[1] / "docs"))
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--objects", default="blocks")
    ap.add_argument("--threshold", type=float, default=0.8)
    ap.add_argument("--compare", help="a second checkpoint for the comparison picture")
    ap.add_argument("--giga", help="GIGA's released checkpoint for its picture")
    ap.add_argument("--only-giga", action="store_true", help="make only GIGA's picture")
    args = ap.parse_args()
    if args.giga:
        giga_picture(args)
    if args.only_giga:
        return
    from playwright.sync_api import sync_playwright

    from app.headless import open_picture_page
    from app.main import start

    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ckpts = ["--checkpoint", str(Path(__file__).resolve().parents[1] / "checkpoints" / "vgn_ours.pt")]
    if args.compare:
        ckpts += [args.compare]
    server, session, app = start(["--port", "0", "--seed", str(args.seed), "--objects", args.objects, *ckpts])
    session.set_params(threshold=args.threshold)
    app.panels.detection.settings.eps.value = args.threshold
    app.redraw()
    with sync_playwright() as p:
        ctx, page = open_picture_page(p, server.get_port())
        app.frame_view()

        def shot(tab: str, name: str, scroll_to: str | None = None) -> None:
            """Open ``tab`` (scrolled to the text ``scroll_to``), let the page draw, shoot."""
            page.get_by_role("tab", name=tab).click()
            time.sleep(2)
            if scroll_to is not None:
                page.get_by_text(scroll_to).scroll_into_view_if_needed()
            time.sleep(2)
            page.screenshot(path=str(out / name))

        shot("Detection", "screenshot.png")
        app.panels.detection.volume.quality_view.value = "slice"
        app.panels.detection.volume.slice_axis.value = "z"
        best = max(session.detections, key=lambda g: g.quality, default=None)
        app.panels.detection.volume.slice_index.value = (
            best.voxel_index[2] if best is not None and best.voxel_index else 12
        )
        app.panels.detection.volume.quality_min.value = 0.3
        app.redraw()
        shot("Detection", "screenshot_slice.png")
        app.panels.detection.volume.quality_view.value = "points"
        app.panels.detection.volume.quality_min.value = 0.7
        app.panels.detection.comparison.grasp_colour.value = "rank"
        app.panels.sensing.depth_view.value = app.panels.sensing.depth_view.options[1]
        app.redraw()
        shot("Sensing", "screenshot_depth.png")
        app.panels.sensing.depth_view.value = "(none)"
        app.panels.detection.comparison.grasp_colour.value = "quality"
        if args.compare:
            session.set_compare_checkpoint(args.compare)
            app.panels.detection.comparison.compare_ckpt.value = args.compare
            app.panels.detection.comparison.compare.value = "vgn"
            app.redraw()
            shot("Detection", "screenshot_compare.png", scroll_to="at the same spot")
            session.set_compare_checkpoint(None)
            app.panels.detection.comparison.compare.value = "(none)"
        failed = None
        session.new_scene(kind="pile", objects="everyday/test", seed=args.seed)  # where failures are
        for k in range(30):
            res = session.step()
            if res is None:
                session.new_scene(kind="pile", objects="everyday/test", seed=args.seed + 1 + k)
                continue
            if not res.success:
                failed = len(session.attempts) - 1
                break
        if failed is not None:
            app.panels.failures.outcome.value = "failure"
            app.redraw()
            app.panels.failures.attempt.value = next(
                o for o in app.panels.failures.attempt.options if o.startswith(f"#{failed} ")
            )
            app.open_attempt()
            app.panels.detection.comparison.grasp_colour.value = "outcome"
            app.redraw()
            shot("Failures", "screenshot_failure.png", scroll_to="finger gap at the close")
        else:
            print("no failure in 30 steps: no screenshot_failure.png")
        ctx.close()
    server.stop()
    print(f"wrote the pictures in {out}")


def giga_picture(args) -> None:
    """GIGA's grasps and occupancy beside VGN's grasps on one scan: ``screenshot_giga.png``."""
    from playwright.sync_api import sync_playwright

    from app.headless import open_picture_page
    from app.main import start

    out = Path(args.out_dir)
    shipped = str(Path(__file__).resolve().parents[1] / "checkpoints" / "vgn_ours.pt")
    server, session, app = start(
        ["--port", "0", "--seed", str(args.seed), "--objects", args.objects, "--planner", "giga",
         "--checkpoint", args.giga, shipped]
    )  # fmt: skip
    session.set_params(threshold=args.threshold)
    app.panels.detection.settings.eps.value = args.threshold
    session.scan(protocol="side")  # GIGA's own setting: one side view (its networks were trained on such)
    app.panels.sensing.cameras.value = "side"
    session.set_compare("vgn")
    app.panels.detection.comparison.compare.value = "vgn"
    app.redraw()
    with sync_playwright() as p:
        ctx, page = open_picture_page(p, server.get_port())
        app.frame_view()
        page.get_by_role("tab", name="Detection").click()
        time.sleep(2)
        page.get_by_text("at the same spot").scroll_into_view_if_needed()
        page.mouse.move(300, 760)  # no hint over the panel
        time.sleep(2)
        page.screenshot(path=str(out / "screenshot_giga.png"))
        ctx.close()
    server.stop()
    session.close()


if __name__ == "__main__":
    main()
