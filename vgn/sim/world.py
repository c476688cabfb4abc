"""A PyBullet world that owns its own physics client.

No global pybullet connection is used: every :class:`World` talks to its own
``BulletClient``, so several worlds in one process do not interfere.

Physics as in the original release: 240 Hz fixed time step, 150 solver iterations,
gravity -9.81 m/s^2 along z.
"""

from __future__ import annotations

import functools
import importlib.util
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, get_args

import numpy as np
import pybullet
from pybullet_utils import bullet_client

from vgn.camera import FAR, NEAR, CameraIntrinsic
from vgn.errors import ConfigError
from vgn.geometry import Rotation, Transform
from vgn.sim.quiet import c_output_silenced

__all__ = ["World", "Body", "Contact", "Camera", "Renderer", "RENDERERS", "renderer_choice"]


@dataclass
class Contact:
    body_a: int
    body_b: int
    link_a: int
    link_b: int
    point: np.ndarray
    normal: np.ndarray
    depth: float
    force: float


@dataclass
class Body:
    """A body in a world: its uid, the URDF it came from and its scale."""

    uid: int
    urdf: str
    scale: float
    name: str = ""


_EGL_OWNER: list = []  # the one World of this process that holds the EGL plugin


class _Client(bullet_client.BulletClient):
    """A ``BulletClient`` that keeps each pybullet function it has bound to its client id,
    so that later calls skip ``BulletClient.__getattr__`` (the simulation makes hundreds
    of thousands of calls per scene; the README, "Measured", gives the cost)."""

    def __getattr__(self, name: str) -> Any:
        attribute = super().__getattr__(name)
        if name != "disconnect" and isinstance(attribute, functools.partial):
            self.__dict__[name] = attribute
        return attribute


#: the depth renderers: Open3D ray casting of the visual meshes, PyBullet's EGL plugin, or
#: PyBullet's TinyRenderer (what the original used)
Renderer = Literal["raycast", "egl", "tiny"]
RENDERERS: tuple[str, ...] = get_args(Renderer)


def renderer_choice(name: str | None = None) -> Renderer:
    """The depth renderer to use: ``name``, else ``VGN_RENDERER``; one of raycast (Open3D
    ray casting of the visual meshes, the default; ``auto`` means it too), egl (PyBullet's
    EGL plugin) or tiny (PyBullet's TinyRenderer, what the original used)."""
    v = (name or os.environ.get("VGN_RENDERER") or "auto").lower()
    if v == "auto":
        v = "raycast"
    if v not in RENDERERS:
        raise ConfigError(f"renderer (or VGN_RENDERER) must be auto, raycast, egl or tiny, got {v!r}")
    return v  # type: ignore[return-value]


class World:
    """One PyBullet simulation.

    Args:
        gui: open a GUI window instead of DIRECT mode.
        egl: load PyBullet's EGL renderer plugin, for :class:`Camera` (off by default: the
            default depth renderer is :class:`vgn.sim.raycast.RaycastCamera`, which needs no
            plugin). It is loaded before any body, and the world falls back to TinyRenderer
            when it fails.
            Only one world per process can hold it (a second plugin in the same process
            corrupts the first one's images), so later worlds render with
            TinyRenderer until the owner is closed. The two renderers differ by a fraction
            of a pixel, so results compared across processes should use one renderer:
            ``VGN_RENDERER=tiny`` (or ``egl``) forces it everywhere.
    """

    dt = 1.0 / 240.0
    solver_iterations = 150

    #: with EGL, reconnect (a fresh client and plugin) every this many resets: the plugin
    #: keeps memory at every resetSimulation that only a reconnect frees (README, "Measured")
    EGL_RECONNECT_EVERY = 16

    def __init__(self, *, gui: bool = False, egl: bool = False) -> None:
        self._gui, self._want_egl, self._resets = gui, egl, 0
        self._connect()
        self.sim_time = 0.0
        self.bodies: dict[int, Body] = {}
        self._configure()

    def _connect(self) -> None:
        gui, egl = self._gui, self._want_egl
        mode = pybullet.GUI if gui else pybullet.DIRECT
        with c_output_silenced():  # PyBullet prints "argv[0]=" at every connection
            self.p = _Client(connection_mode=mode)
        self.egl_plugin = -1
        if egl and not gui and not _EGL_OWNER:
            spec = importlib.util.find_spec("eglRenderer")
            if spec is not None and spec.origin is not None:
                try:
                    with c_output_silenced():
                        self.egl_plugin = self.p.loadPlugin(spec.origin, "_eglRendererPlugin")
                except Exception:  # pragma: no cover - depends on the machine's EGL
                    self.egl_plugin = -1
            if self.egl_plugin >= 0:
                _EGL_OWNER.append(self)

    def _configure(self) -> None:
        self.p.setPhysicsEngineParameter(fixedTimeStep=self.dt, numSolverIterations=self.solver_iterations)
        self.p.setGravity(0.0, 0.0, -9.81)

    @property
    def renderer(self) -> str:
        return "egl" if self.egl_plugin >= 0 else "tiny"

    def reset(self) -> None:
        """Remove everything (bodies, constraints) and restart the clock."""
        if self.egl_plugin >= 0:
            self._resets += 1
            if self._resets >= self.EGL_RECONNECT_EVERY:
                self._resets = 0
                self.close()
                self._connect()
        self.p.resetSimulation()
        self._configure()
        self.bodies = {}
        self.sim_time = 0.0

    def close(self) -> None:
        try:
            if self.egl_plugin >= 0:
                self.p.unloadPlugin(self.egl_plugin)
            self.p.disconnect()
        except Exception:
            pass
        if self in _EGL_OWNER:
            _EGL_OWNER.remove(self)
        self.egl_plugin = -1

    def __del__(self) -> None:  # pragma: no cover
        self.close()

    # bodies -------------------------------------------------------------------------------
    def load_urdf(
        self,
        urdf: str | Path,
        pose: Transform,
        *,
        scale: float = 1.0,
        fixed: bool = False,
        track: bool = True,
        name: str = "",
    ) -> Body:
        """Load a URDF and place its base (centre-of-mass frame) at ``pose``."""
        with c_output_silenced():  # a file it cannot parse makes PyBullet print b3Error lines
            uid = self.p.loadURDF(
                str(urdf),
                pose.translation.tolist(),
                pose.rotation.as_quat().tolist(),
                globalScaling=float(scale),
                useFixedBase=fixed,
            )
        self.p.resetBasePositionAndOrientation(
            uid, pose.translation.tolist(), pose.rotation.as_quat().tolist()
        )
        body = Body(uid, str(urdf), float(scale), name or Path(urdf).stem)
        if track:
            self.bodies[uid] = body
        return body

    def remove_body(self, uid: int) -> None:
        self.p.removeBody(uid)
        self.bodies.pop(uid, None)

    def get_pose(self, uid: int) -> Transform:
        pos, ori = self.p.getBasePositionAndOrientation(uid)
        return Transform(Rotation.from_quat(ori), pos)

    def set_pose(self, uid: int, pose: Transform) -> None:
        self.p.resetBasePositionAndOrientation(
            uid, pose.translation.tolist(), pose.rotation.as_quat().tolist()
        )

    def get_velocity(self, uid: int) -> tuple[np.ndarray, np.ndarray]:
        lin, ang = self.p.getBaseVelocity(uid)
        return np.asarray(lin), np.asarray(ang)

    def get_aabb(self, uid: int) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = self.p.getAABB(uid)
        return np.asarray(lo), np.asarray(hi)

    # simulation ---------------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.p.stepSimulation()
        self.sim_time += n * self.dt

    def update_contacts(self) -> None:
        """Recompute contacts without stepping (they are stale after a load or reset)."""
        self.p.performCollisionDetection()

    def get_contacts(self, uid: int) -> list[Contact]:
        """Contacts of body ``uid`` from the last collision detection (any reported point,
        no distance threshold, as in the original)."""
        out = []
        for c in self.p.getContactPoints(uid):
            out.append(Contact(c[1], c[2], c[3], c[4], np.asarray(c[5]), np.asarray(c[7]), c[8], c[9]))
        return out

    def save_state(self) -> int:
        return self.p.saveState()

    def restore_state(self, state: int) -> None:
        self.p.restoreState(stateId=state)

    def remove_state(self, state: int) -> None:
        self.p.removeState(state)


class Camera:
    """Renders depth images from a world with a pinhole camera (OpenCV extrinsics)."""

    def __init__(
        self, world: World, intrinsic: CameraIntrinsic, near: float = NEAR, far: float = FAR
    ) -> None:
        self.world = world
        self.intrinsic = intrinsic
        self.near, self.far = near, far
        w, h = intrinsic.width, intrinsic.height
        fx, fy, cx, cy = intrinsic.fx, intrinsic.fy, intrinsic.cx, intrinsic.cy
        # OpenGL projection of GL camera coordinates (x right, y up, z backwards)
        proj = np.array(
            [
                [2 * fx / w, 0.0, 1.0 - 2 * cx / w, 0.0],
                [0.0, 2 * fy / h, 2 * cy / h - 1.0, 0.0],
                [0.0, 0.0, -(far + near) / (far - near), -2 * far * near / (far - near)],
                [0.0, 0.0, -1.0, 0.0],
            ]
        )
        self._proj = proj.flatten(order="F").tolist()

    def render(self, extrinsic: Transform) -> np.ndarray:
        """A (H, W) float32 depth image in metres along the optical axis; pixels that see
        nothing hold the far plane."""
        view = np.diag([1.0, -1.0, -1.0, 1.0]) @ extrinsic.as_matrix()  # OpenCV -> GL camera axes
        w, h = self.intrinsic.width, self.intrinsic.height
        renderer = (
            pybullet.ER_BULLET_HARDWARE_OPENGL if self.world.egl_plugin >= 0 else pybullet.ER_TINY_RENDERER
        )
        res = self.world.p.getCameraImage(
            w,
            h,
            view.flatten(order="F").tolist(),
            self._proj,
            renderer=renderer,
            flags=pybullet.ER_NO_SEGMENTATION_MASK,
        )
        zbuf = np.asarray(res[3], dtype=np.float64).reshape(h, w)
        depth = self.far * self.near / (self.far - (self.far - self.near) * zbuf)
        return depth.astype(np.float32)
