"""The app's page in headless Chromium (Debian's), for the browser tests and the benchmarks
that drive it with Playwright: where the browser is and the flags it needs here (no GPU, no
network beyond this machine)."""

from __future__ import annotations

import shutil
import tempfile
import time

__all__ = ["CHROMIUM", "CHROMIUM_ARGS", "open_page"]

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
#: headless, without the sandbox (root) or the GPU, and without Chromium's own traffic
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def open_page(pw, port: int, **kw):
    """A fresh Chromium (its own profile) on the app at 127.0.0.1:``port``, connected;
    ``pw`` is a started Playwright, ``kw`` go to its persistent context. Returns
    (context, page); close the context when done."""
    ctx = pw.chromium.launch_persistent_context(
        user_data_dir=tempfile.mkdtemp(), executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS, **kw
    )
    page = ctx.pages[0]
    page.goto(f"http://127.0.0.1:{port}/")
    page.wait_for_function("() => !document.body.innerText.includes('Connecting...')", timeout=60000)
    return ctx, page


def open_picture_page(pw, port: int):
    """:func:`open_page` at 1280 x 800 for the README's pictures, drawn (3 s) and without
    viser's "Software WebGL" notice (headless Chromium draws without a GPU)."""
    ctx, page = open_page(pw, port, viewport={"width": 1280, "height": 800})
    time.sleep(3)
    note = page.locator(".mantine-Notification-root", has_text="Software WebGL")
    if note.count():
        note.locator("button").click()
    return ctx, page
