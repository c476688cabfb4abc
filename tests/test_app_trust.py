"""The app's state can be trusted: a bad load changes nothing, object files come only from
the object sets' folders, values that make no physical sense are refused, the scene the page
names is the scene it shows, and the counters follow undo and rounds."""

import json
import shutil

import numpy as np
import pytest

from app.session import AppError, Session
from app.texts import rounds_text, run_text, status_text
from vgn.cli import main as vgn_main
from vgn.detect import load_observation
from vgn.observation import Observation, ObservationError, save_observation
from vgn.paths import SCENES_DIR
from vgn.sim.scene import ClutterSim


@pytest.fixture(scope="module")
def session(good_ckpt, tmp_path_factory):
    root = tmp_path_factory.mktemp("root")
    s = Session(checkpoints=[good_ckpt], scene="pile", objects="blocks", n_objects=4, seed=20, roots=[root])
    s.new_scene(seed=20)
    s.set_params(threshold=0.5)
    yield s
    s.close()


def snapshot(s):
    """Everything a failed load must leave as it was."""
    return {
        "scene": s.sim.get_state(),
        "uids": list(s.sim.objects),
        "detections": [(g.pose.translation.tolist(), g.quality) for g in s.detections],
        "attempts": len(s.attempts),
        "round_stats": dict(s.rounds.stats),
        "outcomes": dict(s.rounds.outcomes),
        "status": status_text(s),
        "mode": s.mode,
    }


def scene_with(session, **change):
    doc = session.sim.get_state()
    doc["objects"][0].update(change)
    return doc


def test_a_scene_whose_object_file_is_not_a_urdf_changes_nothing(session):
    fake = session.roots[0] / "fake.urdf"
    fake.write_text("this is not a URDF\n")
    before = snapshot(session)
    with pytest.raises(AppError, match=r"objects\[0\]\.urdf: .*fake\.urdf is not a URDF file"):
        session.load_scene(json.dumps(scene_with(session, urdf=str(fake))).encode(), name="bad.json")
    assert snapshot(session) == before
    # a file that parses as XML but that PyBullet cannot load (a mesh it names is missing)
    broken = session.roots[0] / "broken.urdf"
    broken.write_text(
        '<robot name="b"><link name="l"><visual><geometry><mesh filename="missing.obj"/></geometry></visual>'
        '<collision><geometry><mesh filename="missing.obj"/></geometry></collision>'
        '<inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/>'
        "</inertial></link></robot>"
    )
    doc = scene_with(session, urdf=str(broken))
    try:
        session.load_scene(json.dumps(doc).encode(), name="broken.json")
    except AppError as exc:
        assert "objects[0].urdf" in str(exc)
        assert snapshot(session) == before
    else:  # PyBullet loaded it without the mesh: then the scene is the one asked for
        assert session.sim.num_objects == len(doc["objects"])
        session.new_scene(seed=20)


def test_object_files_come_only_from_the_object_sets_folders(session, tmp_path):
    before = snapshot(session)
    outside = tmp_path / "elsewhere.urdf"
    shutil.copy(SCENES_DIR / "blocks" / "block_cube.urdf", outside)
    messages = []
    for path in (outside, tmp_path / "missing.urdf", "/etc/hostname"):
        with pytest.raises(AppError, match="not a file of an object set's folder") as info:
            session.load_scene(json.dumps(scene_with(session, urdf=str(path))).encode(), name="s.json")
        messages.append(str(info.value).replace(str(path), "PATH"))
        assert snapshot(session) == before
    assert len(set(messages)) == 1  # the same answer whether the file exists or not


@pytest.mark.parametrize(
    "change,msg",
    [
        ({"position": [5.0, 0.1, 0.1]}, "position"),
        ({"position": [0.1, 0.1, -1.0]}, "position"),
        ({"scale": 40.0}, "scale"),
        ({"scale": 1e-4}, "scale"),
    ],
)
def test_values_that_make_no_physical_sense_are_refused(session, change, msg):
    before = snapshot(session)
    with pytest.raises(AppError, match=rf"objects\[0\]\.{msg}"):
        session.load_scene(json.dumps(scene_with(session, **change)).encode(), name="s.json")
    assert snapshot(session) == before


def test_a_workspace_far_from_the_tables_scale_is_refused(session):
    doc = session.sim.get_state()
    doc["size"] = 30.0
    with pytest.raises(AppError, match="size"):
        session.load_scene(json.dumps(doc).encode(), name="s.json")


def observation_file(tmp_path, blocks_scene, name="o.npz", **change):
    sim, depth, views, _ = blocks_scene
    arrays = {
        "depth_imgs": depth,
        "intrinsic": np.asarray(sim.intrinsic.to_list(), np.float64),
        "extrinsics": np.stack([v.as_matrix() for v in views]),
    }
    arrays.update(change)
    path = tmp_path / name
    np.savez(path, **arrays)
    return path


@pytest.mark.parametrize(
    "change,msg",
    [
        ({"intrinsic": np.array([640, 480, np.nan, 540, 320, 240.0])}, "finite"),
        ({"intrinsic": np.array([640, 480, -540, 540, 320, 240.0])}, "focal"),
        ({"intrinsic": np.array([640, 480, 540, 540, 5000, 240.0])}, "principal point"),
        ({"size": np.float64(30.0)}, "size"),
        ({"size": np.float64(0.0)}, "size"),
    ],
)
def test_observations_that_make_no_physical_sense_are_refused(tmp_path, blocks_scene, change, msg):
    with pytest.raises(ObservationError, match=msg):
        load_observation(observation_file(tmp_path, blocks_scene, **change))


def test_an_observation_that_sees_nothing_of_the_workspace_is_refused(
    tmp_path, blocks_scene, good_ckpt, capsys
):
    sim, depth, views, _ = blocks_scene
    path = observation_file(tmp_path, blocks_scene, depth_imgs=depth * 1000.0)  # millimetres, not metres
    with pytest.raises(ObservationError, match="no valid depth pixel sees a point inside"):
        load_observation(path)
    out = tmp_path / "g.json"
    argv = ["detect", "--observation", str(path), "--checkpoint", str(good_ckpt), "--out", str(out)]
    assert vgn_main(argv) == 2
    assert "no valid depth pixel" in capsys.readouterr().err and not out.exists()


def test_pickled_observations_and_text_checkpoints_get_plain_answers(session, tmp_path, blocks_scene):
    path = observation_file(tmp_path, blocks_scene, depth_imgs=np.array([{"a": 1}], dtype=object))
    with pytest.raises(AppError, match="not an observation file") as info:
        session.load_observation(path.read_bytes(), name="p.npz")
    assert "pickle" not in str(info.value)
    text = session.roots[0] / "notes.pt"
    text.write_text("just some text\n")
    with pytest.raises(AppError, match="not a checkpoint file") as info:
        session.set_checkpoint(text)
    assert "Error" not in str(info.value)  # no internal exception names


def test_the_exported_grasps_rebuild_the_scene_they_were_detected_on(session):
    session.new_scene(seed=21)
    m = session.run_rounds(1)
    assert m["rounds"] == 1
    grasps = json.loads(session.export_grasps())
    scene = json.loads(session.export_scene())
    assert grasps["scene"]["format"] == "vgn-scene"
    # the status names the scene that is shown: its own seed, the seed both files hold
    assert f"seed {scene['seed']}" in status_text(session)
    assert grasps["scene"]["seed"] == scene["seed"]
    rebuilt = []
    for doc in (grasps["scene"], scene):
        sim = ClutterSim(doc["kind"], "blocks")
        sim.set_state(doc)
        rebuilt.append(sim.scan(6))
        sim.close()
    np.testing.assert_array_equal(rebuilt[0][0], rebuilt[1][0])  # the same depth images
    # and it is the scene the detections were made on
    shown, _ = session.sim.scan(6)
    np.testing.assert_array_equal(shown, rebuilt[0][0])


def test_undo_puts_the_counters_back(session):
    session.new_scene(seed=22)
    assert not session.can_undo
    before = snapshot(session)
    session.select(0)
    session.execute()
    assert session.last_result is not None and len(session.attempts) == before["attempts"] + 1
    assert session.can_undo
    session.reset_scene()
    after = snapshot(session)
    assert session.last_result is None and not session.can_undo
    for key in ("attempts", "round_stats", "outcomes", "detections"):
        assert after[key] == before[key], key
    with pytest.raises(AppError, match="nothing to undo"):
        session.reset_scene()
    # a new scene leaves nothing to undo: the grasp executed on the old one is not undone on it
    session.select(0)
    session.execute()
    session.new_scene(seed=24)
    assert not session.can_undo
    with pytest.raises(AppError, match="nothing to undo"):
        session.reset_scene()


def test_the_rounds_summary_stays_in_the_panel(session):
    m = session.run_rounds(1)
    assert session.rounds_summary == m
    text = rounds_text(session.rounds_summary, session.rounds.stats, session.sim.num_objects)
    assert f"success {m['success_rate']:.1f} %" in text and "1 round," in text
    assert "None" not in text


def test_benchmark_on_a_missing_object_folder_creates_nothing(tmp_path, good_ckpt, capsys):
    out = tmp_path / "run"
    argv = [
        "benchmark",
        "--checkpoint",
        str(good_ckpt),
        "--objects",
        str(tmp_path / "missing"),
        "--rounds",
        "1",
    ]
    assert vgn_main(argv + ["--out", str(out)]) == 2
    assert "missing" in capsys.readouterr().err
    assert not out.exists()


def test_observation_round_trip_still_loads(tmp_path, blocks_scene):
    sim, depth, views, _ = blocks_scene
    save_observation(tmp_path / "ok.npz", Observation(depth, sim.intrinsic, views))
    assert load_observation(tmp_path / "ok.npz").points_in_workspace() > 1000


def test_every_error_of_the_project_is_a_vgn_error():
    """The command line and the app report VGNError as a problem with the input; an error
    class outside it would surface as a bug (a traceback)."""
    import importlib
    import inspect
    import pkgutil

    import app
    import vgn
    from vgn.errors import VGNError

    found = []
    for pkg in (vgn, app):
        for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            module = importlib.import_module(info.name)
            for _, cls in inspect.getmembers(module, inspect.isclass):
                if (
                    cls.__module__ == module.__name__
                    and issubclass(cls, Exception)
                    and cls.__name__.endswith("Error")
                ):
                    found.append(cls)
    assert len(found) >= 9
    assert [c.__qualname__ for c in found if not issubclass(c, VGNError)] == []


def test_the_failure_browser_says_which_run_it_shows(session, good_ckpt):
    from vgn.benchmark import BenchmarkConfig, run_benchmark

    out = session.roots[0] / "run_for_text"
    run_benchmark(
        BenchmarkConfig(
            checkpoint=str(good_ckpt), out=str(out), rounds=1, seed=6, objects_per_round=2, progress=False
        ),
        print_table=False,
    )
    n = session.load_run(out)
    text = run_text(session.runs.run_dir, session.runs.summary, len(session.attempts))
    assert str(out) in text and f"({n} attempts" in text and "1 rounds of pile / blocks, seed 6" in text
    (out / "summary.json").write_text("{not json")
    with pytest.raises(AppError, match="summary.json"):
        session.load_run(out)
    assert session.runs.run_dir == out and len(session.attempts) == n  # the run shown stays
    session.new_scene(seed=23)
    session.select(0)
    session.execute()  # an attempt of this session: the browser shows this session's again
    assert session.runs.run_dir is None and len(session.attempts) == 1
    assert run_text(session.runs.run_dir, session.runs.summary, 1) == "Browsing this session's attempts (1)."


def test_runs_of_rounds_do_not_repeat_and_a_seed_replays_one(session):
    m1 = session.run_rounds(1)
    first = [(a.reason, a.grasp.pose.translation.tolist()) for a in session.attempts][-m1["attempts"] :]
    scene1 = session.attempts[-1].scene
    m2 = session.run_rounds(1)
    assert m2["seed"] == m1["seed"] + 1 == session.rounds_seed - 1
    assert session.attempts[-1].scene != scene1  # another scene
    m3 = session.run_rounds(1, seed=m1["seed"])  # the seed shown before the first run replays it
    again = [(a.reason, a.grasp.pose.translation.tolist()) for a in session.attempts][-m3["attempts"] :]
    assert m3["seed"] == m1["seed"] and again == first


def test_sliders_while_rounds_run_never_fail_a_redraw(good_ckpt):
    """A slider's redraw from one thread while the worker plays rounds in another: the
    simulator is the worker's meanwhile, and no redraw may fail (before, one read PyBullet
    while the worker removed an object: GetBasePositionAndOrientation failed)."""
    import threading

    from app.main import start

    server, s, app = start(
        ["--port", "0", "--checkpoint", str(good_ckpt), "--n-objects", "6", "--seed", "30"]
    )
    failures, errors = [], []
    real_redraw, real_notify = app.redraw, app.notify

    def redraw():
        try:
            real_redraw()
        except Exception as exc:  # what the redraw let through
            errors.append(exc)
            raise

    def notify(title, body, *, error=False):
        if error:
            failures.append((title, body))
        real_notify(title, body, error=error)

    app.redraw, app.notify = redraw, notify
    try:
        s.set_params(threshold=0.6)
        worker = threading.Thread(target=lambda: s.run_rounds(2))
        worker.start()
        k = 0
        while worker.is_alive():
            # the callback a browser's change fires
            app.panels.detection.settings.eps.value = (0.6, 0.7, 0.8)[k % 3]
            app.panels.detection.settings.sigma.value = (1.0, 1.5)[k % 2]
            k += 1
        worker.join()
        assert k > 20  # the sliders moved all along the rounds
        assert errors == [] and failures == []
        assert app.grasps.grippers.count == len(s.detections)
    finally:
        server.stop()
        s.close()


def test_a_slider_does_not_read_the_simulator_while_the_worker_holds_it(good_ckpt):
    """The deterministic form of the race: while another thread holds the simulator (as a
    running round does), a slider's redraw reads nothing from PyBullet."""
    import threading

    from app.main import start

    server, s, app = start(
        ["--port", "0", "--checkpoint", str(good_ckpt), "--n-objects", "4", "--seed", "31"]
    )
    try:
        reads = []
        world = s.sim.world
        real_get_pose = world.get_pose
        main = threading.current_thread()

        def get_pose(uid):
            if threading.current_thread() is main:
                reads.append(uid)
            return real_get_pose(uid)

        world.get_pose = get_pose
        held, done = threading.Event(), threading.Event()

        def worker():
            with s.sim_lock:
                held.set()
                done.wait(30)

        t = threading.Thread(target=worker)
        t.start()
        held.wait(30)
        try:
            for eps in (0.6, 0.8, 0.7):
                app.panels.detection.settings.eps.value = eps
                assert app.grasps.grippers.count == len(s.detections)  # the rest of the page follows
        finally:
            done.set()
            t.join()
        assert reads == []
        app.redraw()  # with the simulator free again, the objects are drawn from it
        assert len(reads) == s.sim.num_objects > 0
    finally:
        server.stop()
        s.close()
