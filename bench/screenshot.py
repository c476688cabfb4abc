"""Regenerate docs/screenshot.png: the app on the shipped checkpoint, in headless Chromium.

.venv/bin/python bench/screenshot.py [--out docs/screenshot.png]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "docs" / "screenshot.png"))
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--objects", default="blocks")
    ap.add_argument("--threshold", type=float, default=0.8)
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    from app.headless import open_page
    from app.main import start

    server, session, app = start(["--port", "0", "--seed", str(args.seed), "--objects", args.objects])
    session.set_params(threshold=args.threshold)
    app.eps.value = args.threshold
    app.redraw()
    with sync_playwright() as p:
        ctx, page = open_page(p, server.get_port(), viewport={"width": 1280, "height": 800})
        time.sleep(3)
        note = page.locator(".mantine-Notification-root", has_text="Software WebGL")
        if note.count():
            note.locator("button").click()
        page.get_by_role("tab", name="Detection").click()
        time.sleep(4)
        page.screenshot(path=args.out)
        ctx.close()
    server.stop()
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
