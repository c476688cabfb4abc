"""The app's state, headless: what is on screen and what the buttons do.

One :class:`Session` is shared by every browser tab connected to the server (they all
see and drive the same scene). Every public method takes ``self.lock``; long operations
(scans, executions, rounds) also set ``self.busy`` so that the GUI disables the buttons
that would clash, while the sliders (which only redo post-processing) stay responsive.

Everything here calls the library (vgn.*); nothing is computed that the library cannot
compute headless.
"""

from __future__ import annotations

import contextlib
import json
import threading
import time
from collections import Counter, deque
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, cast

import numpy as np
import pybullet_data

from vgn.antipodal import AntipodalPlanner
from vgn.attempts import Attempt, AttemptError, AttemptPayload, compare_runs, read_run
from vgn.benchmark import PLANNERS, ROUND_ENDS, BenchmarkConfig, round_end, run_round
from vgn.camera import circle_views
from vgn.detection import DetectionOptions, DetectionParams, Detector
from vgn.errors import VGNError
from vgn.geometry import Transform
from vgn.grasp import Detections, Grasp, detections_to_dict, match_grasps
from vgn.network import CheckpointError, ConvNet, load_network
from vgn.observation import Observation, ObservationError, load_observation
from vgn.paths import SCENES_DIR
from vgn.sim.execution import ExecutionResult, execute_grasp
from vgn.sim.objects import ObjectSetError, get_object_set
from vgn.sim.scene import SCENE_KINDS, ClutterSim, SceneKind
from vgn.sim.scene_file import SceneError, validate_scene
from vgn.tsdf import FusedGrid, fuse_grid, fuse_surface

__all__ = ["Session", "AppError", "MAX_ATTEMPTS"]

#: attempts kept in memory (oldest dropped), so a long session does not grow without bound
MAX_ATTEMPTS = 300
MAX_UPLOAD_BYTES = 64 * 1024 * 1024


class AppError(VGNError):
    """A user-facing error: the message is shown in a notification."""


@dataclass
class View:
    """What the page shows of the current scan."""

    grid: np.ndarray | None = None  # (1, 40, 40, 40)
    cloud: np.ndarray | None = None  # (P, 3) surface points (120^3 fusion)
    extrinsics: list[Transform] = field(default_factory=list)
    size: float = 0.3
    integration_ms: float = 0.0
    render_ms: float = 0.0
    source: str = ""
    scene: dict | None = None  # the scene document scanned (simulated scenes)
    depth: np.ndarray | None = None  # (n, H, W) the scan's depth images, metres


@dataclass
class _Undo:
    """What undoing the last execution puts back."""

    scene: dict
    round_stats: Counter[str]
    outcomes: Counter[str]
    failures: int
    detect_seed: int  # the random strategy's seed of the scan before the execution
    attempt: Attempt | None = None


def _seed_text(seed: int | None) -> str:
    return "seed unknown (a loaded scene)" if seed is None else f"seed {seed}"


def _failures_at_end(attempts: Sequence[Attempt]) -> int:
    """How many of the last attempts failed in a row."""
    n = 0
    for a in reversed(attempts):
        if a.success:
            break
        n += 1
    return n


class Session:
    """Args:
    checkpoints: checkpoint files offered in the picker (the first that loads is used).
    scene, objects, n_objects, seed: the first simulated scene.
    roots: folders the server may read (run directories, data root); uploads aside,
        nothing outside them is read.
    n_views: views per scan.
    """

    def __init__(
        self,
        *,
        checkpoints: Sequence[str | Path] = (),
        scene: str = "pile",
        objects: str = "blocks",
        n_objects: int = 5,
        seed: int = 0,
        roots: Sequence[str | Path] = (),
        n_views: int = 6,
    ) -> None:
        self.lock = threading.RLock()  # the state the page shows
        self.sim_lock = threading.RLock()  # the simulator; always taken before self.lock
        self.busy: str | None = None
        self.roots = [Path(r).resolve() for r in roots]
        self.checkpoints = [Path(c) for c in checkpoints]
        self.net: ConvNet | None = None
        self.checkpoint: Path | None = None
        self.checkpoint_error: str | None = None
        self.params = DetectionParams()
        #: who proposes grasps: "vgn" (the network, with self.params) or "antipodal"
        self.planner = "vgn"
        self.detector: Detector | None = None
        self.detections = Detections()
        #: the attempt whose explanation (contacts, finger gap) the page shows: the last one
        #: executed here, or the one opened from the failure browser; None on a new scene
        self.explained: Attempt | None = None
        #: a second checkpoint detecting on the same scan with the same settings (compare)
        self.compare_checkpoint: Path | None = None
        self.compare_detector: Detector | None = None
        self.compare_detections = Detections()
        self.selected: int | None = None
        self.view = View()
        self.sim: ClutterSim | None = None
        self.kind, self.objects_name, self.n_objects, self.seed = scene, str(objects), n_objects, seed
        self.n_views = n_views
        self.mode = "sim"  # or "observation"
        self.last_result: ExecutionResult | None = None
        self.state_before_execute: dict | None = None
        self.attempts: deque[Attempt] = deque(maxlen=MAX_ATTEMPTS)
        self.run_summary: dict | None = None
        self.run_dir: Path | None = None  # the benchmark run whose attempts are browsed
        #: the browsed run beside another of the same scenes (compare_with_run), or None
        self.run_comparison: dict | None = None
        #: problems found while starting (an unusable --checkpoint, --objects or --run): the
        #: status shows them until the server stops
        self.problems: list[str] = []
        self.rounds_summary: dict | None = None  # the metrics of the last Run rounds
        #: the seed the next Run rounds uses (round r: SeedSequence([seed, r]), as vgn
        #: benchmark --seed); each run advances it by one, so runs do not repeat
        self.rounds_seed = int(seed)
        self._undo: _Undo | None = None
        #: counts the scenes shown (a new, loaded or opened one; not a rescan or an undo):
        #: the page frames its camera on each new one
        self.scene_serial = 0
        #: the folders object files may come from: our object sets, pybullet_data's, the
        #: folders the server may read, and the --objects folder when it is one
        self.object_dirs = [SCENES_DIR, Path(pybullet_data.getDataPath()), *self.roots]
        if Path(str(objects)).expanduser().is_dir():
            self.object_dirs.append(Path(str(objects)).expanduser().resolve())
        self.round_stats: Counter[str] = Counter()
        self.outcomes: Counter[str] = Counter()
        self._failures_in_row = 0
        self._detect_rng_seed = 0
        for c in self.checkpoints:
            try:
                self.set_checkpoint(c)
                break
            except AppError as exc:
                self.checkpoint_error = str(exc)

    def close(self) -> None:
        """Close the simulator (the session cannot simulate afterwards)."""
        with self._both():
            if self.sim is not None:
                self.sim.close()
                self.sim = None

    # helpers ------------------------------------------------------------------------------
    @contextlib.contextmanager
    def _both(self):
        with self.sim_lock, self.lock:
            yield

    def _check_path(self, path: str | Path) -> Path:
        p = Path(path).expanduser().resolve()
        if not any(p == r or r in p.parents for r in self.roots):
            allowed = (
                ", ".join(str(r) for r in self.roots) or "none (start vgn-app with --run or --data-root)"
            )
            raise AppError(f"{path}: outside the folders this server may read ({allowed})")
        return p

    # checkpoint ---------------------------------------------------------------------------
    def set_checkpoint(self, path: str | Path) -> None:
        with self.lock:
            try:
                net = load_network(path, device="auto")
            except CheckpointError as exc:
                raise AppError(str(exc)) from None
            self.net, self.checkpoint, self.checkpoint_error = net, Path(path), None
            self.detector = Detector(net, self.params)
            if self.view.grid is not None:
                self._detect()

    @property
    def checkpoint_sha256(self) -> str | None:
        return None if self.net is None else self.net.metadata.get("sha256")

    # scenes -------------------------------------------------------------------------------
    def _sim_for(self, kind: str, objects: str) -> ClutterSim:
        """A simulator for scenes of ``kind`` and object set ``objects``: the current one if
        it fits, else a new one, not yet installed (:meth:`_install`), so that a scene that
        fails to load in it leaves the session as it was."""
        if kind not in SCENE_KINDS:
            raise AppError(f"unknown scene kind {kind!r}")
        try:
            object_set = get_object_set(objects)
        except ObjectSetError as exc:
            raise AppError(str(exc)) from None
        if self.sim is not None and self.sim.kind == kind and self.sim.object_set.name == object_set.name:
            return self.sim
        return ClutterSim(cast(SceneKind, kind), object_set)

    def _install(self, sim: ClutterSim, objects: str) -> ClutterSim:
        if sim is not self.sim:
            if self.sim is not None:
                self.sim.close()
            self.sim = sim
        self.kind, self.objects_name = sim.kind, objects
        return sim

    def _ensure_sim(self, kind: str, objects: str) -> ClutterSim:
        """The simulator for scenes of ``kind`` and object set ``objects``, installed (made
        anew when either changes)."""
        return self._install(self._sim_for(kind, objects), objects)

    def _set_scene(self, kind: str, objects: str, state: dict, *, name: str) -> ClutterSim:
        """Rebuild the scene document ``state`` (validated, object files only from
        :attr:`object_dirs`) and install its simulator; on any problem an :class:`AppError`
        naming it, and the session as it was."""
        sim = self._sim_for(kind, objects)
        try:
            sim.set_state(state, allowed_dirs=self.object_dirs)
        except SceneError as exc:
            if sim is not self.sim:
                sim.close()
            raise AppError(f"{name}: {exc}") from None
        return self._install(sim, objects)

    def _require_sim(self) -> ClutterSim:
        if self.sim is None or self.mode != "sim":
            raise AppError("this needs a simulated scene")
        return self.sim

    def new_scene(
        self,
        *,
        kind: str | None = None,
        objects: str | None = None,
        n_objects: int | None = None,
        seed: int | None = None,
    ) -> None:
        """Simulate a new scene, scan it and detect grasps."""
        with self._both():
            kind = kind or self.kind
            objects = str(objects or self.objects_name)
            n = int(n_objects or self.n_objects)
            if n < 1 or n > 20:
                raise AppError(f"object count must be between 1 and 20, got {n}")
            sim = self._ensure_sim(kind, objects)
            self.n_objects = n
            self.seed = int(self.seed + 1 if seed is None else seed)
            sim.reset(n, np.random.default_rng(self.seed), seed=self.seed)
            self.scene_serial += 1
            self.explained = None
            self.mode = "sim"
            self.last_result, self._undo = None, None  # nothing on this scene to undo
            self.round_stats = Counter(placed=sim.num_objects)
            self._failures_in_row = 0
            self.scan()

    def load_scene(self, data: bytes | str | Path, *, name: str = "upload") -> None:
        """Load a saved scene (JSON bytes from an upload, or a path under the roots)."""
        with self._both():
            if isinstance(data, (str, Path)):
                path = self._check_path(data)
                try:
                    data = path.read_bytes()
                except OSError as exc:
                    raise AppError(f"{path}: cannot read ({exc})") from None
                name = str(path)
            try:
                state = json.loads(data.decode("utf-8"))
                validate_scene(state, allowed_dirs=self.object_dirs)
            except (UnicodeDecodeError, json.JSONDecodeError) as exc:
                raise AppError(f"{name}: not a JSON scene file ({exc})") from None
            except SceneError as exc:
                raise AppError(f"{name}: {exc}") from None
            kind = state.get("kind", self.kind) if state.get("kind") in SCENE_KINDS else self.kind
            objects = state.get("object_set") or self.objects_name
            try:
                get_object_set(objects)
            except ObjectSetError:
                objects = self.objects_name  # the scene lists its own URDF files; the set only names it
            sim = self._set_scene(kind, objects, state, name=name)
            self.scene_serial += 1
            self.explained = None
            self.mode = "sim"
            self.last_result = None
            self._undo = None
            self.round_stats = Counter(placed=sim.num_objects)
            self._failures_in_row = 0
            self.scan()

    def export_scene(self) -> bytes:
        with self.lock:
            if self.sim is None or self.mode != "sim":
                raise AppError("no simulated scene to export")
            return json.dumps(self.sim.get_state(), indent=2).encode()

    # observations -----------------------------------------------------------------------------
    def load_observation(self, data: bytes | str | Path, *, name: str = "upload.npz") -> None:
        """Detect on a recorded observation (the ``vgn detect`` format or an original raw
        scene). Execution is off for observations (there is nothing to simulate)."""
        with self.lock:
            if isinstance(data, (str, Path)):
                path = self._check_path(data)
                try:
                    obs = load_observation(path)
                except ObservationError as exc:
                    raise AppError(str(exc)) from None
                self._show_observation(obs, str(path))
                return
            if len(data) > MAX_UPLOAD_BYTES:
                raise AppError(f"{name}: upload too large ({len(data)} bytes)")
            import tempfile

            with tempfile.TemporaryDirectory(prefix="vgn-upload-") as tmpdir:
                path = Path(tmpdir) / "observation.npz"
                path.write_bytes(data)
                try:
                    obs = load_observation(path)
                except ObservationError as exc:
                    raise AppError(str(exc).replace(str(path), name)) from None
            self._show_observation(obs, name)

    def _show_observation(self, obs: Observation, source: str) -> None:
        fused = fuse_grid(obs.depth_imgs, obs.intrinsic, obs.extrinsics, size=obs.size)
        cloud, _ = fuse_surface(obs.depth_imgs, obs.intrinsic, obs.extrinsics, size=obs.size)
        self.view = View(
            fused.grid,
            cloud,
            list(obs.extrinsics),
            obs.size,
            fused.integration_ms,
            0.0,
            source,
            depth=np.asarray(obs.depth_imgs, np.float32),
        )
        self.mode = "observation"
        self.scene_serial += 1
        self.explained = None
        self.last_result, self._undo = None, None
        self._detect()

    # sensing --------------------------------------------------------------------------------
    def scan(self, n_views: int | None = None) -> None:
        """Render the views on the benchmark circle, fuse them, and detect."""
        with self._both():
            if self.sim is None or self.mode != "sim":
                raise AppError("scanning needs a simulated scene")
            if n_views is not None:
                if not 1 <= int(n_views) <= 12:
                    raise AppError(f"views must be between 1 and 12, got {n_views}")
                self.n_views = int(n_views)
            t = time.perf_counter()
            views = circle_views(self.sim.size, self.n_views)
            depth = self.sim.render(views)
            render_ms = (time.perf_counter() - t) * 1000
            fused = fuse_grid(depth, self.sim.intrinsic, views, size=self.sim.size)
            cloud, _ = fuse_surface(depth, self.sim.intrinsic, views, size=self.sim.size)
            scene = self.sim.get_state()
            self.view = View(
                fused.grid,
                cloud,
                views,
                self.sim.size,
                fused.integration_ms,
                render_ms,
                f"simulated {self.kind} / {self.objects_name}, {_seed_text(self.sim.seed)}",
                scene,
                np.asarray(depth, np.float32),
            )
            self._detect_rng_seed += 1
            self._detect()

    # detection ----------------------------------------------------------------------------------
    def _detect(self) -> None:
        self.selected = None
        planner = self._planner()
        if planner is None or self.view.grid is None:
            self.detections = Detections()
        else:
            fused = FusedGrid(self.view.grid, self.view.size, self.view.integration_ms)
            self.detections = planner.detect_fused(
                fused, rng=np.random.default_rng(self._detect_rng_seed), params=self.params
            )
        self._detect_compare()

    def set_compare_checkpoint(self, path: str | Path | None) -> None:
        """Detect on every scan with a second checkpoint too (None: stop comparing); its
        grasps are :attr:`compare_detections`, made with the same settings and seed."""
        with self.lock:
            if path is None:
                self.compare_checkpoint, self.compare_detector = None, None
                self.compare_detections = Detections()
                return
            try:
                net = load_network(path, device="auto")
            except CheckpointError as exc:
                raise AppError(str(exc)) from None
            self.compare_checkpoint, self.compare_detector = Path(path), Detector(net, self.params)
            self._detect_compare()

    def _detect_compare(self) -> None:
        if self.compare_detector is None or self.view.grid is None or self.planner != "vgn":
            self.compare_detections = Detections()
            return
        fused = FusedGrid(self.view.grid, self.view.size, self.view.integration_ms)
        self.compare_detections = self.compare_detector.detect_fused(
            fused, rng=np.random.default_rng(self._detect_rng_seed), params=self.params
        )

    def comparison(self) -> dict:
        """The two checkpoints' grasps on this scan: counts, and which grasps only one has
        (:func:`vgn.grasp.match_grasps`)."""
        with self.lock:
            pairs, only_a, only_b = match_grasps(self.detections, self.compare_detections)
            return {
                "a": len(self.detections),
                "b": len(self.compare_detections),
                "both": len(pairs),
                "only_a": only_a,
                "only_b": only_b,
            }

    def _planner(self) -> Detector | AntipodalPlanner | None:
        """What detects grasps now (None: the vgn planner without a checkpoint)."""
        return AntipodalPlanner() if self.planner == "antipodal" else self.detector

    def set_planner(self, name: str) -> None:
        """Detect with the network ("vgn") or the geometric baseline ("antipodal"); the scan
        shown is detected again."""
        if name not in PLANNERS:
            raise AppError(f"unknown planner {name!r}: expected one of {PLANNERS}")
        with self.lock:
            self.planner = name
            if self.view.grid is not None:
                self._detect()

    def set_params(self, **changes: Any) -> float:
        """Change the network planner's detection parameters (:class:`DetectionParams`: threshold,
        sigma, nms_size, strategy, top_k, collision, border, floor, tta); only the
        post-processing runs again (the network too for another ``tta``). Returns the
        server-side time in ms."""
        t = time.perf_counter()
        with self.lock:
            try:
                params = replace(self.params, **changes)
            except (TypeError, ValueError) as exc:
                raise AppError(f"bad detection parameter: {exc}") from None
            self.params = params
            if self.planner == "vgn" and self.detector is not None and self.detector.volumes is not None:
                self.detections = self.detector.redetect(
                    params, rng=np.random.default_rng(self._detect_rng_seed)
                )
                self.selected = None
            if self.compare_detector is not None and self.compare_detector.volumes is not None:
                self.compare_detections = self.compare_detector.redetect(
                    params, rng=np.random.default_rng(self._detect_rng_seed)
                )
        return (time.perf_counter() - t) * 1000

    def select(self, index: int | None) -> Grasp | None:
        with self.lock:
            if index is None:
                self.selected = None
            elif not 0 <= index < len(self.detections):
                raise AppError(f"no grasp {index} (there are {len(self.detections)})")
            else:
                self.selected = int(index)
            return None if self.selected is None else self.detections[self.selected]

    # execution ------------------------------------------------------------------------------------
    def execute(self, index: int | None = None, *, record: bool = True) -> ExecutionResult:
        """Execute a grasp (default: the selected one) in the current scene; the scene goes
        on (the grasped object is gone) and is scanned again."""
        with self._both():
            if self.mode != "sim" or self.sim is None:
                raise AppError("grasps can only be executed in a simulated scene")
            index = self.selected if index is None else index
            if index is None:
                raise AppError("select a grasp first")
            if not 0 <= index < len(self.detections):
                raise AppError(f"no grasp {index}")
            return self._execute(index, record=record)

    def _execute(self, index: int, *, record: bool) -> ExecutionResult:
        grasp = self.detections[index]
        sim = self._require_sim()
        self.state_before_execute = sim.get_state()
        before = self.state_before_execute
        t = time.perf_counter()
        res = execute_grasp(sim, grasp, allow_contact=True, remove=True, record=record)
        exec_ms = (time.perf_counter() - t) * 1000
        self._undo = _Undo(
            before,
            Counter(self.round_stats),
            Counter(self.outcomes),
            self._failures_in_row,
            self._detect_rng_seed,
        )
        self.last_result = res
        self.outcomes[res.reason] += 1
        self.round_stats["attempts"] += 1
        self.round_stats["successes"] += int(res.success)
        self._failures_in_row = 0 if res.success else self._failures_in_row + 1
        assert self.view.grid is not None  # a simulated scene is scanned when it is made
        payload = AttemptPayload(
            self.view.grid.astype(np.float16),
            np.stack([e.as_matrix() for e in self.view.extrinsics]),
            self.detections,
            executed=index,
        )
        self._undo.attempt = Attempt(
            round=None,
            attempt=len(self.attempts),
            success=res.success,
            reason=res.reason,
            width=res.width,
            removed=res.removed,
            grasp=grasp,
            n_detections=len(self.detections),
            timings_ms=dict(self.detections.timings_ms, execution=exec_ms),
            scene=before,
            payload=payload,
            contacts=[c.to_dict() for c in res.contacts],
            close_width=res.close_width,
        )
        if self.run_dir is not None:  # the failure browser showed a loaded run: now this session's
            self.attempts, self.run_dir, self.run_summary = deque(maxlen=MAX_ATTEMPTS), None, None
        self.attempts.append(self._undo.attempt)
        self.explained = self._undo.attempt
        self.scan()
        return res

    @property
    def can_undo(self) -> bool:
        """Whether :meth:`reset_scene` has an execution to undo."""
        return self._undo is not None and self.sim is not None and self.mode == "sim"

    def reset_scene(self) -> None:
        """Undo the last execution: the scene as it was before it, and the counters and the
        attempt list as if it had not run."""
        with self._both():
            undo = self._undo
            if undo is None or self.sim is None or self.mode != "sim":
                raise AppError("nothing to undo: no grasp was executed on this scene yet")
            self.sim.set_state(undo.scene)
            self.round_stats, self.outcomes, self._failures_in_row = (
                undo.round_stats,
                undo.outcomes,
                undo.failures,
            )
            if self.attempts and self.attempts[-1] is undo.attempt:
                self.attempts.pop()
            self._undo = None
            self.last_result, self.explained = None, None
            self._detect_rng_seed = undo.detect_seed - 1  # the scan counts it up again: the same grasps
            self.scan()

    # clutter removal ---------------------------------------------------------------------------------
    def step(self) -> ExecutionResult | None:
        """One clutter-removal step: execute the first grasp of the current detections (the
        strategy's choice). Returns None when the round is over (no object, no grasp, or
        two failures in a row)."""
        with self._both():
            if self.mode != "sim" or self.sim is None:
                raise AppError("clutter removal needs a simulated scene")
            if self.round_over():
                return None
            return self._execute(0, record=True)

    def round_over(self) -> bool:
        return self.sim is None or self.round_end() is not None

    def round_end(self) -> str | None:
        """Why the clutter-removal round on the current scene is over (a key of
        :data:`vgn.benchmark.ROUND_ENDS`), or None while it goes on."""
        if self.sim is None:
            return None
        end = round_end(self.sim.num_objects, self._failures_in_row)
        if end is None and len(self.detections) == 0:
            end = "no_grasp"
        return end

    def run_rounds(
        self,
        n: int,
        *,
        seed: int | None = None,
        progress=None,
        stop: threading.Event | None = None,
        on_attempt=None,
    ) -> dict:
        """Play ``n`` full rounds of the benchmark on new scenes (library code:
        :func:`vgn.benchmark.run_round`); returns the pooled metrics. ``progress(done, n,
        metrics)`` is called after each round and ``on_attempt(attempt)`` after each attempt,
        in the calling thread, holding the simulator's lock. ``seed``: the run's (default
        :attr:`rounds_seed`); afterwards :attr:`rounds_seed` is the next one."""
        if not 1 <= n <= 1000:
            raise AppError(f"rounds must be between 1 and 1000, got {n}")
        with self._both():
            if self.planner == "vgn" and self.detector is None:
                raise AppError("no checkpoint loaded: detection is off")
            sim = self._ensure_sim(self.kind, self.objects_name)
            options = {f: getattr(self.params, f) for f in DetectionOptions.__dataclass_fields__}
            cfg = BenchmarkConfig(
                checkpoint=None if self.checkpoint is None else str(self.checkpoint),
                planner=cast(Any, self.planner),
                out="",
                scene=sim.kind,
                objects=self.objects_name,
                rounds=n,
                seed=self.rounds_seed if seed is None else int(seed),
                objects_per_round=self.n_objects,
                views=self.n_views,
                progress=False,
                **options,
            )
            detector: Detector | AntipodalPlanner = (
                AntipodalPlanner() if self.planner == "antipodal" else Detector(self.net, self.params)
            )
            self.rounds_seed = cfg.seed + 1
        totals: Counter[str] = Counter()
        for r in range(n):
            if stop is not None and stop.is_set():
                break
            with self.sim_lock:
                rd = run_round(sim, detector, cfg, r, on_attempt=on_attempt)
            with self.lock:
                for a in rd.attempts:
                    self.attempts.append(a)
                    self.outcomes[a.reason] += 1
                # the scene now shown is this round's last: its counts are this round's
                self.round_stats = Counter(
                    placed=rd.placed, attempts=len(rd.attempts), successes=sum(a.success for a in rd.attempts)
                )
                self._failures_in_row = _failures_at_end(rd.attempts)
                self.last_result, self._undo = None, None
                totals["placed"] += rd.placed
                totals["removed"] += rd.removed
                totals["attempts"] += len(rd.attempts)
                totals["successes"] += sum(a.success for a in rd.attempts)
                totals["rounds"] += 1
                totals["end_" + rd.end] += 1
            if progress is not None:
                progress(r + 1, n, self._metrics(totals))
        with self._both():
            self.rounds_summary = self._metrics(totals) | {"seed": cfg.seed}
            self.scan()
        return self.rounds_summary

    @staticmethod
    def _metrics(c: Counter) -> dict:
        return {
            "rounds": c["rounds"],
            "attempts": c["attempts"],
            "success_rate": 100.0 * c["successes"] / max(c["attempts"], 1),
            "percent_cleared": 100.0 * c["removed"] / max(c["placed"], 1),
            "round_ends": {k: c["end_" + k] for k in ROUND_ENDS},
        }

    # attempts / failure inspection --------------------------------------------------------------------
    def load_run(self, run_dir: str | Path) -> int:
        """Browse the attempts of a benchmark run directory (under the server's roots)."""
        with self.lock:
            path = self._check_path(run_dir)
            try:
                recs, summary = read_run(path)
            except AttemptError as exc:
                raise AppError(str(exc)) from None
            self.attempts = deque(recs[-MAX_ATTEMPTS:], maxlen=MAX_ATTEMPTS)
            self.run_summary, self.run_dir = summary, path
            self.run_comparison = None
            return len(recs)

    def compare_with_run(self, other: str | Path) -> dict:
        """Set the browsed run (:meth:`load_run`) beside ``other``, a run of the same scenes
        (:func:`vgn.attempts.compare_runs`): both summaries and the attempts whose outcomes
        differ, as indices into :attr:`attempts` (so they can be opened)."""
        with self.lock:
            if self.run_dir is None:
                raise AppError(
                    "open a benchmark run first (Scene tab: Open path), then compare it with another"
                )
            path = self._check_path(other)
            try:
                c = compare_runs(self.run_dir, path)
            except AttemptError as exc:
                raise AppError(str(exc)) from None
            offset = len(c["attempts_a"]) - len(self.attempts)  # the deque keeps the last MAX_ATTEMPTS
            self.run_comparison = {
                "other": path,
                "b": c["b"],
                "compared": c["compared"],
                "differ": [
                    (r, k, i - offset, c["attempts_a"][i].reason, c["attempts_b"][j].reason)
                    for r, k, i, j in c["differ"]
                    if i >= offset
                ],
            }
            return self.run_comparison

    def filter_attempts(
        self, *, outcome: str = "all", reason: str = "all", touched: str = "all"
    ) -> list[int]:
        """Indices of the attempts with ``outcome`` ("all", "success", "failure", or
        "differs": those whose outcome differs in the run compared with), ``reason``, and
        what the hand ``touched`` before the fingers closed ("all", "table", "object",
        "nothing"; attempts without recorded contacts match only "all")."""
        with self.lock:
            out = []
            differs = {d[2] for d in (self.run_comparison or {}).get("differ", [])}
            for i, a in enumerate(self.attempts):
                if outcome == "differs" and i not in differs:
                    continue
                if outcome == "success" and not a.success:
                    continue
                if outcome == "failure" and a.success:
                    continue
                if reason != "all" and a.reason != reason:
                    continue
                if touched != "all":
                    if a.contacts is None:
                        continue
                    bodies = {c["body"] for c in a.contacts if c["phase"] in ("pregrasp", "approach")}
                    if touched == "table" and "table" not in bodies:
                        continue
                    if touched == "object" and not (bodies - {"table"}):
                        continue
                    if touched == "nothing" and bodies:
                        continue
                out.append(i)
            return out

    def open_attempt(self, i: int) -> Attempt:
        """Show attempt ``i``: its scene, TSDF, detections and executed grasp (selected)."""
        with self._both():
            if not 0 <= i < len(self.attempts):
                raise AppError(f"no attempt {i}")
            a = self.attempts[i]
            try:
                validate_scene(a.scene)
                payload = a.load_payload()
            except (SceneError, AttemptError) as exc:
                raise AppError(f"attempt {i}: {exc}") from None
            self._set_scene(a.scene.get("kind", self.kind), self.objects_name, a.scene, name=f"attempt {i}")
            self.scene_serial += 1
            self.mode = "sim"
            self.last_result, self._undo = None, None
            self.scan()  # TSDF and volumes of the restored scene
            if payload is not None:
                self.detections = payload.detections
            # the executed grasp, highlighted
            executed: Grasp = a.grasp
            idx = next(
                (
                    k
                    for k, d in enumerate(self.detections)
                    if np.allclose(d.pose.translation, executed.pose.translation, atol=1e-5)
                ),
                None,
            )
            if idx is None:
                self.detections = Detections(
                    [executed] + list(self.detections), self.detections.timings_ms, self.detections.params
                )
                idx = 0
            self.selected = idx
            self.state_before_execute = a.scene
            self.explained = a
            return a

    def replay_attempt(self, i: int) -> ExecutionResult:
        """Re-simulate attempt ``i``'s executed grasp from its saved scene, with motion."""
        with self._both():
            self.open_attempt(i)
            assert self.selected is not None  # open_attempt selects the executed grasp
            return self._execute(self.selected, record=True)

    # export --------------------------------------------------------------------------------------------
    def export_grasps(self) -> bytes:
        with self.lock:
            # the scene the detections were made on: its document, which rebuilds it
            scene = self.view.scene if self.mode == "sim" else {"observation": self.view.source}
            doc = detections_to_dict(self.detections, checkpoint_sha256=self.checkpoint_sha256, scene=scene)
            return json.dumps(doc, indent=2).encode()

    # status ------------------------------------------------------------------------------------------------
    def status_markdown(self) -> str:
        with self.lock:
            lines = [f"**Start-up problem:** {p}" for p in self.problems]
            if self.planner == "antipodal":
                lines.append("Planner: antipodal (the geometric baseline; no network)")
            elif self.net is None:
                lines.append(
                    "**No checkpoint loaded: detection is off.** "
                    + (self.checkpoint_error or "Start with `--checkpoint FILE`.")
                )
            else:
                meta = self.net.metadata
                name = self.checkpoint.name if self.checkpoint is not None else "?"
                lines.append(f"Checkpoint `{name}` (sha256 {meta['sha256'][:12]}…)")
            if self.mode == "sim" and self.sim is not None:
                n = self.sim.num_objects
                lines.append(
                    f"Scene: {self.kind} / {self.objects_name}, {_seed_text(self.sim.seed)}, "
                    f"{n} object{'' if n == 1 else 's'}"
                )
            else:
                lines.append(f"Observation: {self.view.source}")
            t = self.detections.timings_ms
            if t:
                lines.append(
                    f"{len(self.detections)} grasp{'' if len(self.detections) == 1 else 's'} · integration {t.get('integration', 0):.0f} ms · "
                    f"network {t.get('network', 0):.0f} ms · post-processing {t.get('postprocess', 0):.1f} ms"
                    + (f" · collision check {t['collision']:.1f} ms" if t.get("collision") else "")
                )
                thr, floor = self.detections.params.get("threshold"), self.detections.params.get("floor")
                if len(self.detections) and thr is not None and all(g.quality < thr for g in self.detections):
                    lines.append(
                        f"No grasp reaches ε {thr:.2f}: these are the clear grasps above the adaptive floor "
                        f"{floor:.2f} (Detection tab)"
                    )
                if self.detections.rejected:
                    n = len(self.detections.rejected)
                    lines.append(
                        f"{n} grasp{'' if n == 1 else 's'} rejected by the collision check (drawn faded)"
                    )
            if self.busy:
                lines.append(f"*Working: {self.busy}…*")
            return "  \n".join(lines)
