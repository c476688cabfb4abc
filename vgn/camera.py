"""Pinhole cameras and view sampling.

Extrinsic convention (used everywhere in the project): an extrinsic is ``T_cam_world``,
the transform from world to camera coordinates, with OpenCV camera axes (+z forward,
+x right, +y down). Depth images are in metres along the camera's z axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np

from vgn.errors import ConfigError
from vgn.geometry import Transform

__all__ = [
    "CameraIntrinsic",
    "DEFAULT_INTRINSIC",
    "camera_on_sphere",
    "circle_views",
    "random_views",
    "side_view",
    "scan_views",
    "scan_view_count",
    "ViewProtocol",
    "VIEW_PROTOCOLS",
]

#: where the benchmark's scan looks from: the circle of views (the VGN paper's), or one view
#: from the side (GIGA's single-view protocol)
ViewProtocol = Literal["circle", "side"]
VIEW_PROTOCOLS: tuple[str, ...] = get_args(ViewProtocol)


@dataclass(frozen=True)
class CameraIntrinsic:
    """Pinhole intrinsics in pixels. Accepted: every value finite, a size of 1 to 16384
    pixels a side, positive focal lengths, and the principal point inside the image
    (0 <= cx <= width, 0 <= cy <= height)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        values = (self.width, self.height, self.fx, self.fy, self.cx, self.cy)
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"intrinsic values must be finite, got {list(values)}")
        if not (1 <= self.width <= 16384 and 1 <= self.height <= 16384):
            raise ValueError(f"camera size must be 1 to 16384 pixels a side, got {self.width}x{self.height}")
        if self.fx <= 0 or self.fy <= 0:
            raise ValueError(f"focal lengths must be positive, got fx={self.fx}, fy={self.fy}")
        if not (0 <= self.cx <= self.width and 0 <= self.cy <= self.height):
            raise ValueError(
                f"the principal point ({self.cx}, {self.cy}) lies outside the "
                f"{self.width}x{self.height} image"
            )

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def to_list(self) -> list[float]:
        """``[width, height, fx, fy, cx, cy]`` as stored in observation files."""
        return [self.width, self.height, self.fx, self.fy, self.cx, self.cy]

    @classmethod
    def from_list(cls, v) -> CameraIntrinsic:
        v = np.asarray(v, dtype=np.float64).reshape(-1)
        if v.shape != (6,):
            raise ValueError(f"intrinsic must be [width, height, fx, fy, cx, cy], got {v.tolist()}")
        return cls(int(v[0]), int(v[1]), float(v[2]), float(v[3]), float(v[4]), float(v[5]))

    def to_dict(self) -> dict[str, Any]:
        return {"width": self.width, "height": self.height, "K": self.K.reshape(-1).tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> CameraIntrinsic:
        """From the original release's ``{width, height, K}`` (K row-major, 9 values)."""
        k = np.asarray(d["K"], dtype=np.float64).reshape(3, 3)
        return cls(int(d["width"]), int(d["height"]), k[0, 0], k[1, 1], k[0, 2], k[1, 2])


#: The camera of the original release: 640x480, fx = fy = 540.
DEFAULT_INTRINSIC = CameraIntrinsic(640, 480, 540.0, 540.0, 320.0, 240.0)
NEAR = 0.1
FAR = 2.0


def camera_on_sphere(center, radius: float, theta: float, phi: float) -> Transform:
    """Extrinsic ``T_cam_world`` of a camera on a sphere looking at ``center``.

    ``theta`` is the polar angle from +z (0 = straight above), ``phi`` the azimuth from +x,
    both in radians; ``radius`` in metres.
    """
    center = np.asarray(center, dtype=np.float64)
    eye = center + radius * np.array(
        [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)]
    )
    if abs(np.sin(theta)) < 1e-6:
        # straight above: any up vector perpendicular to z does
        return Transform.look_at(eye, center, up=(0.0, -1.0, 0.0))
    return Transform.look_at(eye, center, up=(0.0, 0.0, 1.0))


def circle_views(
    size: float, n: int = 6, *, theta: float = np.pi / 6, radius_factor: float = 2.0
) -> list[Transform]:
    """The benchmark's scan: ``n`` views evenly spaced on a circle at polar angle ``theta``
    and radius ``radius_factor * size`` around ``(size/2, size/2, 0)``."""
    if n < 1:
        raise ValueError(f"need at least one view, got {n}")
    center = np.array([size / 2, size / 2, 0.0])
    return [camera_on_sphere(center, radius_factor * size, theta, 2 * np.pi * i / n) for i in range(n)]


def side_view(size: float, *, theta: float = np.pi / 3, radius_factor: float = 2.0) -> Transform:
    """GIGA's single side view (its ``sideview`` option): one camera at polar angle ``theta``
    (60 degrees from +z: 30 degrees above the horizontal, looking down), radius ``radius_factor * size``,
    azimuth -90 degrees (on the -y side of the workspace), looking at ``(size/2, size/2,
    size/3)``. For the 0.3 m workspace the camera is at (0.15, -0.37, 0.40)."""
    center = np.array([size / 2, size / 2, size / 3])
    return camera_on_sphere(center, radius_factor * size, theta, -np.pi / 2)


def scan_views(size: float, protocol: ViewProtocol = "circle", n: int = 6) -> list[Transform]:
    """The views of a scan under ``protocol``: ``circle`` gives :func:`circle_views` (``n``
    views), ``side`` the one :func:`side_view` (``n`` must be 1)."""
    if protocol == "circle":
        return circle_views(size, n)
    if protocol == "side":
        if n != 1:
            raise ValueError(f"the side protocol is one view, got {n}")
        return [side_view(size)]
    raise ValueError(f"unknown view protocol {protocol!r}: expected one of {VIEW_PROTOCOLS}")


def scan_view_count(views: int | None, protocol: ViewProtocol) -> int:
    """The number of views of a configuration's scan: ``views``, or left out (None) 6 on the
    circle and 1 for the side protocol (its only number). Raises :class:`ConfigError` for an
    unknown protocol, a count below 1, or a side protocol of more than one view."""
    if protocol not in VIEW_PROTOCOLS:
        raise ConfigError(f"unknown view protocol {protocol!r}: expected one of {VIEW_PROTOCOLS}")
    if views is None:
        return 1 if protocol == "side" else 6
    if views < 1:
        raise ConfigError(f"views must be positive, got {views}")
    if protocol == "side" and views != 1:
        raise ConfigError(f"the side protocol is one view (GIGA's): views must be 1 or left out, got {views}")
    return int(views)


def random_views(size: float, rng: np.random.Generator, *, max_views: int = 6) -> list[Transform]:
    """The data generator's views: n ~ U{1..max_views}, r ~ U(1.6, 2.4) size,
    theta ~ U(0, pi/4), phi ~ U(0, 2 pi), around ``(size/2, size/2, 0)``."""
    n = int(rng.integers(1, max_views + 1))
    center = np.array([size / 2, size / 2, 0.0])
    views = []
    for _ in range(n):
        r = rng.uniform(1.6 * size, 2.4 * size)
        theta = rng.uniform(0.0, np.pi / 4)
        phi = rng.uniform(0.0, 2 * np.pi)
        views.append(camera_on_sphere(center, r, theta, phi))
    return views
