"""Grasp sampling and labelling, exactly as the original data generator (FACTS.md).

For each scene: render n ~ U{1..6} random views, fuse them at 40^3 (the network input)
and at 120^3 (surface points for sampling), then for each grasp: pick a surface point
with normal z > -0.1, move it along the normal by U(-0.1, 1.1) finger depths, set the
approach to -normal and try 6 yaws in linspace(0, pi, 6) from the saved scene state with
the data-generation rule (a contact on the approach is a failure). The label is 1 if any
yaw lifted the object; the stored yaw is the middle of the widest run of successes, with
its measured width.

Not every yaw needs the physics. The approaches are tested first, without stepping the
scene (:meth:`vgn.data.trials.GraspTrials.approach_collision`). Then the simulated trials
stop once the outcomes known fix the label, yaw and width (the same result as trying all
six; tests/test_data.py checks this for every outcome pattern), and each trial's physics
leaves out the objects it cannot reach (:mod:`vgn.data.trials`; its speed and agreement:
bench/bench_datagen.py and the README).
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass

import numpy as np

from vgn.camera import random_views
from vgn.data.trials import GraspTrials, SceneMotion
from vgn.errors import ConfigError
from vgn.geometry import Rotation, Transform
from vgn.tsdf import fuse_grid, fuse_surface

__all__ = [
    "SceneLabels",
    "label_scene",
    "parse_object_count",
    "draw_object_count",
    "grasp_frame",
    "evaluate_grasp_point",
    "widest_run",
    "decided",
    "CROP_LOWER",
    "CROP_UPPER",
]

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
    trials: int = 0  # grasp trials that stepped the physics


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


def widest_run(successes) -> tuple[int, int] | None:
    """(start, length) of the first longest run of successes, or None if there is none.
    The stored yaw is its middle, ``start + (length - 1) // 2``: what the original's
    ``scipy.signal.find_peaks`` on the zero-padded outcomes picks."""
    best, i, n = None, 0, len(successes)
    while i < n:
        if successes[i]:
            j = i
            while j < n and successes[j]:
                j += 1
            if best is None or j - i > best[1]:
                best = (i, j - i)
            i = j
        else:
            i += 1
    return best


def decided(known: list[bool | None]) -> bool:
    """Whether the outcomes known so far (None: not tried yet) fix the label, the stored
    yaw and its width: every way of filling in the others gives the same widest run, and
    all of that run is known."""
    unknown = [i for i, k in enumerate(known) if k is None]
    runs = set()
    for fill in itertools.product((False, True), repeat=len(unknown)):
        s = list(known)
        for i, v in zip(unknown, fill):
            s[i] = v
        run = widest_run(s)
        if run is not None and any(known[k] is None for k in range(run[0], run[0] + run[1])):
            return False
        runs.add(run)
        if len(runs) > 1:
            return False
    return True


def evaluate_grasp_point(
    trials: GraspTrials,
    state: int,
    position: np.ndarray,
    normal: np.ndarray,
    n_yaws: int = N_YAWS,
    *,
    motion: SceneMotion | None = None,
    isolate: bool = True,
) -> tuple[Rotation, float, int, int]:
    """Try ``n_yaws`` yaws about the approach axis; returns (orientation, width, label,
    trials that stepped the scene).

    The result is the original's (label 1 if any yaw succeeds; the middle of the widest
    run of successes and its width), but not every yaw is simulated to the end. First
    every yaw's approach is tested without stepping the scene
    (:meth:`GraspTrials.approach_collision`, with the scene's ``motion`` from ``state``; a
    contact there is a failure). Then the others run in order until the outcomes known fix
    the result (:func:`decided`), each a :meth:`GraspTrials.trial` (``isolate``: the objects
    it cannot reach left out of its physics)."""
    sim = trials.sim
    R = grasp_frame(normal)
    yaws = np.linspace(0.0, np.pi, n_yaws)
    poses = [Transform(R * Rotation.from_euler("z", yaw), position) for yaw in yaws]
    known: list[bool | None] = [None] * n_yaws
    widths = [sim.gripper.max_opening_width] * n_yaws
    for i, pose in enumerate(poses):
        sim.world.restore_state(state)
        if trials.approach_collision(pose, motion) is not None:
            known[i] = False
    stepped = 0
    for i, pose in enumerate(poses):
        if known[i] is not None:
            continue
        if decided(known):
            break
        res = trials.trial(pose, state, motion=motion, isolate=isolate)
        known[i], widths[i] = res.success, res.width
        stepped += 1
    sim.gripper.park()
    run = widest_run(known)
    if run is None:
        return R * Rotation.from_euler("z", yaws[-1]), sim.gripper.max_opening_width, 0, stepped
    i = run[0] + (run[1] - 1) // 2
    return R * Rotation.from_euler("z", yaws[i]), float(widths[i]), 1, stepped


def parse_object_count(spec: str) -> tuple[int, int] | None:
    """``poisson`` (the original: Poisson(4) + 1 objects) gives None; ``N`` or ``A-B``
    (uniform over A..B, 1 <= A <= B <= 20) gives (A, B). Anything else is a ConfigError."""
    if spec == "poisson":
        return None
    m = re.fullmatch(r"(\d+)(?:-(\d+))?", spec.strip())
    if not m:
        raise ConfigError(f"object count {spec!r}: expected 'poisson', N or A-B (e.g. 1-3)")
    a = int(m.group(1))
    b = int(m.group(2)) if m.group(2) else a
    if not 1 <= a <= b <= 20:
        raise ConfigError(f"object count {spec!r}: need 1 <= A <= B <= 20")
    return a, b


def draw_object_count(spec: str, rng: np.random.Generator) -> int:
    """The number of objects of a new scene (see ``parse_object_count``)."""
    span = parse_object_count(spec)
    if span is None:
        return int(rng.poisson(4)) + 1
    return int(rng.integers(span[0], span[1] + 1))


def label_scene(
    trials: GraspTrials,
    rng: np.random.Generator,
    n_grasps: int = 120,
    *,
    seed: int | None = None,
    object_count: str = "poisson",
    isolate: bool = True,
) -> SceneLabels | None:
    """Make one scene in ``trials.sim`` and label ``n_grasps`` grasps in it. None if nothing
    is visible. ``object_count``: how many objects the scene gets (``draw_object_count``);
    ``isolate``: see :func:`evaluate_grasp_point`."""
    sim = trials.sim
    n_objects = draw_object_count(object_count, rng)
    sim.reset(n_objects, rng, seed=seed)
    if sim.num_objects == 0:
        return None
    views = random_views(sim.size, rng)
    depth = sim.render(views)
    grid = fuse_grid(depth, sim.intrinsic, views, size=sim.size).grid
    points, normals = fuse_surface(depth, sim.intrinsic, views, size=sim.size)
    keep = np.all((points >= CROP_LOWER) & (points <= CROP_UPPER), axis=1)
    points, normals = points[keep], normals[keep]
    ok = normals[:, 2] > -0.1
    points, normals = points[ok], normals[ok]
    if len(points) == 0:
        return None
    state = sim.world.save_state()
    motion = SceneMotion(sim, state)
    fd = sim.gripper.finger_depth
    pos, ori, wid, lab = [], [], [], []
    stepped = 0
    for _ in range(n_grasps):
        i = int(rng.integers(len(points)))
        point, normal = points[i], normals[i] / np.linalg.norm(normals[i])
        p = point + normal * rng.uniform(-0.1 * fd, 1.1 * fd)
        R, w, label, n = evaluate_grasp_point(trials, state, p, normal, motion=motion, isolate=isolate)
        stepped += n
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
        trials=stepped,
    )
