"""The collision check (vgn.collision) and its use in detection."""

from dataclasses import replace

import numpy as np
import pytest
from conftest import unchecked

from vgn.collision import APPROACH_DISTANCE, check_grasps, occupied_points
from vgn.detection import Detector
from vgn.errors import ConfigError
from vgn.geometry import Rotation, Transform
from vgn.grasp import detections_from_dict, detections_to_dict
from vgn.params import DetectionParams
from vgn.planners.vgn import VGNPlanner

VS = 0.3 / 40
DOWN = Rotation.from_rotvec([np.pi, 0.0, 0.0])  # approach (z) straight down, closing along -y


def plane_grid(height: float) -> np.ndarray:
    """The network input of a horizontal surface at ``height`` m seen from above."""
    z = (np.arange(40) + 0.5) * VS
    tsdf = np.clip((z - height) / (4 * VS), -1.0, 1.0)
    g = np.where(np.abs(tsdf) < 0.98, (tsdf + 1) / 2, 0.0).astype(np.float32)
    return np.broadcast_to(g, (40, 40, 40))[None].copy()


def test_occupied_points_lie_on_the_surface():
    pts = occupied_points(plane_grid(0.1), VS)
    assert len(pts) == 40 * 40  # one per surface voxel
    np.testing.assert_allclose(pts[:, 2], 0.1, atol=1e-4)
    assert occupied_points(np.zeros((1, 40, 40, 40), np.float32), VS).shape == (0, 3)


def test_check_by_hand():
    at = Transform(DOWN, [0.15, 0.15, 0.2])
    # a point between the open fingers, 2 cm past the TCP: what a grasp holds
    assert not check_grasps([at], np.array([[0.15, 0.15, 0.18]])).hit[0]
    # under the left finger (y of the hand = -y of the world): the finger meets it first
    r = check_grasps([at], np.array([[0.15, 0.15 - 0.05, 0.17]]))
    assert r.hit[0] and r.part[0] == "finger"
    # the finger tips start 5 cm above their end (0.15 m): the point at 0.17 is met after 3 cm
    assert r.travel[0] == pytest.approx(0.03, abs=1e-3)
    reason = r.reason(0)
    assert reason is not None and "finger" in reason and "3.0 of 5 cm" in reason
    # something above the palm where the hand starts: hit at the pre-grasp pose
    r = check_grasps([at], np.array([[0.15, 0.15, 0.29]]))
    reason = r.reason(0)
    assert r.hit[0] and r.part[0] == "palm" and r.travel[0] == 0.0
    assert reason is not None and "pre-grasp" in reason
    # the margin grows the boxes: a point 2 mm beside the finger is hit with a 3 mm margin
    beside = np.array([[0.15 + 0.0105 + 0.002, 0.15 - 0.05, 0.17]])
    assert not check_grasps([at], beside).hit[0]
    assert check_grasps([at], beside, margin=0.003).hit[0]
    # many grasps at once give the answers one at a time gives
    poses = [
        Transform(Rotation.from_rotvec(v), [0.15, 0.15, 0.2])
        for v in np.random.default_rng(0).normal(size=(30, 3))
    ]
    pts = np.random.default_rng(1).uniform(0.0, 0.3, size=(500, 3))
    together = check_grasps(poses, pts)
    alone = [check_grasps([p], pts) for p in poses]
    assert together.hit.tolist() == [a.hit[0] for a in alone]
    np.testing.assert_allclose(together.travel, [a.travel[0] for a in alone])


def test_the_check_agrees_with_the_simulator_on_the_table(make_sim):
    """A grasp whose finger tips end 1.5 cm into the table hits it after 3.5 cm of the
    approach in the check, and in PyBullet; one that ends 1.5 cm above it is clear in both."""
    from vgn.sim.execution import Outcome, execute_grasp
    from vgn.tsdf import fuse_grid
    from vgn.workspace import TABLE_HEIGHT

    sim = make_sim("pile", "blocks")  # a new simulator holds the bare table
    depth, views = sim.scan(6)
    fused = fuse_grid(depth, sim.intrinsic, views, size=sim.size)
    pts = occupied_points(fused.grid, fused.voxel_size)
    into = Transform(DOWN, [0.15, 0.15, TABLE_HEIGHT + 0.05 - 0.015])
    above = Transform(DOWN, [0.15, 0.15, TABLE_HEIGHT + 0.05 + 0.015])
    r = check_grasps([into, above], pts)
    assert r.hit.tolist() == [True, False]
    assert r.part[0] == "finger" and r.travel[0] == pytest.approx(APPROACH_DISTANCE - 0.015, abs=0.003)
    assert execute_grasp(sim, into, allow_contact=False, remove=False).reason == Outcome.COLLISION_APPROACH
    assert execute_grasp(sim, above, allow_contact=False, remove=False).reason == Outcome.NOTHING_GRASPED


class FixedNet:
    """A network stand-in that returns given volumes (detection's input is what is tested)."""

    def __init__(self, q: np.ndarray, rot: np.ndarray) -> None:
        self.q, self.rot = q, rot

    def precision_for(self, fast):
        return "fp32"

    def predict(self, grid, fast=True):
        return self.q, self.rot, np.full(self.q.shape, 4.0, np.float32)


def table_detector(params: DetectionParams) -> tuple[Detector, np.ndarray]:
    """Two grasps straight down over a table at z = 0.05 m: voxel (20, 20, 15) holds its finger
    tips 1.2 cm above the table (clear), voxel (10, 30, 9) 3.3 cm into it (q 0.97, higher)."""
    q = np.zeros((40, 40, 40), np.float32)
    q[20, 20, 15], q[10, 30, 9] = 0.95, 0.97
    rot = np.zeros((4, 40, 40, 40), np.float32)
    rot[:, ...] = np.asarray(DOWN.as_quat(), np.float32)[:, None, None, None]
    det = Detector(VGNPlanner(FixedNet(q, rot)), params)
    grid = plane_grid(0.05)
    grid[0, :, :, 8:] = np.maximum(grid[0, :, :, 8:], 0.75)  # free space above: grasps may be there
    return det, grid


def test_detection_ranks_or_rejects_what_would_collide(monkeypatch):
    import time

    import vgn.detection

    def slow_check(*args, **kw):  # the check made to take 50 ms more: its timing must hold them
        time.sleep(0.05)
        return check_grasps(*args, **kw)

    base = DetectionParams(sigma=0.0, strategy="quality", collision="off", floor=None)
    det, grid = table_detector(base)
    off = det.detect(grid, VS)
    assert [g.voxel_index for g in off] == [(10, 30, 9), (20, 20, 15)] and off.rejected == []
    assert all(g.collision is None for g in off)
    monkeypatch.setattr(vgn.detection, "check_grasps", slow_check)
    t = time.perf_counter()
    ranked = det.redetect(replace(base, collision="rank"))
    wall_ms = (time.perf_counter() - t) * 1000
    monkeypatch.undo()
    assert [g.voxel_index for g in ranked] == [(20, 20, 15), (10, 30, 9)]
    hit = ranked[1].collision
    assert ranked[0].collision is None and hit is not None and "finger" in hit
    # the collision timing is the check's: its 50 ms and more, within the call's wall time
    assert 50.0 <= ranked.timings_ms["collision"] <= wall_ms
    assert off.timings_ms["collision"] < 50.0  # with the check off it does not run
    rejected = det.redetect(replace(base, collision="reject"))
    assert [g.voxel_index for g in rejected] == [(20, 20, 15)]
    assert [g.voxel_index for g in rejected.rejected] == [(10, 30, 9)]
    # the grasp file keeps what the check found, and what it left out
    back, _ = detections_from_dict(detections_to_dict(rejected))
    assert back.params["collision"] == "reject"
    assert [g.voxel_index for g in back.rejected] == [(10, 30, 9)]
    assert back.rejected[0].collision == rejected.rejected[0].collision
    # an older file without the fields still reads
    doc = detections_to_dict(off)
    del doc["rejected"]
    for g in doc["grasps"]:
        del g["collision"]
    assert len(detections_from_dict(doc)[0]) == 2


def test_border_drops_grasps_at_the_grid_sides():
    off = DetectionParams(sigma=0.0, collision="off", border=0)
    det, grid = table_detector(off)
    assert len(det.detect(grid, VS)) == 2
    q = det.net.q
    q[1, 20, 15] = 0.99  # at the side: where the network sees zero padding
    det = Detector(det.planner, off)
    assert (1, 20, 15) in [g.voxel_index for g in det.detect(grid, VS)]
    assert (1, 20, 15) not in [g.voxel_index for g in det.redetect(replace(off, border=3))]
    assert DetectionParams().border == 3  # on by default


def test_floor_is_used_only_when_nothing_reaches_epsilon():
    det, grid = table_detector(DetectionParams(sigma=0.0, threshold=0.98, collision="off", floor=None))
    assert len(det.detect(grid, VS)) == 0
    low = det.redetect(
        DetectionParams(sigma=0.0, threshold=0.98, floor=0.9, strategy="random", collision="off")
    )
    assert [g.voxel_index for g in low] == [(10, 30, 9), (20, 20, 15)]  # best first
    # with the collision check rejecting one, the floor's grasps are checked too
    low = det.redetect(DetectionParams(sigma=0.0, threshold=0.98, floor=0.9, collision="reject"))
    assert [g.voxel_index for g in low] == [(20, 20, 15)]
    # below epsilon a grasp the check flags is left out in the rank mode too
    low = det.redetect(DetectionParams(sigma=0.0, threshold=0.98, floor=0.9, collision="rank"))
    assert [g.voxel_index for g in low] == [(20, 20, 15)] and [g.voxel_index for g in low.rejected] == [
        (10, 30, 9)
    ]
    # above epsilon, the floor changes nothing
    high = det.redetect(DetectionParams(sigma=0.0, threshold=0.96, floor=0.5, collision="off"))
    assert [g.voxel_index for g in high] == [(10, 30, 9)]


def test_bad_settings_are_refused():
    from vgn.errors import ConfigError

    with pytest.raises(ConfigError, match="collision mode"):
        DetectionParams(collision=unchecked("maybe"))
    with pytest.raises(ConfigError, match="floor"):
        DetectionParams(floor=1.5)
    with pytest.raises(ConfigError, match="border"):
        DetectionParams(border=-1)


def test_held_depth_is_how_far_the_seen_surface_reaches_between_the_fingers():
    """A box's top face between the fingers of top-down grasps at three heights: the depth the
    fingers would hold is the finger depth minus the face's distance from the TCP, and 0 when
    the fingers end above it (and for grasps beside the box, which close on nothing)."""
    from vgn.collision import held_depths

    n, vs = 40, 0.3 / 40
    grid = np.full((n, n, n), 0.8, np.float32)  # observed free space everywhere
    grid[15:25, 15:25, 5:15] = 0.2  # a box: its top face halfway between voxels 14 and 15
    top = 15 * vs  # the crossing, in metres (voxel i describes (i + 0.5) * voxel size)
    points = occupied_points(grid, vs)
    down = Rotation.from_euler("x", np.pi)  # the approach (grasp z) points down
    poses = [Transform(down, [20 * vs, 20 * vs, top + h]) for h in (0.0375, 0.0475, 0.06)]
    poses.append(Transform(down, [5 * vs, 5 * vs, top + 0.03]))
    d = held_depths(poses, [0.04] * 4, points)
    assert d[0] == pytest.approx(0.0125, abs=1e-4) and d[1] == pytest.approx(0.0025, abs=1e-4)
    assert d[2] == 0.0 and d[3] == 0.0


def test_finger_clearance_catches_an_object_as_wide_as_the_opening():
    """A box 75 mm across between the open fingers (their inner faces 80 mm apart): the fingers as
    they are pass it; moved 5 mm inward (``finger_clearance``) they land on it, and the detector
    then rejects the grasp."""
    n, vs = 40, 0.3 / 40
    grid = np.full((n, n, n), 0.8, np.float32)
    grid[15:25, 15:25, 5:15] = 0.2  # 75 mm across in x and y, its top 112.5 mm up
    points = occupied_points(grid, vs)
    grasp = Transform(DOWN, [20 * vs, 20 * vs, 15 * vs + 0.02])  # the fingers reach 30 mm down its sides
    assert not check_grasps([grasp], points).hit[0]
    report = check_grasps([grasp], points, clearance=0.005)
    assert report.hit[0] and report.part[0] == "finger"
    with pytest.raises(ConfigError, match="finger_clearance"):
        DetectionParams(finger_clearance=0.05)


def test_the_check_says_where_it_touched_and_which_boxes_it_swept():
    """The first observed point the hand touches is reported (and drawn in the app), and it lies
    in one of the boxes swept from the pre-grasp pose to the grasp (swept_boxes)."""
    from vgn.collision import swept_boxes

    at = Transform(DOWN, [0.15, 0.15, 0.2])
    pts = np.array([[0.15, 0.15 - 0.05, 0.17], [0.15, 0.15 - 0.05, 0.23], [0.15, 0.15, 0.18]])
    r = check_grasps([at, Transform(DOWN, [0.05, 0.05, 0.2])], pts)
    assert r.hit.tolist() == [True, False]
    # moving in from 5 cm back, the finger meets the higher point (z 0.23) first
    np.testing.assert_allclose(r.point[0], pts[1], atol=1e-6)
    assert np.all(np.isnan(r.point[1]))
    boxes = swept_boxes(at)
    assert [name for name, _, _ in boxes] == ["palm", "palm", "finger", "finger"]

    def inside(p, T, dims):
        local = T.inverse().apply(np.asarray(p)[None])[0]
        return bool(np.all(np.abs(local) <= dims / 2 + 1e-9))

    assert any(inside(pts[1], T, dims) for _, T, dims in boxes)
    assert not any(inside(pts[2], T, dims) for _, T, dims in boxes)  # held between the fingers
    # every box reaches back to the pre-grasp pose: 5 cm more along the approach than the hand
    assert all(dims[2] > APPROACH_DISTANCE for _, _, dims in boxes)
    # a wider margin grows each box by twice the margin in each dimension
    wide = swept_boxes(at, 0.002)
    assert all(np.allclose(w[2], b[2] + 0.004) for w, b in zip(wide, boxes))


def test_detection_records_the_hit_point_and_the_file_keeps_it():
    base = DetectionParams(sigma=0.0, strategy="quality", collision="reject", floor=None)
    det, grid = table_detector(base)
    found = det.detect(grid, VS)
    (hit,) = found.rejected
    assert hit.collision_point is not None and all(g.collision_point is None for g in found)
    assert det.volumes is not None
    surface = occupied_points(det.volumes.grid, VS)
    assert np.min(np.linalg.norm(surface - np.asarray(hit.collision_point), axis=1)) < 1e-6
    assert hit.collision_point[2] == pytest.approx(0.05, abs=VS)  # on the table
    back, _ = detections_from_dict(detections_to_dict(found))
    assert back.rejected[0].collision_point == pytest.approx(hit.collision_point)
    assert back.grasps[0].collision_point is None


def test_the_planners_and_the_collision_check_do_not_import_pybullet():
    """The hand's geometry is vgn.hands' (pure numbers): a planner that reads it, and the
    collision check, run without the simulator installed (issue 31)."""
    import subprocess
    import sys

    code = "import sys, vgn.planners.antipodal, vgn.collision, vgn.detection; print(sorted(m for m in sys.modules if 'pybullet' in m))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_unseen_points_are_the_voxels_no_camera_saw():
    """One side view of a pile: the space behind the blocks has TSDF weight 0 (unseen), the
    six views on the circle see almost all of it; ``near`` keeps only the shadow next to the
    observed surface."""
    from vgn.camera import ViewProtocol
    from vgn.collision import unseen_points
    from vgn.sim.scene import ClutterSim
    from vgn.tsdf import fuse_grid

    sim = ClutterSim("pile", "blocks")
    try:
        sim.reset(4, np.random.default_rng(3), seed=3)
        counts = {}
        scans: tuple[tuple[ViewProtocol, int], ...] = (("circle", 6), ("side", 1))
        for protocol, n in scans:
            depth, views = sim.scan(n, protocol=protocol)
            fused = fuse_grid(depth, sim.intrinsic, views, size=sim.size)
            assert fused.observed is not None
            above = fused.observed[:, :, 8:]  # above the table top (z = 0.05 m, voxel 6.7)
            counts[protocol] = int((~above).sum())
            pts = unseen_points(fused.observed, fused.grid, fused.voxel_size)
            assert len(pts) == int((~fused.observed).sum())
            # each point is a voxel centre of an unseen voxel
            idx = np.floor(pts / fused.voxel_size).astype(int)
            assert not fused.observed[idx[:, 0], idx[:, 1], idx[:, 2]].any()
            near = unseen_points(fused.observed, fused.grid, fused.voxel_size, near=2)
            assert 0 < len(near) < len(pts)
        assert counts["side"] > 5 * max(counts["circle"], 1)
    finally:
        sim.close()
