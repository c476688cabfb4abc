"""The workspace placed in a robot's base frame, and grasps carried out to that frame.

VGN sees a cube of side ``size`` whose corner is the origin of the *workspace frame* (z up);
every grasp it finds is a TCP pose in that frame. On a real scene the cube lies somewhere in
the robot's *base frame*: ``T_base_workspace`` places it. :func:`parse_workspace` reads it
from ``X,Y,Z,YAW_DEG`` (the cube's corner in the base frame, metres, and a rotation about the
base's z axis through it, degrees) or from a JSON file holding a 4x4 rigid transform.

An observation whose cameras are given in the base frame (``T_cam_base``) is carried into the
workspace frame with :func:`observation_in_workspace`, and grasps back out with
:func:`grasp_in_base`; ``tcp_offset`` (m) is how far behind the TCP, along the approach (z),
the hand's flange lies, so that a robot is sent the flange's pose.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from vgn.errors import WorkspaceError
from vgn.geometry import Rotation, Transform, rigid
from vgn.observation import Observation, ObservationError

__all__ = [
    "TABLE_HEIGHT",
    "Placement",
    "parse_workspace",
    "place",
    "observation_in_workspace",
    "base_points",
    "auto_workspace",
    "place_on_table",
    "grasp_in_base",
    "pose_dict",
]

#: the table's height (m) in the workspace frame: where the simulator lays it and the network
#: was trained to see it
TABLE_HEIGHT = 0.05


def parse_workspace(spec: str) -> Transform:
    """``T_base_workspace`` from ``X,Y,Z,YAW_DEG`` or from the path of a JSON 4x4 matrix;
    raises :class:`WorkspaceError` naming the problem."""
    parts = spec.split(",")
    if len(parts) == 4:
        try:
            x, y, z, yaw = (float(p) for p in parts)
        except ValueError:
            raise WorkspaceError(f"workspace {spec!r}: expected X,Y,Z,YAW_DEG (numbers)") from None
        if not np.all(np.isfinite([x, y, z, yaw])):
            raise WorkspaceError(f"workspace {spec!r}: NaN or infinite value")
        return Transform(Rotation.from_euler("z", yaw, degrees=True), [x, y, z])
    path = Path(spec)
    if not path.is_file():
        if path.suffix.lower() == ".json":
            raise WorkspaceError(f"workspace {spec!r}: no such file")
        raise WorkspaceError(f"workspace {spec!r}: neither X,Y,Z,YAW_DEG nor a JSON file of a 4x4 matrix")
    try:
        m = np.asarray(json.loads(path.read_text()), dtype=np.float64)
    except (OSError, UnicodeDecodeError, ValueError, TypeError) as exc:
        raise WorkspaceError(f"{path}: not a JSON 4x4 matrix ({exc})") from None
    return rigid(m, str(path))


#: where a recording's workspace cube goes: a ``T_base_workspace``, ``"auto"`` (on the table
#: the depth sees) or None (the recording's world frame, or the workspace an .npz saved)
Placement = Transform | Literal["auto"] | None


def place(obs: Observation, where: Placement, *, hint: str = "") -> Observation:
    """``obs`` with its workspace cube placed (the one placement of every recording: ``vgn
    detect``, the app and the tests):

    - None: as it is (the recording's world frame is the workspace frame, or the workspace an
      observation file saved);
    - a transform: the recording's cameras are in the robot's base frame, and the cube is
      placed there (:func:`observation_in_workspace`);
    - ``"auto"``: the cube is placed on the table the depth sees (:func:`auto_workspace`; a
      :class:`WorkspaceError` when it sees none).

    Raises :class:`ObservationError` when no valid depth pixel then sees a point inside the
    cube (``hint`` tells the user how to place it)."""
    src = obs.source or "observation"
    if isinstance(where, str):
        if where != "auto":
            raise ObservationError(f"workspace {where!r}: expected a transform or 'auto'")
        where = auto_workspace(obs)
    placed = obs if where is None else observation_in_workspace(obs, where)
    if placed.points_in_workspace() == 0:
        raise ObservationError(
            f"{src}: no valid depth pixel sees a point inside the workspace cube"
            f"{'' if where is None else ' placed there'} (its side {obs.size} m{'; ' + hint if hint else ''})"
        )
    return placed


def observation_in_workspace(obs: Observation, T_base_workspace: Transform) -> Observation:
    """``obs`` with its workspace placed at ``T_base_workspace`` in the base frame: its cameras
    carried into that cube's frame (T_cam_workspace = T_cam_base T_base_workspace, where
    T_cam_base = T_cam_old T_base_old^-1 from the workspace ``obs`` held)."""
    T_old_base = obs.T_base_workspace.inverse()
    return replace(
        obs,
        extrinsics=[T * T_old_base * T_base_workspace for T in obs.extrinsics],
        T_base_workspace=T_base_workspace,
    )


def base_points(obs: Observation, *, max_points: int = 200_000, max_range: float = 3.0) -> np.ndarray:
    """The valid depth pixels of ``obs`` back-projected into the base frame (P, 3), at most
    ``max_points`` of them (every k-th), none farther than ``max_range`` m from its camera."""
    return np.concatenate(view_points(obs, max_points=max_points, max_range=max_range))


def view_points(obs: Observation, *, max_points: int = 200_000, max_range: float = 3.0) -> list[np.ndarray]:
    """:func:`base_points`, one array a view."""
    views = obs.workspace_points(max_points=max_points, max_range=max_range)
    return [obs.T_base_workspace.apply(p) for p in views]


def _plane(points: np.ndarray, threshold: float, seed: int) -> tuple[np.ndarray, float, np.ndarray]:
    """The largest plane (RANSAC, Open3D), refitted to its inliers: (unit normal, offset d
    with n.p + d = 0, inlier mask)."""
    import open3d as o3d

    o3d.utility.random.seed(seed)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    _, idx = pcd.segment_plane(distance_threshold=threshold, ransac_n=3, num_iterations=2000)
    mask = np.zeros(len(points), dtype=bool)
    mask[np.asarray(idx, dtype=np.int64)] = True
    inl = points[mask]
    centre = inl.mean(axis=0)
    normal = np.linalg.svd(inl - centre, full_matrices=False)[2][-1]
    return normal, -float(normal @ centre), mask


def _min_area_rectangle(xy: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """The smallest rectangle around 2-D points: (centre, angle of one side (rad), side lengths)."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = xy[ConvexHull(xy).vertices]
    except (QhullError, ValueError):
        hull = xy
    best: tuple[float, float, np.ndarray, np.ndarray] | None = None
    edges = np.roll(hull, -1, axis=0) - hull
    for angle in np.unique(np.round(np.arctan2(edges[:, 1], edges[:, 0]) % (np.pi / 2), 9)):
        c, s = np.cos(angle), np.sin(angle)
        local = hull @ np.array([[c, -s], [s, c]])  # coordinates along the rotated axes
        lo, hi = local.min(axis=0), local.max(axis=0)
        area = float(np.prod(hi - lo))
        if best is None or area < best[0]:
            best = (area, float(angle), lo, hi)
    assert best is not None
    _, angle, lo, hi = best
    c, s = np.cos(angle), np.sin(angle)
    centre = np.array([[c, -s], [s, c]]) @ ((lo + hi) / 2)
    return centre, angle, hi - lo


#: auto placement: points within this distance (m) of the table plane are the table's
AUTO_PLANE_THRESHOLD = 0.008
#: auto placement: points this high (m) above the table, up to the cube's top, are the objects'
AUTO_MIN_HEIGHT = 0.015
#: auto placement: the objects' extent's ends are these percentiles of their points (robust to
#: noise and stray pixels); the cube turns from the base's axes only when they would come
#: nearer than this (m) to its sides
AUTO_EXTENT_PERCENTILE, AUTO_FIT_MARGIN = 1.0, 0.02
#: auto placement: the views' planes that are the same table: normals within this many
#: degrees, heights within this many metres
AUTO_AGREE_DEG, AUTO_AGREE_M = 5.0, 0.05


def auto_workspace(obs: Observation, *, table_height: float | None = None, seed: int = 0) -> Transform:
    """Place the workspace cube on the table ``obs`` sees; returns ``T_base_workspace``.

    The table is the largest plane each view sees (RANSAC, Open3D; its normal turned towards
    the camera), averaged over the views whose planes agree (the group with the most inliers:
    a view whose largest plane is the floor or a wall is left out); each view's points are
    scaled about its camera so that its table lies on that one (a view's depth-scale error). The objects are the points from
    :data:`AUTO_MIN_HEIGHT` above it to the cube's top; the cube's z axis is the table's
    normal, its x axis the base's x axis laid on the table (the y axis, when the table faces
    along x), unless the objects fit within :data:`AUTO_FIT_MARGIN` of its sides only turned
    along the sides of their smallest rectangle seen from above (then x is the side nearest
    the base's x axis); its centre lies over the middle of the objects' extent along its axes
    (the extent's ends the :data:`AUTO_EXTENT_PERCENTILE` percentiles of their points). The table lies at ``table_height`` in the
    workspace frame (default: the simulator's, 0.05 m, where the network was trained to see
    it). Raises :class:`WorkspaceError` when no table or no object is seen."""
    if table_height is None:
        table_height = TABLE_HEIGHT
    src = obs.source or "observation"
    views = view_points(obs)
    cams = [(obs.T_base_workspace * T.inverse()).translation for T in obs.extrinsics]
    planes: list[tuple[np.ndarray, float, int, int]] = []  # (normal, d, inliers, view)
    for i, (pts, cam) in enumerate(zip(views, cams)):
        # each view on its own: views whose depth scales differ a little (a camera's
        # calibration, or the simulated noise's gamma factor) see the table at heights a
        # centimetre or two apart, and the union of their points is no plane
        if len(pts) < 100:
            continue
        normal, d, on_plane = _plane(pts, AUTO_PLANE_THRESHOLD, seed + i)
        if on_plane.sum() < 0.05 * len(pts):
            continue
        if cam @ normal + d < 0:
            normal, d = -normal, -d
        planes.append((normal, d, int(on_plane.sum()), i))
    if not planes:
        n = sum(len(p) for p in views)
        raise WorkspaceError(
            f"{src}: auto workspace: no view sees a plane holding 5 % of its {n} points "
            "(at least 100 valid pixels a view); no table seen"
        )
    # the table: the planes that agree (normals within AUTO_AGREE_DEG, heights at the points'
    # middle within AUTO_AGREE_M) with the most inliers among them, averaged by inliers; a view
    # whose largest plane is the floor or a wall is left out of it
    middle = np.concatenate(views).mean(axis=0)

    def agree(p, q) -> bool:
        angle = np.degrees(np.arccos(np.clip(p[0] @ q[0], -1.0, 1.0)))
        return bool(
            angle < AUTO_AGREE_DEG and abs((p[0] @ middle + p[1]) - (q[0] @ middle + q[1])) < AUTO_AGREE_M
        )

    group = max(([q for q in planes if agree(p, q)] for p in planes), key=lambda g: sum(q[2] for q in g))
    w = np.array([q[2] for q in group], dtype=np.float64)
    normal = np.sum([q[0] * wi for q, wi in zip(group, w)], axis=0)
    normal /= np.linalg.norm(normal)
    d = float(np.sum([(q[1] + (q[0] - normal) @ middle) * wi for q, wi in zip(group, w)]) / w.sum())
    # each view's depth scale against the table's: a view whose depth reads a factor g too far
    # sees the table g times as far below its camera; its points are scaled back about its
    # camera by 1/g (a camera's depth-scale error, or the simulated noise's gamma factor), and
    # its objects measured from its own plane (the views whose plane was not the table's are
    # left out)
    lifted = []
    for n_i, d_i, _, i in group:
        pts, cam = views[i], cams[i]
        h = pts @ n_i + d_i
        up = pts[h > AUTO_MIN_HEIGHT]
        g = (cam @ n_i + d_i) / (cam @ normal + d)
        lifted.append(cam + (up - cam) / g if np.isfinite(g) and 0.5 < g < 2.0 else up)
    return place_on_table(np.concatenate(lifted), normal, d, obs.size, table_height, src=src)


def place_on_table(
    points: np.ndarray,
    normal: np.ndarray,
    d: float,
    size: float,
    table_height: float,
    *,
    src: str = "observation",
) -> Transform:
    """``T_base_workspace`` of a cube of side ``size`` standing on the table plane
    ``normal . p + d = 0`` (``normal`` a unit vector pointing up, towards the cameras) with the
    table at ``table_height`` in the workspace frame, centred and turned on the points
    (P, 3; base frame) that stand on the table (see :func:`auto_workspace`)."""
    pts = np.asarray(points, dtype=np.float64)
    normal = np.asarray(normal, dtype=np.float64)
    height = pts @ normal + d
    above = pts[(height > AUTO_MIN_HEIGHT) & (height < size - table_height)]
    if len(above) < 50:
        raise WorkspaceError(
            f"{src}: auto workspace: {len(above)} points stand on the table (fewer than 50); nothing to centre on"
        )
    # axes in the plane: the base's x axis projected (or y, when the table faces along x)
    ref = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = ref - (ref @ normal) * normal
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    xy = np.stack([above @ e1, above @ e2], axis=1)
    # the objects nearest the middle of what stands on the table: drop what lies farther than a
    # cube's diagonal from the median (another object at the table's far end)
    keep = np.linalg.norm(xy - np.median(xy, axis=0), axis=1) < size * np.sqrt(2) / 2
    pts2 = xy[keep]

    def extent(angle: float) -> tuple[np.ndarray, np.ndarray]:
        """(middle, sides) of the points along axes turned ``angle`` from (e1, e2), their ends
        the AUTO_EXTENT_PERCENTILE percentiles (a few stray or noisy points aside)."""
        c, s_ = np.cos(angle), np.sin(angle)
        R2 = np.array([[c, -s_], [s_, c]])
        lo, hi = np.percentile(pts2 @ R2, [AUTO_EXTENT_PERCENTILE, 100 - AUTO_EXTENT_PERCENTILE], axis=0)
        return R2 @ ((lo + hi) / 2), hi - lo

    # the base's axes, unless the objects fit in the cube only turned along the sides of their
    # smallest rectangle: a footprint's sides are ill-defined for a heap, and a turn the noise
    # decides would move the cube from one scan to the next
    angle = 0.0
    centre, sides = extent(angle)
    if max(sides) > size - AUTO_FIT_MARGIN:
        _, turned, _ = _min_area_rectangle(pts2)
        turned = (turned + np.pi / 4) % (np.pi / 2) - np.pi / 4  # the side nearest the base's x axis
        c2, s2 = extent(turned)
        if max(s2) < max(sides):
            angle, centre = turned, c2
    x_axis = np.cos(angle) * e1 + np.sin(angle) * e2
    y_axis = np.cross(normal, x_axis)
    R = np.stack([x_axis, y_axis, normal], axis=1)
    on_table = centre[0] * e1 + centre[1] * e2 - d * normal  # the centre, on the plane
    corner = on_table - 0.5 * size * (x_axis + y_axis) - table_height * normal
    return Transform(Rotation.from_matrix(R), corner)


def grasp_in_base(
    T_workspace_grasp: Transform,
    T_base_workspace: Transform,
    tcp_offset: float = 0.0,
    *,
    T_tcp_flange: Transform | None = None,
) -> Transform:
    """A grasp's TCP pose in the base frame, moved ``tcp_offset`` metres back along its approach
    (the flange's pose for a hand whose flange is that far behind the TCP), or by
    ``T_tcp_flange`` (a named hand's, :mod:`vgn.hands`) when given."""
    if T_tcp_flange is None:
        T_tcp_flange = Transform(Rotation.identity(), [0.0, 0.0, -float(tcp_offset)])
    return T_base_workspace * T_workspace_grasp * T_tcp_flange


def pose_dict(T: Transform) -> dict[str, Any]:
    """A pose as the grasp JSON writes it: position (m) and orientation_xyzw."""
    return {
        "position": [float(v) for v in T.translation],
        "orientation_xyzw": [float(v) for v in T.rotation.as_quat()],
    }
