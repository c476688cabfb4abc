"""ROS bags read into observations (vgn.formats.bag): ROS 1 .bag, ROS 2 folders and bare
MCAP / .db3 files; depth encodings, intrinsics from CameraInfo, camera poses composed from
/tf and /tf_static, frame selection, laziness, and a clear error for each bad input."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from vgn.camera import CameraIntrinsic
from vgn.detect import load_observation
from vgn.formats import ReadOptions, read_recording, recording_format
from vgn.formats.bag import CAMERA_INFO, IMAGE, read_bag
from vgn.formats.bag_write import (
    BagMessage,
    camera_info_message,
    depth_messages,
    float32_message,
    image_message,
    tf_message,
    write_bag,
    write_messages,
)
from vgn.geometry import Rotation, Transform
from vgn.observation import Observation, ObservationError

NS = 10**9
T0 = 1_700_000_000 * NS
#: where the workspace cube lies in the robot's base frame: turned and raised
T_BASE_WS = Transform(Rotation.from_euler("xyz", [0.0, 0.0, 0.8]), [0.45, -0.25, 0.3])
SUFFIX = {"ros1": ".bag", "ros2": "", "mcap": ".mcap"}
KINDS = ("ros1", "ros2", "mcap")


@pytest.fixture(scope="module")
def scene() -> Observation:
    """Three rendered views of a small pile (80x60 pixels), the cube placed at T_BASE_WS."""
    from vgn.sim.scene import ClutterSim

    k = CameraIntrinsic(80, 60, 67.5, 67.5, 40.0, 30.0)
    sim = ClutterSim("pile", "blocks", intrinsic=k)
    try:
        sim.reset(3, np.random.default_rng(0))
        depth, views = sim.scan(3, grid_resolution=None)
    finally:
        sim.close()
    return Observation(depth, sim.intrinsic, views, sim.size, T_base_workspace=T_BASE_WS)


def cams_in_base(obs: Observation) -> list[Transform]:
    """The extrinsics T_cam_base a bag of ``obs`` must give."""
    return [T * obs.T_base_workspace.inverse() for T in obs.extrinsics]


def assert_poses(got: list[Transform], want: list[Transform], atol: float = 1e-6) -> None:
    assert len(got) == len(want)
    for a, b in zip(got, want):
        np.testing.assert_allclose(a.as_matrix(), b.as_matrix(), atol=atol)


def bag_path(tmp_path: Path, kind: str, name: str = "rec") -> Path:
    return tmp_path / f"{name}{SUFFIX[kind]}"


def frames_of(obs: Observation, n: int) -> Observation:
    """``obs`` with ``n`` frames (its own, repeated)."""
    idx = [i % len(obs.extrinsics) for i in range(n)]
    return replace(obs, depth_imgs=obs.depth_imgs[idx], extrinsics=[obs.extrinsics[i] for i in idx])


@pytest.mark.parametrize("encoding", ["16UC1", "32FC1"])
@pytest.mark.parametrize("kind", KINDS)
def test_a_bag_reads_back_as_the_observation_it_was_written_from(scene, tmp_path, kind, encoding):
    path = write_bag(bag_path(tmp_path, kind), scene, kind=kind, encoding=encoding)
    assert recording_format(path) == "bag"
    obs = read_bag(path, ReadOptions())
    assert obs.source == str(path) and obs.intrinsic == scene.intrinsic
    assert obs.depth_imgs.dtype == np.float32 and obs.depth_imgs.shape == scene.depth_imgs.shape
    valid = np.isfinite(scene.depth_imgs) & (scene.depth_imgs > 0)
    assert valid.mean() > 0.9
    tol = 0.0005 + 1e-6 if encoding == "16UC1" else 0.0
    np.testing.assert_allclose(obs.depth_imgs[valid], scene.depth_imgs[valid], atol=tol, rtol=0)
    assert not np.any(obs.depth_imgs[~valid] > 0)
    assert_poses(obs.extrinsics, cams_in_base(scene))
    assert obs.T_base_workspace.as_matrix() == pytest.approx(np.eye(4))


def test_a_bare_db3_file_reads_like_its_folder(scene, tmp_path):
    folder = write_bag(tmp_path / "rec", scene, kind="ros2")
    (db3,) = folder.glob("*.db3")
    a, b = read_bag(folder, ReadOptions()), read_bag(db3, ReadOptions())
    np.testing.assert_array_equal(a.depth_imgs, b.depth_imgs)
    assert_poses(b.extrinsics, a.extrinsics, atol=0)


@pytest.mark.parametrize("kind", ["ros1", "mcap"])
def test_the_camera_pose_is_composed_along_the_tf_chain(scene, tmp_path, kind):
    mount = Transform(Rotation.from_euler("xyz", [0.3, 0.2, -1.0]), [1.0, 0.5, 1.2])
    path = write_bag(bag_path(tmp_path, kind), scene, kind=kind, mount=mount)
    # the dynamic link alone is the camera in the mount's frame, not in the base's
    mount_cams = read_bag(path, ReadOptions(base_frame="camera_mount")).extrinsics
    assert_poses(mount_cams, [T * mount for T in cams_in_base(scene)])
    assert not np.allclose(mount_cams[0].as_matrix(), cams_in_base(scene)[0].as_matrix(), atol=1e-3)
    # the root of the tree is the default base; naming it (with tf1's slash) is the same
    assert_poses(read_bag(path, ReadOptions()).extrinsics, cams_in_base(scene))
    assert_poses(read_bag(path, ReadOptions(base_frame="/base_link")).extrinsics, cams_in_base(scene))
    # a base below the root, on another branch than the camera: through the common ancestor
    msgs = depth_messages(scene, mount=mount)
    tool = Transform(Rotation.from_euler("z", 0.4), [0.1, 0.0, 0.9])
    msgs.append(tf_message("/tf_static", T0, [("base_link", "tool0", tool)]))
    other = write_messages(tmp_path / f"tool{SUFFIX[kind]}", kind, msgs)
    assert_poses(
        read_bag(other, ReadOptions(base_frame="tool0")).extrinsics, [T * tool for T in cams_in_base(scene)]
    )


def test_dynamic_links_are_interpolated_between_the_neighbouring_tf_samples(scene, tmp_path):
    one = frames_of(scene, 1)
    T_a = Transform(Rotation.from_euler("xyz", [0.0, 0.0, 0.2]), [0.0, 0.0, 0.0])
    T_b = Transform(Rotation.from_euler("xyz", [0.0, 0.0, 0.6]), [0.2, -0.1, 0.04])
    msgs = [m for m in depth_messages(one, mount=Transform.identity()) if m.topic != "/tf"]
    cam = "camera_depth_optical_frame"
    msgs += [  # samples 30 ms before and 10 ms after the image: 3/4 of the way from a to b
        tf_message("/tf", T0 - 30_000_000, [("camera_mount", cam, T_a)]),
        tf_message("/tf", T0 + 10_000_000, [("camera_mount", cam, T_b)]),
    ]
    path = write_messages(tmp_path / "interp.bag", "ros1", msgs)
    (E,) = read_bag(path, ReadOptions()).extrinsics
    want = Transform(Rotation.from_euler("z", 0.5), 0.25 * T_a.translation + 0.75 * T_b.translation)
    np.testing.assert_allclose(E.inverse().as_matrix(), want.as_matrix(), atol=1e-9)
    # a sample only 0.3 s away is too far (TF_TOLERANCE 0.1 s): an error naming the frame and link
    msgs = [m for m in msgs if m.topic != "/tf"] + [
        tf_message("/tf", T0 + 300_000_000, [("camera_mount", cam, T_a)])
    ]
    far = write_messages(tmp_path / "far.bag", "ros1", msgs)
    with pytest.raises(
        ObservationError,
        match=r"far\.bag: /camera/depth/image_rect_raw: message 0 .*camera_mount -> camera_depth_optical_frame is 0\.300 s away",
    ):
        read_bag(far, ReadOptions())


def test_frames_start_end_and_the_depth_topic_pick_the_messages(scene, tmp_path):
    obs = frames_of(scene, 7)  # stamps 0, 0.5, ..., 3 s
    msgs = depth_messages(obs)
    # a second depth topic (the first message of the bag is the static tf, at 0 s)
    second = depth_messages(obs, depth_topic="/cam2/depth/image_raw", info_topic="/cam2/depth/camera_info")
    msgs += [m for m in second if m.msgtype in (IMAGE, CAMERA_INFO)]
    path = write_messages(tmp_path / "two.bag", "ros1", msgs)
    with pytest.raises(
        ObservationError,
        match=r"two\.bag: several depth image topics \(/cam2/depth/image_raw, /camera/depth/image_rect_raw\).*--depth-topic",
    ):
        read_bag(path, ReadOptions())
    want = cams_in_base(obs)
    topic = "/camera/depth/image_rect_raw"
    got = read_bag(path, ReadOptions(depth_topic=topic, frames=3))
    assert_poses(got.extrinsics, [want[i] for i in (0, 3, 6)])
    np.testing.assert_allclose(
        got.depth_imgs, read_bag(path, ReadOptions(depth_topic=topic)).depth_imgs[[0, 3, 6]]
    )
    got = read_bag(path, ReadOptions(depth_topic=topic, start=0.7, end=2.1))  # 1, 1.5, 2 s
    assert_poses(got.extrinsics, [want[i] for i in (2, 3, 4)])
    got = read_bag(path, ReadOptions(depth_topic=topic, start=0.7, end=2.6, frames=2))
    assert_poses(got.extrinsics, [want[i] for i in (2, 5)])
    # the second camera's images carry the same frame_id, so the same poses
    got = read_bag(path, ReadOptions(depth_topic="/cam2/depth/image_raw", frames=1))
    assert_poses(got.extrinsics, want[:1])
    with pytest.raises(
        ObservationError,
        match=r"two\.bag: /camera/depth/image_rect_raw: no depth image from 3\.5 s to the end \(the bag lasts 3\.000 s\)",
    ):
        read_bag(path, ReadOptions(depth_topic=topic, start=3.5))
    with pytest.raises(
        ObservationError, match=r"two\.bag: no topic /camera/color/image_raw \(image topics: "
    ):
        read_bag(path, ReadOptions(depth_topic="/camera/color/image_raw"))


def test_more_than_200_frames_ask_for_frames(tmp_path):
    k = CameraIntrinsic(4, 3, 3.0, 3.0, 2.0, 1.5)
    obs = Observation(np.full((201, 3, 4), 0.5, np.float32), k, [Transform.identity()] * 201)
    path = write_bag(tmp_path / "long.bag", obs, kind="ros1", interval=0.01)
    with pytest.raises(
        ObservationError,
        match=r"long\.bag: /camera/depth/image_rect_raw: 201 depth images; at most 200 .*--frames",
    ):
        read_bag(path, ReadOptions())
    assert len(read_bag(path, ReadOptions(frames=200)).extrinsics) == 200


@pytest.mark.parametrize("kind", KINDS)
def test_only_the_chosen_frames_are_deserialized(scene, tmp_path, kind, monkeypatch):
    from rosbags.highlevel import AnyReader

    obs = frames_of(scene, 50)
    path = write_bag(bag_path(tmp_path, kind), obs, kind=kind, interval=0.05)
    images = []
    deserialize = AnyReader.deserialize

    def counting(self, rawdata, typ):
        if typ == IMAGE:
            images.append(len(rawdata))
        return deserialize(self, rawdata, typ)

    monkeypatch.setattr(AnyReader, "deserialize", counting)
    got = read_bag(path, ReadOptions(frames=3))
    assert_poses(got.extrinsics, [cams_in_base(obs)[i] for i in (0, 24, 49)])  # round(24.5) is 24
    # one peek at the topic's first message to tell its encoding, then the 3 frames
    assert len(images) == 4
    images.clear()
    read_bag(path, ReadOptions(frames=3, depth_topic="/camera/depth/image_rect_raw"))
    assert len(images) == 3


def test_read_recording_and_load_observation_take_a_bag(scene, tmp_path):
    path = write_bag(tmp_path / "rec.mcap", scene, kind="mcap")
    obs = read_recording(path, ReadOptions(frames=2))
    assert_poses(obs.extrinsics, [cams_in_base(scene)[i] for i in (0, 2)])
    folder = write_bag(tmp_path / "ros2", scene, kind="ros2")
    assert recording_format(folder) == "bag"
    placed = load_observation(folder, T_BASE_WS)
    assert_poses(placed.extrinsics, scene.extrinsics)  # the cameras in the cube's frame again
    n = placed.points_in_workspace()  # as many as the rendered scene sees (to the mm rounding)
    assert n > 0.2 * scene.depth_imgs.size and abs(n - scene.points_in_workspace()) < 0.01 * n


def test_a_bag_without_tf_is_one_frame_in_the_camera_frame(scene, tmp_path):
    msgs = [m for m in depth_messages(scene) if m.msgtype != "tf2_msgs/msg/TFMessage"]
    path = write_messages(tmp_path / "notf.mcap", "mcap", msgs)
    with pytest.raises(
        ObservationError,
        match=r"notf\.mcap: no /tf or /tf_static, so the 3 depth images of /camera/depth/image_rect_raw have no camera poses.*--frames 1",
    ):
        read_bag(path, ReadOptions())
    obs = read_bag(path, ReadOptions(frames=1))
    assert_poses(obs.extrinsics, [Transform.identity()], atol=0)


def test_a_realsense_viewer_recording(scene, tmp_path):
    """RealSense Viewer's layout: mono16 on .../Depth_0/image/data, its CameraInfo on
    .../Depth_0/info/camera_info, no frame_id, no tf, and the Depth Units option (0.1 mm here,
    as a D405 records)."""
    k = scene.intrinsic
    units = np.round(scene.depth_imgs[0] / 0.0001).astype(np.uint16)
    stream = "/device_0/sensor_0/Depth_0"
    msgs = [
        float32_message("/device_0/sensor_0/option/Depth Units/value", 0, 0.0001),
        camera_info_message(f"{stream}/info/camera_info", 0, "", k.K, k.width, k.height),
        image_message("/device_0/sensor_1/Color_0/image/data", 10, "", np.zeros((6, 8, 3), np.uint8), "rgb8"),
    ]
    msgs += [image_message(f"{stream}/image/data", 10 + i, "", units, "mono16") for i in range(3)]
    path = write_messages(tmp_path / "realsense.bag", "ros1", msgs)
    obs = read_bag(path, ReadOptions(frames=1))
    assert obs.intrinsic == k
    assert_poses(obs.extrinsics, [Transform.identity()], atol=0)
    valid = scene.depth_imgs[0] > 0
    np.testing.assert_allclose(
        obs.depth_imgs[0][valid], scene.depth_imgs[0][valid], atol=0.00005 + 1e-6, rtol=0
    )


# bad inputs ----------------------------------------------------------------------------------


def without(msgs: list[BagMessage], msgtype: str) -> list[BagMessage]:
    return [m for m in msgs if m.msgtype != msgtype]


def test_a_colour_image_is_not_depth(scene, tmp_path):
    rgb = np.zeros((scene.intrinsic.height, scene.intrinsic.width, 3), np.uint8)
    msgs = without(depth_messages(scene), IMAGE)
    msgs.append(image_message("/camera/color/image_raw", T0, "camera_depth_optical_frame", rgb, "rgb8"))
    path = write_messages(tmp_path / "colour.bag", "ros1", msgs)
    with pytest.raises(
        ObservationError, match=r"colour\.bag: no depth image topic \(/camera/color/image_raw is rgb8;"
    ):
        read_bag(path, ReadOptions())
    with pytest.raises(
        ObservationError,
        match=r"colour\.bag: /camera/color/image_raw: message 0 .*encoding 'rgb8' is not depth",
    ):
        read_bag(path, ReadOptions(depth_topic="/camera/color/image_raw"))


def test_no_camera_info_for_the_depth_topic(scene, tmp_path):
    msgs = without(depth_messages(scene), CAMERA_INFO)
    k = scene.intrinsic  # a camera info of another camera: another namespace, another frame
    msgs.append(
        camera_info_message(
            "/camera/color/camera_info", T0, "camera_color_optical_frame", k.K, k.width, k.height
        )
    )
    path = write_messages(tmp_path / "noinfo.mcap", "mcap", msgs)
    with pytest.raises(
        ObservationError,
        match=r"noinfo\.mcap: no sensor_msgs/CameraInfo for the depth topic /camera/depth/image_rect_raw .*camera_info topics: /camera/color/camera_info",
    ):
        read_bag(path, ReadOptions())


def test_a_camera_info_elsewhere_is_found_by_its_frame_id(scene, tmp_path):
    msgs = [
        m._replace(topic="/calib/depth_info") if m.msgtype == CAMERA_INFO else m
        for m in depth_messages(scene)
    ]
    path = write_messages(tmp_path / "elsewhere.bag", "ros1", msgs)
    assert read_bag(path, ReadOptions()).intrinsic == scene.intrinsic


def test_zero_K(scene, tmp_path):
    msgs = [
        m._replace(fields={**m.fields, "K": np.zeros(9)}) if m.msgtype == CAMERA_INFO else m
        for m in depth_messages(scene)
    ]
    path = write_messages(tmp_path / "zerok", "ros2", msgs)
    with pytest.raises(
        ObservationError,
        match=r"zerok: /camera/depth/camera_info \(the camera info of /camera/depth/image_rect_raw\): K is all zero",
    ):
        read_bag(path, ReadOptions())


def test_no_tf_path_from_the_camera_to_the_base(scene, tmp_path):
    path = write_bag(tmp_path / "rec.bag", scene, kind="ros1")
    with pytest.raises(
        ObservationError,
        match=r"rec\.bag: no tf path from the camera frame camera_depth_optical_frame to the base frame 'map': 'map' is not in tf",
    ):
        read_bag(path, ReadOptions(base_frame="map"))
    # a disconnected tree: the static link base_link -> camera_mount is missing, another tree is there
    msgs = [m for m in depth_messages(scene) if m.topic != "/tf_static"]
    msgs.append(tf_message("/tf_static", T0, [("base_link", "table", Transform.identity())]))
    apart = write_messages(tmp_path / "apart.bag", "ros1", msgs)
    with pytest.raises(
        ObservationError,
        match=r"apart\.bag: tf has 2 roots \(base_link, camera_mount\); pick the base frame with base_frame \(the camera frame camera_depth_optical_frame hangs under camera_mount\)",
    ):
        read_bag(apart, ReadOptions())
    with pytest.raises(
        ObservationError,
        match=r"apart\.bag: no tf path from the camera frame camera_depth_optical_frame to the base frame base_link \(the camera hangs under camera_mount, the base under base_link",
    ):
        read_bag(apart, ReadOptions(base_frame="base_link"))
    # the images' frame is not in tf at all
    msgs = [
        m._replace(fields={**m.fields, "frame_id": "ir_frame"}) if m.msgtype == IMAGE else m
        for m in depth_messages(scene)
    ]
    other = write_messages(tmp_path / "other.bag", "ros1", msgs)
    with pytest.raises(
        ObservationError,
        match=r"other\.bag: the camera frame 'ir_frame' \(the depth images' frame_id\) is not in tf",
    ):
        read_bag(other, ReadOptions())


@pytest.mark.parametrize("kind", ["ros1", "mcap"])
def test_a_truncated_bag(scene, tmp_path, kind):
    path = write_bag(bag_path(tmp_path, kind), scene, kind=kind)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ObservationError, match=rf"{path.name}: not a readable ROS bag \("):
        read_bag(path, ReadOptions())


@pytest.mark.parametrize("name", ["garbage.bag", "garbage.mcap", "garbage.db3", "empty.bag"])
def test_an_unreadable_file(tmp_path, name):
    path = tmp_path / name
    path.write_bytes(b"" if name.startswith("empty") else np.random.default_rng(0).bytes(4000))
    with pytest.raises(ObservationError, match=rf"{name}: not a readable ROS bag \("):
        read_recording(path)


def test_missing_files_and_folders(tmp_path):
    with pytest.raises(ObservationError, match=r"nothere\.bag: file not found"):
        read_bag(tmp_path / "nothere.bag", ReadOptions())
    (tmp_path / "folder").mkdir()
    with pytest.raises(ObservationError, match=r"folder: a folder without metadata\.yaml is not a ROS 2 bag"):
        read_bag(tmp_path / "folder", ReadOptions())


def test_a_camera_info_of_another_size(scene, tmp_path):
    msgs = [
        m._replace(fields={**m.fields, "width": 160, "height": 120}) if m.msgtype == CAMERA_INFO else m
        for m in depth_messages(scene)
    ]
    path = write_messages(tmp_path / "size.bag", "ros1", msgs)
    with pytest.raises(
        ObservationError,
        match=r"size\.bag: /camera/depth/camera_info .*is for 160x120 but the depth images are 80x60",
    ):
        read_bag(path, ReadOptions())


def test_a_frame_with_two_parents(scene, tmp_path):
    msgs = depth_messages(scene)
    msgs.append(tf_message("/tf_static", T0, [("table", "camera_mount", Transform.identity())]))
    path = write_messages(tmp_path / "parents.bag", "ros1", msgs)
    with pytest.raises(
        ObservationError,
        match=r"parents\.bag: tf gives frame camera_mount several parents \(base_link, table; tf is a tree\)",
    ):
        read_bag(path, ReadOptions(base_frame="base_link"))
