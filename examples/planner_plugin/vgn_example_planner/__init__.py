"""An example planner plugin: top-down grasps on the highest points of the scan.

It proposes, for the highest observed surface points (at least 3 cm apart), a grasp from
straight above, centred on the top face around it and closing across its narrower side, and scores it by
height (the TCP, where the fingers start, so high that their tips reach ``depth`` below the
point). It returns candidate grasps; vgn-inspect's shared post-processing orders them, runs
the collision check on them and keeps top-k. Installed (``pip install examples/planner_plugin``),
it is ``--planner top-down`` in ``vgn benchmark`` and ``vgn detect``, and in the app's
planner dropdown and comparison.
"""

import numpy as np

from vgn.collision import occupied_points
from vgn.geometry import Rotation, Transform
from vgn.grasp import Grasp
from vgn.hands import FINGER_DEPTH
from vgn.planners import PlannerSpec, Prediction, Scan


class TopDownPlanner:
    name = "top-down"

    def __init__(self, candidates: int = 20, depth: float = 0.03) -> None:
        self.candidates, self.depth = int(candidates), float(depth)

    def identity(self) -> dict:
        return {"planner": self.name, "candidates": self.candidates, "depth": self.depth}

    def predict(self, scan: Scan, *, rng: np.random.Generator, tta: int = 1) -> Prediction:
        points = occupied_points(scan.fused.grid, scan.fused.voxel_size)
        points = points[points[:, 2] > 0.055]  # above the table (its top at z = 0.05)
        grasps = []
        for p in points[np.argsort(-points[:, 2])]:
            if len(grasps) == self.candidates:
                break
            if any(np.linalg.norm(p[:2] - g.pose.translation[:2]) < 0.03 for g in grasps):
                continue
            top = points[
                (np.linalg.norm(points[:, :2] - p[:2], axis=1) < 0.04) & (points[:, 2] > p[2] - 0.01)
            ]
            centre = top[:, :2].mean(axis=0)  # the middle of the top face around the point
            _, axes = np.linalg.eigh(np.cov(top[:, :2].T)) if len(top) > 2 else (None, np.eye(2))
            y = np.array([*axes[:, 0], 0.0])  # close across the narrower side
            z = np.array([0.0, 0.0, -1.0])  # from straight above
            rot = Rotation.from_matrix(np.stack([np.cross(y, z), y, z], axis=1))
            extent = np.ptp(top[:, :2] @ axes[:, 0]) if len(top) > 2 else 0.03
            width = float(np.clip(extent + 0.02, 0.01, 0.08))
            # the TCP is where the fingers start: their tips reach `depth` below the top
            tcp = np.array([*centre, p[2] + FINGER_DEPTH - self.depth])
            grasps.append(Grasp(Transform(rot, tcp), width, float(np.clip(p[2] / 0.3, 0.0, 1.0))))
        return Prediction(candidates=grasps)


def _make(checkpoint, **options):  # (no checkpoint: the registry refuses one)
    return TopDownPlanner(**options)


SPEC = PlannerSpec("top-down", "top-down grasps on the highest points (an example plugin)", _make)
