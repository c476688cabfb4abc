"""Grasp execution in a :class:`~vgn.sim.scene.ClutterSim`, as the original VGN did it, and
the fixed taxonomy of its outcomes.

A grasp is a TCP pose in the world frame (z the approach, y the closing direction). The
open hand appears 5 cm back along the approach (:func:`pregrasp_pose`), moves in at
0.1 m/s in 2 mm steps, stopping on contact, closes for 0.5 s, then lifts 10 cm
(:func:`retreat_pose`). It succeeded if the fingers still touch something and are more
than 10 % open. Semantics: ../shared/docs/FACTS.md.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum
from typing import TYPE_CHECKING, Protocol

import numpy as np

from vgn.geometry import Rotation, Transform
from vgn.grasp import Grasp

if TYPE_CHECKING:
    from vgn.sim.scene import ClutterSim

__all__ = [
    "Outcome",
    "FAILURE_REASONS",
    "Recording",
    "ExecutionResult",
    "ContactRecord",
    "CloseHooks",
    "execute_grasp",
    "pregrasp_pose",
    "retreat_pose",
]


class Outcome(StrEnum):
    """The fixed taxonomy of grasp outcomes (their values are what files hold). A failure
    names the first thing that went wrong: a contact at the pre-grasp pose, then a contact
    on the approach, then the fingers closing on nothing, then the object slipping while
    lifting."""

    SUCCESS = "success"
    COLLISION_PREGRASP = "collision_pregrasp"  # the open hand already touches something 5 cm back
    COLLISION_APPROACH = "collision_approach"  # contact while moving in (a failure when generating data)
    NOTHING_GRASPED = "nothing_grasped"  # the fingers closed on nothing
    SLIPPED = "slipped"  # something was between the fingers, but not after lifting


FAILURE_REASONS = (
    Outcome.COLLISION_PREGRASP,
    Outcome.COLLISION_APPROACH,
    Outcome.NOTHING_GRASPED,
    Outcome.SLIPPED,
)


@dataclass
class Recording:
    """Motion of one grasp trial, sampled every ``dt`` seconds of simulated time.

    ``gripper`` (F, 7) TCP poses [qx, qy, qz, qw, x, y, z]; ``width`` (F,) finger opening in
    metres; ``objects`` (F, K, 7) base poses of the bodies named ``object_names`` (NaN once
    a body is gone).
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
            "objects": np.asarray(self.objects, dtype=np.float32).reshape(
                len(self.gripper), len(self.object_names), 7
            ),
        }


@dataclass(frozen=True)
class ContactRecord:
    """A contact of the hand at a moment that decides the outcome (``phase``: "pregrasp"
    (the open hand, 5 cm back), "approach" (where the move in stopped), "close" (the fingers
    stopped), "lift" (the end of the lift)): the body touched (its object name, or
    "table"), the point on it (world frame, m), the contact normal on it (pointing at the
    hand) and the normal force (N)."""

    phase: str
    body: str
    point: tuple[float, float, float]
    normal: tuple[float, float, float]
    force: float

    def to_dict(self) -> dict:
        return {
            "phase": self.phase,
            "body": self.body,
            "point": list(self.point),
            "normal": list(self.normal),
            "force": self.force,
        }


@dataclass
class ExecutionResult:
    """What a grasp trial did: whether it succeeded and why not (``reason``), the finger
    opening at the end (m; the maximum opening when it failed), the name of the object it
    removed, its recorded motion, the physics steps it took, and (the benchmark's and the
    app's executions, which allow contacts) the hand's contacts at the moments that decide
    the outcome and the finger opening when the fingers stopped closing (``close_width``, m)."""

    success: bool
    reason: Outcome
    width: float
    removed: str | None = None
    recording: Recording | None = None
    steps: int = 0
    contacts: list[ContactRecord] = field(default_factory=list)
    close_width: float | None = None


class CloseHooks(Protocol):
    """What data generation changes in a trial's close and lift (see
    :mod:`vgn.data.trials`): called before the fingers close, after they stopped, and after
    every waypoint of the lift. A hook may raise to abandon the trial."""

    def before_close(self) -> None: ...

    def after_close(self) -> None: ...

    def during_lift(self, T_world_retreat: Transform) -> None: ...


def pregrasp_pose(T_world_grasp: Transform) -> Transform:
    """Where the open hand appears: 5 cm back along the grasp's approach axis."""
    return T_world_grasp * Transform(Rotation.identity(), [0.0, 0.0, -0.05])


def retreat_pose(T_world_grasp: Transform) -> Transform:
    """Where the lift ends: 10 cm up along world z if the approach is more than 60 degrees
    from straight down, else 10 cm back along the approach."""
    approach = T_world_grasp.rotation.as_matrix()[:, 2]
    angle = np.arccos(np.clip(np.dot(approach, [0.0, 0.0, -1.0]), -1.0, 1.0))
    if angle > np.pi / 3:
        return Transform(Rotation.identity(), [0.0, 0.0, 0.1]) * T_world_grasp
    return T_world_grasp * Transform(Rotation.identity(), [0.0, 0.0, -0.1])


def execute_grasp(
    sim: ClutterSim,
    grasp: Grasp | Transform,
    *,
    allow_contact: bool = True,
    remove: bool = True,
    record: bool = False,
    record_every: int = 8,
    early_exit: bool = False,
    approach: Callable[[Transform], Outcome | None] | None = None,
    hooks: CloseHooks | None = None,
) -> ExecutionResult:
    """Execute a grasp (a TCP pose) in ``sim`` as the original did.

    With ``allow_contact`` (the benchmark) contacts on the approach are allowed, as in the
    original; without it (data generation) a contact at the pre-grasp pose or on the
    approach fails at once. With ``remove`` the grasped object is removed and the scene
    settles (objects that left the workspace go too). ``record`` samples the motion every
    ``record_every`` physics steps.

    Data generation's variants (:mod:`vgn.data.trials`): ``early_exit`` stops a trial as
    soon as its failure is certain (the fingers closed below 10 % of the opening, while
    closing or lifting: they never open again); ``approach`` (only without
    ``allow_contact`` and ``record``) replaces the simulated move in: it returns the
    reason the approach fails, or None with the hand and the scene where the move in
    leaves them; ``hooks`` change the close and lift (:class:`CloseHooks`).
    """
    T_world_grasp = grasp.pose if isinstance(grasp, Grasp) else grasp
    g = sim.gripper
    world = sim.world
    T_world_pregrasp = pregrasp_pose(T_world_grasp)
    T_world_retreat = retreat_pose(T_world_grasp)
    if approach is not None and (allow_contact or record):
        raise ValueError(
            "a replaced approach is data generation's: it needs allow_contact=False, record=False"
        )

    rec = None
    on_step = None
    t0 = world.sim_time
    if record:
        uids = list(sim.objects)
        rec = Recording(world.dt * record_every, [sim.objects[u].name for u in uids])
        counter = [0]

        def snap() -> None:
            rec.gripper.append(g.tcp_pose().to_list())
            rec.width.append(g.read_width())
            # a removed object (the one grasped, or one that fell off) is recorded as NaN
            rec.objects.append(
                np.array(
                    [world.get_pose(u).to_list() if u in sim.objects else np.full(7, np.nan) for u in uids]
                ).reshape(-1, 7)
            )

        def on_step() -> None:
            counter[0] += 1
            if counter[0] % record_every == 0:
                snap()

    contacts: list[ContactRecord] = []
    close_width: list[float] = []

    def note_contacts(phase: str) -> None:
        """Keep the hand's contacts now (only where contacts are allowed: not in data generation)."""
        if not allow_contact:
            return
        for c in g.contacts():
            body = (
                "table"
                if c.body_b == sim.table.uid
                else (sim.objects[c.body_b].name if c.body_b in sim.objects else f"body {c.body_b}")
            )
            contacts.append(
                ContactRecord(
                    phase,
                    body,
                    tuple(float(v) for v in c.point),  # type: ignore[arg-type]
                    tuple(float(v) for v in c.normal),  # type: ignore[arg-type]
                    float(c.force),
                )
            )

    def finish(success: bool, reason: Outcome, width: float, removed: str | None = None) -> ExecutionResult:
        steps = int(round((world.sim_time - t0) / world.dt))
        if record:
            snap()
        g.park()
        if remove:
            sim.remove_and_wait()
        return ExecutionResult(
            success, reason, width, removed, rec, steps, contacts, close_width[0] if close_width else None
        )

    if approach is not None:
        blocked = approach(T_world_grasp)
        if blocked is not None:
            return finish(False, blocked, g.max_opening_width)
        pregrasp_contact = touched = False
    else:
        g.reset(T_world_pregrasp)
        world.update_contacts()
        if record:
            snap()
        pregrasp_contact = g.in_contact()
        if pregrasp_contact:
            note_contacts("pregrasp")
        if pregrasp_contact and not allow_contact:
            return finish(False, Outcome.COLLISION_PREGRASP, g.max_opening_width)
        touched = g.move_tcp_xyz(T_world_grasp, abort_on_contact=True, on_step=on_step)
        if touched:
            note_contacts("approach")
        if touched and not allow_contact:
            return finish(False, Outcome.COLLISION_APPROACH, g.max_opening_width)

    # close, then lift
    min_width = g.min_grasp_width
    abort_if = (lambda: g.read_width() <= min_width) if early_exit else None
    if hooks is not None:
        hooks.before_close()
    g.close(on_step=on_step, abort_if=abort_if)
    if allow_contact:
        close_width.append(g.read_width())
        note_contacts("close")
    if hooks is not None:
        hooks.after_close()
    closed_on_something = g.read_width() > min_width
    if early_exit and not closed_on_something:
        return finish(False, Outcome.NOTHING_GRASPED, g.max_opening_width)
    lift_check = abort_if
    if hooks is not None:

        def lift_check() -> bool:
            hooks.during_lift(T_world_retreat)
            return abort_if is not None and abort_if()

    g.move_tcp_xyz(T_world_retreat, abort_on_contact=False, on_step=on_step, abort_if=lift_check)
    held, width = g.contacts(), g.read_width()
    note_contacts("lift")

    if held and width > min_width:
        removed = None
        if remove:
            for c in held:
                if c.body_b in sim.objects:
                    removed = sim.objects[c.body_b].name
                    sim.remove_object(c.body_b)
                    break
        return finish(True, Outcome.SUCCESS, width, removed)
    if pregrasp_contact:
        return finish(False, Outcome.COLLISION_PREGRASP, g.max_opening_width)
    if touched:
        return finish(False, Outcome.COLLISION_APPROACH, g.max_opening_width)
    reason = Outcome.SLIPPED if closed_on_something else Outcome.NOTHING_GRASPED
    return finish(False, reason, g.max_opening_width)
