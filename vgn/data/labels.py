"""Grasp sampling and labelling, exactly as the original data generator (FACTS.md).

For each scene: render n ~ U{1..6} random views, fuse them at 40^3 (the network input)
and at 120^3 (surface points for sampling), then for each grasp: pick a surface point
with normal z > -0.1, move it along the normal by U(-0.1, 1.1) finger depths, set the
approach to -normal and try 6 yaws in linspace(0, pi, 6) from the saved scene state with
the data-generation rule (a contact on the approach is a failure). The label is 1 if any
yaw lifted the object; the stored yaw is the middle of the widest run of successes, with
its measured width.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from vgn.camera import random_views
from vgn.geometry import Rotation, Transform
from vgn.sim.scene import ClutterSim
from vgn.tsdf import fuse

__all__ = ["SceneLabels", "label_scene", "grasp_frame", "evaluate_grasp_point", "CROP_LOWER", "CROP_UPPER"]

CROP_LOWER = np.array([0.02, 0.02, 0.055])
CROP_UPPER = np.array([0.28, 0.28, 0.30])
N_YAWS = 6


@dataclass
class SceneLabels:
    grid: np.ndarray  # (1, 40, 40, 40) float32
    scene: dict  # the scene state (ClutterSim.get_state)
    extrinsics: np.ndarray  # (n, 4, 4) T_cam_world
    positions: np.ndarray  # (L, 3) metres
    orientations: np.ndarray  # (L, 4) xyzw
    widths: np.ndarray  # (L,) metres
    labels: np.ndarray  # (L,) uint8
    trials: int = 0


def grasp_frame(normal: np.ndarray) -> Rotation:
    """A grasp frame whose z axis is ``-normal`` (x from world x, or world y if parallel)."""
    z = -np.asarray(normal, dtype=np.float64)
    z /= np.linalg.norm(z)
    x = np.array([1.0, 0.0, 0.0])
    if np.isclose(abs(np.dot(x, z)), 1.0, atol=1e-4):
        x = np.array([0.0, 1.0, 0.0])
    y = np.cross(z, x)
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    return Rotation.from_matrix(np.column_stack([x, y, z]))


def evaluate_grasp_point(sim: ClutterSim, state: int, position: np.ndarray, normal: np.ndarray,
                         n_yaws: int = N_YAWS) -> tuple[Rotation, float, int]:
    """Try ``n_yaws`` yaws about the approach axis; returns (orientation, width, label)."""
    R = grasp_frame(normal)
    yaws = np.linspace(0.0, np.pi, n_yaws)
    outcomes, widths = [], []
    for yaw in yaws:
        sim.world.restore_state(state)
        ori = R * Rotation.from_euler("z", yaw)
        res = sim.execute_grasp(Transform(ori, position), allow_contact=False, remove=False,
                                early_exit=True, sweep_approach=True)
        outcomes.append(res.success)
        widths.append(res.width)
    successes = np.asarray(outcomes, dtype=float)
    if successes.sum() == 0:
        return R * Rotation.from_euler("z", yaws[-1]), sim.gripper.max_opening_width, 0
    peaks, props = signal.find_peaks(np.r_[0.0, successes, 0.0], height=1, width=1)
    i = peaks[np.argmax(props["widths"])] - 1
    return R * Rotation.from_euler("z", yaws[i]), float(widths[i]), 1


def label_scene(sim: ClutterSim, rng: np.random.Generator, n_grasps: int = 120, *,
                seed: int | None = None) -> SceneLabels | None:
    """Make one scene and label ``n_grasps`` grasps in it. None if nothing is visible."""
    n_objects = int(rng.poisson(4)) + 1
    sim.reset(n_objects, rng, seed=seed)
    if sim.num_objects == 0:
        return None
    views = random_views(sim.size, rng)
    depth = sim.render(views)
    grid = fuse(depth, sim.intrinsic, views, size=sim.size, resolution=40).grid()
    fine = fuse(depth, sim.intrinsic, views, size=sim.size, resolution=120)
    points, normals = fine.surface_points()
    keep = np.all((points >= CROP_LOWER) & (points <= CROP_UPPER), axis=1)
    points, normals = points[keep], normals[keep]
    ok = normals[:, 2] > -0.1
    points, normals = points[ok], normals[ok]
    if len(points) == 0:
        return None
    state = sim.world.save_state()
    fd = sim.gripper.finger_depth
    pos, ori, wid, lab = [], [], [], []
    for _ in range(n_grasps):
        i = int(rng.integers(len(points)))
        point, normal = points[i], normals[i] / np.linalg.norm(normals[i])
        p = point + normal * rng.uniform(-0.1 * fd, 1.1 * fd)
        R, w, label = evaluate_grasp_point(sim, state, p, normal)
        pos.append(p)
        ori.append(R.as_quat())
        wid.append(w)
        lab.append(label)
    sim.world.restore_state(state)
    sim.world.remove_state(state)
    return SceneLabels(
        grid=grid,
        scene=sim.get_state(),
        extrinsics=np.stack([v.as_matrix() for v in views]),
        positions=np.asarray(pos, dtype=np.float32),
        orientations=np.asarray(ori, dtype=np.float32),
        widths=np.asarray(wid, dtype=np.float32),
        labels=np.asarray(lab, dtype=np.uint8),
        trials=n_grasps * N_YAWS,
    )
