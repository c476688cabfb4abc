"""The page's widgets as the server sets them (what every tab is sent), driven headless: the
real viser server and :class:`app.gui.GraspApp`, no browser; a change of a widget's value
fires its callback as a browser's would."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="module")
def page_app(good_ckpt):
    from app.main import start

    server, session, app = start(
        ["--port", "0", "--checkpoint", str(good_ckpt), "--n-objects", "4", "--seed", "10"]
    )
    session.set_params(threshold=0.5)
    app.redraw()
    yield server, session, app
    server.stop()
    session.close()


def idle(app) -> None:
    """The worker's jobs done, their redraws too."""
    app.worker.pool.submit(lambda: None).result(timeout=120)


def execute_best(app, session) -> None:
    """Select the best grasp of the scene shown and execute it (the worker done)."""
    session.select(max(range(len(session.detections)), key=lambda k: session.detections[k].quality))
    app.run_long("execute", app.execute_selected)
    idle(app)


def back_to(app, session, scene) -> None:
    """The page as the module's tests start it: off the timeline, on ``scene``, epsilon 0.5."""
    app.close_motion()
    app.run_long("load scene", session.load_scene, scene, name="back")
    idle(app)
    session.set_params(threshold=0.5)
    app.redraw()


def test_a_planner_without_a_checkpoint_shows_none_in_the_checkpoint_box(page_app):
    """Issue 42: the box kept showing the vgn checkpoint for the antipodal planner."""
    _, session, app = page_app
    picker = app.panels.detection.picker
    assert picker.ckpt.value == str(session.checkpoint) and not picker.ckpt.disabled
    try:
        app.panels.detection.picker.planner.value = "antipodal"
        idle(app)
        assert session.planner == "antipodal" and session.checkpoint is None
        assert picker.ckpt.value == "(none)" and picker.ckpt.disabled
    finally:
        app.panels.detection.picker.planner.value = "vgn"
        idle(app)
    assert session.planner == "vgn" and picker.ckpt.value == str(session.checkpoint)
    assert not picker.ckpt.disabled


def test_the_views_slider_is_off_for_the_one_side_camera(page_app):
    """Issue 42: the Views slider stayed enabled for the side protocol (one view)."""
    _, _, app = page_app
    sensing = app.panels.sensing
    try:
        sensing.cameras.value = "side"
        assert sensing.n_views.disabled
    finally:
        sensing.cameras.value = "circle"
    assert not sensing.n_views.disabled


def test_a_recording_disables_execute_and_scan_and_says_why(page_app, blocks_scene, tmp_path):
    """Issue 43 §5: Execute off with no reason, Scan on until clicked, for a recording."""
    from vgn.observation import Observation, save_observation

    server, session, app = page_app
    scene = session.export_scene()
    sim, depth, views, _ = blocks_scene
    p = tmp_path / "o.npz"
    save_observation(p, Observation(depth, sim.intrinsic, views))
    sensing, execute = app.panels.sensing, app.panels.execute
    assert not sensing.btn_scan.disabled and sensing.why_not_scan.content == ""
    try:
        app.run_long("load observation", session.load_observation, p.read_bytes(), name="o.npz")
        idle(app)
        assert session.mode == "observation"
        assert sensing.btn_scan.disabled and "simulated scene" in sensing.why_not_scan.content
        assert execute.btn_exec.disabled and "simulated scene" in execute.why_not.content
    finally:
        back_to(app, session, scene)
    assert not sensing.btn_scan.disabled and sensing.why_not_scan.content == ""


def test_back_to_the_scene_takes_the_removed_objects_contacts_away(page_app):
    """Issue 42: after "Back to the scene", the removed object's contacts and label stayed."""
    _, session, app = page_app
    scene = session.export_scene()
    try:
        execute_best(app, session)
        assert session.explained is not None and session.explained.contacts and app.motion.active
        nodes = app.server.scene._handle_from_node_name
        assert any(n.startswith("/contacts/") for n in nodes), "the contacts drawn with the motion"
        app.close_motion()
        assert not any(n.startswith("/contacts/") for n in nodes), "the contacts left on the scene after"
    finally:
        back_to(app, session, scene)


def choose_attempt(app, i: int) -> None:
    f = app.panels.failures
    f.outcome.value = "all"
    app.redraw()
    f.attempt.value = next(o for o in f.attempt.options if o.startswith(f"#{i} "))


def test_a_replay_from_the_failures_tab_stays_on_the_timeline(page_app):
    """Issue 42: after a replay from the Failures tab the page said "The Execute tab shows the
    replay", but the hand and its target were no longer drawn and Play, Pause and Back were off."""
    _, session, app = page_app
    scene = session.export_scene()
    e = app.panels.execute
    try:
        session.select(0)
        app.run_long("execute", app.execute_selected)
        idle(app)
        app.close_motion()
        i = len(session.attempts) - 1
        choose_attempt(app, i)
        app.run_long("replay attempt", app.replay_attempt)
        idle(app)
        assert (
            session.replayed is not None
            and "Execute tab shows the replay" in app.panels.failures.attempt_info.content
        )
        assert app.motion.active, "the replay's motion on screen"
        assert not (
            e.btn_play.disabled or e.btn_pause.disabled or e.btn_close_motion.disabled or e.timeline.disabled
        )
        nodes = app.server.scene._handle_from_node_name
        assert "/replay/hand" in nodes and "/replay/target/hand" in nodes
    finally:
        back_to(app, session, scene)


def test_an_opened_attempt_says_what_it_did_in_the_execute_tab(page_app):
    """Issue 42: attempts opened (from a rounds run) said "No grasp executed on this scene yet"."""
    _, session, app = page_app
    scene = session.export_scene()
    try:
        session.select(0)
        app.run_long("execute", app.execute_selected)
        idle(app)
        i = len(session.attempts) - 1
        choose_attempt(app, i)
        app.run_long("open attempt", app.open_attempt)
        idle(app)
        text = app.panels.execute.outcome.content
        assert "No grasp executed" not in text
        assert session.attempts[i].reason in text and "Replay" in text
    finally:
        back_to(app, session, scene)


def test_the_rank_labels_sit_on_their_grippers(page_app):
    """Issue 42: the rank labels (#0, #3) floated far from their grippers when zoomed in: each
    was 9 cm behind its TCP, 4.6 cm past the drawn hand's end."""
    import numpy as np

    from app.draw.hands import HAND_LENGTH

    _, session, app = page_app
    app.redraw()
    nodes = app.server.scene._handle_from_node_name
    assert len(session.detections) > 0
    for i, g in enumerate(list(session.detections)[:3]):
        label = nodes[f"/grasp_labels/{i}"]
        at = np.asarray(label.position)
        tcp, z = g.pose.translation, g.pose.rotation.as_matrix()[:, 2]
        back = float(np.dot(tcp - at, z))
        assert np.linalg.norm(tcp - back * z - at) < 1e-4  # on the approach axis, behind the TCP
        assert 0 < back <= HAND_LENGTH + 1e-6, f"#{i} {1000 * back:.0f} mm behind its TCP"


def test_a_checkpoint_path_typed_or_a_file_uploaded_loads_without_a_restart(good_ckpt, random_ckpt, tmp_path):
    """Issue 43 §5: "Load checkpoint file" had an upload icon but read only a typed path, and a
    typed path + Enter did nothing, silently. Now a typed path loads once it names a file under
    the roots, an upload loads as any other file, and a bad upload is named in one line."""
    import shutil
    from types import SimpleNamespace

    from app.main import start

    mine = tmp_path / "mine.pt"
    shutil.copy(random_ckpt, mine)
    server, session, app = start(
        ["--port", "0", "--checkpoint", str(good_ckpt), "--data-root", str(tmp_path), "--n-objects", "3",
         "--seed", "2"]
    )  # fmt: skip
    said: list[tuple[str, str, bool]] = []
    real = app.worker.notify

    def notify(title: str, body: str, *, error: bool = False) -> None:
        said.append((title, body, error))
        real(title, body, error=error)

    app.worker.notify = notify
    try:
        picker = app.panels.detection.picker
        assert picker.up_ckpt is not None and "upload" not in str(picker.btn_ckpt.icon)
        picker.ckpt_path.value = str(tmp_path / "mi")  # half typed: nothing happens
        idle(app)
        assert session.checkpoint == good_ckpt and not any(e for *_, e in said)
        picker.ckpt_path.value = str(mine)  # the whole path: loaded, no button needed
        idle(app)
        assert session.checkpoint == mine.resolve() and picker.ckpt.value == str(mine.resolve())

        # an upload: the callbacks viser runs with the file's name and bytes (viser's private state)
        def upload(name: str, data: bytes) -> None:
            ev = SimpleNamespace(target=SimpleNamespace(value=SimpleNamespace(name=name, content=data)))
            for cb in picker.up_ckpt._impl.update_cb:
                cb(ev)
            idle(app)

        upload("good.pt", good_ckpt.read_bytes())
        assert session.checkpoint is not None and session.checkpoint.name.endswith("good.pt")
        assert str(session.checkpoint) in picker.ckpt.options
        now = session.checkpoint
        upload("notes.pt", b"not a checkpoint")
        errors = [b for _, b, e in said if e]
        assert len(errors) == 1 and "notes.pt" in errors[0] and "\n" not in errors[0]
        assert session.checkpoint == now
    finally:
        server.stop()
        session.close()


def hand_faces_near(hand, points, radius: float) -> int:
    """How many faces of the drawn Panda hand have a corner within ``radius`` of ``points``
    (world frame), from the meshes as sent (their vertices, the parts' and the hand's poses)."""
    import numpy as np

    from vgn.geometry import Rotation, Transform, wxyz_to_xyzw

    def pose(h) -> Transform:
        return Transform(Rotation.from_quat(wxyz_to_xyzw(np.asarray(h.wxyz))), np.asarray(h.position))

    T_frame, n = pose(hand.frame), 0
    for m in hand._meshes:
        v = (T_frame * pose(m)).apply(np.asarray(m.vertices, float))
        near = np.zeros(len(v), bool)
        for p in points:
            near |= np.linalg.norm(v - p, axis=1) < radius
        n += int(near[np.asarray(m.faces)].any(axis=1).sum())
    return n


def test_an_opened_attempts_hand_is_cut_away_around_its_contacts(page_app):
    """Issue 42: in a failure picture the translucent Panda hand hid the red approach contact.
    The hand of the attempt opened is cut away around its contacts; another grasp's is whole."""
    from app.draw.panda import CUT_RADIUS

    _, session, app = page_app
    scene = session.export_scene()
    try:
        execute_best(app, session)
        app.close_motion()
        i = len(session.attempts) - 1
        contacts = [c["point"] for c in session.attempts[i].contacts or []]
        assert contacts, "the best grasp on this scene touches something"
        choose_attempt(app, i)
        app.run_long("open attempt", app.open_attempt)
        idle(app)
        hand = app.grasps.hand
        assert session.selected is not None and hand.frame is not None and hand.frame.visible
        whole = sum(len(m.faces) for m in hand._meshes)
        assert hand_faces_near(hand, contacts, CUT_RADIUS * 0.9) == 0, "the hand covers its contacts"
        others = [k for k in range(len(session.detections)) if k != session.selected]
        if others:  # another grasp selected: its hand whole again
            session.select(others[0])
            app.redraw()
            assert sum(len(m.faces) for m in hand._meshes) > whole
    finally:
        back_to(app, session, scene)


def test_the_cubes_edges_keep_their_width_close_up(page_app):
    """Issue 42: "Frame this attempt" could give a close view with a thick cube edge across it:
    the edges were 1.5 mm thick in the world, a band across a close view; in pixels they stay thin."""
    server, _, _ = page_app
    edges = server.scene._handle_from_node_name["/world/workspace"]
    assert edges.thickness_units == "screen" and edges.thickness <= 2.0
