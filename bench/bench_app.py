"""The app as a user feels it, in a real browser, beside an earlier implementation measured
in the same run.

    .venv/bin/python bench/bench_app.py [--baseline REF] [--repeats 15] [--steps 100]

For this checkout and for ``--baseline`` (a git revision, default 3d6e221: the app before the
redraw that sends only what changed; checked out into a temporary worktree), one process
each: the real viser server with the shipped checkpoint and a pile of 5 blocks (seed 10),
driven in headless Chromium with Playwright:

- an ε change: from typing the value (Enter) until the page shows the new grasp count;
- a pick from the grasp list: from the click until the page shows the grasp's panel (the
  same redraw moves the Panda hand there);
- a clutter-removal step: from the click until the server is idle and the page shows the
  step's attempt (execute, rescan, detect, redraw; this checkout's Step replays the motion
  only when asked, the baseline's always did: that row is measured both ways here);
- memory: the server's RSS before and after ``--steps`` steps, server side.

Medians (and p90) over ``--repeats``; the machine is shared, so compare within a run.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import beside_baseline, headless, report, rss_mb, table, use_checkout  # noqa: E402


def wait_for(cond, timeout=60.0):
    t = time.time()
    while time.time() - t < timeout:
        if cond():
            return
        time.sleep(0.005)
    raise TimeoutError


def measure(repeats: int, steps: int, replay_variants: bool) -> dict:
    """Runs in the child process (the checkout under test first on sys.path)."""
    import numpy as np
    from playwright.sync_api import sync_playwright

    from app.main import start

    open_page = headless().open_page  # this checkout's, whichever app is measured

    server, session, app = start(["--port", "0", "--n-objects", "5", "--seed", "10"])
    out: dict = {}
    with sync_playwright() as p:
        ctx, page = open_page(p, server.get_port(), viewport={"width": 1280, "height": 800})
        wait_for(lambda: len(server.get_clients()) > 0)
        time.sleep(2.0)

        def shows(text: str, timeout=60000):
            page.wait_for_function(
                "(t) => document.body.innerText.includes(t)", arg=text, timeout=timeout, polling=10
            )

        # ε changes, alternating between two values with different grasp counts
        page.get_by_role("tab", name="Detection").click()
        box = (
            page.locator("label", has_text="Quality threshold")
            .first.locator("xpath=ancestor::div[contains(@class,'Flex-root')][1]")
            .locator("input:not([type='hidden'])")
        )
        eps = []
        values = ("0.5", "0.95")
        for k in range(repeats + 1):
            v = values[k % 2]
            n_before = len(session.detections)
            t = time.perf_counter()
            box.fill(v)
            box.press("Enter")
            wait_for(lambda: abs(session.params.threshold - float(v)) < 1e-6)
            n = len(session.detections)
            shows(f"{n} grasps ·")
            if k > 0 and n != n_before:  # the first sets the start value
                eps.append((time.perf_counter() - t) * 1000)
        out["eps_ms"] = eps
        # picks from the grasp list (at ε 0.5)
        box.fill("0.5")
        box.press("Enter")
        wait_for(lambda: abs(session.params.threshold - 0.5) < 1e-6)
        shows(f"{len(session.detections)} grasps ·")
        page.get_by_role("tab", name="Grasps").click()
        picks = []
        for k in range(min(repeats, len(session.detections))):
            page.locator(f"[id='{app.grasp_list._impl.uuid}']").click()
            option = page.get_by_role("option").nth(1 + k)
            t = time.perf_counter()
            option.click()
            shows(f"Grasp #{k}")
            picks.append((time.perf_counter() - t) * 1000)
        out["pick_ms"] = picks
        # clutter-removal steps
        page.get_by_role("tab", name="Clutter removal").click()

        def steps_ms(n_steps: int) -> list:
            times = []
            for _ in range(n_steps):
                if session.round_over():
                    session.new_scene()
                    app.redraw()
                    time.sleep(0.5)
                n = len(session.attempts)
                t = time.perf_counter()
                page.get_by_role("button", name="Step (execute the strategy's grasp)").click()
                wait_for(lambda: len(session.attempts) > n and session.busy is None, timeout=120)
                shows(f"{len(session.detections)} grasps ·")
                times.append((time.perf_counter() - t) * 1000)
            return times

        replay = getattr(app, "replay_steps", None)
        if replay is not None:
            replay.value = False
            out["step_ms"] = steps_ms(max(3, repeats // 2))
            if replay_variants:
                replay.value = True
                out["step_replay_ms"] = steps_ms(max(3, repeats // 2))
                replay.value = False
        else:  # the baseline's Step always replayed the motion
            out["step_replay_ms"] = steps_ms(max(3, repeats // 2))
        ctx.close()
    # memory over many steps, server side
    session.set_params(threshold=0.6)
    mem = [rss_mb()]
    done = 0
    while done < steps:
        if session.step() is None:
            session.new_scene()
        else:
            done += 1
        app.redraw()
    mem.append(rss_mb())
    out["rss_mb"] = mem
    server.stop()
    out["p90"] = {k: float(np.percentile(v, 90)) for k, v in out.items() if k.endswith("_ms") and v}
    return out


def child_main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--src", required=True)
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--steps", type=int, default=100)
    args = ap.parse_args(argv)
    use_checkout(args.src)  # the checkout under test, not the editable install of this one
    report(measure(args.repeats, args.steps, replay_variants=True))


def main() -> None:
    if sys.argv[1:2] == ["--child"]:
        child_main(sys.argv[2:])
        return
    import numpy as np

    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline", default="3d6e221", help="git revision measured beside this checkout")
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--steps", type=int, default=100)
    args = ap.parse_args()
    base, ours = beside_baseline(
        __file__, args.baseline, ["--repeats", str(args.repeats), "--steps", str(args.steps)]
    )

    def cell(res: dict, key: str) -> str:
        v = res.get(key)
        if not v:
            return "n/a"
        return f"{np.median(v):7.0f} ms (p90 {np.percentile(v, 90):.0f}, n {len(v)})"

    rows = [
        ("ε change -> new grasp count in the page", cell(ours, "eps_ms"), cell(base, "eps_ms")),
        ("pick from the grasp list -> its panel", cell(ours, "pick_ms"), cell(base, "pick_ms")),
        ("step (execute, rescan, detect, redraw)", cell(ours, "step_ms"), "n/a (it always replayed)"),
        ("step with the motion replayed", cell(ours, "step_replay_ms"), cell(base, "step_replay_ms")),
        (
            f"server RSS before / after {args.steps} steps",
            "{:.0f} / {:.0f} MB".format(*ours["rss_mb"]),
            "{:.0f} / {:.0f} MB".format(*base["rss_mb"]),
        ),
    ]
    table(f"app in headless Chromium: this checkout | baseline {args.baseline} (same run)", rows)


if __name__ == "__main__":
    main()
