"""The app as a user feels it, in a real browser, beside an earlier implementation measured
in the same run.

    .venv/bin/python bench/bench_app.py [--baseline REF] [--repeats 15] [--steps 100]

For this checkout and for ``--baseline`` (a git revision, default 3d6e221: the app before the
redraw that sends only what changed; checked out into a temporary worktree), one process
each: the real viser server with the shipped checkpoint and a pile of 5 blocks (seed 10),
driven in headless Chromium with Playwright:

- an ε change: from typing the value until the page shows the new grasp count and the 3D
  view has drawn the new grippers (a frame drawn from the new instances);
- a pick from the grasp list: from the click until the page shows the grasp's panel and the
  3D view has drawn the selection (the Panda hand at the grasp, its gripper magenta);
- a clutter-removal step: from the click until the server is idle and the page shows the
  step's attempt (execute, rescan, detect, redraw; this checkout's Step replays the motion
  only when asked, the baseline's always did: that row is measured both ways here);
- memory: the server's RSS before and after ``--steps`` steps, server side.

"Drawn" is read off the page's own three.js scene: a hook after each render notes what the
frame drew (how many grippers' palms have a non-zero scale; where the selected hand and
each palm are, and the palms' colours), and a frame counts once its task has ended, which
with software compositing is after the canvas was read back for the screen. The same probe
measures both revisions. Each row also gives the median time until the text alone showed.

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


#: Installed once in the page: after every render of the viewer's scene, what that frame
#: drew (see the module docstring); ``window.__vgnDrawn`` holds the latest frame's record.
PROBE_JS = """() => {
  const M = window.__viserMutable;
  const scene = M.scene;
  if (scene.__vgnProbe) return;
  scene.__vgnProbe = true;
  let mat = null, col = null, v = null;
  function shown(o) {
    for (; o; o = o.parent) { if (!o.visible) return false; if (o === scene) return true; }
    return false;
  }
  function im2(name) {
    const node = M.nodeRefFromName[name];
    let found = null;
    if (node && shown(node)) node.traverse((o) => { if (o.isInstancedMesh2 && found === null) found = o; });
    return found;
  }
  const prev = scene.onAfterRender;
  scene.onAfterRender = function (...args) {
    if (prev) prev.apply(this, args);
    const palm = im2("/grasps/palm");
    const rec = { frame: (window.__vgnDrawn ? window.__vgnDrawn.frame : 0) + 1, n: 0, palms: [], colors: [], sel: null };
    if (palm !== null) {
      if (mat === null) { mat = palm.matrixWorld.clone(); col = palm.material.color.clone(); v = palm.position.clone(); }
      for (let i = 0; i < palm.instancesCount; i++) {
        if (palm.getVisibilityAt && !palm.getVisibilityAt(i)) continue;
        palm.getMatrixAt(i, mat);
        if (Math.abs(mat.determinant()) < 1e-12) continue;
        mat.premultiply(palm.matrixWorld);
        v.setFromMatrixPosition(mat);
        rec.n += 1;
        rec.palms.push([i, v.x, v.y, v.z]);
        palm.getColorAt(i, col);
        rec.colors.push([col.r, col.g, col.b]);
      }
    }
    const hand = M.nodeRefFromName["/selected"];
    if (hand && shown(hand) && v !== null) { v.setFromMatrixPosition(hand.matrixWorld); rec.sel = [v.x, v.y, v.z]; }
    window.__vgnDrawn = rec;
  };
}"""

#: True once the page shows ``text`` (a regular expression; noting when, in ``window.__vgnTextAt``) and its latest
#: drawn frame has ``n`` grippers (``pick`` None) or has drawn grasp ``pick`` selected.
DRAWN_JS = """([text, n, pick]) => {
  const now = performance.now();
  if (!new RegExp(text).test(document.body.innerText)) return false;
  if (window.__vgnTextAt === null) window.__vgnTextAt = now;
  const d = window.__vgnDrawn;
  if (!d) return false;
  if (pick === null) return d.n === n;
  const k = d.palms.findIndex((p) => p[0] === pick);
  if (k < 0 || d.sel === null) return false;
  const p = d.palms[k], c = d.colors[k];
  const near = Math.hypot(p[1] - d.sel[0], p[2] - d.sel[1], p[3] - d.sel[2]) < 1e-4;
  return near && c[0] > 0.99 && c[1] < 0.01 && c[2] > 0.99;
}"""


def measure(repeats: int, steps: int, replay_variants: bool, ui_only: bool = False) -> dict:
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
            """Wait until the page shows ``text`` (a regular expression)."""
            page.wait_for_function(
                "(t) => new RegExp(t).test(document.body.innerText)", arg=text, timeout=timeout, polling=10
            )

        def count(n: int) -> str:
            """The status's grasp count ("1 grasp ·" here, "1 grasps ·" in 3d6e221)."""
            return f"(^|[^0-9]){n} grasps? ·"

        page.wait_for_function("() => !!(window.__viserMutable && window.__viserMutable.scene)")
        page.evaluate(PROBE_JS)

        def mark() -> float:
            """Forget when a text was first seen; returns the page's clock (ms)."""
            return page.evaluate("() => { window.__vgnTextAt = null; return performance.now(); }")

        def drawn(t0: float, pt0: float, text: str, n: int, pick: int | None = None) -> tuple:
            """Wait until the page shows ``text`` and has drawn the state (DRAWN_JS); returns
            (ms until drawn since ``t0``, perf_counter; ms until the text showed since ``pt0``,
            the page's clock at the same moment)."""
            page.wait_for_function(DRAWN_JS, arg=[text, n, pick], timeout=60000, polling=5)
            ms = (time.perf_counter() - t0) * 1000
            return ms, page.evaluate("() => window.__vgnTextAt") - pt0

        def n_grasps() -> int:
            with session.lock:  # (the threshold is set before the detections are)
                return len(session.detections)

        # ε changes, alternating between two values with different grasp counts (in both
        # revisions: 3 and 2 here, 7 and 2 in 3d6e221; 0.95 left 3 here)
        page.get_by_role("tab", name="Detection").click()
        box = (
            page.locator("label", has_text="Quality threshold")
            .first.locator("xpath=ancestor::div[contains(@class,'Flex-root')][1]")
            .locator("input:not([type='hidden'])")
        )
        eps, eps_text = [], []
        values = ("0.5", "0.97")
        n_before = -1
        for k in range(repeats + 1):
            v = values[k % 2]
            pt0 = mark()
            t = time.perf_counter()
            box.fill(v)
            box.press("Enter")
            wait_for(lambda: abs(session.params.threshold - float(v)) < 1e-6)
            n = n_grasps()
            ms, text_ms = drawn(t, pt0, count(n), n)
            if k > 0 and n != n_before:  # the first sets the start value
                eps.append(ms)
                eps_text.append(text_ms)
            n_before = n
        out["eps_ms"], out["eps_text_ms"] = eps, eps_text
        # picks from the grasp list (at ε 0.5), going round the grasps
        box.fill("0.5")
        box.press("Enter")
        wait_for(lambda: abs(session.params.threshold - 0.5) < 1e-6)
        n = n_grasps()
        drawn(time.perf_counter(), mark(), count(n), n)
        page.get_by_role("tab", name="Grasps").click()
        picks, picks_text = [], []
        # the widgets are the panels' since the app's split into panels (issue 28), the app's before
        panels = getattr(app, "panels", None)
        grasp_list = panels.grasps.grasp_list if panels is not None else app.grasp_list
        for j in range(repeats if n > 1 else 0):
            k = j % n
            page.locator(f"[id='{grasp_list._impl.uuid}']").click()
            option = page.get_by_role("option").nth(1 + k)
            option.wait_for()
            pt0 = mark()
            t = time.perf_counter()
            option.click()
            ms, text_ms = drawn(t, pt0, f"Grasp #{k}\\b", n, k)
            picks.append(ms)
            picks_text.append(text_ms)
        out["pick_ms"], out["pick_text_ms"] = picks, picks_text
        if ui_only:
            ctx.close()
            server.stop()
            return out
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
                shows(count(n_grasps()))
                times.append((time.perf_counter() - t) * 1000)
            return times

        replay = panels.rounds.replay_steps if panels is not None else getattr(app, "replay_steps", None)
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
    ap.add_argument("--ui-only", action="store_true")
    args = ap.parse_args(argv)
    use_checkout(args.src)  # the checkout under test, not the editable install of this one
    report(measure(args.repeats, args.steps, replay_variants=True, ui_only=args.ui_only))


def main() -> None:
    if sys.argv[1:2] == ["--child"]:
        child_main(sys.argv[2:])
        return
    import numpy as np

    ap = argparse.ArgumentParser()
    ap.add_argument("--baseline", default="3d6e221", help="git revision measured beside this checkout")
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument(
        "--ui-only", action="store_true", help="only the ε changes and the picks (no steps, no memory)"
    )
    args = ap.parse_args()
    child = ["--repeats", str(args.repeats), "--steps", str(args.steps)] + ["--ui-only"] * args.ui_only
    base, ours = beside_baseline(__file__, args.baseline, child)

    def cell(res: dict, key: str) -> str:
        v = res.get(key)
        if not v:
            return "n/a"
        return f"{np.median(v):7.0f} ms (p90 {np.percentile(v, 90):.0f}, n {len(v)})"

    def ratio(key: str) -> str:
        a, b = ours.get(key), base.get(key)
        return f"{np.median(a) / np.median(b):.2f}x" if a and b else "n/a"

    rows = [
        ("ε change -> new grippers drawn", cell(ours, "eps_ms"), cell(base, "eps_ms"), ratio("eps_ms")),
        ("  ... until the grasp count showed", cell(ours, "eps_text_ms"), cell(base, "eps_text_ms")),
        (
            "pick from the grasp list -> selection drawn",
            cell(ours, "pick_ms"),
            cell(base, "pick_ms"),
            ratio("pick_ms"),
        ),
        ("  ... until its panel showed", cell(ours, "pick_text_ms"), cell(base, "pick_text_ms")),
    ]
    rows += (
        []
        if args.ui_only
        else [
            ("step (execute, rescan, detect, redraw)", cell(ours, "step_ms"), "n/a (it always replayed)"),
            (
                "step with the motion replayed",
                cell(ours, "step_replay_ms"),
                cell(base, "step_replay_ms"),
                ratio("step_replay_ms"),
            ),
        ]
    )
    if "rss_mb" in ours and "rss_mb" in base:
        rows.append(
            (
                f"server RSS before / after {args.steps} steps",
                "{:.0f} / {:.0f} MB".format(*ours["rss_mb"]),
                "{:.0f} / {:.0f} MB".format(*base["rss_mb"]),
            )
        )
    table(
        f"app in headless Chromium: this checkout | baseline {args.baseline} (same run) | ratio of medians",
        rows,
    )


if __name__ == "__main__":
    main()
