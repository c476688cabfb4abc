"""One executed grasp as a record: the benchmark's attempt files and the app's failure browser.

An :class:`Attempt` is one line of a run's ``attempts.jsonl`` (:meth:`Attempt.to_json`):
round (None for the app's own attempts), attempt index in its round, success, reason (an
:class:`~vgn.sim.execution.Outcome` value), the finger width at the end (m), the object
removed, the executed grasp (:meth:`vgn.grasp.Grasp.to_dict`), the number of detections,
timings (ms), the scene before the attempt (a scene document, :mod:`vgn.sim.scene_file`)
and ``file``, its npz payload's path relative to the run directory (or None). Since record
version 2 (``record_version``; lines without it are version 1 and still read) also
``contacts``, the hand's contacts at the moments that decided the outcome
(:class:`~vgn.sim.execution.ContactRecord`), and ``close_width``, the finger opening when
the fingers stopped closing (m). Since version 3 the execution started from the world
rebuilt from ``scene`` with the grasp as recorded, so the record replays exactly
(:mod:`vgn.replay`).

The payload (:class:`AttemptPayload`, ``attempts/rRRRR_aAA.npz``): ``grid`` (1, 40, 40, 40)
float16, ``extrinsics`` (n, 4, 4) T_cam_world, the detections as ``positions`` (K, 3),
``orientations_xyzw`` (K, 4), ``widths`` (K,) in metres, ``qualities`` (K,), and
``executed`` (the index of the grasp run).
"""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from vgn.errors import VGNError
from vgn.geometry import Rotation, Transform
from vgn.grasp import Detections, Grasp
from vgn.words import plural

if TYPE_CHECKING:
    from vgn.sim.execution import ExecutionResult

__all__ = [
    "Attempt",
    "AttemptPayload",
    "AttemptError",
    "load_attempts",
    "attempt_file",
    "read_run",
    "compare_runs",
    "RunComparison",
    "RoundSideBySide",
]

#: the version of the attempts.jsonl lines written now (1: no contacts, no close_width;
#: 2: the execution started from the simulator as the scan left it, so a replay from the
#: record may differ; 3: from the world rebuilt from the record's scene, so it replays exactly)
RECORD_VERSION = 3
#: the first record version whose attempts a replay reproduces (:mod:`vgn.replay`)
REPLAYABLE_VERSION = 3
#: the fields every attempts.jsonl line has
REQUIRED = ("round", "attempt", "success", "reason", "grasp", "scene")


class AttemptError(VGNError):
    """An attempt record or payload that cannot be read; the message names the file."""


def attempt_file(round_index: int, attempt_index: int) -> str:
    """The payload's path in a run directory."""
    return f"attempts/r{round_index:04d}_a{attempt_index:02d}.npz"


@dataclass(frozen=True)
class AttemptPayload:
    """What the page needs to show an attempt as it was: the network's input grid, the
    cameras (T_cam_world) and the detections, with the index of the grasp executed."""

    grid: np.ndarray
    extrinsics: np.ndarray
    detections: Detections
    executed: int = 0

    def to_npz_bytes(self) -> bytes:
        det = self.detections
        buf = io.BytesIO()
        np.savez_compressed(
            buf,
            grid=np.asarray(self.grid).astype(np.float16),
            extrinsics=np.asarray(self.extrinsics, dtype=np.float32).reshape(-1, 4, 4),
            positions=det.positions.astype(np.float32),
            orientations_xyzw=np.array([g.pose.rotation.as_quat() for g in det], dtype=np.float32).reshape(
                -1, 4
            ),
            widths=np.array([g.width for g in det], dtype=np.float32),
            qualities=det.qualities.astype(np.float32),
            executed=np.array(self.executed),
        )
        return buf.getvalue()

    @classmethod
    def from_npz_bytes(cls, data: bytes, *, name: str = "attempt payload") -> AttemptPayload:
        try:
            with np.load(io.BytesIO(data), allow_pickle=False) as z:
                grasps = [
                    Grasp(Transform(Rotation.from_quat(q), p), float(w), float(s))
                    for p, q, w, s in zip(z["positions"], z["orientations_xyzw"], z["widths"], z["qualities"])
                ]
                return cls(z["grid"], z["extrinsics"], Detections(grasps, {}, {}), int(z["executed"]))
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
            raise AttemptError(
                f"{name}: not a readable attempt payload ({type(exc).__name__}: {exc})"
            ) from exc


@dataclass(frozen=True)
class Attempt:
    """One executed grasp (see the module's docstring). ``payload`` is held in memory (the
    app's attempts, a round's before they are written); ``run_dir`` is where ``file`` lies
    for an attempt read from a run (:func:`load_attempts`)."""

    round: int | None
    attempt: int
    success: bool
    reason: str
    width: float
    removed: str | None
    grasp: Grasp
    n_detections: int
    timings_ms: dict[str, float]
    scene: dict[str, Any]
    file: str | None = None
    payload: AttemptPayload | None = None
    run_dir: Path | None = None
    contacts: list[dict[str, Any]] | None = None  # ContactRecord.to_dict()s; None: not recorded
    close_width: float | None = None
    record_version: int = RECORD_VERSION
    #: who planned the grasp (:meth:`vgn.planners.GraspPlanner.identity`); None in older records
    planner: dict[str, Any] | None = None

    @classmethod
    def from_execution(
        cls,
        res: ExecutionResult,
        *,
        round: int | None,
        attempt: int,
        detections: Detections,
        executed: int,
        timings_ms: dict[str, float],
        scene: dict[str, Any],
        file: str | None = None,
        payload: AttemptPayload | None = None,
    ) -> Attempt:
        """The record of execution ``res`` of ``detections[executed]``, made on ``scene`` (the
        scene document before it): the one constructor of the benchmark's and the app's
        attempts."""
        return cls(
            round=round,
            attempt=attempt,
            success=bool(res.success),
            reason=res.reason,
            width=float(res.width),
            removed=res.removed,
            grasp=detections[executed],
            n_detections=len(detections),
            timings_ms=timings_ms,
            scene=scene,
            file=file,
            payload=payload,
            contacts=[c.to_dict() for c in res.contacts],
            close_width=res.close_width,
            planner=dict(detections.planner) or None,
        )

    @property
    def where(self) -> str:
        """ "round R, attempt A" (the app's own attempts: "attempt A")."""
        return (
            f"attempt {self.attempt}" if self.round is None else f"round {self.round}, attempt {self.attempt}"
        )

    def describe(self) -> str:
        """One line for a list of attempts: where, the outcome, and what the grasp was (its
        quality, the approach's angle from straight down, the opening, how many grasps the
        scan had, and the collision check's finding when it had one)."""
        approach = self.grasp.pose.rotation.as_matrix()[:, 2]
        tilt = float(np.degrees(np.arccos(np.clip(-approach[2], -1.0, 1.0))))
        parts = [
            f"q {self.grasp.quality:.2f}",
            f"{tilt:.0f}° from vertical",
            f"predicted width {1000 * self.grasp.width:.0f} mm",
            f"{plural(self.n_detections, 'grasp')} found",
        ]
        if self.removed:
            parts.append(f"removed {self.removed}")
        if self.grasp.collision:
            parts.append(f"check: {self.grasp.collision}")
        return f"{self.where}: {self.reason} · " + ", ".join(parts)

    def explain(self) -> list[str]:
        """Why it ended as it did, from the contacts recorded at the deciding moments (one
        line per phase), and the finger gap at the close beside the predicted width; an
        attempt of record version 1 says that it has no contacts."""
        if self.contacts is None:
            return ["no contacts recorded (a record from before record version 2)"]
        lines = []
        names = {"pregrasp": "at the pre-grasp pose", "approach": "where the approach stopped",
                 "close": "when the fingers stopped", "lift": "after the lift"}  # fmt: skip
        for phase in ("pregrasp", "approach", "close", "lift"):
            cs = [c for c in self.contacts if c["phase"] == phase]
            if not cs and phase not in ("close", "lift"):
                continue
            bodies = sorted({c["body"] for c in cs})
            what = (
                ", ".join(f"{b} ({plural(sum(c['body'] == b for c in cs), 'point')})" for b in bodies)
                or "nothing"
            )
            lines.append(f"{names[phase]}: the hand touched {what}")
        if self.close_width is not None:
            lines.append(
                f"finger gap at the close {1000 * self.close_width:.1f} mm (the opening when the fingers "
                f"stopped), predicted width {1000 * self.grasp.width:.1f} mm"
            )
        lines.append(self.verdict())
        return lines

    def verdict(self) -> str:
        """Why the outcome is what it is, from the rule that decides it
        (:class:`~vgn.sim.execution.GraspExecution`): held means the fingers still touch an
        object after the lift and are more than 10 % of the opening apart; a failure is named
        after the first thing that went wrong."""
        lifted = [c for c in self.contacts or [] if c["phase"] == "lift"]
        if self.success:
            what = f"`{self.removed}`" if self.removed else "an object"
            return f"held: after the lift the fingers still hold {what}, {1000 * self.width:.1f} mm apart"
        if self.contacts is None:
            after = "not held after the lift"
        elif lifted:
            after = (
                "not held: after the lift the hand still touches something, but the fingers are 10 % of the "
                "opening apart or less, which the rule counts as holding nothing (a part thinner than 8 mm, "
                "a rim or a handle, counts so too)"
            )
        else:
            after = "not held: after the lift the hand touches nothing"
        first = {
            "collision_pregrasp": "the open hand already touched something at the pre-grasp pose",
            "collision_approach": "the hand hit something on the way in, stopped there and closed",
            "slipped": "the fingers closed on something that did not stay between them on the lift",
            "nothing_grasped": "the fingers closed to 10 % of the opening or less (nothing between them, or "
            "something thinner than 8 mm)",
        }.get(self.reason, self.reason)
        return f"{after}; {self.reason}: {first}"

    def to_json(self) -> dict[str, Any]:
        """The attempts.jsonl line."""
        return {
            "round": self.round,
            "attempt": self.attempt,
            "success": bool(self.success),
            "reason": str(self.reason),
            "width": float(self.width),
            "removed": self.removed,
            "grasp": self.grasp.to_dict(),
            "n_detections": int(self.n_detections),
            "timings_ms": dict(self.timings_ms),
            "scene": self.scene,
            "file": self.file,
            "record_version": self.record_version,
            "contacts": self.contacts,
            "close_width": self.close_width,
            "planner": self.planner,
        }

    @classmethod
    def from_json(cls, rec: Any, *, run_dir: Path | None = None, where: str = "attempt") -> Attempt:
        """An attempt from its attempts.jsonl line; raises :class:`AttemptError` naming ``where``."""
        if not isinstance(rec, dict):
            raise AttemptError(f"{where}: an attempt record must be a JSON object")
        for key in REQUIRED:
            if key not in rec:
                raise AttemptError(f"{where}: attempt record has no {key!r}")
        try:
            grasp = Grasp.from_record(rec["grasp"])
        except (AttributeError, KeyError, TypeError, ValueError) as exc:
            raise AttemptError(
                f"{where}: grasp: expected position, orientation_xyzw and width ({exc})"
            ) from None
        return cls(
            rec["round"],
            int(rec["attempt"]),
            bool(rec["success"]),
            str(rec["reason"]),
            float(rec.get("width", 0.0)),
            rec.get("removed"),
            grasp,
            int(rec.get("n_detections", 0)),
            dict(rec.get("timings_ms") or {}),
            rec["scene"],
            rec.get("file"),
            None,
            run_dir,
            _contacts(rec.get("contacts"), where),
            None if rec.get("close_width") is None else float(rec["close_width"]),
            int(rec.get("record_version", 1)),
            rec.get("planner") if isinstance(rec.get("planner"), dict) else None,
        )

    def load_payload(self) -> AttemptPayload | None:
        """The payload: the one in memory, else the run directory's file; None if there is none."""
        if self.payload is not None:
            return self.payload
        if self.file is None or self.run_dir is None:
            return None
        path = self.run_dir / self.file
        if not path.is_file():
            return None
        return AttemptPayload.from_npz_bytes(path.read_bytes(), name=str(path))

    def written(self, file: str | None) -> Attempt:
        """This attempt as written to a run: its payload in ``file`` (None: not written)."""
        return replace(self, file=file, payload=None)


def _contacts(raw: Any, where: str) -> list[dict[str, Any]] | None:
    """A record's contacts, checked (None for version 1 records, which have none)."""
    if raw is None:
        return None
    if not isinstance(raw, list):
        raise AttemptError(f"{where}: contacts: expected a list")
    out = []
    for k, c in enumerate(raw):
        try:
            point, normal = [float(v) for v in c["point"]], [float(v) for v in c["normal"]]
            if len(point) != 3 or len(normal) != 3:
                raise ValueError("point and normal need 3 numbers")
            out.append(
                {"phase": str(c["phase"]), "body": str(c["body"]), "point": point, "normal": normal,
                 "force": float(c.get("force", 0.0))}
            )  # fmt: skip
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise AttemptError(
                f"{where}: contacts[{k}]: expected phase, body, point and normal ({exc})"
            ) from None
    return out


def load_attempts(run_dir: str | Path) -> list[Attempt]:
    """Read a benchmark directory's attempt records (raises :class:`AttemptError` naming the
    file and line)."""
    run_dir = Path(run_dir)
    path = run_dir / "attempts.jsonl"
    if not path.is_file():
        raise AttemptError(f"{run_dir}: not a benchmark run (no attempts.jsonl)")
    out = []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError as exc:
            raise AttemptError(f"{path}:{n}: not valid JSON ({exc})") from None
        out.append(Attempt.from_json(rec, run_dir=run_dir, where=f"{path}:{n}"))
    return out


def read_run(run_dir: str | Path) -> tuple[list[Attempt], dict | None]:
    """A benchmark run directory's attempts and its summary (None when it has no
    summary.json); raises :class:`AttemptError` naming the file."""
    run_dir = Path(run_dir)
    attempts = load_attempts(run_dir)
    s = run_dir / "summary.json"
    if not s.is_file():
        return attempts, None
    try:
        summary = json.loads(s.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise AttemptError(f"{s}: not a readable summary ({exc})") from None
    if not isinstance(summary, dict):
        raise AttemptError(f"{s}: not a readable summary (not a JSON object)")
    return attempts, summary


#: the settings two runs must share for their attempts to be compared one to one
SAME_SCENES = ("scene", "objects", "seed", "objects_per_round", "views")


@dataclass(frozen=True)
class RoundSideBySide:
    """One round of two runs: each run's outcomes (reasons, in attempt order) and how many of
    its first attempts started from the same scene in both (``same``; after that the runs'
    rounds have parted: an earlier attempt grasped differently)."""

    round: int | None
    a: list[str]
    b: list[str]
    same: int

    @property
    def differs(self) -> bool:
        """Whether the round went differently: other outcomes, or another number of attempts."""
        return self.a != self.b


@dataclass(frozen=True)
class RunComparison:
    """Two benchmark runs of the same scenes side by side (:func:`compare_runs`): their
    summaries and attempts, how many attempts were ``compared`` (both started from the same
    scene), those whose outcomes differ, as (round, attempt, index in a, index in b), and
    every round's outcomes in both (``rounds``)."""

    a: dict[str, Any]
    b: dict[str, Any]
    attempts_a: list[Attempt]
    attempts_b: list[Attempt]
    compared: int
    differ: list[tuple[int | None, int, int, int]]
    rounds: list[RoundSideBySide] = field(default_factory=list)


def compare_runs(a: str | Path, b: str | Path) -> RunComparison:
    """Two benchmark runs of the same scenes side by side: the attempts whose outcomes
    differ. Attempts are matched by round and attempt number, and compared only while both
    start from the same scene (the same objects at the same poses, to 0.1 mm and 1e-4 in
    each quaternion component): once a round's two runs grasp differently, its later
    attempts are not. Raises :class:`AttemptError` when a run cannot be read or the runs are
    not of the same scenes (the setting is named)."""
    att_a, sum_a = read_run(a)
    att_b, sum_b = read_run(b)
    if sum_a is None or sum_b is None:
        raise AttemptError(f"{a if sum_a is None else b}: no summary.json, so its scenes are unknown")
    ca, cb = sum_a.get("config") or {}, sum_b.get("config") or {}
    for k in SAME_SCENES:
        if ca.get(k) != cb.get(k):
            raise AttemptError(
                f"the runs are not of the same scenes: {k} is {ca.get(k)!r} in {a}, {cb.get(k)!r} in {b}"
            )
    index_b = {(x.round, x.attempt): j for j, x in enumerate(att_b)}
    differ, compared = [], 0
    for i, x in enumerate(att_a):
        j = index_b.get((x.round, x.attempt))
        if j is None or not _same_scene(x.scene, att_b[j].scene):
            continue
        compared += 1
        if att_b[j].reason != x.reason:
            differ.append((x.round, x.attempt, i, j))
    return RunComparison(sum_a, sum_b, att_a, att_b, compared, differ, _rounds_side_by_side(att_a, att_b))


def _rounds_side_by_side(att_a: list[Attempt], att_b: list[Attempt]) -> list[RoundSideBySide]:
    by_a: dict[int | None, list[Attempt]] = {}
    by_b: dict[int | None, list[Attempt]] = {}
    for att, by in ((att_a, by_a), (att_b, by_b)):
        for x in att:
            by.setdefault(x.round, []).append(x)
    out = []
    for r in sorted(set(by_a) | set(by_b), key=lambda r: -1 if r is None else r):
        xa, xb = by_a.get(r, []), by_b.get(r, [])
        same = 0
        while same < min(len(xa), len(xb)) and _same_scene(xa[same].scene, xb[same].scene):
            same += 1
        out.append(RoundSideBySide(r, [x.reason for x in xa], [x.reason for x in xb], same))
    return out


def _same_scene(a: dict[str, Any], b: dict[str, Any], tol: float = 1e-4) -> bool:
    """Whether two scene documents hold the same objects (URDF files) at the same poses:
    positions within ``tol`` m, orientations' quaternions within ``tol`` per component (up to
    the quaternion's sign)."""
    oa, ob = a.get("objects") or [], b.get("objects") or []
    if len(oa) != len(ob):
        return False
    for x, y in zip(oa, ob):
        if x.get("urdf") != y.get("urdf"):
            return False
        if not np.allclose(x.get("position", 0.0), y.get("position", 0.0), atol=tol):
            return False
        qx = np.asarray(x.get("orientation_xyzw", (0.0, 0.0, 0.0, 1.0)), dtype=float)
        qy = np.asarray(y.get("orientation_xyzw", (0.0, 0.0, 0.0, 1.0)), dtype=float)
        if not (np.allclose(qx, qy, atol=tol) or np.allclose(qx, -qy, atol=tol)):
            return False
    return True
