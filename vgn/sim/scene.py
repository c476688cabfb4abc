"""Cluttered scenes, depth scans and grasp execution (the simulator of the original VGN).

World frame: z up, metres; the workspace is the cube [0, size]^3; the table top is at
z = 0.05 (the finger depth). Scenes are ``pile`` (objects dropped into a box that is then
removed) or ``packed`` (objects stood upright). Semantics follow ../shared/docs/FACTS.md.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vgn.camera import DEFAULT_INTRINSIC, CameraIntrinsic, circle_views
from vgn.geometry import Rotation, Transform
from vgn.grasp import Grasp
from vgn.paths import ASSETS_DIR, REPO_DIR
from vgn.sim.gripper import Gripper
from vgn.sim.objects import ObjectSet, get_object_set
from vgn.sim.raycast import RaycastCamera
from vgn.sim.world import Camera, World, renderer_choice

__all__ = [
    "ClutterSim",
    "SceneMotion",
    "ExecutionResult",
    "Recording",
    "SceneError",
    "SCENE_KINDS",
    "Outcome",
    "FAILURE_REASONS",
]

SCENE_KINDS = ("pile", "packed")
TABLE_HEIGHT = 0.05
SCENE_FORMAT = "vgn-scene"


class SceneError(ValueError):
    """A malformed scene file or an impossible scene request."""


class Outcome:
    """The fixed taxonomy of grasp outcomes. A failure names the first thing that went
    wrong: a contact at the pre-grasp pose, then a contact on the approach, then the
    fingers closing on nothing, then the object slipping while lifting."""

    SUCCESS = "success"
    COLLISION_PREGRASP = "collision_pregrasp"  # the open hand already touches something 5 cm back
    COLLISION_APPROACH = "collision_approach"  # contact while moving in (a failure when generating data)
    NOTHING_GRASPED = "nothing_grasped"  # the fingers closed on nothing
    SLIPPED = "slipped"  # something was between the fingers, but not after lifting


FAILURE_REASONS = (Outcome.COLLISION_PREGRASP, Outcome.COLLISION_APPROACH, Outcome.NOTHING_GRASPED, Outcome.SLIPPED)


@dataclass
class Recording:
    """Motion of one grasp trial, sampled every ``every`` physics steps.

    ``gripper`` (F, 7) TCP poses [qx, qy, qz, qw, x, y, z]; ``width`` (F,) finger opening in
    metres; ``objects`` (F, K, 7) base poses of the bodies named ``object_names``.
    """

    dt: float
    object_names: list[str]
    gripper: list[np.ndarray] = field(default_factory=list, repr=False)
    width: list[float] = field(default_factory=list, repr=False)
    objects: list[np.ndarray] = field(default_factory=list, repr=False)

    def arrays(self) -> dict[str, np.ndarray]:
        return {
            "gripper": np.asarray(self.gripper, dtype=np.float32).reshape(-1, 7),
            "width": np.asarray(self.width, dtype=np.float32),
            "objects": np.asarray(self.objects, dtype=np.float32).reshape(len(self.gripper), len(self.object_names), 7),
        }


@dataclass
class ExecutionResult:
    success: bool
    reason: str
    width: float
    removed: str | None = None
    recording: Recording | None = None
    steps: int = 0


@dataclass
class SceneObject:
    uid: int
    urdf: str
    scale: float
    name: str


def _portable(path: str) -> str:
    p = Path(path).resolve()
    try:
        return str(p.relative_to(REPO_DIR))
    except ValueError:
        return str(p)


def _resolve(path: str) -> Path:
    p = Path(path)
    return p if p.is_absolute() else REPO_DIR / p


class SceneMotion:
    """The objects' motion from a saved state with the hand parked: their poses and
    velocities after each of the first ``steps`` physics steps, recorded once, so that every
    trial started from that state can put the objects where they would be so many steps
    later without stepping the scene (:meth:`ClutterSim.approach_collision`). The default
    covers the 5 cm approach (at most 125 steps)."""

    def __init__(self, sim: ClutterSim, state: int, steps: int = 130) -> None:
        self.sim = sim
        self.uids = list(sim.objects)
        p = sim.world.p
        sim.world.restore_state(state)
        sim.gripper.park()
        self.frames = [self._frame(p)]
        for _ in range(steps):
            sim.world.step()
            self.frames.append(self._frame(p))
        sim.world.restore_state(state)

    def _frame(self, p) -> list[tuple]:
        return [(*p.getBasePositionAndOrientation(u), *p.getBaseVelocity(u)) for u in self.uids]

    def place(self, step: int, *, poses_only: bool = False) -> None:
        """Put every object where it is ``step`` steps after the saved state."""
        if step >= len(self.frames):
            raise ValueError(f"the scene's motion was recorded for {len(self.frames) - 1} steps, not {step}")
        p = self.sim.world.p
        for u, (pos, orn, lin, ang) in zip(self.uids, self.frames[step]):
            p.resetBasePositionAndOrientation(u, pos, orn)
            if not poses_only:
                p.resetBaseVelocity(u, lin, ang)


class ClutterSim:
    """A simulated workspace with a table, objects of one set, the hand and a camera.

    Args:
        scene: ``pile`` or ``packed``.
        objects: an object set name or a folder of URDFs (see :mod:`vgn.sim.objects`).
        size: workspace side (m).
        gui: show PyBullet's GUI.
        egl: allow PyBullet's EGL plugin when ``renderer`` asks for it (False: TinyRenderer
            instead).
        renderer: the depth renderer, ``raycast`` (default), ``egl`` or ``tiny``; None
            reads ``VGN_RENDERER`` (see :func:`vgn.sim.world.renderer_choice`).
    """

    def __init__(
        self,
        scene: str = "pile",
        objects: str | ObjectSet = "blocks",
        *,
        size: float = 0.3,
        gui: bool = False,
        egl: bool = True,
        intrinsic: CameraIntrinsic = DEFAULT_INTRINSIC,
        renderer: str | None = None,
    ) -> None:
        if scene not in SCENE_KINDS:
            raise SceneError(f"unknown scene kind {scene!r}: expected one of {SCENE_KINDS}")
        self.kind = scene
        self.object_set = objects if isinstance(objects, ObjectSet) else get_object_set(objects)
        self.size = float(size)
        choice = renderer_choice(renderer)
        if choice == "egl" and not egl:
            choice = "tiny"
        self.world = World(gui=gui, egl=choice == "egl")
        self.camera = RaycastCamera(self.world, intrinsic) if choice == "raycast" else Camera(self.world, intrinsic)
        self.intrinsic = intrinsic
        self.objects: dict[int, SceneObject] = {}
        self.seed: int | None = None
        self.table = None
        self.gripper: Gripper | None = None
        self._free_hand: Gripper | None = None  # the hand alone in a world of its own (approach_collision)
        self._free_cache: dict = {}  # its latest motions, by grasp pose
        #: what leaving objects out of grasp trials did (:meth:`_close_and_lift`): trials that
        #: set objects aside while the fingers closed, lifts finished with one object alone,
        #: and trials run again in full because an object left out was reached
        self.isolation = {"closes": 0, "lifts_alone": 0, "run_again": 0}
        self._clear()

    # set-up -----------------------------------------------------------------------------------
    def _clear(self) -> None:
        self.world.reset()
        self.objects = {}
        self.table = self.world.load_urdf(
            ASSETS_DIR / "table.urdf", Transform(Rotation.identity(), [0.15, 0.15, TABLE_HEIGHT]),
            fixed=True, track=False, name="table",
        )
        self.gripper = Gripper(self.world)

    def close(self) -> None:
        self.world.close()
        if self._free_hand is not None:
            self._free_hand.world.close()

    @property
    def num_objects(self) -> int:
        return len(self.objects)

    def _add_object(self, urdf: Path | str, pose: Transform, scale: float) -> SceneObject:
        body = self.world.load_urdf(urdf, pose, scale=scale)
        obj = SceneObject(body.uid, str(urdf), float(scale), Path(urdf).stem)
        self.objects[body.uid] = obj
        return obj

    def _remove_object(self, uid: int) -> None:
        self.world.remove_body(uid)
        self.objects.pop(uid, None)

    def reset(self, n_objects: int, rng: np.random.Generator, *, seed: int | None = None) -> None:
        """A new scene of ``n_objects`` objects drawn with ``rng``."""
        if n_objects < 1:
            raise SceneError(f"a scene needs at least one object, got {n_objects}")
        self._clear()
        self.seed = seed
        if self.kind == "pile":
            self._generate_pile(n_objects, rng)
        else:
            self._generate_packed(n_objects, rng)

    def _generate_pile(self, n: int, rng: np.random.Generator) -> None:
        box = self.world.load_urdf(ASSETS_DIR / "pile_box.urdf",
                                   Transform(Rotation.identity(), [0.02, 0.02, TABLE_HEIGHT]), fixed=True, track=False)
        for urdf in self.object_set.choose(rng, n):
            rotation = Rotation.from_quat(_random_quat(rng))
            xy = rng.uniform(self.size / 3, 2 * self.size / 3, 2)
            scale = rng.uniform(0.8, 1.0)
            self._add_object(urdf, Transform(rotation, np.r_[xy, TABLE_HEIGHT + 0.2]), self.object_set.global_scale * scale)
            self.wait_for_rest(timeout=1.0)
        self.world.p.removeBody(box.uid)
        self.remove_and_wait()

    def _generate_packed(self, n: int, rng: np.random.Generator) -> None:
        attempts = 0
        while self.num_objects < n and attempts < 12:
            state = self.world.save_state()
            urdf = self.object_set.choose(rng, 1)[0]
            x, y = rng.uniform(0.08, 0.22), rng.uniform(0.08, 0.22)
            angle = rng.uniform(0.0, 2 * np.pi)
            rotation = Rotation.from_rotvec([0.0, 0.0, angle])
            scale = rng.uniform(0.7, 0.9)
            obj = self._add_object(urdf, Transform(rotation, [x, y, 1.0]), self.object_set.global_scale * scale)
            lo, hi = self.world.get_aabb(obj.uid)
            z = TABLE_HEIGHT + 0.5 * (hi[2] - lo[2]) + 0.002
            self.world.set_pose(obj.uid, Transform(rotation, [x, y, z]))
            self.world.step()
            if self.world.p.getContactPoints(obj.uid):
                self._remove_object(obj.uid)
                self.world.restore_state(state)
            else:
                self.remove_and_wait()
            self.world.remove_state(state)
            attempts += 1

    # settling -----------------------------------------------------------------------------------
    def wait_for_rest(self, timeout: float = 2.0, tol: float = 0.01) -> None:
        """Step until every object's |(v, w)| < tol, checked every 60 steps, at most ``timeout`` s."""
        end = self.world.sim_time + timeout
        while self.world.sim_time < end:
            self.world.step(60)
            resting = True
            for uid in self.objects:
                lin, ang = self.world.get_velocity(uid)
                if np.sqrt(lin @ lin + ang @ ang) > tol:
                    resting = False
                    break
            if resting:
                return

    def remove_outside(self) -> bool:
        removed = False
        for uid in list(self.objects):
            xyz = self.world.get_pose(uid).translation
            if np.any(xyz < 0.0) or np.any(xyz > self.size):
                self._remove_object(uid)
                removed = True
        return removed

    def remove_and_wait(self) -> None:
        while True:
            self.wait_for_rest()
            if not self.remove_outside():
                return

    # scene files ------------------------------------------------------------------------------------
    def get_state(self) -> dict[str, Any]:
        """The scene as a JSON-ready dict: object files, scales and base poses."""
        objs = []
        for uid, o in self.objects.items():
            pose = self.world.get_pose(uid)
            objs.append({
                "name": o.name,
                "urdf": _portable(o.urdf),
                "scale": o.scale,
                "position": pose.translation.tolist(),
                "orientation_xyzw": pose.rotation.as_quat().tolist(),
            })
        return {
            "format": SCENE_FORMAT,
            "version": 1,
            "kind": self.kind,
            "object_set": self.object_set.name,
            "seed": self.seed,
            "size": self.size,
            "table_height": TABLE_HEIGHT,
            "objects": objs,
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Rebuild a scene from :meth:`get_state`'s dict. Validates everything first, so a
        malformed scene raises :class:`SceneError` and leaves the current scene as it was."""
        objs = validate_scene(state)
        self._clear()
        self.seed = state.get("seed")
        for o in objs:
            obj = self._add_object(o["path"], o["pose"], o["scale"])
            obj.name = o["name"]

    def save(self, path: str | Path) -> None:
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps(self.get_state(), indent=2))
        tmp.replace(path)

    def load(self, path: str | Path) -> None:
        path = Path(path)
        try:
            state = json.loads(Path(path).read_text())
        except (OSError, json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise SceneError(f"{path}: not a readable scene JSON file ({exc})") from None
        try:
            self.set_state(state)
        except SceneError as exc:
            raise SceneError(f"{path}: {exc}") from None

    # sensing -------------------------------------------------------------------------------------
    @property
    def renderer(self) -> str:
        """The depth renderer in use: raycast, egl or tiny."""
        return "raycast" if isinstance(self.camera, RaycastCamera) else self.world.renderer

    def render(self, extrinsics: list[Transform], *, grid_resolution: int | None = None) -> np.ndarray:
        """Depth images (n, H, W) float32 for extrinsics T_cam_world, of the table and the
        objects (the hand is parked out of view).

        ``grid_resolution``: with the ray-casting renderer, cast only the pixels that a TSDF
        of the workspace at that resolution reads (the others hold the far plane): the
        fused grid is the same, at a fraction of the cost. PyBullet's renderers always draw
        whole images."""
        extrinsics = list(extrinsics)
        if isinstance(self.camera, RaycastCamera):
            uids = [self.table.uid, *self.objects]
            pixels = None
            if grid_resolution is not None:
                pixels = [self.camera.grid_pixels(e, self.size, grid_resolution) for e in extrinsics]
            return self.camera.render_many(extrinsics, uids, pixels=pixels)
        return np.stack([self.camera.render(e) for e in extrinsics])

    def scan(self, n_views: int = 6, *, grid_resolution: int | None = 40) -> tuple[np.ndarray, list[Transform]]:
        """The benchmark scan: ``n_views`` views on a circle (FACTS.md), rendered for a
        TSDF at ``grid_resolution`` (None: whole images; see :meth:`render`)."""
        views = circle_views(self.size, n_views)
        return self.render(views, grid_resolution=grid_resolution), views

    # grasping ------------------------------------------------------------------------------------
    @staticmethod
    def pregrasp_pose(T_world_grasp: Transform) -> Transform:
        """Where the open hand appears: 5 cm back along the grasp's approach axis."""
        return T_world_grasp * Transform(Rotation.identity(), [0.0, 0.0, -0.05])

    def approach_collision(self, grasp: Grasp | Transform, motion: SceneMotion | None = None) -> str | None:
        """Data generation's approach test, without stepping the scene: the reason
        (:attr:`Outcome.COLLISION_PREGRASP` or :attr:`Outcome.COLLISION_APPROACH`) if the
        open hand touches anything at the pre-grasp pose or at a contact test of the move
        in, else None, with the hand and the objects where and as the move in leaves them.

        Until the hand touches something, its motion does not depend on the scene and the
        scene's does not depend on it. So the move in (:meth:`Gripper.move_tcp_xyz`) is
        simulated with the hand alone in a world of its own, and the objects' motion meanwhile
        is ``motion``, recorded once from the state the trial starts from (see
        :class:`SceneMotion`; None: the objects stay where they are). At each waypoint's
        contact test both are put where that step's collision detection saw them, and only
        the collision detection runs, test by test as the hand's motion is simulated, so a
        motion that touches something is simulated only as far as the first contact. The
        motions that touch nothing are kept for the trial that follows (the yaws of a grasp
        point are tested together). The answers are the dynamic approach's
        (tests/test_data.py measures the agreement)."""
        T_world_grasp = grasp.pose if isinstance(grasp, Grasp) else grasp
        g = self.gripper
        T_world_pregrasp = self.pregrasp_pose(T_world_grasp)
        g.reset(T_world_pregrasp)
        self.world.update_contacts()
        if g.in_contact():
            return Outcome.COLLISION_PREGRASP
        p = self.world.p

        def touches(step: int, state: tuple) -> bool:
            g.set_state(state, pose_only=True)
            if motion is not None:
                motion.place(step, poses_only=True)
            p.performCollisionDetection()
            return bool(p.getContactPoints(g.uid))

        key = (T_world_grasp.translation.tobytes(), T_world_grasp.rotation.as_quat().tobytes())
        if key in self._free_cache:
            checks, final, steps, T_world_tcp = self._free_cache[key]
            if any(touches(step, state) for step, state in checks):
                return Outcome.COLLISION_APPROACH
        else:
            # the hand's motion and the tests interleaved: a motion that touches something is
            # simulated only as far as the first contact (and not kept)
            if self._free_hand is None:
                self._free_hand = Gripper(World())
            run = self._free_hand.free_approach(T_world_pregrasp, T_world_grasp, stop=touches)
            if run is None:
                return Outcome.COLLISION_APPROACH
            if len(self._free_cache) >= 12:  # the yaws of a grasp point are tried together
                self._free_cache.clear()
            self._free_cache[key] = run
            checks, final, steps, T_world_tcp = run
        g.set_state(final)
        if motion is not None:
            motion.place(steps)
        g._hold(T_world_tcp * g.T_tcp_body)
        g.T_world_tcp = T_world_tcp.copy()
        return None

    #: how far (m) an object must be from the hand, from the fingers' way and from the
    #: objects of a grasp trial to be set aside for part of it (data generation only;
    #: :meth:`_close_and_lift`)
    ISOLATION_GAP = 0.01
    #: an object moving faster than this (norm of linear plus angular velocity) is never set
    #: aside while the fingers close
    ISOLATION_REST = 1e-3

    def _near(self, a: int, b: int, distance: float) -> bool:
        return bool(self.world.p.getClosestPoints(a, b, distance))

    def _set_aside(self, keep) -> dict[int, tuple]:
        """Move every object not in ``keep`` far apart and out of the way, at rest. Returns
        their states (pose and velocity) for :meth:`_bring_back`."""
        p = self.world.p
        saved = {}
        for i, u in enumerate(self.objects):
            if u not in keep:
                saved[u] = (*p.getBasePositionAndOrientation(u), *p.getBaseVelocity(u))
                p.resetBasePositionAndOrientation(u, [100.0 + 2.0 * i, 100.0, 100.0], [0.0, 0.0, 0.0, 1.0])
                p.resetBaseVelocity(u, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        return saved

    def _bring_back(self, saved: dict[int, tuple]) -> bool:
        """Put the objects :meth:`_set_aside` moved back as they were. False if one of the
        objects that stayed, or the hand, has come within half :attr:`ISOLATION_GAP` of
        where one of them is: then they might have touched."""
        p = self.world.p
        for u, (pos, orn, lin, ang) in saved.items():
            p.resetBasePositionAndOrientation(u, pos, orn)
            p.resetBaseVelocity(u, lin, ang)
        stayed = [self.gripper.uid, *(u for u in self.objects if u not in saved)]
        half = 0.5 * self.ISOLATION_GAP
        return not any(self._near(u, v, half) for u in saved for v in stayed)

    def _bystanders(self) -> set[int]:
        """The objects the closing fingers cannot reach: farther than :attr:`ISOLATION_GAP`
        from the hand with its fingers anywhere between open and shut, and from every other
        object that can be reached, and at rest (:attr:`ISOLATION_REST`)."""
        p = self.world.p
        g = self.gripper
        hand, gap = g.uid, self.ISOLATION_GAP
        part = set()
        for u in self.objects:
            lin, ang = p.getBaseVelocity(u)
            if np.linalg.norm(lin) + np.linalg.norm(ang) > self.ISOLATION_REST:
                part.add(u)
        # the fingers' way, tested at widths from open to shut, at most the gap apart
        fingers = [p.getJointState(hand, j)[:2] for j in (g.j1, g.j2)]
        half_width = 0.5 * g.max_opening_width
        for w in np.linspace(half_width, 0.0, int(np.ceil(half_width / gap)) + 1):
            for j in (g.j1, g.j2):
                p.resetJointState(hand, j, w)
            part.update(u for u in self.objects if u not in part and self._near(hand, u, gap))
        for j, (q, dq) in zip((g.j1, g.j2), fingers):
            p.resetJointState(hand, j, q, dq)
        front = list(part)
        while front:
            k = front.pop()
            for u in self.objects:
                if u not in part and self._near(k, u, gap):
                    part.add(u)
                    front.append(u)
        return set(self.objects) - part

    def _lift_alone(self, T_world_retreat: Transform) -> bool:
        """During the lift: if the hand touches one object only, that object touches nothing
        but the hand, and both are at least :attr:`ISOLATION_GAP` from every other object,
        set aside the other objects that the rest of the lift cannot reach (the hand and the
        object, moved along it in steps of the gap, stay farther than the gap from them).
        Returns whether it did."""
        p = self.world.p
        g = self.gripper
        hand, gap = g.uid, self.ISOLATION_GAP
        touching = {c[2] for c in p.getContactPoints(hand)}
        if len(touching) != 1:
            return False
        (held,) = touching
        if held not in self.objects or any(c[2] != hand for c in p.getContactPoints(held)):
            return False
        others = [u for u in self.objects if u != held]
        if any(self._near(held, u, gap) or self._near(hand, u, gap) for u in others):
            return False
        way = T_world_retreat.translation - g.T_world_tcp.translation
        n = int(np.ceil(np.linalg.norm(way) / gap))
        poses = {b: p.getBasePositionAndOrientation(b) for b in (hand, held)}
        in_way = set()
        for k in range(1, n + 1):
            for b, (pos, orn) in poses.items():
                p.resetBasePositionAndOrientation(b, (np.asarray(pos) + way * (k / n)).tolist(), orn)
            in_way.update(u for u in others if u not in in_way and (self._near(hand, u, gap) or self._near(held, u, gap)))
        for b, (pos, orn) in poses.items():
            p.resetBasePositionAndOrientation(b, pos, orn)
        self._set_aside(in_way | {held})
        return True

    def _close_and_lift(self, T_world_retreat: Transform, *, early_exit: bool, on_step, isolate: bool):
        """Close the fingers, then lift (:meth:`execute_grasp`). Returns (whether the
        fingers closed on something, the hand's contacts, the width) at the end.

        ``isolate`` (data generation) leaves out of the simulation what cannot take part:
        the objects the fingers cannot reach (:meth:`_bystanders`) while they close, and,
        once the hand holds one object clear of the others, the objects the rest of the lift
        cannot reach (:meth:`_lift_alone`). A step of the physics costs what the objects in
        it cost, so a trial costs what the objects it can reach cost. Returns None if an
        object left out during the close was reached after all (:meth:`_bring_back`): the
        caller runs the trial again without isolation."""
        g = self.gripper
        min_width = g.min_grasp_width
        abort_if = (lambda: g.read_width() <= min_width) if early_exit else None
        aside = self._set_aside(set(self.objects) - self._bystanders()) if isolate else {}
        self.isolation["closes"] += bool(aside)
        g.close(on_step=on_step, abort_if=abort_if)
        if aside and not self._bring_back(aside):
            return None
        closed_on_something = g.read_width() > min_width
        if early_exit and not closed_on_something:
            return False, [], g.read_width()
        lift_check = abort_if
        if isolate:
            alone = [False]

            def lift_check() -> bool:
                if not alone[0]:
                    alone[0] = self._lift_alone(T_world_retreat)
                    self.isolation["lifts_alone"] += alone[0]
                return abort_if is not None and abort_if()
        g.move_tcp_xyz(T_world_retreat, abort_on_contact=False, on_step=on_step, abort_if=lift_check)
        return closed_on_something, g.contacts(), g.read_width()

    def execute_grasp(
        self,
        grasp: Grasp | Transform,
        *,
        allow_contact: bool = True,
        remove: bool = True,
        record: bool = False,
        record_every: int = 8,
        early_exit: bool = False,
        kinematic_approach: bool = False,
        motion: SceneMotion | None = None,
        isolate_from: int | None = None,
    ) -> ExecutionResult:
        """Execute a grasp (a TCP pose) as the original did.

        The hand appears 5 cm back along the approach axis and moves in at 0.1 m/s in 2 mm
        steps, stopping on contact. With ``allow_contact`` (the benchmark) contacts there are
        allowed, as in the original; without it (data generation) a contact at the
        pre-grasp pose or on the approach fails at once. Then it closes for
        0.5 s, then lifts 10 cm along world z if the approach is more than 60 degrees from
        straight down, else retreats 10 cm along the approach. It succeeded if the fingers
        still touch something and are more than 10 % open. With ``remove`` the grasped
        object is removed and the scene settles (objects that left the workspace go too).

        ``early_exit`` (data generation) stops a trial as soon as its failure is certain:
        the fingers closed below 10 % of the opening, while closing or while lifting (they
        never open again). ``kinematic_approach`` (only with ``allow_contact=False``) tests
        the approach with :meth:`approach_collision` (with the scene's ``motion``) instead of
        stepping the scene: the same answer at a fraction of the cost. ``isolate_from``
        (data generation: a saved state the trial starts from, without ``allow_contact``,
        ``remove`` or ``record``) leaves the objects the trial cannot reach out of its close
        and lift (:meth:`_close_and_lift`); if one is neared after all, the trial runs again
        from that state in full.
        """
        T_world_grasp = grasp.pose if isinstance(grasp, Grasp) else grasp
        g = self.gripper
        T_world_pregrasp = self.pregrasp_pose(T_world_grasp)
        approach = T_world_grasp.rotation.as_matrix()[:, 2]
        angle = np.arccos(np.clip(np.dot(approach, [0.0, 0.0, -1.0]), -1.0, 1.0))
        if angle > np.pi / 3:
            T_world_retreat = Transform(Rotation.identity(), [0.0, 0.0, 0.1]) * T_world_grasp
        else:
            T_world_retreat = T_world_grasp * Transform(Rotation.identity(), [0.0, 0.0, -0.1])

        rec = None
        on_step = None
        t0 = self.world.sim_time
        if record:
            uids = list(self.objects)
            rec = Recording(self.world.dt * record_every, [self.objects[u].name for u in uids])
            counter = [0]

            def snap() -> None:
                T = g.tcp_pose()
                rec.gripper.append(T.to_list())
                rec.width.append(g.read_width())
                # a removed object (the one grasped, or one that fell off) is recorded as NaN
                rec.objects.append(np.array([self.world.get_pose(u).to_list() if u in self.objects
                                             else np.full(7, np.nan) for u in uids]).reshape(-1, 7))

            def on_step() -> None:
                counter[0] += 1
                if counter[0] % record_every == 0:
                    snap()

        def finish(success: bool, reason: str, width: float, removed: str | None = None) -> ExecutionResult:
            steps = int(round((self.world.sim_time - t0) / self.world.dt))
            if record:
                snap()
            g.park()
            if remove:
                self.remove_and_wait()
            return ExecutionResult(success, reason, width, removed, rec, steps)

        if kinematic_approach and not allow_contact and not record:
            blocked = self.approach_collision(T_world_grasp, motion)
            if blocked is not None:
                return finish(False, blocked, g.max_opening_width)
            pregrasp_contact = touched = False
        else:
            g.reset(T_world_pregrasp)
            self.world.update_contacts()
            if record:
                snap()
            pregrasp_contact = g.in_contact()
            if pregrasp_contact and not allow_contact:
                return finish(False, Outcome.COLLISION_PREGRASP, g.max_opening_width)
            touched = g.move_tcp_xyz(T_world_grasp, abort_on_contact=True, on_step=on_step)
            if touched and not allow_contact:
                return finish(False, Outcome.COLLISION_APPROACH, g.max_opening_width)
        isolate = isolate_from is not None and not allow_contact and not remove and not record
        result = self._close_and_lift(T_world_retreat, early_exit=early_exit, on_step=on_step, isolate=isolate)
        if result is None:  # an object set aside was reached after all: the whole trial again, in full
            self.isolation["run_again"] += 1
            self.world.restore_state(isolate_from)
            return self.execute_grasp(grasp, allow_contact=allow_contact, remove=remove, early_exit=early_exit,
                                      kinematic_approach=kinematic_approach, motion=motion)
        closed_on_something, contacts, width = result
        if early_exit and not closed_on_something:
            return finish(False, Outcome.NOTHING_GRASPED, g.max_opening_width)
        if contacts and width > g.min_grasp_width:
            removed = None
            if remove:
                for c in contacts:
                    if c.body_b in self.objects:
                        removed = self.objects[c.body_b].name
                        self._remove_object(c.body_b)
                        break
            return finish(True, Outcome.SUCCESS, width, removed)
        if pregrasp_contact:
            return finish(False, Outcome.COLLISION_PREGRASP, g.max_opening_width)
        if touched:
            return finish(False, Outcome.COLLISION_APPROACH, g.max_opening_width)
        reason = Outcome.SLIPPED if closed_on_something else Outcome.NOTHING_GRASPED
        return finish(False, reason, g.max_opening_width)


def _random_quat(rng: np.random.Generator) -> np.ndarray:
    """A uniformly random unit quaternion (xyzw) drawn from ``rng``."""
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def validate_scene(state: Any) -> list[dict[str, Any]]:
    """Check a scene dict; returns its objects with resolved paths and poses."""
    if not isinstance(state, dict):
        raise SceneError("a scene must be a JSON object")
    if state.get("format") != SCENE_FORMAT:
        raise SceneError(f"format: expected {SCENE_FORMAT!r}, got {state.get('format')!r}")
    objs = state.get("objects")
    if not isinstance(objs, list):
        raise SceneError("objects: expected a list")
    out = []
    for i, o in enumerate(objs):
        where = f"objects[{i}]"
        if not isinstance(o, dict):
            raise SceneError(f"{where}: expected an object")
        for key in ("urdf", "scale", "position", "orientation_xyzw"):
            if key not in o:
                raise SceneError(f"{where}.{key}: missing")
        path = _resolve(str(o["urdf"]))
        if not path.is_file():
            raise SceneError(f"{where}.urdf: file {path} not found")
        try:
            pos = np.asarray(o["position"], dtype=np.float64).reshape(3)
            q = np.asarray(o["orientation_xyzw"], dtype=np.float64).reshape(4)
            scale = float(o["scale"])
        except (TypeError, ValueError):
            raise SceneError(f"{where}: position, orientation_xyzw and scale must be numbers") from None
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(q)) and np.isfinite(scale)):
            raise SceneError(f"{where}: NaN or infinite value")
        if scale <= 0:
            raise SceneError(f"{where}.scale: must be positive")
        if abs(np.linalg.norm(q) - 1.0) > 1e-3:
            raise SceneError(f"{where}.orientation_xyzw: not a unit quaternion")
        out.append({"path": path, "scale": scale, "name": str(o.get("name", path.stem)),
                    "pose": Transform(Rotation.from_quat(q), pos)})
    return out
