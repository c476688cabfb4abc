"""GIGA and a plugin planner in the page, end to end: the real viser server in headless
Chromium, GIGA's grasps and its occupancy drawn, the planner dropdown and the comparison of
two planners (GIGA against VGN, against an installed plugin)."""

from __future__ import annotations

import sys

import pytest
from conftest import SHARED, SHIPPED, choose, has_node, open_app_page, wait_for

from vgn.planners import reload_plugins

pytestmark = pytest.mark.browser
GIGA = SHARED / "reference" / "giga" / "giga_pile.pt"


@pytest.fixture(scope="module")
def giga_app(example_plugin_site, request):
    if not GIGA.is_file():
        pytest.skip(f"GIGA's released checkpoint is not at {GIGA}")
    chromium = request.getfixturevalue("chromium")  # (after the skip above: no browser for nothing)
    site = example_plugin_site  # installed as a user would (once for the session, conftest)
    sys.path.insert(0, str(site))
    reload_plugins()
    from app.main import start

    server, session, app = start(
        ["--port", "0", "--planner", "giga", "--checkpoint", str(GIGA), str(SHIPPED), "--n-objects", "4",
         "--seed", "10"]
    )  # fmt: skip
    session.set_params(threshold=0.6)  # both planners find grasps on the blocks left after an execution
    app.panels.detection.settings.eps.value = 0.6
    app.redraw()
    try:
        ctx, page = open_app_page(chromium, server.get_port(), viewport={"width": 1280, "height": 800})
        wait_for(lambda: len(server.get_clients()) > 0, what="a connected client")
        yield server, session, app, page
        ctx.close()
    finally:
        server.stop()
        session.close()
        sys.path.remove(str(site))
        sys.modules.pop("vgn_example_planner", None)
        reload_plugins()


def test_giga_grasps_and_occupancy_in_the_page(giga_app):
    server, session, app, page = giga_app
    assert session.planner == "giga" and len(session.detections) > 0
    page.wait_for_function("() => document.body.innerText.includes('Planner giga')", timeout=30000)
    wait_for(lambda: has_node(page, "/grasps/finger_l"), what="GIGA's grippers in the page")
    wait_for(lambda: has_node(page, "/occupancy"), what="GIGA's occupancy surface in the page")
    # the occupancy's outline in the slice, beside the quality's slice
    page.get_by_role("tab", name="Detection").click()
    choose(page, app.panels.detection.volume.quality_view, "slice")
    choose(page, app.panels.detection.volume.occupancy_view, "slice")
    wait_for(lambda: has_node(page, "/occupancy_outline") and not has_node(page, "/occupancy"),
             what="the occupancy's outline in the slice")  # fmt: skip
    wait_for(lambda: has_node(page, "/quality_slice"), what="the quality's slice")
    choose(page, app.panels.detection.volume.quality_view, "points")
    choose(page, app.panels.detection.volume.occupancy_view, "surface")
    wait_for(lambda: has_node(page, "/occupancy"), what="the surface back")
    # executed as VGN's are, and the attempt names its planner
    session.select(0)
    app.run_long("execute", app.execute_selected).result(timeout=300)
    assert session.attempts[-1].planner["planner"] == "giga"
    wait_for(lambda: session.busy is None, what="the server idle")
    app.close_motion()  # back to the scene as it is now


def test_planner_dropdown_and_comparison_of_two_planners(giga_app):
    server, session, app, page = giga_app
    panel = app.panels.detection
    assert {"vgn", "giga", "antipodal", "top-down"} <= set(panel.picker.planner.options)  # the plugin too
    assert "top-down" in panel.comparison.compare.options
    page.get_by_role("tab", name="Detection").click()
    choose(page, panel.comparison.compare, "vgn")  # VGN on its shipped checkpoint beside GIGA
    wait_for(lambda: session.detection.compare_detector is not None and session.busy is None, 60, "VGN")
    assert len(session.detection.compare_detections) > 0
    wait_for(lambda: has_node(page, "/compare/finger_l"), what="VGN's grasps in orange")
    page.wait_for_function("() => document.body.innerText.includes('giga · giga_pile.pt')", timeout=30000)
    choose(page, panel.comparison.compare, "top-down")  # the plugin, beside GIGA
    wait_for(
        lambda: (
            session.detection.compare_detections.planner.get("planner") == "top-down" and session.busy is None
        ),
        what="the plugin's grasps",
    )
    choose(page, panel.comparison.compare, "(none)")
    wait_for(lambda: not has_node(page, "/compare/finger_l"), what="the comparison gone")
    # the planner itself, from the page: VGN, then GIGA again (its checkpoint kept)
    choose(page, panel.picker.planner, "vgn")
    wait_for(lambda: session.planner == "vgn" and session.busy is None, what="the planner switched")
    wait_for(lambda: not has_node(page, "/occupancy"), what="no occupancy for VGN")
    choose(page, panel.picker.planner, "giga")
    wait_for(lambda: session.planner == "giga" and session.busy is None, what="GIGA again")
    assert session.checkpoint == GIGA
    wait_for(lambda: has_node(page, "/occupancy"), what="GIGA's occupancy again")
