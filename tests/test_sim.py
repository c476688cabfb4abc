import json

import numpy as np
import pytest

from vgn.camera import DEFAULT_INTRINSIC
from vgn.geometry import Rotation, Transform
from vgn.sim.execution import Outcome, execute_grasp
from vgn.sim.gripper import GRIPPER, Gripper
from vgn.sim.objects import REGISTRY, ObjectSetError, get_object_set
from vgn.sim.scene_file import SceneError
from vgn.sim.world import Camera, World
from vgn.workspace import TABLE_HEIGHT

TOP_DOWN = Rotation.from_euler("x", np.pi)  # grasp z (approach) pointing down


def single_block_sim(make_sim, urdf="block_bar", yaw=0.0):
    sim = make_sim("pile", "blocks")
    sim.clear()
    path = get_object_set("blocks").urdfs[[u.stem for u in get_object_set("blocks").urdfs].index(urdf)]
    sim.add_object(path, Transform(Rotation.from_euler("z", yaw), [0.15, 0.15, TABLE_HEIGHT + 0.0155]), 1.0)
    sim.wait_for_rest()
    return sim


def test_worlds_do_not_interfere():
    a, b = World(egl=False), World(egl=False)
    from vgn.paths import SCENES_DIR

    ua = a.load_urdf(SCENES_DIR / "blocks" / "block_cube.urdf", Transform(translation=[0, 0, 1]))
    b.load_urdf(SCENES_DIR / "blocks" / "block_cube.urdf", Transform(translation=[0, 0, 2]))
    a.step(100)
    assert b.get_pose(ua.uid).translation[2] == pytest.approx(2.0)  # b did not move
    assert a.get_pose(ua.uid).translation[2] < 1.0
    s = a.save_state()
    z = a.get_pose(ua.uid).translation[2]
    a.step(20)
    a.restore_state(s)
    assert a.get_pose(ua.uid).translation[2] == pytest.approx(z)
    a.close()
    b.close()


def test_gripper_dimensions_measured_in_the_sim():
    w = World(egl=False)
    g = Gripper(w)
    T = Transform(TOP_DOWN, [0.0, 0.0, 0.5])
    g.reset(T)
    assert g.read_width() == pytest.approx(0.08)
    # finger link frames as the simulator places them (the finger meshes' inner faces lie at
    # y = 0 of their link frames and their tips 0.0538 m along z, see pybullet_data's finger.obj)
    frames = [np.asarray(w.p.getLinkState(g.uid, j, computeForwardKinematics=True)[4]) for j in (g.j1, g.j2)]
    assert np.linalg.norm(frames[0] - frames[1]) == pytest.approx(0.08, abs=1e-4)
    tip_z = frames[0][2] - 0.0538
    assert 0.5 - tip_z == pytest.approx(GRIPPER.finger_depth, abs=1e-3)
    # the TCP is 0.022 m along the hand's approach from its body frame (FACTS.md): the hand
    # held at a TCP pose pointing down has its body 0.022 m above it
    assert w.get_pose(g.uid).translation[2] == pytest.approx(0.5 + 0.022, abs=1e-9)
    np.testing.assert_allclose(g.tcp_pose().translation, T.translation, atol=1e-9)
    w.close()


@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_every_registered_set_builds_a_scene(name, make_sim):
    s = get_object_set(name)
    assert len(s) >= 5
    sim = make_sim("pile", name)
    sim.reset(3, np.random.default_rng(0))
    # seed 0 drops its 3 objects into the workspace for every set: none falls out to be removed
    assert sim.num_objects == len(sim.objects) == 3
    for uid in sim.objects:
        p = sim.world.get_pose(uid).translation
        assert np.all(p >= 0) and np.all(p <= 0.3)


def test_unknown_or_empty_object_sets(tmp_path):
    with pytest.raises(ObjectSetError, match="unknown object set 'nope'"):
        get_object_set("nope")
    (tmp_path / "readme.txt").write_text("x")
    with pytest.raises(ObjectSetError, match="no loadable URDF"):
        get_object_set(tmp_path)
    (tmp_path / "bad.urdf").write_text("<robot><oops")
    with pytest.raises(ObjectSetError, match="no loadable URDF"):
        get_object_set(str(tmp_path) + "/")


def test_original_folder_by_path(vgn_data):
    s = get_object_set(vgn_data / "pile" / "train")
    assert len(s) == 303
    assert get_object_set(vgn_data / "blocks").global_scale == pytest.approx(1.67)


@pytest.mark.parametrize("kind", ["pile", "packed"])
def test_scene_json_round_trip(tmp_path, kind, make_sim):
    sim = make_sim(kind, "blocks", egl=False)
    sim.reset(4, np.random.default_rng(5), seed=5)
    path = tmp_path / "scene.json"
    sim.save(path)
    before = json.loads(path.read_text())["objects"]
    other = make_sim(kind, "blocks", egl=False)
    other.load(path)
    assert other.num_objects == sim.num_objects == len(before)
    for (uid, obj), ref in zip(other.objects.items(), before):
        p = other.world.get_pose(uid)
        assert obj.name == ref["name"]
        np.testing.assert_allclose(p.translation, ref["position"], atol=1e-9)
        np.testing.assert_allclose(abs(p.rotation.as_quat() @ ref["orientation_xyzw"]), 1.0, atol=1e-9)
    d1, _ = sim.scan(2)
    d2, _ = other.scan(2)
    np.testing.assert_allclose(d1, d2, atol=1e-5)


def test_objects_of_the_same_file_have_names_of_their_own(make_sim):
    """Two block_discs are block_disc and block_disc#2, in the scene, its document and its
    records, and a scene loaded again keeps them apart (an older document's too)."""
    sim = make_sim("pile", "blocks", egl=False)
    urdf = "scenes/blocks/block_disc.urdf"
    a = sim.add_object(urdf, Transform(Rotation.identity(), [0.1, 0.1, 0.1]), 1.0)
    b = sim.add_object(urdf, Transform(Rotation.identity(), [0.2, 0.2, 0.1]), 1.0)
    c = sim.add_object(urdf, Transform(Rotation.identity(), [0.15, 0.2, 0.1]), 1.0)
    assert (a.name, b.name, c.name) == ("block_disc", "block_disc#2", "block_disc#3")
    doc = sim.get_state()
    assert [o["name"] for o in doc["objects"]] == ["block_disc", "block_disc#2", "block_disc#3"]
    sim.restore(doc)
    assert [o.name for o in sim.objects.values()] == ["block_disc", "block_disc#2", "block_disc#3"]
    old = dict(doc, objects=[dict(o, name="block_disc") for o in doc["objects"]])
    sim.set_state(old)
    assert [o.name for o in sim.objects.values()] == ["block_disc", "block_disc#2", "block_disc#3"]


@pytest.mark.parametrize(
    "bad,msg",
    [
        ({"format": "x"}, "format"),
        (
            {
                "format": "vgn-scene",
                "objects": [
                    {"urdf": "nope.urdf", "scale": 1, "position": [0, 0, 0], "orientation_xyzw": [0, 0, 0, 1]}
                ],
            },
            "not found",
        ),
        (
            {
                "format": "vgn-scene",
                "objects": [
                    {
                        "urdf": "scenes/blocks/block_cube.urdf",
                        "scale": 1,
                        "position": [0, 0, "a"],
                        "orientation_xyzw": [0, 0, 0, 1],
                    }
                ],
            },
            "numbers",
        ),
        (
            {
                "format": "vgn-scene",
                "objects": [
                    {
                        "urdf": "scenes/blocks/block_cube.urdf",
                        "scale": 1,
                        "position": [0, 0, 0],
                        "orientation_xyzw": [0, 0, 0, 2],
                    }
                ],
            },
            "unit quaternion",
        ),
        ({"format": "vgn-scene", "objects": [{"scale": 1}]}, "urdf: missing"),
    ],
)
def test_malformed_scenes_leave_the_scene_as_it_was(tmp_path, bad, msg, make_sim):
    sim = make_sim("pile", "blocks")
    sim.reset(3, np.random.default_rng(1))
    before = sim.get_state()
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(bad))
    with pytest.raises(SceneError, match=msg):
        sim.load(p)
    assert sim.get_state() == before
    p.write_text("{not json")
    with pytest.raises(SceneError, match="bad.json"):
        sim.load(p)


def test_depth_back_projects_onto_the_table(make_sim):
    sim = make_sim("pile", "blocks")
    cam = Camera(sim.world, DEFAULT_INTRINSIC)
    from vgn.camera import circle_views

    view = circle_views(0.3, 6)[2]
    d = cam.render(view)
    K = DEFAULT_INTRINSIC
    v, u = np.mgrid[0 : K.height, 0 : K.width]
    m = d < 1.9
    X = np.c_[(u[m] - K.cx) * d[m] / K.fx, (v[m] - K.cy) * d[m] / K.fy, d[m]]
    P = view.inverse().apply(X)
    np.testing.assert_allclose(P[:, 2], TABLE_HEIGHT, atol=1e-3)
    # the image centre looks at the circle's centre (0.15, 0.15, 0)... which lies below the table top
    c = view.inverse().apply(np.array([0, 0, 1.0])) - view.inverse().translation
    assert c[2] < 0


EGL_CHECK = """
import numpy as np
from vgn.sim.scene import ClutterSim
from vgn.tsdf import fuse
a = ClutterSim("pile", "blocks", renderer="egl")
if a.renderer != "egl":
    raise SystemExit(77)
b = ClutterSim("pile", "blocks", renderer="tiny")
a.reset(3, np.random.default_rng(2))
b.set_state(a.get_state())
da, views = a.scan(6)
db, _ = b.scan(6)
ga = fuse(da, a.intrinsic, views).grid()
gb = fuse(db, b.intrinsic, views).grid()
c = ClutterSim("pile", "blocks", renderer="raycast")
c.set_state(a.get_state())
dc, _ = c.scan(6, grid_resolution=None)
print("RESULT", np.median(np.abs(da - db)), np.mean(np.abs(da - db) < 2e-3), np.mean(np.abs(ga - gb) > 0.05),
      np.median(np.abs(da - dc)), np.mean(np.abs(da - dc) < 1e-3))
"""


def test_egl_tiny_and_raycast_renderers_give_the_same_depth():
    # in a fresh process: only one world per process may hold the EGL plugin
    import os
    import subprocess
    import sys

    env = dict(os.environ, VGN_RENDERER="auto")
    r = subprocess.run(
        [sys.executable, "-c", EGL_CHECK], capture_output=True, text=True, timeout=120, env=env
    )
    if r.returncode == 77:
        pytest.skip("EGL renderer not available here")
    assert r.returncode == 0, r.stderr[-2000:]
    line = next(x for x in r.stdout.splitlines() if x.startswith("RESULT"))
    median, within, grid_diff, median_rc, within_rc = map(float, line.split()[1:])
    # the rasterisers differ by a fraction of a pixel: sub-millimetre depth, except at edges
    assert median < 1e-3
    assert within > 0.97
    assert grid_diff < 0.01
    # ray casting (the default) gives EGL's depth
    assert median_rc < 1e-4
    assert within_rc > 0.99


def _compare_renderers(make_sim, kind, objects, seed):
    from vgn.tsdf import fuse

    a = make_sim(kind, objects, renderer="raycast")
    b = make_sim(kind, objects, renderer="tiny")
    assert (a.renderer, b.renderer) == ("raycast", "tiny")
    a.reset(4, np.random.default_rng(seed))
    b.set_state(a.get_state())
    da, views = a.scan(6, grid_resolution=None)
    db, _ = b.scan(6)
    ga = fuse(da, a.intrinsic, views).grid()
    gb = fuse(db, b.intrinsic, views).grid()
    err = np.abs(da - db)
    return err, np.abs(ga - gb)


def test_raycast_renderer_gives_pybullets_depth(make_sim):
    # the default renderer casts rays at the visual meshes; TinyRenderer is what the original used
    err, grid_err = _compare_renderers(make_sim, "pile", "blocks", 2)
    # as close as EGL and TinyRenderer are to each other (TinyRenderer's depth is 0.3 mm off
    # both on flat faces; EGL and ray casting agree to 0.01 mm, test below)
    assert np.median(err) < 1e-3
    assert np.mean(err < 2e-3) > 0.97
    assert np.mean(grid_err > 0.05) < 0.01


def test_raycast_renderer_on_mesh_objects(vgn_data, make_sim):
    err, grid_err = _compare_renderers(make_sim, "packed", str(vgn_data / "packed" / "train"), 5)
    assert np.median(err) < 1e-3
    assert np.mean(err < 2e-3) > 0.97
    assert np.mean(grid_err > 0.05) < 0.01


def test_casting_only_the_pixels_a_grid_reads_gives_the_same_grid(make_sim):
    from vgn.camera import circle_views, random_views
    from vgn.tsdf import fuse

    sim = make_sim("pile", "blocks", renderer="raycast")
    sim.reset(4, np.random.default_rng(7))
    rng = np.random.default_rng(0)
    for views in (circle_views(sim.size, 6), random_views(sim.size, rng), random_views(sim.size, rng)):
        full = sim.render(views)
        # at the network's 40^3 most pixels are not cast...
        assert np.mean(sim.render(views, grid_resolution=40) == full) < 0.6
        for res in (40, 120):
            part = sim.render(views, grid_resolution=res)
            g_full = fuse(full, sim.intrinsic, views, resolution=res).grid()
            g_part = fuse(part, sim.intrinsic, views, resolution=res).grid()
            np.testing.assert_array_equal(g_part, g_full)  # ...and no voxel reads them


def test_top_down_grasp_lifts_a_block_and_records_motion(make_sim):
    sim = single_block_sim(make_sim, "block_bar")
    # the bar is 3 cm wide along x and 6 cm along y: close across x (grasp y along world x)
    T = Transform(TOP_DOWN * Rotation.from_euler("z", np.pi / 2), [0.15, 0.15, TABLE_HEIGHT + 0.02])
    res = execute_grasp(sim, T, record=True)
    assert res.success and res.reason == Outcome.SUCCESS
    assert res.width == pytest.approx(0.03, abs=0.004)
    assert res.removed == "block_bar" and sim.num_objects == 0
    assert res.recording is not None
    arr = res.recording.arrays()
    assert arr["gripper"].shape[1] == 7 and arr["objects"].shape[1:] == (1, 7)
    assert np.nanmax(arr["objects"][:, 0, 6]) > TABLE_HEIGHT + 0.08  # the block went up with the hand
    assert np.isnan(arr["objects"][-1, 0, 0])  # and was removed
    # the phases, in order, each where its motion is: the hand still at the pre-grasp pose, the
    # fingers open until the close, closed on the 3 cm bar during the lift
    ph = res.recording.phases
    assert list(ph) == ["pregrasp", "approach", "close", "lift"]
    assert 0 == ph["pregrasp"] < ph["approach"] <= ph["close"] < ph["lift"] < len(arr["gripper"])
    assert arr["width"][ph["close"] - 1] > 0.07 and arr["width"][-1] == pytest.approx(0.03, abs=0.004)
    assert (
        res.recording.phase_at(0) == "pregrasp" and res.recording.phase_at(len(arr["gripper"]) - 1) == "lift"
    )
    assert res.recording.phase_at(ph["close"]) == "close"


def test_failure_reasons(make_sim):
    sim = single_block_sim(make_sim, "block_bar")
    state = sim.get_state()
    # closing along the bar's 6 cm length from above: fingers land on top of it -> approach contact
    T = Transform(TOP_DOWN, [0.15, 0.15, TABLE_HEIGHT + 0.02])
    r = execute_grasp(sim, T, allow_contact=False, remove=False)
    assert not r.success and r.reason == Outcome.COLLISION_APPROACH
    # a grasp far from everything closes on nothing
    sim.set_state(state)
    r = execute_grasp(sim, Transform(TOP_DOWN, [0.05, 0.05, 0.15]), allow_contact=False, remove=False)
    assert r.reason == Outcome.NOTHING_GRASPED
    # a hand that starts inside the table
    sim.set_state(state)
    r = execute_grasp(sim, Transform(TOP_DOWN, [0.05, 0.05, TABLE_HEIGHT - 0.02]), allow_contact=False)
    assert r.reason == Outcome.COLLISION_PREGRASP and r.steps == 0


def test_an_object_outside_the_workspace_after_settling_leaves_the_scene(make_sim):
    """settle_rebuilt (before each scan): an object that is outside the workspace once the
    rebuilt world is at rest (here one put beside it; in a gate run, one the rebuild's solver
    threw off the table) leaves the scene, as after a grasp, so that the document the benchmark
    records, and rebuilds the execution from (vgn.replay), holds only objects it can rebuild."""
    from vgn.sim.scene_file import validate_scene

    sim = make_sim("pile", "blocks", egl=False)
    sim.clear()
    urdf = "scenes/blocks/block_disc.urdf"
    sim.add_object(urdf, Transform(Rotation.identity(), [0.15, 0.15, TABLE_HEIGHT + 0.02]), 1.0)
    sim.add_object(
        urdf, Transform(Rotation.identity(), [0.36, 0.15, TABLE_HEIGHT + 0.02]), 1.0
    )  # beside the cube
    assert sim.num_objects == 2
    sim.settle_rebuilt()
    assert sim.num_objects == 1
    validate_scene(sim.get_state())  # rebuildable: nothing far outside the workspace
    sim.restore(sim.get_state())
