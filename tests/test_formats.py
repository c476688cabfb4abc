"""Recordings in the layouts cameras and their tools write (vgn.formats): read back from
fixtures rendered by PyBullet with the scene moved away from the origin (the table at another
height, tilted, the workspace turned), placed by hand and by ``--workspace auto``, and every
bad input refused with a message naming the file and the problem."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from vgn.cli import main
from vgn.detect import load_observation
from vgn.errors import WorkspaceError
from vgn.formats import ReadOptions, read_recording, recording_format
from vgn.formats.folder import write_folder
from vgn.formats.nerfstudio import write_transforms
from vgn.geometry import Rotation, Transform
from vgn.grasp import load_grasps
from vgn.observation import Observation, ObservationError
from vgn.sim.noise import apply_depth_noise
from vgn.sim.scene import ClutterSim
from vgn.workspace import TABLE_HEIGHT, auto_workspace, base_points, parse_workspace, place_on_table

#: where the simulated workspace lies in the fixtures' base frame: raised 0.73 m, 0.6 m out,
#: turned 37 deg and tilted a few degrees (a camera's "base" is rarely level with the table)
T_TRUE = Transform(Rotation.from_euler("xyz", [4.0, -3.0, 37.0], degrees=True), [0.6, -0.2, 0.73])


@pytest.fixture(scope="module")
def scene():
    """A packed scene of 4 blocks at the origin, its 6 depth images (whole) and cameras."""
    sim = ClutterSim("packed", "blocks")
    try:
        sim.reset(4, np.random.default_rng(3), seed=3)
        depth, views = sim.scan(6, grid_resolution=None)
        return Observation(depth, sim.intrinsic, views, sim.size, "sim"), sim.size
    finally:
        sim.close()


def in_base(obs: Observation, noise: bool = False) -> Observation:
    """``obs`` as a camera in the fixtures' base frame records it (optionally with DexNet's
    noise model): the same images, the cameras where T_TRUE puts them."""
    depth = obs.depth_imgs
    if noise:
        depth = apply_depth_noise(depth, "dexnet", np.random.default_rng(7))
    return replace(obs, depth_imgs=depth, T_base_workspace=T_TRUE)


def true_placement(obs: Observation) -> Transform:
    """The rule of :func:`auto_workspace` on the truth: the table plane where the simulator
    put it and the noise-free points standing on it."""
    normal = T_TRUE.rotation.as_matrix()[:, 2]
    d = -float(normal @ T_TRUE.apply(np.array([[0.0, 0.0, TABLE_HEIGHT]]))[0])
    return place_on_table(base_points(in_base(obs)), normal, d, obs.size, TABLE_HEIGHT)


def pose_error(a: Transform, b: Transform) -> tuple[float, float]:
    """(distance between the origins, m; angle between the rotations, degrees)."""
    d = a.inverse() * b
    return float(np.linalg.norm(a.translation - b.translation)), float(np.degrees(d.rotation.magnitude()))


def placement_error(a: Transform, b: Transform, size: float = 0.3) -> tuple[float, float]:
    """How far two placements of the cube are apart as cubes: the distance between their
    centres (m) and the angle (degrees) between them, their turns about z taken modulo 90
    degrees (a cube turned a quarter about its vertical axis is the same cube)."""
    centre = np.array([[size / 2, size / 2, size / 2]])
    dist = float(np.linalg.norm(a.apply(centre) - b.apply(centre)))
    best = 180.0
    for k in range(4):
        quarter = Transform(Rotation.from_euler("z", 90 * k, degrees=True), [0.0, 0.0, 0.0])
        best = min(best, float(np.degrees((a.rotation.inv() * b.rotation * quarter.rotation).magnitude())))
    return dist, best


def write(kind: str, root: Path, obs: Observation) -> Path:
    if kind == "transforms.json":
        return write_transforms(root / "tj", obs)
    if kind == "transforms folder":
        return write_transforms(root / "tf", obs).parent
    if kind == "folder + poses.json":
        return write_folder(root / "fj", obs)
    return write_folder(root / "fl", obs, poses="log")


KINDS = ["transforms.json", "transforms folder", "folder + poses.json", "folder + trajectory.log"]


@pytest.mark.parametrize("kind", KINDS)
def test_each_layout_reads_back_the_depth_and_the_cameras_in_the_base_frame(tmp_path, scene, kind):
    obs, _ = scene
    path = write(kind, tmp_path, in_base(obs))
    assert recording_format(path) == ("folder" if kind.startswith("folder") else "transforms")
    got = read_recording(path)
    assert got.intrinsic == obs.intrinsic and len(got.extrinsics) == 6
    # 16-bit millimetres: half a millimetre at most, missing pixels stay missing
    valid = obs.depth_imgs > 0
    assert np.abs(got.depth_imgs[valid] - obs.depth_imgs[valid]).max() <= 0.0005 + 1e-6
    # the cameras come in the base frame: placing the cube at the truth gives the sim's cameras
    placed = load_observation(path, T_TRUE)
    for a, b in zip(placed.extrinsics, obs.extrinsics):
        np.testing.assert_allclose(a.as_matrix(), b.as_matrix(), atol=1e-6)
    assert placed.T_base_workspace is T_TRUE
    # frames picked evenly
    two = read_recording(path, ReadOptions(frames=2))
    np.testing.assert_allclose(two.extrinsics[1].as_matrix(), got.extrinsics[5].as_matrix())


@pytest.mark.parametrize("noise", [False, True], ids=["clean", "dexnet-noise"])
def test_auto_workspace_places_the_cube_within_1cm_and_5deg(scene, noise):
    obs, _ = scene
    got = auto_workspace(in_base(obs, noise))
    want = true_placement(obs)
    dist, angle = placement_error(got, want)
    assert dist < 0.01 and angle < 5.0, (dist, angle)
    # the table: its normal is the workspace's z axis, and it lies at TABLE_HEIGHT in the cube
    tilt = np.degrees(np.arccos(got.rotation.as_matrix()[:, 2] @ T_TRUE.rotation.as_matrix()[:, 2]))
    assert tilt < 1.0
    table_point = T_TRUE.apply(np.array([[0.1, 0.2, TABLE_HEIGHT]]))
    assert abs(got.inverse().apply(table_point)[0, 2] - TABLE_HEIGHT) < 0.003


@pytest.mark.parametrize("length,width,turn", [(0.2, 0.08, 0.0), (0.26, 0.2, 30.0)])
def test_the_cube_keeps_the_base_axes_unless_a_turn_makes_the_objects_fit(length, width, turn):
    """A box of points turned 30 deg on a level table: one that fits in the cube as it is
    leaves it on the base's axes; a larger one that fits only turned turns it along its sides."""
    rng = np.random.default_rng(0)
    local = rng.uniform([-length / 2, -width / 2, 0.02], [length / 2, width / 2, 0.1], size=(4000, 3))
    pts = Rotation.from_euler("z", 30, degrees=True).apply(local) + [1.0, 2.0, 0.0]
    T = place_on_table(pts, np.array([0.0, 0.0, 1.0]), 0.0, 0.3, 0.05)
    # centred on the box (the cube's floor's middle at (1, 2) on the table)
    np.testing.assert_allclose(T.apply(np.array([[0.15, 0.15, 0.05]]))[0], [1.0, 2.0, 0.0], atol=3e-3)
    assert np.degrees(T.rotation.as_euler("xyz")[2]) == pytest.approx(turn, abs=0.5)


def test_detect_on_a_transforms_json_in_the_base_frame(tmp_path, scene, good_ckpt):
    """The grasps found on the displaced recording, with the workspace given, are the grasps
    found at the origin carried into the base frame (1 mm, 1 deg); with --workspace auto the
    command places the cube itself and writes where."""
    obs, _ = scene
    origin = write_folder(tmp_path / "origin", obs)  # the same scene, the workspace at the origin
    path = write_transforms(tmp_path / "moved", in_base(obs))
    detect = ["detect", "--checkpoint", str(good_ckpt), "--threshold", "0.5", "--strategy", "quality"]
    assert main([*detect, "--observation", str(origin), "--out", str(tmp_path / "g0.json")]) == 0
    ws = tmp_path / "T.json"
    ws.write_text(json.dumps(T_TRUE.as_matrix().tolist()))
    out = tmp_path / "g1.json"
    assert main([*detect, "--observation", str(path), "--workspace", str(ws), "--out", str(out)]) == 0
    g0, _ = load_grasps(tmp_path / "g0.json")
    g1, _ = load_grasps(out)
    doc = json.loads(out.read_text())
    assert len(g0) == len(g1) > 0
    for a, b, rec in zip(g0, g1, doc["grasps"]):
        base = Transform(Rotation.from_quat(rec["base"]["orientation_xyzw"]), rec["base"]["position"])
        dist, angle = pose_error(base, T_TRUE * a.pose)
        assert dist < 1e-3 and angle < 1.0
        assert max(pose_error(a.pose, b.pose)) < 1e-3
    auto = tmp_path / "g2.json"
    assert main([*detect, "--observation", str(path), "--workspace", "auto", "--out", str(auto)]) == 0
    doc = json.loads(auto.read_text())
    dist, angle = pose_error(Transform.from_matrix(np.asarray(doc["T_base_workspace"])), true_placement(obs))
    assert dist < 0.01 and angle < 5.0


def test_one_image_without_a_pose_is_read_in_the_camera_frame(tmp_path, scene):
    obs, _ = scene
    one = replace(obs, depth_imgs=obs.depth_imgs[:1], extrinsics=obs.extrinsics[:1])
    # the camera is the base: T_base_workspace = T_cam_workspace^-1 ... seen from the camera
    cam = replace(one, extrinsics=[Transform.identity()], T_base_workspace=one.extrinsics[0])
    folder = write_folder(tmp_path / "one", cam)
    (folder / "poses.json").unlink()
    got = read_recording(folder)
    assert got.extrinsics[0].as_matrix() == pytest.approx(np.eye(4))
    placed = load_observation(folder, "auto")
    # the cube's z axis is the table's normal, which the camera sees from above and in front
    z_in_cam = placed.T_base_workspace.rotation.as_matrix()[:, 2]
    np.testing.assert_allclose(z_in_cam, one.extrinsics[0].rotation.as_matrix()[:, 2], atol=0.02)


# bad input -----------------------------------------------------------------------------


def folder_with(tmp_path: Path, scene) -> Path:
    """A folder of two of the scene's depth images (16-bit PNGs), intrinsics.json and poses.json."""
    obs, _ = scene
    one = replace(obs, depth_imgs=obs.depth_imgs[:2], extrinsics=obs.extrinsics[:2])
    return write_folder(tmp_path / "f", one)


def test_an_8bit_colour_png_given_as_depth_is_refused(tmp_path, scene):
    f = folder_with(tmp_path, scene)
    Image.fromarray(np.zeros((480, 640, 3), np.uint8)).save(f / "depth_0.png")
    with pytest.raises(ObservationError, match=r"depth_0\.png: a RGB image .* is not depth"):
        read_recording(f)
    Image.fromarray(np.zeros((480, 640), np.uint8)).save(f / "depth_0.png")
    with pytest.raises(ObservationError, match=r"depth_0\.png: a L image"):
        read_recording(f)


def test_a_depth_image_whose_size_does_not_match_its_intrinsics(tmp_path, scene):
    f = folder_with(tmp_path, scene)
    Image.fromarray(np.zeros((240, 640), np.uint16)).save(f / "depth_1.png")
    with pytest.raises(
        ObservationError, match=r"depth_1\.png: the depth image is 640x240 but intrinsics\.json says 640x480"
    ):
        read_recording(f)
    # transforms.json: another resolution of the same aspect is the same camera, scaled ...
    obs, _ = scene
    tj = write_transforms(tmp_path / "t", in_base(obs))
    small = np.asarray(Image.open(tj.parent / "depth/0000.png"))[::2, ::2]
    for i in range(6):
        Image.fromarray(np.ascontiguousarray(small)).save(tj.parent / f"depth/{i:04d}.png")
    got = read_recording(tj)
    assert (got.intrinsic.width, got.intrinsic.height) == (320, 240)
    assert got.intrinsic.fx == pytest.approx(obs.intrinsic.fx / 2)
    # ... another aspect is not
    Image.fromarray(np.zeros((100, 320), np.uint16)).save(tj.parent / "depth/0003.png")
    with pytest.raises(ObservationError, match=r"frame 3 \(depth/0003\.png\): the depth image is 320x100"):
        read_recording(tj)


@pytest.mark.parametrize(
    "intrinsics,msg",
    [
        (None, "no intrinsics JSON"),
        (
            {"width": 640, "height": 480, "fx": 0, "fy": 540, "ppx": 320, "ppy": 240},
            "focal lengths must be positive",
        ),
        ({"width": 640, "height": 480, "fx": 540, "ppx": 320, "ppy": 240}, "'fy' missing"),
        ({"width": 640, "height": 480, "intrinsic_matrix": [0] * 9}, "focal lengths must be positive"),
    ],
)
def test_missing_or_zero_intrinsics(tmp_path, scene, intrinsics, msg):
    f = folder_with(tmp_path, scene)
    if intrinsics is None:
        (f / "intrinsics.json").unlink()
    else:
        (f / "intrinsics.json").write_text(json.dumps(intrinsics))
    with pytest.raises(ObservationError, match=msg):
        read_recording(f)


def test_transforms_json_missing_intrinsics_names_the_frame(tmp_path, scene):
    obs, _ = scene
    tj = write_transforms(tmp_path / "t", in_base(obs))
    doc = json.loads(tj.read_text())
    del doc["fl_y"]
    tj.write_text(json.dumps(doc))
    with pytest.raises(ObservationError, match=r"transforms\.json: frame 0: intrinsic 'fl_y' missing"):
        read_recording(tj)
    doc["fl_y"], doc["k1"] = 540.0, 0.1
    tj.write_text(json.dumps(doc))
    with pytest.raises(ObservationError, match="lens distortion k1=0.1"):
        read_recording(tj)


def test_non_rigid_pose_matrices(tmp_path, scene):
    f = folder_with(tmp_path, scene)
    poses = json.loads((f / "poses.json").read_text())
    poses[1][0][0] *= 2.0
    (f / "poses.json").write_text(json.dumps(poses))
    with pytest.raises(ObservationError, match=r"poses\.json: pose 1: not a rigid transform"):
        read_recording(f)
    obs, _ = scene
    tj = write_transforms(tmp_path / "t", in_base(obs))
    doc = json.loads(tj.read_text())
    doc["frames"][2]["transform_matrix"] = [[1, 0, 0], [0, 1, 0]]
    tj.write_text(json.dumps(doc))
    with pytest.raises(ObservationError, match=r"frame 2: transform_matrix: expected a 4x4 matrix"):
        read_recording(tj)


def test_depth_in_the_wrong_unit_and_poses_that_do_not_count_up(tmp_path, scene):
    f = folder_with(tmp_path, scene)
    np.save(f / "depth_1.npy", np.full((480, 640), 700.0, np.float32))  # millimetres as floats
    (f / "depth_1.png").unlink()
    with pytest.raises(ObservationError, match=r"depth_1\.npy: float depth up to 700\.0"):
        read_recording(f)
    (f / "depth_1.npy").unlink()
    with pytest.raises(ObservationError, match=r"poses\.json: 2 poses for 1 depth images"):
        read_recording(f)


def test_depth_with_no_valid_pixel_inside_the_workspace(tmp_path, scene):
    obs, _ = scene
    path = write_transforms(tmp_path / "t", in_base(obs))
    far = Transform(Rotation.identity(), [5.0, 5.0, 0.0])  # a cube where no camera looks
    with pytest.raises(ObservationError, match=r"transforms\.json: no valid depth pixel sees a point inside"):
        load_observation(path, far)
    for i in range(6):
        Image.fromarray(np.zeros((480, 640), np.uint16)).save(path.parent / f"depth/{i:04d}.png")
    with pytest.raises(ObservationError, match="no valid depth pixel"):
        load_observation(path)


def test_a_workspace_that_holds_no_points(tmp_path, scene):
    """An empty table: auto placement finds the table but nothing standing on it."""
    sim = ClutterSim("packed", "blocks")
    try:
        sim.reset(1, np.random.default_rng(0), seed=0)
        sim.remove_object(next(iter(sim.objects)))
        depth, views = sim.scan(2, grid_resolution=None)
    finally:
        sim.close()
    empty = Observation(depth, sim.intrinsic, views, sim.size, "empty table")
    with pytest.raises(WorkspaceError, match="empty table: auto workspace: 0 points stand on the table"):
        auto_workspace(in_base(empty))


def test_unknown_files_and_folders(tmp_path):
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(ObservationError, match=r"notes\.txt: unknown recording"):
        read_recording(tmp_path / "notes.txt")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ObservationError, match="neither transforms.json"):
        read_recording(tmp_path / "empty")
    (tmp_path / "t.json").write_text(json.dumps({"frames": []}))
    with pytest.raises(ObservationError, match=r"t\.json: not a transforms\.json"):
        read_recording(tmp_path / "t.json")
    with pytest.raises(ObservationError, match="file not found"):
        read_recording(tmp_path / "missing.json")


def test_toy_displaced_scene_bench_grasps_succeed_as_often(monkeypatch, good_ckpt):
    """bench/displaced_scene.py at toy size: the best grasp found on the displaced recording,
    the cube placed by auto, carried back into the simulator, does what the one found at the
    origin does."""
    from conftest import load_bench

    bench = load_bench("displaced_scene", monkeypatch)
    res = bench.run(str(good_ckpt), [("pile", "blocks")], [1], 2, "none")
    assert res["pile"]["scenes"] == 2 and res["pile"]["placement_error_m_max"] < 0.01
    assert res["pile"]["success_displaced"] == res["pile"]["success_origin"]
    assert all(r["displaced"] == r["origin"] for r in res["rows"])


@pytest.mark.parametrize(
    "layout,name", [("transforms", "scan/transforms.json"), ("bag", "scan.bag"), ("mcap", "scan.mcap")]
)
def test_the_readme_two_lines_work_with_a_transforms_json_and_a_bag(tmp_path, good_ckpt, layout, name):
    """`vgn record --layout L --base ...` then `vgn detect --workspace auto --hand panda`."""
    out = tmp_path / name.split("/")[0]
    base = "0.5,-0.2,0.7,30"
    argv = [
        "record",
        "--out",
        str(out),
        "--layout",
        layout,
        "--base",
        base,
        "--n-objects",
        "3",
        "--views",
        "3",
    ]
    assert main(argv) == 0
    g = tmp_path / "g.json"
    detect = ["detect", "--observation", str(tmp_path / name), "--workspace", "auto", "--hand", "panda"]
    assert main([*detect, "--checkpoint", str(good_ckpt), "--threshold", "0.5", "--out", str(g)]) == 0
    doc = json.loads(g.read_text())
    assert doc["hand"] == "panda" and doc["scene"]["workspace"] == "auto"
    T = Transform.from_matrix(np.asarray(doc["T_base_workspace"]))
    # the cube stands on the recorded table (its corner 0.7 m up, level) around the pile, which
    # lies near the middle of the simulated cube the --base placement put there
    T_base = parse_workspace(base)
    assert T.translation[2] == pytest.approx(0.7, abs=0.003)
    assert np.degrees(np.arccos(T.rotation.as_matrix()[2, 2])) < 1.0
    middle = np.array([[0.15, 0.15, 0.05]])
    assert np.linalg.norm(T.apply(middle) - T_base.apply(middle)) < 0.06


def _png_header(width: int, height: int) -> bytes:
    """A PNG of a 16-bit grey image that declares ``width`` x ``height`` and holds no pixels."""
    import struct
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", width, height, 16, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b"")


@pytest.mark.parametrize("size", [(64000, 48000), (8000, 6000)])
def test_a_depth_png_that_declares_too_many_pixels_is_refused_unread(tmp_path, scene, size, capsys):
    """A header of 64000x48000 (PIL's decompression-bomb limit) or 8000x6000 (above ours, under
    PIL's): one line naming the file and the size, before any pixel is decoded (the file holds
    none), on the command line too, and no grasp file written."""
    f = folder_with(tmp_path, scene)
    (f / "depth_0.png").write_bytes(_png_header(*size))
    with pytest.raises(ObservationError, match=r"depth_0\.png: its header declares .*not read") as err:
        read_recording(f)
    assert len(str(err.value).splitlines()) == 1
    if size == (8000, 6000):
        assert "8000x6000 pixels" in str(err.value)
    out = tmp_path / "g.json"
    assert main(["detect", "--observation", str(f), "--out", str(out)]) != 0
    printed = capsys.readouterr().err.strip().splitlines()
    assert len(printed) == 1 and "depth_0.png: its header declares" in printed[0], printed
    assert not out.exists()


def test_a_pose_with_nan_says_where_it_is_not_finite(tmp_path, scene):
    f = folder_with(tmp_path, scene)
    poses = json.loads((f / "poses.json").read_text())
    poses[1][2][3] = float("nan")
    (f / "poses.json").write_text(json.dumps(poses))
    with pytest.raises(
        ObservationError,
        match=r"pose 1: the 4x4 matrix holds 1 value\(s\) that are not finite numbers \(row 2, column 3 is nan\)",
    ):
        read_recording(f)
