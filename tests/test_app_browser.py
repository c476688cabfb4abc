"""End to end: the real viser server, driven in Debian's headless Chromium with Playwright."""

from __future__ import annotations

import json
import shutil
import tempfile
import time

import jsonschema
import numpy as np
import pytest
from conftest import choose, has_node, open_app_page, wait_for

from app.draw.workspace import GIZMO_NAME
from vgn.grasp import SCHEMA_PATH

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def app_server(good_ckpt):
    from app.main import start

    server, session, app = start(
        ["--port", "0", "--checkpoint", str(good_ckpt), "--n-objects", "4", "--seed", "10"]
    )
    session.set_params(threshold=0.5)
    app.panels.detection.settings.eps.value = 0.5
    app.redraw()
    yield server, session, app
    server.stop()


def found_state(session, app) -> dict:
    """What each test finds the module's server in, and leaves it in: the scene of seed 10
    scanned, at ε 0.5 and the default settings, nothing selected, compared or replayed, and
    the controls the tests change as they were."""
    return {
        # to the micrometre: a scene loaded again is the same to ~1e-16
        "scene": [
            (o["name"], np.round(o["position"], 6).tolist(), np.round(o["orientation_xyzw"], 6).tolist())
            for o in session.sim.get_state()["objects"]
        ],
        "mode": session.mode,
        "params": session.params,
        # the set of grasps (the random strategy's order follows the scan's count)
        "detections": sorted(
            (np.round(g.pose.translation, 6).tolist(), round(g.quality, 6)) for g in session.detections
        ),
        "selected": session.selected,
        "executed": session.last_result is not None,
        "compare": session.detection.compare_checkpoint,
        "motion": app.motion.active,
        "controls": [
            c.value
            for c in (
                app.panels.detection.settings.eps,
                app.panels.detection.settings.floor,
                app.panels.detection.settings.collision,
                app.panels.detection.comparison.compare,
                app.panels.detection.comparison.compare_ckpt,
                app.panels.detection.comparison.show_first,
                app.panels.detection.volume.quality_view,
                app.panels.sensing.depth_view,
            )
        ],
    }


@pytest.fixture
def unchanged_server(app_server):
    """The module's server, for a test that leaves it as it found it (checked after)."""
    _, session, app = app_server
    before = found_state(session, app)
    yield app_server
    wait_for(lambda: session.busy is None, timeout=120, what="the server idle")
    assert found_state(session, app) == before, "the test changed the module's server"


@pytest.fixture
def restored_server(app_server):
    """The module's server, for a test that executes grasps or opens attempts on it: the
    scene it found is loaded again after it (a scan), the motion closed and the selection
    cleared, and checked to be as it was."""
    _, session, app = app_server
    before = found_state(session, app)
    scene = session.export_scene()
    yield app_server
    wait_for(lambda: session.busy is None, timeout=120, what="the server idle")
    app.close_motion()
    if found_state(session, app) != before:
        app.run_long("put back", session.load_scene, scene, name="the scene the test found").result(
            timeout=300
        )
        session.select(None)
        app.redraw()
    assert found_state(session, app) == before, "the module's server was not put back"


@pytest.fixture(scope="module")
def page(app_server, chromium):
    server, session, app = app_server
    ctx, pg = open_app_page(
        chromium, server.get_port(), viewport={"width": 1280, "height": 800}, accept_downloads=True
    )
    wait_for(lambda: len(server.get_clients()) > 0, what="a connected client")
    yield pg
    ctx.close()


def in_scene(page, name: str) -> bool:
    """Whether the page's scene tree holds ``name`` (labels are there without a 3D object)."""
    return page.evaluate("(n) => !!window.__viserMutable && n in window.__viserMutable.nodeRefFromName", name)


def test_page_shows_scene_and_grasps(page, unchanged_server):
    _, session, app = unchanged_server
    wait_for(lambda: has_node(page, "/grasps/finger_l"), what="grippers in the page")
    assert app.grasps.grippers.count == len(session.detections) > 0
    # the first grasps carry the index the Grasps list gives them
    from app.draw.grasps import LABELLED

    n = min(LABELLED, len(session.detections))
    wait_for(
        lambda: all(in_scene(page, f"/grasp_labels/{i}") for i in range(n)), what="the grippers' indices"
    )
    assert not in_scene(page, f"/grasp_labels/{n}")
    assert any(has_node(page, f"/objects/o{uid}_{o.name}") for uid, o in session.sim.objects.items())
    assert has_node(page, "/world/table")
    assert not has_node(page, "/tsdf/surface")  # off by default: it would bury the objects
    page.screenshot(path=str(tempfile.gettempdir() + "/vgn_app.png"))


def slider_input(page, label: str):
    return (
        page.locator("label", has_text=label)
        .first.locator("xpath=ancestor::div[contains(@class,'Flex-root')][1]")
        .locator("input:not([type='hidden'])")
    )


def test_epsilon_slider_changes_the_grippers_drawn(page, unchanged_server):
    _, session, app = unchanged_server
    page.get_by_role("tab", name="Detection").click()
    before = app.grasps.grippers.count
    assert before == len(session.detections) > 0  # the scene at ε 0.5 has grasps
    box = slider_input(page, "Quality threshold")
    box.fill("0.99")
    box.press("Enter")
    wait_for(lambda: abs(session.params.threshold - 0.99) < 1e-6, what="the threshold to reach the server")
    # nothing reaches 0.99 here: the adaptive floor (on by default) shows the clear grasps
    # above it, and the page says so
    assert len(session.detections) > 0 and all(g.quality < 0.99 for g in session.detections)
    page.wait_for_function("() => document.body.innerText.includes('No grasp reaches ε 0.99')", timeout=30000)
    floor = slider_input(page, "Adaptive floor")
    floor.fill("0")
    floor.press("Enter")
    wait_for(lambda: session.params.floor is None, what="the floor off")
    # without the floor, ε 0.99 leaves no grasp at all
    wait_for(lambda: app.grasps.grippers.count == 0, what="no grippers")
    assert len(session.detections) == 0
    box.fill("0.5")
    box.press("Enter")
    floor.fill("0.5")
    floor.press("Enter")
    wait_for(
        lambda: (session.params.threshold, session.params.floor) == (0.5, 0.5), what="ε and the floor back"
    )
    wait_for(lambda: app.grasps.grippers.count == before, what="the grippers to come back")


def test_collision_check_draws_the_rejected_grasps_faded(page, unchanged_server):
    _, session, app = unchanged_server
    page.get_by_role("tab", name="Detection").click()
    choose(page, app.panels.detection.settings.collision, "reject")
    wait_for(lambda: session.params.collision == "reject", what="the collision mode to reach the server")
    assert session.detections.rejected, "this scene at epsilon 0.5 has grasps the check rejects"
    wait_for(lambda: has_node(page, "/rejected/finger_l"), what="the rejected grasps in the page")
    page.wait_for_function(
        "() => document.body.innerText.includes('rejected by the collision check')", timeout=30000
    )
    assert app.grasps.grippers.count == len(session.detections)
    # a rejected grasp clicked: what the check saw, the swept boxes and the point they touched
    app._other_clicked("rejected", 0)  # what a click on a faded gripper calls
    wait_for(
        lambda: has_node(page, "/collision/hit") and has_node(page, "/collision/box0"),
        what="the hit point drawn",
    )
    assert app.grasps.collision.shown is session.detections.rejected[0]
    page.wait_for_function("() => document.body.innerText.includes('collision check')", timeout=30000)
    app._grasp_clicked(0)  # a clear grasp selected: nothing of the check is drawn
    wait_for(lambda: not has_node(page, "/collision/hit"), what="the hit point gone")
    app._grasp_clicked(None)
    choose(page, app.panels.detection.settings.collision, "off")
    wait_for(lambda: not has_node(page, "/rejected/finger_l"), what="the rejected grasps to go")
    assert not session.detections.rejected
    choose(page, app.panels.detection.settings.collision, "reject")  # the default again, for the other tests
    wait_for(lambda: session.params.collision == "reject", what="the collision check back on")
    wait_for(lambda: has_node(page, "/rejected/finger_l"), what="the rejected grasps back")


def test_slice_view_depth_image_and_reset_view(page, unchanged_server):
    server, session, app = unchanged_server
    page.get_by_role("tab", name="Detection").click()
    choose(page, app.panels.detection.volume.quality_view, "slice")
    wait_for(lambda: has_node(page, "/quality_slice"), what="the quality slice in the page")
    assert not has_node(page, "/quality")
    page.wait_for_function(
        "() => document.body.innerText.includes('Quality volume, 0.70 to 1')", timeout=30000
    )
    box = slider_input(page, "Slice position")
    box.fill("20")
    box.press("Enter")
    wait_for(
        lambda: int(app.panels.detection.volume.slice_index.value) == 20,
        what="the slice position to reach the server",
    )
    # the quality volume around a grasp: the slice through its voxel
    session.select(0)
    app.redraw()
    page.get_by_role("button", name="Slice through the selected grasp").click()
    z = session.detections[0].voxel_index[2]
    wait_for(
        lambda: int(app.panels.detection.volume.slice_index.value) == z,
        what="the slice through the selected grasp",
    )
    choose(page, app.panels.detection.volume.quality_view, "points")
    wait_for(
        lambda: has_node(page, "/quality") and not has_node(page, "/quality_slice"), what="the points back"
    )
    # a depth image of the scan
    page.get_by_role("tab", name="Sensing").click()
    choose(page, app.panels.sensing.depth_view, "view 2 of 6")
    page.wait_for_function("() => document.body.innerText.includes('depth, view 2 of 6')", timeout=30000)
    assert app.panels.sensing.depth_image.visible
    # moving the camera away, then Reset view, frames the scene again
    client = next(iter(server.get_clients().values()))
    framed = np.array(client.camera.position)
    client.camera.position = (2.0, 2.0, 2.0)
    wait_for(
        lambda: np.linalg.norm(np.array(client.camera.position) - framed) > 1.0,
        what="the camera to move away",
    )
    page.get_by_role("tab", name="Scene").click()
    page.get_by_role("button", name="Reset view").click()
    wait_for(
        lambda: np.linalg.norm(np.array(client.camera.position) - framed) < 1e-3, what="the framing again"
    )
    # as the other tests find the page: no depth image, nothing selected
    page.get_by_role("tab", name="Sensing").click()
    choose(page, app.panels.sensing.depth_view, "(none)")
    wait_for(lambda: app.panels.sensing.depth_view.value == "(none)", what="the depth image off")
    session.select(None)
    app.redraw()


def test_compare_draws_the_second_checkpoints_grasps(page, unchanged_server, good_ckpt):
    _, session, app = unchanged_server
    page.get_by_role("tab", name="Detection").click()
    choose(page, app.panels.detection.comparison.compare_ckpt, str(good_ckpt))  # (nothing compared yet)
    choose(page, app.panels.detection.comparison.compare, "vgn")  # the same network, on that checkpoint
    wait_for(
        lambda: session.detection.compare_detector is not None and session.busy is None,
        what="the second checkpoint",
    )
    assert session.detection.compare_checkpoint == good_ckpt
    wait_for(lambda: has_node(page, "/compare/finger_l"), what="the second checkpoint's grasps in the page")
    n = len(session.detections)
    page.wait_for_function(
        "(n) => document.body.innerText.includes(`at the same spot (1.5 cm): ${n}`)", arg=n, timeout=30000
    )
    page.get_by_label("Show the first planner's grasps").uncheck()
    wait_for(
        lambda: not app.panels.detection.comparison.show_first.value, what="the toggle to reach the server"
    )
    wait_for(
        lambda: all(not h.visible for h in app.grasps.grippers.handles),
        what="the first checkpoint's grasps hidden",
    )
    page.get_by_label("Show the first planner's grasps").check()
    # one of the second checkpoint's grasps, picked from the Grasps list (where they follow the
    # first's) or clicked: its own panel text
    page.get_by_role("tab", name="Grasps").click()
    second = next(str(o) for o in app.panels.grasps.grasp_list.options if str(o).startswith("2nd #0 "))
    choose(page, app.panels.grasps.grasp_list, second)
    page.wait_for_function(
        '() => document.body.innerText.includes("Second planner\'s grasp #0")', timeout=30000
    )
    assert session.selected is None  # shown, not selected: the list's selection is the first checkpoint's
    app._other_clicked("compare", 1)  # what a click on an orange gripper calls
    page.wait_for_function(
        '() => document.body.innerText.includes("Second planner\'s grasp #1")', timeout=30000
    )
    page.get_by_role("tab", name="Detection").click()
    choose(page, app.panels.detection.comparison.compare, "(none)")
    wait_for(lambda: not has_node(page, "/compare/finger_l"), what="the comparison to go")
    choose(page, app.panels.detection.comparison.compare_ckpt, "(its own)")


def test_execute_shows_an_outcome(page, restored_server):
    _, session, app = restored_server
    page.get_by_role("tab", name="Grasps").click()
    page.locator(f"[id='{app.panels.grasps.grasp_list._impl.uuid}']").click()
    page.get_by_role("option").nth(1).click()
    wait_for(lambda: session.selected is not None, what="a selected grasp")
    page.get_by_role("tab", name="Execute").click()
    page.get_by_role("button", name="Execute selected grasp").click()
    reasons = ("success", "collision_pregrasp", "collision_approach", "nothing_grasped", "slipped")
    page.wait_for_function(
        "(rs) => rs.some(r => document.body.innerText.includes(r))", arg=list(reasons), timeout=60000
    )
    wait_for(lambda: session.busy is None, timeout=60, what="the execution to finish")
    assert session.last_result is not None and session.last_result.reason in reasons


def test_timeline_scrubs_the_recorded_motion(page, restored_server):
    _, session, app = restored_server
    session.select(0)  # a motion of its own, whichever tests ran before
    app.run_long("execute", app.execute_selected).result(timeout=120)
    wait_for(lambda: session.busy is None, timeout=60, what="the execution to finish")
    page.get_by_role("tab", name="Execute").click()
    assert (
        not app.panels.execute.timeline.disabled
        and app.panels.execute.timeline.max > 1
        and has_node(page, "/replay/hand")
    )
    # the target's ghost, and the phases under the timeline
    assert has_node(page, "/replay/target/hand")
    page.wait_for_function("() => document.body.innerText.includes('phases begin at')", timeout=30000)
    hand = app.motion.hand.frame
    box = slider_input(page, "Motion frame")
    box.fill("0")
    box.press("Enter")
    wait_for(lambda: int(app.panels.execute.timeline.value) == 0, what="frame 0")
    start = np.array(hand.position)
    box.fill(str(int(app.panels.execute.timeline.max)))
    box.press("Enter")
    wait_for(
        lambda: np.linalg.norm(np.array(hand.position) - start) > 0.02, what="the hand at the last frame"
    )
    page.get_by_role("button", name="Play motion").click()
    wait_for(
        lambda: int(app.panels.execute.timeline.value) < int(app.panels.execute.timeline.max),
        what="playing from the start",
    )
    page.get_by_role("button", name="Pause").click()
    # "Follow the hand": played, the camera ends looking at the hand
    app.panels.execute.follow.value = True
    page.get_by_role("button", name="Play motion").click()
    client = next(iter(app.server.get_clients().values()))
    wait_for(
        lambda: (
            int(app.panels.execute.timeline.value) == int(app.panels.execute.timeline.max)
            and np.linalg.norm(np.asarray(client.camera.look_at) - np.array(hand.position)) < 0.01
        ),
        what="the camera on the hand at the end",
    )
    app.panels.execute.follow.value = False
    page.get_by_role("button", name="Back to the scene").click()
    wait_for(
        lambda: not has_node(page, "/replay/hand") and has_node(page, "/grasps/finger_l"),
        what="the scene again",
    )
    assert app.panels.execute.timeline.disabled
    # a step while a motion is on screen ends the motion: the view follows the scene
    if len(session.detections) == 0:
        app.run_long("new scene", session.new_scene, seed=10).result(timeout=120)
    session.select(0)
    app.run_long("execute", app.execute_selected).result(timeout=120)
    assert app.motion.active
    app.run_long("step", app.step).result(timeout=120)
    wait_for(
        lambda: not app.motion.active and not has_node(page, "/replay/hand"),
        what="the motion closed by a step",
    )


def test_failures_tab_counts_and_describes_attempts(page, restored_server):
    _, session, app = restored_server
    # an attempt of its own, whichever tests ran before: the scene's best grasp, whose hand
    # touches the objects
    best = max(range(len(session.detections)), key=lambda k: session.detections[k].quality)
    session.select(best)
    app.run_long("execute", session.execute).result(timeout=120)
    i = len(session.attempts) - 1
    mine = session.attempts[i]
    assert mine.contacts, "the best grasp on this scene touches something"
    page.get_by_role("tab", name="Failures").click()
    choose(page, app.panels.failures.outcome, "all")
    page.wait_for_function("() => document.body.innerText.includes('By reason:')", timeout=30000)
    a = session.attempts[0]
    assert a.describe() in str(app.panels.failures.attempt.options[0])
    assert "from vertical" in a.describe() and a.reason in a.describe()
    # opening it shows why, in 3D: the contacts where they were, and the finger gap
    choose(
        page,
        app.panels.failures.attempt,
        next(str(o) for o in app.panels.failures.attempt.options if str(o).startswith(f"#{i} ")),
    )
    page.get_by_role("button", name="Open attempt").click()
    page.wait_for_function("() => document.body.innerText.includes('finger gap at the close')", timeout=60000)
    wait_for(lambda: session.busy is None, timeout=60, what="the attempt to open")
    assert session.explained is mine
    wait_for(lambda: has_node(page, "/contacts/points"), what="the contacts in the page")
    # the executed grasp's hand at the finger gap it closed to, not at the predicted width
    assert mine.close_width is not None
    wait_for(lambda: abs(app.grasps.hand.width - mine.close_width) < 1e-9, what="the hand at its close width")
    # the network's view of the selected (executed) grasp
    page.get_by_role("tab", name="Grasps").click()
    page.wait_for_function("() => document.body.innerText.includes('after smoothing')", timeout=30000)


def test_rounds_leave_no_earlier_contacts_or_grippers(page, restored_server):
    """After a step's contacts are drawn, a run of rounds draws only the scene it leaves:
    the earlier contacts are gone and the grippers are the final scan's (issue 29, item 2)."""
    _, session, app = restored_server
    best = max(range(len(session.detections)), key=lambda k: session.detections[k].quality)
    session.select(best)
    # (an execution's contacts are drawn with its motion: the scene after it no longer holds
    # what the hand touched where it touched it, issue 42)
    app.run_long("execute", app.execute_selected).result(timeout=120)
    assert app.motion.active
    wait_for(lambda: has_node(page, "/contacts/points"), what="the step's contacts in the page")
    page.get_by_role("tab", name="Clutter removal").click()
    app.panels.rounds.n_rounds.value = 1
    page.get_by_role("button", name="Run rounds").click()
    page.wait_for_function("() => document.body.innerText.includes('Rounds done')", timeout=180000)
    wait_for(lambda: session.busy is None, timeout=120, what="the rounds to finish")
    assert session.explained is None
    wait_for(lambda: not has_node(page, "/contacts/points"), what="the earlier contacts removed")
    wait_for(lambda: app.grasps.grippers.count == len(session.detections), what="the final scan's grippers")


def test_the_selected_hand_can_fade_hide_deselect_and_frame_the_attempt(page, restored_server):
    """The selected grasp's hand: its opacity slider (0 hides it), "Deselect", and "Frame this
    attempt" pointing the page's camera at the hand and its contacts (issue 29, item 3)."""
    _, session, app = restored_server
    best = max(range(len(session.detections)), key=lambda k: session.detections[k].quality)
    session.select(best)
    app.run_long("execute", session.execute).result(timeout=120)
    app.close_motion()
    a = session.explained
    assert a is not None and a.contacts
    session.select(0)
    app.redraw()
    wait_for(lambda: has_node(page, "/selected/hand"), what="the selected hand in the page")
    page.get_by_role("tab", name="Grasps").click()
    app.panels.grasps.hand_opacity.value = 0.0  # as the slider sets it
    wait_for(
        lambda: app.grasps.hand.frame is not None and not app.grasps.hand.frame.visible,
        what="the hand hidden",
    )
    app.panels.grasps.hand_opacity.value = 0.7
    wait_for(
        lambda: app.grasps.hand.frame.visible and app.grasps.hand.opacity == 0.7, what="the hand shown at 0.7"
    )
    page.get_by_role("button", name="Deselect").click()
    wait_for(lambda: session.selected is None and not app.grasps.hand.frame.visible, what="the deselection")
    app.panels.grasps.hand_opacity.value = 0.4
    page.get_by_role("tab", name="Failures").click()
    page.get_by_role("button", name="Frame this attempt").click()
    client = next(iter(app.server.get_clients().values()))
    centre = np.asarray(a.grasp.pose.translation)
    wait_for(
        lambda: np.linalg.norm(np.asarray(client.camera.position) - centre) < 0.8,
        what="the camera framing the attempt",
    )
    assert np.linalg.norm(np.asarray(client.camera.look_at) - centre) < 0.2


def test_test_time_augmentation_runs_on_the_worker(page, unchanged_server):
    """Changing test-time augmentation runs the network again (seconds): it runs as a long job,
    with the busy sign, and the grasps drawn are the new detections' (issue 29, item 7)."""
    _, session, app = unchanged_server
    page.get_by_role("tab", name="Detection").click()
    before = session.params.tta
    choose(page, app.panels.detection.settings.tta, "4")
    wait_for(lambda: session.params.tta == 4 and session.busy is None, timeout=60, what="four passes")
    assert app.worker.done[-1] == "test-time augmentation" and session.detections.params["tta"] == 4
    # the job's redraw follows it: the grippers drawn become the new detections'
    wait_for(lambda: app.grasps.grippers.count == len(session.detections), what="the new grasps drawn")
    n = len(app.worker.done)
    app.panels.detection.settings.eps.value = 0.55  # another setting: at once, not a long job
    assert len(app.worker.done) == n and session.params.threshold == 0.55
    app.panels.detection.settings.eps.value = 0.5
    choose(page, app.panels.detection.settings.tta, str(before))
    wait_for(lambda: session.params.tta == before and session.busy is None, timeout=60, what="as it was")


def test_export_downloads_valid_json(page, unchanged_server):
    page.get_by_role("tab", name="Export").click()
    with page.expect_download(timeout=30000) as dl:
        page.get_by_role("button", name="Download grasps (JSON)").click()
    doc = json.loads(open(dl.value.path()).read())
    jsonschema.validate(doc, json.loads(SCHEMA_PATH.read_text()))
    assert doc["format"] == "vgn-grasps"


def test_malformed_upload_shows_an_error(page, unchanged_server):
    _, session, app = unchanged_server
    before = session.sim.get_state()["objects"]
    page.get_by_role("tab", name="Scene").click()
    page.locator(f"[id='file_upload_{app.panels.scene.up_scene._impl.uuid}']").set_input_files(
        files=[{"name": "broken.json", "mimeType": "application/json", "buffer": b"{this is not json"}]
    )
    page.wait_for_function("() => document.body.innerText.includes('not a JSON scene file')", timeout=30000)
    assert len(session.sim.get_state()["objects"]) == len(before)


def test_undo_clears_the_outcome_line_and_the_count(page, restored_server):
    _, session, app = restored_server
    page.get_by_role("tab", name="Execute").click()
    session.select(0)  # an execution of its own to undo, whichever tests ran before
    app.run_long("execute", session.execute).result(timeout=120)
    n = len(session.attempts)
    assert session.can_undo and not app.panels.execute.btn_reset.disabled
    page.get_by_role("button", name="Reset scene (undo last grasp)").click()
    page.wait_for_function(
        "() => document.body.innerText.includes('No grasp executed on this scene yet.')", timeout=60000
    )
    wait_for(lambda: session.busy is None, timeout=60, what="the undo to finish")
    assert len(session.attempts) == n - 1 and not session.can_undo and app.panels.execute.btn_reset.disabled


@pytest.mark.xdist_group("browser-own-server")  # its own server: may run beside the module's
def test_start_up_problems_show_in_the_page(chromium, good_ckpt, tmp_path):
    from app.main import start

    server, session, app = start(
        [
            "--port",
            "0",
            "--checkpoint",
            str(good_ckpt),
            "--objects",
            str(tmp_path / "nonexistent"),
            "--seed",
            "3",
        ]
    )
    try:
        assert any("nonexistent" in p for p in session.problems)
        assert app.panels.scene.seed.value == 3  # not the seed the first New scene would take minus one
        ctx, pg = open_app_page(chromium, server.get_port())
        pg.wait_for_function(
            "() => document.body.innerText.includes('Start-up problem') && "
            "document.body.innerText.includes('nonexistent')",
            timeout=30000,
        )
        ctx.close()
    finally:
        server.stop()
        session.close()


@pytest.mark.xdist_group("browser-own-server")  # its own server: may run beside the module's
def test_a_checkpoint_file_is_loaded_from_the_page(chromium, good_ckpt, tmp_path):
    """A checkpoint under --data-root, typed in the Detection tab, is loaded and joins the
    lists; one outside the roots is refused with the reason (issue 29, item 7)."""

    from app.main import start

    mine = tmp_path / "mine.pt"
    shutil.copy(good_ckpt, mine)
    server, session, app = start(
        ["--port", "0", "--data-root", str(tmp_path), "--n-objects", "3", "--seed", "2"]
    )
    try:
        ctx, pg = open_app_page(chromium, server.get_port())
        pg.get_by_role("tab", name="Detection").click()
        box = slider_input(pg, "Checkpoint file")  # (a text input, found the same way)
        box.fill(str(tmp_path / "elsewhere" / ".." / ".." / "x.pt"))
        box.press("Enter")
        pg.get_by_role("button", name="Load checkpoint file").click()
        pg.wait_for_function("() => document.body.innerText.includes('outside the folders')", timeout=30000)
        assert session.checkpoint != mine.resolve()
        box.fill(str(mine))
        box.press("Enter")
        pg.get_by_role("button", name="Load checkpoint file").click()
        wait_for(
            lambda: session.checkpoint == mine.resolve() and session.busy is None, what="the file loaded"
        )
        # (the list, the value shown and the comparison's list are set by one redraw after the job)
        wait_for(
            lambda: (
                str(mine.resolve()) in app.panels.detection.picker.ckpt.options
                and app.panels.detection.picker.ckpt.value == str(mine.resolve())
                and str(mine.resolve()) in app.panels.detection.comparison.compare_ckpt.options
            ),
            what="the file in the lists, shown",
        )
        ctx.close()
    finally:
        server.stop()
        session.close()


def test_an_epsilon_change_sends_only_the_grippers(unchanged_server):
    """A slider redoes the post-processing: the page gets the grippers' new instances, not
    the TSDF surface, the quality volume (ε leaves it as it is) or new gripper meshes."""
    _, session, app = unchanged_server
    app.panels.detection.settings.eps.value = 0.5
    sent = []
    scene = app.server.scene
    real = {
        name: getattr(scene, name)
        for name in ("add_point_cloud", "add_batched_meshes_simple", "add_mesh_simple")
    }

    def recorded(name, fn):
        def send(*a, **k):
            sent.append(name)
            return fn(*a, **k)

        return send

    for name, fn in real.items():
        setattr(scene, name, recorded(name, fn))
    try:
        for eps in (0.8, 0.5, 0.7):
            app.panels.detection.settings.eps.value = eps  # the callback a browser's change fires
            assert app.grasps.grippers.count == len(session.detections)
    finally:
        for name, fn in real.items():
            setattr(scene, name, fn)
        app.panels.detection.settings.eps.value = 0.5  # as the other tests find it
    assert sent == []


def screen_point(page, camera, p) -> tuple[float, float]:
    """Where the world point ``p`` appears on the page, from the client's camera (its pose,
    vertical field of view and aspect, as viser reports them)."""
    pos, look, up = np.asarray(camera.position), np.asarray(camera.look_at), np.asarray(camera.up_direction)
    f = (look - pos) / np.linalg.norm(look - pos)
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    d = np.asarray(p, dtype=np.float64) - pos
    x, y, z = d @ r, d @ u, d @ f
    box = page.locator("canvas").first.bounding_box()
    t = np.tan(camera.fov / 2)
    return (
        float(box["x"] + box["width"] * (0.5 + 0.5 * x / (z * t * camera.aspect))),
        float(box["y"] + box["height"] * (0.5 - 0.5 * y / (z * t))),
    )


def test_a_recording_is_uploaded_placed_and_its_cube_dragged(page, restored_server, tmp_path):
    """A zip of a displaced transforms.json: uploaded, its cube placed on its table, then
    dragged with the mouse by the gizmo's x arrow: on release the depth is fused again in the
    moved cube (along its x axis) and detected on."""
    from test_app_recordings import write_displaced, zipped

    server, session, app = restored_server
    tj = write_displaced(tmp_path / "scan")
    page.get_by_role("tab", name="Scene").click()
    page.locator(f"[id='file_upload_{app.panels.scene.up_obs._impl.uuid}']").set_input_files(
        files=[{"name": "scan.zip", "mimeType": "application/zip", "buffer": zipped(tj.parent)}]
    )
    page.wait_for_function(
        "() => document.body.innerText.includes('placed on the table it sees (auto)')", timeout=60000
    )
    wait_for(lambda: session.mode == "observation" and session.busy is None, what="the recording detected on")
    assert in_scene(page, "/recording/points") and in_scene(page, "/recording/base")
    assert not app.server.scene.get_handle_by_name("/world/table").visible  # its own table is in its points
    assert app.panels.export.btn_scene.disabled  # no scene document to download
    T0 = session.view.T_base_workspace
    page.get_by_role("button", name="Auto-place on the table").click()
    wait_for(lambda: session.view.T_base_workspace is not T0 and session.busy is None, what="auto-place")
    np.testing.assert_allclose(session.view.T_base_workspace.as_matrix(), T0.as_matrix(), atol=1e-5)
    T0 = session.view.T_base_workspace
    try:
        app.panels.scene.move_cube.value = True
        app.redraw()
        page.wait_for_function(
            "(n) => !!window.__viserMutable && n in window.__viserMutable.nodeRefFromName", arg=GIZMO_NAME
        )
        time.sleep(1.0)  # the gizmo drawn
        camera = next(iter(server.get_clients().values())).camera
        a = screen_point(page, camera, [0.15 + 0.15, 0.15, 0.05])  # on the x arrow (scale 0.2)
        b = screen_point(page, camera, [0.15 + 0.2, 0.15, 0.05])
        seen_from = np.array(camera.position), np.array(camera.look_at)
        reported: list[tuple[np.ndarray, np.ndarray]] = []  # the page's camera, as the page reports it
        camera.on_update(lambda c: reported.append((np.array(c.position), np.array(c.look_at))))
        page.mouse.move(*a)
        page.mouse.down()
        for k in range(1, 11):
            page.mouse.move(a[0] + (b[0] - a[0]) * k / 10, a[1] + (b[1] - a[1]) * k / 10)
        page.mouse.up()
        wait_for(
            lambda: session.view.T_base_workspace is not T0 and session.busy is None, what="the cube moved"
        )
        D = T0.inverse() * session.view.T_base_workspace
        # a 5 cm drag along the arrow moves the cube 5 cm along its x axis
        assert abs(D.translation[0] - 0.05) < 0.01
        assert abs(D.translation[1]) < 1e-6 and abs(D.translation[2]) < 1e-6
        assert D.rotation.magnitude() < 1e-9
        assert session.view.grid is not None
        # the page's camera carried with the workspace frame: it sees the world where it saw it
        want = [D.inverse().apply(p[None])[0] for p in seen_from]
        wait_for(
            lambda: any(all(np.allclose(g, w, atol=1e-4) for g, w in zip(r, want)) for r in reported),
            what="the page's camera carried by the move",
        )
        assert np.linalg.norm(want[0] - seen_from[0]) > 0.04  # (the camera did move)
    finally:
        app.panels.scene.move_cube.value = False
    # a simulated scene again (the fixture loads it): the table is back
    wait_for(lambda: session.busy is None, what="idle")


def downloaded_page(page, tmp_path):
    """Download the Export tab's page (.zip) into ``tmp_path``, serve it with a plain static
    server on 127.0.0.1 and open it in a new page; yields that page."""
    import contextlib
    import functools
    import http.server
    import io
    import threading
    import zipfile

    @contextlib.contextmanager
    def opened():
        page.get_by_role("tab", name="Export").click()
        with page.expect_download(timeout=60000) as dl:
            page.get_by_role("button", name="Download 3D view as a page (.zip)").click()
        zipfile.ZipFile(io.BytesIO(open(dl.value.path(), "rb").read())).extractall(tmp_path)
        assert (tmp_path / "vgn-view" / "recording.viser").stat().st_size > 1000
        handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(tmp_path))
        httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        threading.Thread(target=httpd.serve_forever, daemon=True).start()
        other = page.context.new_page()
        try:
            other.goto(f"http://127.0.0.1:{httpd.server_address[1]}/vgn-view/index.html")
            yield other
        finally:
            other.close()
            httpd.shutdown()

    return opened()


def test_the_view_downloads_as_a_page_that_opens_from_a_static_server(page, unchanged_server, tmp_path):
    """Export tab: the 3D view as a page (.zip): served by a plain static server, it draws the
    scene's objects and grippers without the app's server."""
    with downloaded_page(page, tmp_path) as other:
        other.wait_for_function(
            "() => !!window.__viserMutable && Object.keys(window.__viserMutable.nodeRefFromName)"
            ".some(n => n.startsWith('/objects/o')) && '/grasps' in window.__viserMutable.nodeRefFromName",
            timeout=60000,
        )
        assert "checkpoint" in other.inner_text("#vgn-caption")


def test_an_executed_attempt_downloads_as_a_page_whose_motion_plays(page, restored_server, tmp_path):
    _, session, app = restored_server
    session.select(0)
    app.run_long("execute", app.execute_selected).result(timeout=120)
    wait_for(lambda: app.motion.active, what="the motion on the timeline")
    with downloaded_page(page, tmp_path) as other:
        other.wait_for_function(
            "() => !!window.__viserMutable && '/replay/hand' in window.__viserMutable.nodeRefFromName",
            timeout=60000,
        )
        hand = "() => window.__viserMutable.nodeRefFromName['/replay/hand'].position.toArray()"
        seen = set()
        for _ in range(12):
            seen.add(tuple(round(v, 4) for v in other.evaluate(hand)))
            time.sleep(0.25)
        assert len(seen) >= 3, "the recorded motion did not play"
        assert "attempt" in other.inner_text("#vgn-caption")
