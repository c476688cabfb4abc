"""The workspace placed in the robot's base frame (vgn.workspace): cameras given in the base
frame, grasps written in it, and the hand's flange pose beside each."""

import json

import jsonschema
import numpy as np
import pytest

from vgn.cli import main
from vgn.detect import load_observation
from vgn.errors import WorkspaceError
from vgn.geometry import Rotation, Transform
from vgn.grasp import SCHEMA_PATH, load_grasps
from vgn.observation import save_observation
from vgn.workspace import parse_workspace

SPEC = "0.4,-0.2,0.7,30"


def test_grasps_found_on_a_displaced_scene_are_the_same_grasps_in_the_base_frame(tmp_path, good_ckpt):
    obs_path = tmp_path / "obs.npz"
    assert main(["record", "--out", str(obs_path), "--n-objects", "3", "--seed", "4"]) == 0
    detect = ["detect", "--checkpoint", str(good_ckpt), "--threshold", "0.5", "--strategy", "quality"]
    assert main([*detect, "--observation", str(obs_path), "--out", str(tmp_path / "g0.json")]) == 0
    # the same scene, its cameras given in a base frame where the cube sits elsewhere, turned 30°
    T = parse_workspace(SPEC)
    np.testing.assert_allclose(T.translation, [0.4, -0.2, 0.7])
    np.testing.assert_allclose(T.rotation.as_euler("xyz", degrees=True), [0, 0, 30], atol=1e-9)
    obs = load_observation(obs_path)
    obs.extrinsics = [E * T.inverse() for E in obs.extrinsics]  # T_cam_base
    moved = tmp_path / "moved.npz"
    save_observation(moved, obs)
    out = tmp_path / "g1.json"
    argv = [
        *detect,
        "--observation",
        str(moved),
        "--out",
        str(out),
        "--workspace",
        SPEC,
        "--tcp-offset",
        "0.1034",
    ]
    assert main(argv) == 0
    doc = json.loads(out.read_text())
    jsonschema.validate(doc, json.loads(SCHEMA_PATH.read_text()))
    assert doc["version"] == 3 and doc["tcp_offset"] == 0.1034 and doc["hand"] is None
    np.testing.assert_allclose(doc["T_base_workspace"], T.as_matrix(), atol=1e-12)
    g0, _ = load_grasps(tmp_path / "g0.json")
    g1, _ = load_grasps(out)
    assert len(g1) == len(g0) > 0
    for a, b, rec in zip(g0, g1, doc["grasps"]):
        # the workspace-frame grasps are the ones found at the origin (1 mm, 1°)
        assert np.linalg.norm(a.pose.translation - b.pose.translation) < 1e-3
        assert (a.pose.rotation.inv() * b.pose.rotation).magnitude() < np.radians(1)
        # and the base-frame pose is the workspace pose carried out by T_base_workspace
        base = Transform(Rotation.from_quat(rec["base"]["orientation_xyzw"]), rec["base"]["position"])
        want = T * b.pose
        np.testing.assert_allclose(base.translation, want.translation, atol=1e-9)
        assert (base.rotation.inv() * want.rotation).magnitude() < 1e-9
        # the flange: 10.34 cm behind the TCP, along the approach
        flange = np.asarray(rec["flange"]["position"])
        np.testing.assert_allclose(
            flange, want.translation - 0.1034 * want.rotation.as_matrix()[:, 2], atol=1e-9
        )


def test_an_older_grasp_file_still_reads(tmp_path, good_ckpt):
    from vgn.geometry import Transform as T
    from vgn.grasp import Detections, Grasp, detections_to_dict

    doc = detections_to_dict(Detections([Grasp(T(), 0.04, 0.9)]))
    assert doc["version"] == 3 and doc["grasps"][0]["base"]["position"] == [0.0, 0.0, 0.0]
    old = dict(doc, version=1, frame="world")
    for k in ("T_base_workspace", "tcp_offset", "hand", "T_tcp_flange"):
        del old[k]
    old["grasps"] = [{k: v for k, v in g.items() if k not in ("base", "flange")} for g in doc["grasps"]]
    path = tmp_path / "old.json"
    path.write_text(json.dumps(old))
    det, _ = load_grasps(path)
    assert len(det) == 1 and det[0].width == 0.04


@pytest.mark.parametrize("name,offset,yaw", [("panda", 0.062, 45.0), ("robotiq-2f85", 0.1144, 0.0)])
def test_a_named_hand_gives_its_flange_pose(name, offset, yaw):
    from vgn.errors import ConfigError
    from vgn.grasp import Detections, Grasp, GraspFileError, detections_to_dict
    from vgn.hands import HANDS, PAD_PAST_TCP
    from vgn.sim import gripper

    # the Panda's flange offset is the project's own hand description: the mounting face is
    # 0.04 m below the hand body frame, the TCP 0.022 m above it; its pad centre then lies at
    # Franka's 0.1034 m from the flange, and the 2F-85's pad centre is put at the same place
    assert HANDS["panda"].offset == pytest.approx(gripper.TCP_OFFSET - gripper._MESH_Z)
    franka_flange_to_pads = 0.1034  # Franka's documented flange-to-TCP distance (the pads' centre)
    menagerie_mount_to_pinch = 0.007 + 0.0038 + 0.145  # base mount, base and pinch site
    assert PAD_PAST_TCP == pytest.approx(franka_flange_to_pads - (gripper.TCP_OFFSET - gripper._MESH_Z))
    assert HANDS["robotiq-2f85"].offset == pytest.approx(menagerie_mount_to_pinch - PAD_PAST_TCP)
    # franka_description: panda_hand_joint turns panda_hand -45 deg about z from panda_link8,
    # so the flange's frame is the hand's (the TCP's) turned +45 deg
    assert HANDS["panda"].yaw_deg == pytest.approx(-np.degrees(-0.785398163397), abs=1e-6)
    T = parse_workspace(SPEC)
    pose = Transform(Rotation.from_euler("xyz", [170, 10, 40], degrees=True), [0.1, 0.12, 0.08])
    doc = detections_to_dict(Detections([Grasp(pose, 0.04, 0.9)]), T_base_workspace=T, hand=name)
    assert doc["hand"] == name and doc["tcp_offset"] == pytest.approx(offset, abs=1e-9)
    rec = doc["grasps"][0]
    tcp = T * pose
    flange = Transform(Rotation.from_quat(rec["flange"]["orientation_xyzw"]), rec["flange"]["position"])
    z = tcp.rotation.as_matrix()[:, 2]
    np.testing.assert_allclose(flange.translation, tcp.translation - offset * z, atol=1e-6)
    # same approach axis, turned by the hand's yaw about it
    np.testing.assert_allclose(flange.rotation.as_matrix()[:, 2], z, atol=1e-9)
    x_tcp, x_fl = tcp.rotation.as_matrix()[:, 0], flange.rotation.as_matrix()[:, 0]
    assert np.degrees(np.arctan2(np.cross(x_tcp, x_fl) @ z, x_tcp @ x_fl)) == pytest.approx(yaw, abs=1e-6)
    np.testing.assert_allclose(
        np.asarray(doc["T_tcp_flange"]), (tcp.inverse() * flange).as_matrix(), atol=1e-9
    )
    with pytest.raises(ConfigError, match="unknown hand 'ur'"):
        detections_to_dict(Detections([Grasp(pose, 0.04, 0.9)]), hand="ur")
    with pytest.raises(GraspFileError, match="not both"):
        detections_to_dict(Detections([Grasp(pose, 0.04, 0.9)]), hand=name, tcp_offset=0.1)


@pytest.mark.parametrize(
    "content,msg",
    [
        ([[1, 0, 0, 0], [0, 2, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], "not a rigid transform"),
        ([[1, 0, 0], [0, 1, 0], [0, 0, 1]], "4x4"),
        ("nope", "4x4"),
    ],
)
def test_bad_workspaces_name_the_problem(tmp_path, content, msg):
    path = tmp_path / "ws.json"
    path.write_text(json.dumps(content))
    with pytest.raises(WorkspaceError, match=msg):
        parse_workspace(str(path))


def test_bad_workspace_strings_and_the_cli(tmp_path, capsys):
    for spec, msg in [("1,2,3", "neither"), ("1,2,x,4", "numbers"), ("1,2,nan,4", "NaN")]:
        with pytest.raises(WorkspaceError, match=msg):
            parse_workspace(spec)
    out = tmp_path / "g.json"
    argv = [
        "detect",
        "--observation",
        str(tmp_path / "x.npz"),
        "--checkpoint",
        "x.pt",
        "--out",
        str(out),
        "--workspace",
        "1,2",
    ]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "workspace '1,2'" in err[0] and not out.exists()
