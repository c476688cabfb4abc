"""The original checkpoint, through our own fusion and detection, on boxes on a table."""

import numpy as np

from vgn.detection import Detector
from vgn.geometry import Rotation, Transform
from vgn.network import load_network
from vgn.params import DetectionParams
from vgn.planners.vgn import VGNPlanner
from vgn.sim.objects import get_object_set
from vgn.tsdf import fuse_grid
from vgn.workspace import TABLE_HEIGHT


def test_reference_grasps_close_across_the_narrow_side_of_boxes(reference_ckpt, make_sim):
    sim = make_sim("pile", "blocks", egl=False)
    sim.clear()
    bar = next(u for u in get_object_set("blocks").urdfs if u.stem == "block_bar")  # 3 x 6 x 3 cm
    boxes = [((0.09, 0.10), 0.3), ((0.20, 0.12), 1.2), ((0.14, 0.21), -0.5)]
    for (x, y), yaw in boxes:
        sim.add_object(bar, Transform(Rotation.from_euler("z", yaw), [x, y, TABLE_HEIGHT + 0.0151]), 1.0)
    sim.wait_for_rest()
    depth, views = sim.scan(6)
    fused = fuse_grid(depth, sim.intrinsic, views, size=sim.size)
    det = Detector(
        VGNPlanner(load_network(reference_ckpt)), DetectionParams(threshold=0.9, strategy="quality")
    ).detect_fused(fused)
    assert len(det) >= 3
    for uid in sim.objects:
        T = sim.world.get_pose(uid)
        near = [g for g in det if np.linalg.norm(g.pose.translation[:2] - T.translation[:2]) < 0.03]
        assert near, f"no grasp above 0.9 on the box at {T.translation[:2]}"
        narrow = T.rotation.apply([1.0, 0.0, 0.0])  # the box's 3 cm side
        for g in near:
            closing = g.pose.rotation.apply([0.0, 1.0, 0.0])
            angle = np.degrees(np.arccos(min(1.0, abs(closing @ narrow))))
            # the fingers land on the two long faces: the closing line crosses the 3 cm side
            # (a line tilted by a from the narrow axis crosses it while 3 tan(a) < 6 cm: a < 63 deg)
            assert angle < 60, f"closes {angle:.0f} deg off the narrow axis (along the long side)"
            assert g.quality > 0.9 and 0.025 < g.width < 0.07
            assert g.pose.rotation.apply([0.0, 0.0, 1.0])[2] < -0.9  # from above
