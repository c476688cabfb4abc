"""The viser front end: panels bound to a :class:`app.session.Session`.

All tabs share one session and one set of widgets (``server.gui`` / ``server.scene``).
Long work (new scene, scan, execute, rounds) runs on one worker thread; while it runs
the buttons that would clash are disabled, and the sliders (post-processing only) stay
live.
"""

from __future__ import annotations

import functools
import logging
import threading
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import trimesh
import viser

from app.session import AppError, Session
from app.views import (
    SLICE_AXES,
    colorbar_html,
    depth_picture,
    framing,
    quality_colors,
    rank_colors,
    slice_image,
    volume_colors,
)
from vgn.benchmark import PLANNERS, ROUND_ENDS
from vgn.detection import COLLISION_MODES, STRATEGIES, TTA_CHOICES
from vgn.errors import VGNError
from vgn.geometry import Rotation, Transform, xyzw_to_wxyz
from vgn.sim.execution import FAILURE_REASONS, Outcome
from vgn.sim.gripper import GRIPPER
from vgn.sim.objects import REGISTRY
from vgn.sim.scene_file import resolve_path
from vgn.sim.visual import body_meshes, gripper_parts
from vgn.sim.world import World

__all__ = ["GraspApp", "quality_colors"]

HIGHLIGHT = (255, 0, 255)
REJECTED = (120, 120, 120)  # grasps the collision check left out, drawn faded
COMPARE = (255, 140, 0)  # the second checkpoint's grasps
#: the table's colour: lit with the toon material it shows (about 222, 222, 226) as the standard
#: material's (200, 200, 200) did under the default lights (218-224)
TABLE_COLOR = (245, 245, 250)
#: the border (voxels) the "drop grasps at the grid's sides" box sets
SIDE_BORDER = 3
#: objects whose meshes carry no colour of their own (white) are drawn in this one
DEFAULT_OBJECT_COLOR = (120, 160, 200)
log = logging.getLogger("vgn.app")


@functools.lru_cache(maxsize=1)
def _schematic_hand() -> tuple[trimesh.Trimesh, trimesh.Trimesh, trimesh.Trimesh]:
    """Palm (1 m long in y, scaled per grasp to its width), stem and one finger, in the
    grasp (TCP) frame; built once, not on every redraw."""
    fd = GRIPPER.finger_depth
    palm = trimesh.creation.box(extents=(0.008, 1.0, 0.004)).apply_translation((0, 0, -0.002))
    stem = trimesh.creation.box(extents=(0.004, 0.004, 0.04)).apply_translation((0, 0, -0.024))
    finger = trimesh.creation.box(extents=(0.008, 0.004, fd)).apply_translation((0, 0.002, fd / 2))
    return palm, stem, finger


def _objects(n: int) -> str:
    return f"{n} object{'' if n == 1 else 's'}"


def rounds_text(summary: dict | None, this_scene: dict, objects_left: int) -> str:
    """The Clutter removal panel's text: the last Run rounds' metrics (they stay until the
    next run) and the current scene's counts."""
    lines = []
    if summary is not None:
        ends = ", ".join(f"{ROUND_ENDS[k]}: {v}" for k, v in summary["round_ends"].items() if v)
        lines.append(
            f"**Last run** (seed {summary.get('seed')}): {summary['rounds']} rounds, "
            f"{summary['attempts']} attempts · success "
            f"{summary['success_rate']:.1f} % · cleared {summary['percent_cleared']:.1f} % · ended by {ends}"
        )
    if this_scene.get("attempts"):
        lines.append(
            f"This scene: {this_scene['successes']} of {this_scene['attempts']} grasps succeeded, "
            f"{_objects(objects_left)} of {this_scene.get('placed', 0)} left"
        )
    return "  \n".join(lines)


def run_text(run_dir, summary: dict | None, n_attempts: int) -> str:
    """The Failures tab's line: whose attempts it browses, and the run's summary."""
    if run_dir is None:
        return f"Browsing this session's attempts ({n_attempts})."
    line = f"Browsing the run `{run_dir}` ({n_attempts} attempts"
    if summary is None:
        return line + "; it has no summary.json)."
    c = summary.get("config") or {}
    return (
        line
        + f"): {summary.get('rounds')} rounds of {c.get('scene')} / {c.get('objects')}, seed {c.get('seed')} · "
        f"success {summary.get('success_rate', 0):.1f} % · cleared {summary.get('percent_cleared', 0):.1f} %"
    )


def compare_text(summary: dict | None, comparison: dict | None) -> str:
    """Two runs side by side: their summaries, and how many attempts differ."""
    if comparison is None or summary is None:
        return ""
    b = comparison["b"]

    def row(name: str, s: dict) -> str:
        ends = s.get("round_ends") or {}
        no_grasp = (ends.get("no_grasp") or {}).get("rounds", "?")
        return (
            f"| {name} | {s.get('success_rate', 0):.1f} | {s.get('percent_cleared', 0):.1f} | "
            f"{s.get('attempts', '?')} | {no_grasp} |"
        )

    n = len(comparison["differ"])
    return (
        "| run | success % | cleared % | attempts | rounds ended with no grasp |\n| --- | --- | --- | --- | --- |\n"
        + row("browsed", summary)
        + "\n"
        + row(f"`{comparison['other'].name}`", b)
        + f"\n\n{n} of the {comparison['compared']} attempts made on the same scene differ in outcome "
        "(Outcome: differs lists them)."
    )


def _wxyz(T: Transform) -> tuple:
    return tuple(xyzw_to_wxyz(T.rotation.as_quat()))


class GraspApp:
    def __init__(self, server: viser.ViserServer, session: Session) -> None:
        self.server = server
        self.session = session
        self.worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="vgn-work")
        self.stop_rounds = threading.Event()
        self._drawn_objects: dict[int, viser.SceneNodeHandle] = {}
        self._grasp_handles: list = []  # the grippers' four batched meshes
        self._rejected_handles: list = []  # the rejected grasps' batched meshes
        self._compare_handles: list = []  # the second checkpoint's grasps' batched meshes
        self._rejected_cap = self._compare_cap = 0  # the instances those hold
        self._grippers_cap = 0  # the instances they hold
        self._drawn: dict[str, tuple] = {}  # layer -> (sources, values) it was drawn from
        self._hand: tuple | None = None  # the selected grasp's Panda hand: (frame, left, right), made once
        self._motion: dict | None = None  # the recorded motion on screen (replay / timeline)
        self._pause = threading.Event()
        self._framed_serial: int | None = None  # the scene the camera was last framed on
        self._updating_panels = False
        self.n_grippers_drawn = 0
        self._build_gui()
        self.server.scene.set_up_direction("+z")
        self.server.initial_camera.position = (0.42, -0.22, 0.42)
        self.server.initial_camera.look_at = (0.15, 0.15, 0.07)
        self._draw_static()
        self.redraw()

    # notifications ---------------------------------------------------------------------------
    def notify(self, title: str, body: str, *, error: bool = False) -> None:
        for client in self.server.get_clients().values():
            client.add_notification(
                title, body, color="red" if error else "blue", auto_close_seconds=None if error else 5.0
            )
        self.last_notification = (title, body, error)

    def _guard(self, fn, *args, title: str = "Error", **kw):
        """Run a callback's work: a problem with the user's input (:class:`VGNError`) is shown
        as it is; anything else is a bug, logged with its traceback and shown as one, so that
        a callback never dies silently."""
        try:
            return fn(*args, **kw)
        except (VGNError, OSError) as exc:
            self.notify(title, str(exc), error=True)
        except Exception as exc:
            log.exception("%s failed", title)
            self.notify(
                title,
                f"internal error (a bug; the server log has the traceback): {type(exc).__name__}: {exc}",
                error=True,
            )
        return None

    def run_long(self, label: str, fn, *args, **kw):
        """Run ``fn`` on the worker thread with the clashing buttons disabled."""
        if self.session.busy:
            self.notify("Busy", f"wait for '{self.session.busy}' to finish")
            return None

        def job():
            self.session.busy = label
            self._set_busy(True)
            try:
                out = self._guard(fn, *args, title=label, **kw)
                return out
            finally:
                self.session.busy = None
                self._set_busy(False)
                self.redraw()

        return self.worker.submit(job)

    def _set_busy(self, busy: bool) -> None:
        for b in self._long_buttons:
            b.disabled = busy
        self.status.content = self.session.status_markdown()

    # GUI ----------------------------------------------------------------------------------------
    def _build_gui(self) -> None:
        gui = self.server.gui
        gui.configure_theme(control_width="large", titlebar_content=None)
        self.status = gui.add_markdown(self.session.status_markdown())
        tabs = gui.add_tab_group()
        self._long_buttons = []

        with tabs.add_tab("Scene", viser.Icon.BOX):
            self.kind = gui.add_dropdown("Scene kind", ("pile", "packed"), initial_value=self.session.kind)
            sets = list(REGISTRY)
            if self.session.objects_name not in sets:
                sets.append(self.session.objects_name)
            self.objects = gui.add_dropdown(
                "Object set", tuple(sets), initial_value=self.session.objects_name
            )
            self.n_objects = gui.add_slider("Objects", 1, 12, 1, self.session.n_objects)
            self.seed = gui.add_number("Seed", self.session.seed, step=1)
            self.btn_new = gui.add_button("New scene", icon=viser.Icon.REFRESH)
            self.btn_new.on_click(
                lambda _: self.run_long(
                    "new scene",
                    self.session.new_scene,
                    kind=self.kind.value,
                    objects=self.objects.value,
                    n_objects=int(self.n_objects.value),
                    seed=int(self.seed.value),
                )
            )
            self.up_scene = gui.add_upload_button(
                "Load scene JSON", mime_type="application/json", icon=viser.Icon.UPLOAD
            )
            self.up_scene.on_upload(
                lambda ev: self.run_long(
                    "load scene", self.session.load_scene, ev.target.value.content, name=ev.target.value.name
                )
            )
            self.up_obs = gui.add_upload_button("Load observation (.npz)", icon=viser.Icon.UPLOAD)
            self.up_obs.on_upload(
                lambda ev: self.run_long(
                    "load observation",
                    self.session.load_observation,
                    ev.target.value.content,
                    name=ev.target.value.name,
                )
            )
            self.path = gui.add_text("Path (under --data-root / --run)", "")
            self.btn_path_scene = gui.add_button("Open path as scene / observation / run")
            self.btn_path_scene.on_click(
                lambda _: self.run_long("open path", self._open_path, self.path.value)
            )
            self._long_buttons += [self.btn_new, self.btn_path_scene]
            self.btn_view = gui.add_button("Reset view", icon=viser.Icon.FOCUS_2)
            self.btn_view.on_click(lambda _: self.frame_view())

        with tabs.add_tab("Sensing", viser.Icon.CAMERA):
            self.n_views = gui.add_slider("Views", 1, 12, 1, self.session.n_views)
            self.btn_scan = gui.add_button("Scan", icon=viser.Icon.SCAN)
            self.btn_scan.on_click(
                lambda _: self.run_long("scan", self.session.scan, int(self.n_views.value))
            )
            self.show_cams = gui.add_checkbox("Show cameras", True)
            # off by default: its points would bury the objects (an observation has no object
            # meshes, so there it is drawn whatever the box says)
            self.show_cloud = gui.add_checkbox("Show TSDF surface", False)
            self.show_cams.on_update(lambda _: self.redraw())
            self.show_cloud.on_update(lambda _: self.redraw())
            self.timings = gui.add_markdown("")
            self.depth_view = gui.add_dropdown("Depth image", ("(none)",), initial_value="(none)",
                                               hint="one of the scan's depth images: near bright, far dark, missing black")  # fmt: skip
            self.depth_view.on_update(lambda _: self.redraw())
            self.depth_image = gui.add_image(np.zeros((48, 64, 3), np.uint8), label="depth", format="jpeg")
            self.depth_image.visible = False
            self._long_buttons.append(self.btn_scan)

        with tabs.add_tab("Detection", viser.Icon.TARGET):
            opts = tuple(str(c) for c in self.session.checkpoints) or ("(none)",)
            init = str(self.session.checkpoint) if self.session.checkpoint else opts[0]
            self.ckpt = gui.add_dropdown("Checkpoint", opts, initial_value=init)
            self.ckpt.on_update(
                lambda _: self.run_long("load checkpoint", self.session.set_checkpoint, self.ckpt.value)
            )
            self.eps = gui.add_slider("Quality threshold ε", 0.5, 1.0, 0.01, self.session.params.threshold)
            self.sigma = gui.add_slider("Smoothing σ (voxels)", 0.0, 3.0, 0.1, self.session.params.sigma)
            self.nms = gui.add_slider("NMS size (voxels)", 1, 9, 1, self.session.params.nms_size)
            self.strategy = gui.add_dropdown(
                "Strategy", STRATEGIES, initial_value=self.session.params.strategy
            )
            self.top_k = gui.add_slider("Top-k (0 = all)", 0, 100, 1, 0)
            p = self.session.params
            self.collision = gui.add_dropdown(
                "Collision check",
                COLLISION_MODES,
                initial_value=p.collision,
                hint=(
                    "The open hand's motion against the observed surface: off (the original), "
                    "rank (grasps that would hit go last) or reject (left out, drawn faded)"
                ),
            )
            self.border = gui.add_checkbox(
                "Drop grasps at the grid's sides",
                p.border > 0,
                hint=f"the outer {SIDE_BORDER} voxels, where the network sees zero padding and scores the bare table",
            )
            self.floor = gui.add_slider(
                "Adaptive floor (0 = off)",
                0.0,
                0.9,
                0.05,
                p.floor or 0.0,
                hint="when no grasp reaches ε, the clear grasps at or above this quality, best first",
            )
            self.tta = gui.add_dropdown(
                "Test-time augmentation",
                tuple(str(t) for t in TTA_CHOICES),
                initial_value=str(p.tta),
                hint="network passes on the grid turned about z (and mirrored), averaged",
            )
            self._vgn_controls = (self.eps, self.sigma, self.nms, self.strategy, self.top_k,
                                  self.collision, self.border, self.floor, self.tta)  # fmt: skip
            for h in self._vgn_controls:
                h.on_update(lambda _: self._params_changed())
            self.planner = gui.add_dropdown(
                "Planner",
                PLANNERS,
                initial_value=self.session.planner,
                hint="vgn: the network with the settings above; antipodal: the geometric baseline",
            )
            self.planner.on_update(lambda _: self._planner_changed())
            self.show_rejected = gui.add_checkbox("Show rejected grasps", True)
            self.show_rejected.on_update(lambda _: self.redraw())
            # a second checkpoint on the same scan, with the same settings
            copts = ("(none)",) + tuple(str(c) for c in self.session.checkpoints)
            self.compare = gui.add_dropdown("Compare with", copts, initial_value="(none)",
                                            hint="a second checkpoint detecting on the same scan, drawn orange")  # fmt: skip
            self.compare.on_update(lambda _: self.run_long("compare", self._compare_changed))
            self.show_first = gui.add_checkbox("Show the first checkpoint's grasps", True)
            self.show_second = gui.add_checkbox("Show the second checkpoint's grasps", True)
            for h in (self.show_first, self.show_second):
                h.on_update(lambda _: self.redraw())
            self.compare_info = gui.add_markdown("")
            self.grasp_colour = gui.add_dropdown(
                "Colour grasps by",
                ("quality", "rank", "outcome"),
                initial_value="quality",
                hint="quality: red (0) to green (1); rank: bright cyan (executed first) to dark blue; "
                "outcome: an opened attempt's executed grasp green (success) or red, the others grey",
            )
            self.grasp_bar = gui.add_markdown(self._grasp_legend("quality"))
            self.show_frames = gui.add_checkbox("Show grasp frames", False)
            self.quality_view = gui.add_dropdown(
                "Quality volume",
                ("points", "slice", "off"),
                initial_value="points",
                hint="the post-processed quality: voxels above the lower bound, or one plane of them",
            )
            self.quality_min = gui.add_slider("Show quality above", 0.0, 1.0, 0.05, 0.7)
            self.slice_axis = gui.add_dropdown("Slice axis", SLICE_AXES, initial_value="z")
            self.slice_index = gui.add_slider("Slice position (voxel)", 0, 39, 1, 12)
            self.btn_slice_here = gui.add_button(
                "Slice through the selected grasp", icon=viser.Icon.CROSSHAIR
            )
            self.btn_slice_here.on_click(lambda _: self._slice_at_selection())
            self.volume_bar = gui.add_markdown("")
            for h in (self.grasp_colour, self.show_frames, self.quality_view, self.quality_min,
                      self.slice_axis, self.slice_index):  # fmt: skip
                h.on_update(lambda _: self.redraw())

        with tabs.add_tab("Grasps", viser.Icon.HAND_GRAB):
            self.grasp_list = gui.add_dropdown("Grasp", ("(pick a grasp)",))
            self.grasp_list.on_update(lambda _: self._pick_from_list())
            self.grasp_info = gui.add_markdown("Click a gripper or pick one from the list.")

        with tabs.add_tab("Execute", viser.Icon.PLAYER_PLAY):
            self.btn_exec = gui.add_button("Execute selected grasp", icon=viser.Icon.PLAYER_PLAY)
            self.btn_exec.on_click(lambda _: self.run_long("execute", self._execute_and_replay))
            self.btn_reset = gui.add_button("Reset scene (undo last grasp)", icon=viser.Icon.ARROW_BACK)
            self.btn_reset.on_click(lambda _: self.run_long("reset", self.session.reset_scene))
            self.replay_speed = gui.add_slider("Replay speed", 0.25, 4.0, 0.25, 1.0)
            self.outcome = gui.add_markdown("No grasp executed yet.")
            # the timeline of the last recorded motion: scrub it, play it, pause it
            self.timeline = gui.add_slider("Motion frame", 0, 1, 1, 0, disabled=True,
                                           hint="the recorded motion of the last execution or replay")  # fmt: skip
            self.timeline.on_update(lambda _: self._show_frame(int(self.timeline.value)))
            self.btn_play = gui.add_button("Play motion", icon=viser.Icon.PLAYER_PLAY, disabled=True)
            self.btn_play.on_click(self._play_clicked)
            self.btn_pause = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE, disabled=True)
            self.btn_pause.on_click(lambda _: self._pause.set())
            self.btn_close_motion = gui.add_button("Back to the scene", icon=viser.Icon.X, disabled=True)
            self.btn_close_motion.on_click(lambda _: self.close_motion())
            self._long_buttons += [self.btn_exec, self.btn_reset]

        with tabs.add_tab("Clutter removal", viser.Icon.CHART_BAR):
            self.btn_step = gui.add_button(
                "Step (execute the strategy's grasp)", icon=viser.Icon.PLAYER_TRACK_NEXT
            )
            self.btn_step.on_click(lambda _: self.run_long("step", self._step))
            self.replay_steps = gui.add_checkbox(
                "Replay each step's motion",
                False,
                hint="off: a step shows its result at once (the Execute tab replays)",
            )
            self.n_rounds = gui.add_number("Rounds", 5, min=1, max=1000, step=1)
            self.rounds_seed = gui.add_number(
                "Rounds seed",
                self.session.rounds_seed,
                step=1,
                hint="the seed of the next run (vgn benchmark --seed replays it); each run advances it by one",
            )
            self.btn_rounds = gui.add_button("Run rounds", icon=viser.Icon.PLAYER_PLAY)
            self.btn_rounds.on_click(lambda _: self._start_rounds())
            self.btn_stop = gui.add_button("Stop", icon=viser.Icon.PLAYER_STOP)
            self.btn_stop.on_click(lambda _: self.stop_rounds.set())
            self.progress = gui.add_progress_bar(0.0)
            self.metrics = gui.add_markdown("")
            self.plot = gui.add_image(np.full((8, 8, 3), 255, np.uint8), label="Outcomes", format="png")
            self._long_buttons += [self.btn_step, self.btn_rounds]

        with tabs.add_tab("Failures", viser.Icon.BUG):
            self.f_outcome = gui.add_dropdown(
                "Outcome",
                ("all", "failure", "success", "differs"),
                initial_value="failure",
                hint="differs: the attempts whose outcome differs in the run compared with (below)",
            )
            self.f_reason = gui.add_dropdown(
                "Reason", ("all",) + FAILURE_REASONS + (Outcome.SUCCESS,), initial_value="all"
            )
            self.f_touched = gui.add_dropdown(
                "Touched on the approach",
                ("anything", "the table", "an object", "nothing"),
                initial_value="anything",
                hint="what the hand touched before the fingers closed (recorded contacts, record version 2)",
            )
            self.f_touched.on_update(lambda _: self._refresh_attempts())
            self.f_counts = gui.add_markdown("")
            self.f_list = gui.add_dropdown("Attempt", ("(none)",))
            for h in (self.f_outcome, self.f_reason):
                h.on_update(lambda _: self._refresh_attempts())
            self.btn_open = gui.add_button("Open attempt", icon=viser.Icon.EYE)
            self.btn_open.on_click(lambda _: self.run_long("open attempt", self._open_attempt))
            self.btn_replay = gui.add_button("Replay attempt (re-simulate)", icon=viser.Icon.PLAYER_PLAY)
            self.btn_replay.on_click(lambda _: self.run_long("replay attempt", self._replay_attempt))
            self.attempt_info = gui.add_markdown("")
            self.run_info = gui.add_markdown("")
            self.other_run = gui.add_text("Compare with run (path)", "",
                                          hint="another benchmark run of the same scenes, under --run / --data-root")  # fmt: skip
            self.btn_compare_run = gui.add_button("Compare runs", icon=viser.Icon.ARROWS_DIFF)
            self.btn_compare_run.on_click(
                lambda _: self.run_long("compare runs", self.session.compare_with_run, self.other_run.value)
            )
            self.run_compare_info = gui.add_markdown("")
            self._long_buttons.append(self.btn_compare_run)
            self._long_buttons += [self.btn_open, self.btn_replay]

        with tabs.add_tab("Export", viser.Icon.DOWNLOAD):
            self.btn_export = gui.add_button("Download grasps (JSON)", icon=viser.Icon.DOWNLOAD)
            self.btn_export.on_click(lambda ev: self._download(ev, "grasps.json", self.session.export_grasps))
            self.btn_export_scene = gui.add_button("Download scene (JSON)", icon=viser.Icon.DOWNLOAD)
            self.btn_export_scene.on_click(
                lambda ev: self._download(ev, "scene.json", self.session.export_scene)
            )

    # callbacks ------------------------------------------------------------------------------------
    def _params_changed(self) -> None:
        k = int(self.top_k.value)
        self._guard(
            self.session.set_params,
            threshold=float(self.eps.value),
            sigma=float(self.sigma.value),
            nms_size=int(self.nms.value),
            strategy=str(self.strategy.value),
            top_k=k or None,
            collision=str(self.collision.value),
            border=SIDE_BORDER if self.border.value else 0,
            floor=min(float(self.floor.value), float(self.eps.value)) or None,
            tta=int(self.tta.value),
        )
        self.redraw()

    def _slice_at_selection(self) -> None:
        """The quality volume around the selected grasp: the slice through its voxel."""
        s = self.session
        if s.selected is None or s.detections[s.selected].voxel_index is None:
            self.notify("No grasp selected", "select a grasp (click a gripper) to slice through it")
            return
        vi = s.detections[s.selected].voxel_index
        assert vi is not None
        self.quality_view.value = "slice"  # type: ignore[misc]  # viser's stubs: read-only
        self.slice_index.value = int(vi[SLICE_AXES.index(str(self.slice_axis.value))])  # type: ignore[misc]
        self.redraw()

    def _compare_changed(self) -> None:
        v = str(self.compare.value)
        self.session.set_compare_checkpoint(None if v == "(none)" else v)

    def _planner_changed(self) -> None:
        self._guard(self.session.set_planner, str(self.planner.value))
        for h in self._vgn_controls:  # the network's settings do not apply to the baseline
            h.disabled = self.session.planner != "vgn"
        self.redraw()

    def _pick_from_list(self) -> None:
        if self._updating_panels:
            return  # a programmatic change of the options, not the user's pick
        v = self.grasp_list.value
        if v.startswith("#"):
            self._guard(self.session.select, int(v[1:].split(" ")[0]))
            self.redraw()

    def _grasp_clicked(self, ev) -> None:
        if ev.instance_index is not None and ev.instance_index < self.n_grippers_drawn:
            self._guard(self.session.select, int(ev.instance_index))
            self.redraw()

    def _open_path(self, path: str) -> None:
        from pathlib import Path

        p = self.session._check_path(path)
        if p.is_dir():
            n = self.session.load_run(p)
            self.notify("Run loaded", f"{n} attempts from {p}")
        elif p.suffix == ".json":
            self.session.load_scene(p)
        elif p.suffix == ".npz":
            self.session.load_observation(p)
        else:
            raise AppError(f"{Path(path)}: expected a run directory, a scene .json or an observation .npz")

    def _execute_and_replay(self) -> None:
        self.replay(self.session.execute())

    def _step(self) -> None:
        self.close_motion(redraw=False)  # the scene moves on: a motion on screen is over
        res = self.session.step()
        if res is None:
            why = ROUND_ENDS.get(self.session.round_end() or "", "no scene")
            self.notify("Round over", f"{why}: start a new scene")
            return
        if self.replay_steps.value:
            self.replay(res)

    def _start_rounds(self) -> None:
        self.stop_rounds.clear()
        self.close_motion(redraw=False)  # the 3D view follows the rounds, not an old motion

        def progress(done, total, m):
            self.progress.value = 100.0 * done / total
            self.metrics.content = (
                f"Rounds {m['rounds']}/{total} · attempts {m['attempts']} · "
                f"success {m['success_rate']:.1f} % · cleared {m['percent_cleared']:.1f} %"
            )
            self._draw_plot()

        def job():
            m = self.session.run_rounds(
                int(self.n_rounds.value),
                seed=int(self.rounds_seed.value),
                progress=progress,
                stop=self.stop_rounds,
                on_attempt=lambda _: self.redraw(),
            )
            self.rounds_seed.value = self.session.rounds_seed
            ends = ", ".join(f"{ROUND_ENDS[k]}: {v}" for k, v in m["round_ends"].items() if v)
            self.notify(
                "Rounds done",
                f"success {m['success_rate']:.1f} %, cleared {m['percent_cleared']:.1f} %; "
                f"rounds ended: {ends}",
            )

        self.run_long("rounds", job)

    def _selected_attempt(self) -> int:
        v = self.f_list.value
        if not v.startswith("#"):
            raise AppError("no attempt chosen")
        return int(v[1:].split(" ")[0])

    def _open_attempt(self) -> None:
        a = self.session.open_attempt(self._selected_attempt())
        self.attempt_info.content = (
            f"{a.describe()}  \n"
            + "".join(f"{line}  \n" for line in a.explain())
            + "The executed grasp is selected (magenta); the contacts are drawn where they were."
        )

    def _network_view(self, g) -> str:
        """The network's view of grasp ``g``: quality before and after smoothing, the predicted
        width and its rank."""
        d = self.session.detector if self.session.planner == "vgn" else None
        v = None if d is None else d.grasp_view(g, self.session.detections)
        if v is None:
            return ""
        text = f"  \nnetwork: quality {v['raw_quality']:.3f} as predicted"
        if v["processed_quality"] is not None:
            text += f", {v['processed_quality']:.3f} after smoothing (σ {v['sigma']:.1f})"
        text += f"; predicted width {1000 * v['predicted_width']:.1f} mm"
        if "rank" in v:
            text += f"; rank {v['rank']} of {v['of']} by quality"
        return text

    def _draw_contacts(self) -> None:
        """The explained attempt's contacts: points coloured by phase, their normals, and the
        bodies touched named."""
        sc = self.server.scene
        a = self.session.explained
        if not self._changed("contacts", (a,)):
            return
        sc.remove_by_name("/contacts")
        if a is None or not a.contacts:
            return
        colours = {
            "pregrasp": (200, 0, 0),
            "approach": (230, 30, 30),
            "close": (255, 150, 0),
            "lift": (0, 180, 60),
        }
        pts = np.array([c["point"] for c in a.contacts], np.float32)
        normals = np.array([c["normal"] for c in a.contacts], np.float32)
        cols = np.array([colours.get(c["phase"], (255, 255, 255)) for c in a.contacts], np.uint8)
        sc.add_point_cloud("/contacts/points", pts, cols, point_size=0.006, point_shape="circle")
        segs = np.stack([pts, pts + 0.02 * normals], axis=1)
        sc.add_line_segments(
            "/contacts/normals", segs, np.repeat(cols[:, None, :], 2, axis=1), thickness=0.0015
        )
        seen = set()
        for c, p in zip(a.contacts, pts):
            key = (c["phase"], c["body"])
            if key in seen:
                continue
            seen.add(key)
            sc.add_label(
                f"/contacts/label_{len(seen)}", f"{c['phase']}: {c['body']}", position=tuple(p + [0, 0, 0.01])
            )

    def _replay_attempt(self) -> None:
        res = self.session.replay_attempt(self._selected_attempt())
        self.replay(res)

    def _download(self, ev, name: str, fn) -> None:
        data = self._guard(fn, title="Export")
        if data is None:
            return
        target = ev.client if ev.client is not None else self.server
        target.send_file_download(name, data, save_immediately=True)

    # drawing ----------------------------------------------------------------------------------------
    def _draw_static(self) -> None:
        """The table, the workspace's edges and the lights. Every change in the page waits for
        whole frames, and without a GPU a frame costs the pixels it fills, most of them the
        table's: so the lights cast no shadow maps and the table, one flat face seen from
        above, has the cheap toon material in the grey the standard one gave it (README,
        Benchmarks, ``bench/bench_app.py``)."""
        sc = self.server.scene
        sc.configure_default_lights(enabled=True, cast_shadow=False)
        sc.add_box(
            "/world/table",
            color=TABLE_COLOR,
            dimensions=(0.6, 0.6, 0.01),
            position=(0.15, 0.15, 0.045),
            material="toon3",
            cast_shadow=False,
            receive_shadow=False,
        )
        side = 0.3
        c = np.array([[x, y, z] for x in (0, side) for y in (0, side) for z in (0.05, 0.05 + side)])
        edges = [
            (0, 1),
            (2, 3),
            (4, 5),
            (6, 7),
            (0, 2),
            (1, 3),
            (4, 6),
            (5, 7),
            (0, 4),
            (1, 5),
            (2, 6),
            (3, 7),
        ]
        sc.add_line_segments(
            "/world/workspace", np.array([[c[a], c[b]] for a, b in edges]), (90, 90, 90), thickness=0.0015
        )

    def redraw(self) -> None:
        """Bring the page up to the session's state, sending only what changed: each layer
        remembers what it last drew (a key of the state it drew from) and is sent again
        only when that changes; a new selection recolours the grippers and moves the one
        Panda hand instead of sending them anew."""
        # The simulator is the worker's while it runs (rounds hold it for a whole round): a
        # redraw from a callback (a slider) then leaves the objects as they are drawn and
        # redoes the rest, which reads only the session's state; the worker redraws the
        # objects itself after each attempt. The lock order is the session's: simulator first.
        have_sim = self.session.sim_lock.acquire(blocking=False)
        try:
            # one batch: the page applies it in one frame and draws it in the next (batches
            # split across the server's send windows cost the page a software-rendered frame each)
            with self.session.lock, self.server.atomic():
                if self._framed_serial != self.session.scene_serial:  # (not a layer: invalidate keeps it)
                    self._framed_serial = self.session.scene_serial
                    if self._motion is not None:  # another scene: the motion on screen is over
                        self.close_motion(redraw=False)
                    self.frame_view()
                self._draw_contacts()
                if self._motion is None:  # while a recorded motion is on screen, only the panels
                    if have_sim:
                        self._draw_objects()
                    self._draw_sensing()
                    self._draw_quality()
                    self._draw_grasps()
                self._update_panels()
        except Exception as exc:  # a bug: never silent, and the next redraw sends everything again
            log.exception("redraw failed")
            self.invalidate()
            self.notify(
                "Redraw failed",
                f"internal error (a bug; the server log has the traceback): {type(exc).__name__}: {exc}",
                error=True,
            )
        finally:
            if have_sim:
                self.session.sim_lock.release()

    def _changed(self, layer: str, sources: tuple, values: tuple = ()) -> bool:
        """Whether ``layer`` must be drawn again: it was last drawn from other ``sources``
        (objects, compared by identity; they are kept, so an identity is never reused) or
        other ``values`` (compared by value). Remembers these."""
        old = self._drawn.get(layer)
        if old is not None and len(old[0]) == len(sources) and all(a is b for a, b in zip(old[0], sources)):
            if old[1] == values:
                return False
        self._drawn[layer] = (sources, values)
        return True

    @staticmethod
    def _set_content(handle, text: str) -> None:
        """Set a markdown's text only when it changes (each assignment is sent)."""
        if handle.content != text:
            handle.content = text

    def invalidate(self) -> None:
        """Forget what was drawn: the next redraw sends every layer again."""
        self._drawn = {}

    def _draw_objects(self) -> None:
        sim = self.session.sim if self.session.mode == "sim" else None
        want = dict(sim.objects) if sim is not None else {}
        for uid in list(self._drawn_objects):
            if uid not in want or self._drawn_objects[uid].name != f"/objects/o{uid}_{want[uid].name}":
                self._drawn_objects.pop(uid).remove()
        for uid, obj in want.items():
            assert sim is not None  # want is empty without one
            T = sim.world.get_pose(uid)
            if uid in self._drawn_objects:
                h = self._drawn_objects[uid]
                h.position, h.wxyz = tuple(T.translation), _wxyz(T)
                continue
            name = f"/objects/o{uid}_{obj.name}"
            self._drawn_objects[uid] = self._draw_body(name, sim.world, uid, pose=T)

    def _draw_body(
        self, name: str, world: World, uid: int, *, pose: Transform | None = None
    ) -> viser.FrameHandle:
        """A frame ``name`` at ``pose`` (world frame; None: the origin) holding the visual
        meshes of body ``uid`` of ``world`` in its base frame."""
        sc = self.server.scene
        pose = pose or Transform()
        frame = sc.add_frame(name, show_axes=False, position=tuple(pose.translation), wxyz=_wxyz(pose))
        for k, part in enumerate(body_meshes(world, uid)):
            r, g, b = (int(255 * c) for c in part.rgba[:3])
            rgb = (r, g, b)
            sc.add_mesh_simple(
                f"{name}/p{k}",
                np.asarray(part.mesh.vertices, np.float32),
                np.asarray(part.mesh.faces, np.uint32),
                color=DEFAULT_OBJECT_COLOR if rgb == (255, 255, 255) else rgb,
                position=tuple(part.T_body_part.translation),
                wxyz=_wxyz(part.T_body_part),
            )
        return frame

    def _draw_sensing(self) -> None:
        sc = self.server.scene
        v = self.session.view
        t = self.session.detections.timings_ms
        self._set_content(
            self.timings,
            f"render {v.render_ms:.0f} ms · integration {v.integration_ms:.0f} ms · "
            f"network {t.get('network', 0):.0f} ms · post-processing {t.get('postprocess', 0):.1f} ms",
        )
        self._draw_depth()
        show_cloud = self.show_cloud.value or self.session.mode == "observation"
        if not self._changed("sensing", (v,), (show_cloud, self.show_cams.value)):
            return
        if v.cloud is not None and len(v.cloud) and show_cloud:
            sc.add_point_cloud(
                "/tsdf/surface",
                np.asarray(v.cloud, np.float32),
                (130, 130, 130),
                point_size=0.0015,
                precision="float32",
            )
        else:
            sc.remove_by_name("/tsdf/surface")
        sc.remove_by_name("/cameras")
        if self.show_cams.value:
            K = self.session.sim.intrinsic if self.session.sim is not None else None
            for i, e in enumerate(v.extrinsics):
                T = e.inverse()
                fov = 2 * np.arctan(240 / 540) if K is None else 2 * np.arctan(K.height / 2 / K.fy)
                sc.add_camera_frustum(
                    f"/cameras/c{i}",
                    fov=float(fov),
                    aspect=4 / 3,
                    scale=0.04,
                    thickness=0.0015,
                    position=tuple(T.translation),
                    wxyz=_wxyz(T),
                    color=(40, 90, 200),
                )

    def _draw_depth(self) -> None:
        """The scan's depth image the Sensing tab names (a wrong scan explains many failures)."""
        v = self.session.view
        n = 0 if v.depth is None else len(v.depth)
        opts = ("(none)",) + tuple(f"view {i + 1} of {n}" for i in range(n))
        if tuple(self.depth_view.options) != opts:
            self.depth_view.options = opts
        choice = str(self.depth_view.value)
        if not self._changed("depth", (v,), (choice,)):
            return
        if v.depth is None or choice not in opts[1:]:
            self.depth_image.visible = False
            return
        self.depth_image.image = depth_picture(v.depth[opts.index(choice) - 1])
        self.depth_image.label = f"depth, {choice} (near bright, far dark, missing black)"
        self.depth_image.visible = True

    def _draw_quality(self) -> None:
        """The post-processed quality volume, on its own colour map (not the grippers'): the
        voxels above the lower bound as points, or one plane of the volume as a picture whose
        values below the bound are transparent, with a colour bar."""
        sc = self.server.scene
        d = self.session.detector if self.session.planner == "vgn" else None
        q = None if d is None else d.processed_quality
        mode, lo = str(self.quality_view.value), float(self.quality_min.value)
        axis, index = str(self.slice_axis.value), int(self.slice_index.value)
        self.slice_axis.visible = self.slice_index.visible = mode == "slice"
        self.btn_slice_here.disabled = self.session.selected is None
        self._set_content(
            self.volume_bar,
            "" if mode == "off" else f"Quality volume, {lo:.2f} to 1" + colorbar_html("volume", lo, 1.0),
        )
        if not self._changed("quality", (d, q), (mode, lo, axis, index)):
            return
        sc.remove_by_name("/quality")
        sc.remove_by_name("/quality_slice")
        if d is None or d.volumes is None or q is None or mode == "off":
            return
        vs = d.volumes.voxel_size
        if mode == "slice":
            image, position, wxyz, (w, h) = slice_image(q, axis, index, vs, lo, 1.0)
            sc.add_image(
                "/quality_slice", image, w, h, format="png", position=tuple(position), wxyz=tuple(wxyz),
                cast_shadow=False, receive_shadow=False,
            )  # fmt: skip
            return
        idx = np.argwhere(q > lo)
        if len(idx) == 0:
            return
        sc.add_point_cloud(
            "/quality",
            (idx * vs).astype(np.float32),
            volume_colors(q[tuple(idx.T)], lo, 1.0),
            point_size=vs * 0.2,  # small: the objects stay readable between them
            point_shape="circle",
            precision="float32",
        )

    def frame_view(self) -> None:
        """Point every page's camera (and new pages') at the scene's objects, so that they fill
        most of the view: the observed surface above the table, or the workspace."""
        cloud = self.session.view.cloud
        pts = np.zeros((0, 3)) if cloud is None else np.asarray(cloud)
        pts = pts[pts[:, 2] > 0.056] if len(pts) else pts
        fov = float(self.server.initial_camera.fov)
        position, look_at = framing(pts, fov)
        self.server.initial_camera.position = tuple(position)
        self.server.initial_camera.look_at = tuple(look_at)
        for client in self.server.get_clients().values():
            aspect = float(client.camera.aspect or 1.6)
            position, look_at = framing(pts, float(client.camera.fov), aspect=aspect)
            with client.atomic():
                client.camera.position = tuple(position)
                client.camera.look_at = tuple(look_at)  # after position, which moves it

    @staticmethod
    def _grasp_legend(mode: str) -> str:
        if mode == "rank":
            return (
                "Grasps by rank: <span style='color:#00e6ff'>■</span> executed first → "
                "<span style='color:#141e6e'>■</span> last; magenta: selected"
            )
        if mode == "outcome":
            return (
                "Grasps by outcome (an opened or executed attempt): <span style='color:#00c800'>■</span> "
                "succeeded, <span style='color:#e60000'>■</span> failed, grey: not executed"
            )
        return "Grasps by quality; magenta: selected" + colorbar_html("grasps")

    def _grasp_colors(self) -> np.ndarray:
        det = self.session.detections
        mode = self.grasp_colour.value
        if mode == "rank":
            colors = rank_colors(len(det))
        elif mode == "outcome":
            colors = np.tile(np.array(REJECTED, np.uint8), (len(det), 1))
            a = self.session.explained
            if a is not None:
                for k, g in enumerate(det):
                    if np.allclose(g.pose.translation, a.grasp.pose.translation, atol=1e-5):
                        colors[k] = (0, 200, 0) if a.success else (230, 0, 0)
        else:
            colors = quality_colors(det.qualities)
        colors = colors.reshape(-1, 3)
        if self.session.selected is not None:
            colors[self.session.selected] = HIGHLIGHT
        return colors

    def _draw_grasps(self) -> None:
        det = self.session.detections
        mode = str(self.grasp_colour.value)
        self._set_content(self.grasp_bar, self._grasp_legend(mode))
        if self._changed("rejected", (det,), (self.show_rejected.value,)):
            self._draw_rejected()
        cd = self.session.compare_detections
        if self._changed("compare", (det, cd, self.session.compare_detector), (self.show_second.value,)):
            self._draw_compare()
        if self._changed("first", (det,), (self.show_first.value,)):  # (each assignment is sent)
            for h in self._grasp_handles:
                h.visible = bool(self.show_first.value)
        if self._changed("grasps", (det,), (self.show_frames.value,)):
            self._draw_grippers()
            self._changed("selection", (det, self.session.explained), (self.session.selected, mode))
        elif self._changed("selection", (det, self.session.explained), (self.session.selected, mode)):
            colors = self._grasp_colors()
            colors = np.concatenate([colors, np.zeros((self._grippers_cap - len(colors), 3), np.uint8)])
            for h in self._grasp_handles:  # palm, stem, fingers: recoloured in place
                h.batched_colors = colors
        self._draw_selected_hand()

    def _draw_selected_hand(self) -> None:
        """The real Panda hand at the selected grasp: its meshes sent once, then moved."""
        det, i = self.session.detections, self.session.selected
        if i is None:
            if self._hand is not None:
                self._hand[0].visible = False
            return
        g = det[i]
        if self._hand is None:
            self._hand = self._draw_hand("/selected", g.pose, g.width, color=HIGHLIGHT, opacity=0.4)
        frame, left, right = self._hand
        frame.position, frame.wxyz = tuple(g.pose.translation), _wxyz(g.pose)
        left.position, right.position = (0.0, g.width / 2, 0.0), (0.0, -g.width / 2, 0.0)
        frame.visible = True

    def _draw_compare(self) -> None:
        """The second checkpoint's grasps (orange, translucent), and what the two share."""
        s = self.session
        if s.compare_detector is None:
            for h in self._compare_handles:
                h.remove()
            self._compare_handles, self._compare_cap = [], 0
            self._set_content(self.compare_info, "")
            return
        c = s.comparison()
        name_a = s.checkpoint.name if s.checkpoint is not None else "?"
        assert s.compare_checkpoint is not None
        only_a = ", ".join(f"#{i}" for i in c["only_a"][:12]) or "none"
        self._set_content(
            self.compare_info,
            f"**First** `{name_a}`: {c['a']} grasps · **second** `{s.compare_checkpoint.name}` (orange): "
            f"{c['b']} grasps  \nat the same spot (1.5 cm): {c['both']} · only the first: {len(c['only_a'])} "
            f"({only_a}) · only the second: {len(c['only_b'])}",
        )
        grasps = list(s.compare_detections) if self.show_second.value else []
        colors = np.tile(np.array(COMPARE, np.uint8), (len(grasps), 1))
        self._compare_handles, self._compare_cap, _ = self._update_hands(
            "/compare", self._compare_handles, self._compare_cap, grasps, colors, 0.6, None
        )

    def _draw_rejected(self) -> None:
        """The grasps the collision check left out, faded and grey; a click names what the
        hand would hit."""
        rejected = self.session.detections.rejected if self.show_rejected.value else []
        if not rejected:  # none: the set goes (it is made again, rarely, when some come back)
            for h in self._rejected_handles:
                h.remove()
            self._rejected_handles, self._rejected_cap = [], 0
            return
        colors = np.tile(np.array(REJECTED, np.uint8), (len(rejected), 1))
        self._rejected_handles, self._rejected_cap, _ = self._update_hands(
            "/rejected",
            self._rejected_handles,
            self._rejected_cap,
            rejected,
            colors,
            0.35,
            self._rejected_clicked,
        )

    def _update_hands(self, root: str, handles: list, cap: int, grasps: list, colors, opacity, on_click):
        """Schematic hands for ``grasps`` under ``root``: the batched meshes are made once for
        a capacity (a power of two, grown when needed) and then updated in place, the
        instances beyond the grasps shrunk to nothing (making a batched mesh anew costs the
        browser far more than updating it, ``bench/bench_app.py``). Returns (handles,
        capacity, the specs drawn)."""
        n = len(grasps)
        new_cap = max(16, 1 << max(n - 1, 0).bit_length(), cap)  # grows, never shrinks
        cols = np.zeros((new_cap, 3), np.uint8)
        cols[:n] = np.asarray(colors, np.uint8).reshape(-1, 3)[:n]
        specs = self._schematic_specs(grasps, new_cap)
        if len(handles) >= 4 and cap == new_cap:
            for h, (_, _, q, p, scale) in zip(handles, specs):
                h.batched_wxyzs, h.batched_positions, h.batched_scales, h.batched_colors = q, p, scale, cols
            return handles, cap, specs
        for h in handles:
            h.remove()
        return self._add_hands(root, specs, cols, opacity, on_click), new_cap, specs

    def _add_hands(self, root: str, specs: list[tuple], colors, opacity: float | None, on_click) -> list:
        """The four batched meshes of :meth:`_schematic_specs` under ``root``; their handles."""
        handles = []
        for name, mesh, q, p, scale in specs:
            h = self.server.scene.add_batched_meshes_simple(
                f"{root}/{name}",
                np.asarray(mesh.vertices, np.float32),
                np.asarray(mesh.faces, np.uint32),
                batched_wxyzs=q,
                batched_positions=np.asarray(p, np.float32),
                batched_scales=scale,
                batched_colors=colors,
                opacity=opacity,
                lod="off",
                cast_shadow=opacity is None,
            )
            if on_click is not None:
                h.on_click(on_click)
            handles.append(h)
        return handles

    def _rejected_clicked(self, ev) -> None:
        rejected = self.session.detections.rejected
        i = ev.instance_index
        if i is not None and i < len(rejected):
            g = rejected[i]
            self._set_content(
                self.grasp_info,
                f"**Rejected grasp** · quality {g.quality:.3f} · width {1000 * g.width:.1f} mm  \n"
                f"collision check: {g.collision}",
            )

    @staticmethod
    def _schematic_specs(grasps, cap: int) -> list[tuple]:
        """(name, mesh, wxyz, positions, scales) of the schematic hands (palm, stem and the
        two fingers) of ``grasps``, padded to ``cap`` instances of scale 0."""
        n = len(grasps)
        rots = (
            Rotation.from_quat(np.array([g.pose.rotation.as_quat() for g in grasps]).reshape(-1, 4))
            if n
            else None
        )
        pos = np.zeros((cap, 3), np.float32)
        pos[:n] = np.array([g.pose.translation for g in grasps]).reshape(-1, 3)
        widths = np.zeros(cap, np.float32)
        widths[:n] = [g.width for g in grasps]
        wxyz = np.tile(np.array([1.0, 0.0, 0.0, 0.0], np.float32), (cap, 1))
        flip = wxyz.copy()
        y = np.zeros((cap, 3), np.float32)
        if rots is not None:
            wxyz[:n] = xyzw_to_wxyz(rots.as_quat())
            flip[:n] = xyzw_to_wxyz((rots * Rotation.from_euler("z", np.pi)).as_quat())
            y[:n] = rots.apply(np.array([0.0, 1.0, 0.0]))
        unit = np.zeros((cap, 3), np.float32)
        unit[:n] = 1.0  # the instances beyond the grasps have scale 0: not drawn, not clickable
        palm_scale = unit.copy()
        palm_scale[:n, 1] = widths[:n] + 0.008
        palm, stem, finger = _schematic_hand()
        return [
            ("palm", palm, wxyz, pos, palm_scale),
            ("stem", stem, wxyz, pos, unit),
            ("finger_l", finger, wxyz, pos + y * widths[:, None] / 2, unit),
            ("finger_r", finger, flip, pos - y * widths[:, None] / 2, unit),
        ]

    def _draw_grippers(self) -> None:
        """A schematic hand per grasp (fingers, palm, stem), as four batched meshes, so that
        many grasps stay readable; the selected grasp also gets the real Panda hand. The
        batched meshes are made once for a capacity (a power of two, grown when needed) and
        then updated in place, the instances beyond the grasps shrunk to nothing: making a batched mesh
        anew costs the browser far more than updating it (``bench/bench_app.py``)."""
        sc = self.server.scene
        det = self.session.detections
        n = len(det)
        self.n_grippers_drawn = n
        self._grasp_handles, self._grippers_cap, specs = self._update_hands(
            "/grasps",
            self._grasp_handles,
            self._grippers_cap,
            list(det),
            self._grasp_colors(),
            None,
            self._grasp_clicked,
        )
        sc.remove_by_name("/grasps/frames")
        if self.show_frames.value and n:
            sc.add_batched_axes(
                "/grasps/frames",
                batched_wxyzs=specs[0][2][:n],
                batched_positions=specs[0][3][:n],
                axes_length=0.02,
                axes_radius=0.001,
            )

    def _draw_hand(self, name: str, T: Transform, width: float, *, color, opacity=None):
        """Draw the Panda hand at TCP pose T opened to ``width``; returns (frame, left, right)."""
        sc = self.server.scene
        parts = gripper_parts("visual")
        frame = sc.add_frame(
            name,
            show_axes=True,
            axes_length=0.03,
            axes_radius=0.001,
            position=tuple(T.translation),
            wxyz=_wxyz(T),
        )
        sc.add_mesh_simple(
            f"{name}/hand",
            parts["hand"].vertices.astype(np.float32),
            parts["hand"].faces.astype(np.uint32),
            color=color,
            opacity=opacity,
        )
        left = sc.add_mesh_simple(
            f"{name}/finger_l",
            parts["finger"].vertices.astype(np.float32),
            parts["finger"].faces.astype(np.uint32),
            color=color,
            opacity=opacity,
            position=(0.0, width / 2, 0.0),
        )
        right = sc.add_mesh_simple(
            f"{name}/finger_r",
            parts["finger"].vertices.astype(np.float32),
            parts["finger"].faces.astype(np.uint32),
            color=color,
            opacity=opacity,
            position=(0.0, -width / 2, 0.0),
            wxyz=(0.0, 0.0, 0.0, 1.0),
        )
        return frame, left, right

    def _update_panels(self) -> None:
        self._updating_panels = True
        try:
            self._fill_panels()
        finally:
            self._updating_panels = False

    def _fill_panels(self) -> None:
        s = self.session
        self._set_content(self.status, s.status_markdown())
        det = s.detections
        labels = tuple(
            f"#{i} q={g.quality:.3f} z={g.pose.translation[2]:.3f}{' ⚠ would collide' if g.collision else ''}"
            for i, g in enumerate(det)
        )
        if tuple(self.grasp_list.options) != ("(pick a grasp)",) + labels:
            self.grasp_list.options = ("(pick a grasp)",) + labels
        if s.selected is None and self.grasp_list.value != "(pick a grasp)":
            self.grasp_list.value = "(pick a grasp)"  # type: ignore[misc]  # viser's stubs: a read-only property
        if s.selected is not None:
            g = det[s.selected]
            p = g.pose.translation
            q = g.pose.rotation.as_quat()
            self._set_content(
                self.grasp_info,
                f"**Grasp #{s.selected}** · quality {g.quality:.3f} · width {1000 * g.width:.1f} mm  \n"
                f"position [{p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}] m  \n"
                f"orientation xyzw [{q[0]:.3f}, {q[1]:.3f}, {q[2]:.3f}, {q[3]:.3f}]  \nvoxel {g.voxel_index}"
                + (f"  \n⚠ collision check: {g.collision}" if g.collision else "")
                + self._network_view(g),
            )
            if self.grasp_list.value != labels[s.selected]:
                self.grasp_list.value = labels[s.selected]  # type: ignore[misc]
        else:
            self._set_content(
                self.grasp_info, f"{len(det)} grasps. Click a gripper or pick one from the list."
            )
        r = s.last_result
        if r is not None:
            colour = "green" if r.success else "red"
            why = s.explained.explain() if s.explained is not None else []
            self._set_content(
                self.outcome,
                f"<span style='color:{colour}'>**{r.reason}**</span> · width {1000 * r.width:.1f} mm"
                + (f" · removed `{r.removed}`" if r.removed else "")
                + "".join(f"  \n{line}" for line in why)
                + (
                    "  \n(contacts drawn: red on the approach, orange at the close, green after the lift)"
                    if why
                    else ""
                ),
            )
        else:
            self._set_content(self.outcome, "No grasp executed on this scene yet.")
        can_exec = s.mode == "sim" and (s.net is not None or s.planner == "antipodal")
        self.btn_exec.disabled = bool(s.busy) or not can_exec or s.selected is None
        self.btn_step.disabled = bool(s.busy) or not can_exec
        self.btn_reset.disabled = bool(s.busy) or not s.can_undo
        self.btn_stop.disabled = s.busy != "rounds"
        self._set_content(self.run_info, run_text(s.run_dir, s.run_summary, len(s.attempts)))
        self._set_content(self.run_compare_info, compare_text(s.run_summary, s.run_comparison))
        self._set_content(
            self.metrics, rounds_text(s.rounds_summary, s.round_stats, s.sim.num_objects if s.sim else 0)
        )
        self._refresh_attempts()
        self._draw_plot()

    def _refresh_attempts(self) -> None:
        attempts = self.session.attempts
        counts = Counter(a.reason for a in attempts)
        order = (Outcome.SUCCESS, *FAILURE_REASONS)
        self._set_content(
            self.f_counts,
            (
                "By reason: "
                + " · ".join(f"{r} **{counts[r]}**" for r in order if counts[r])
                + " (pick one under Reason to list them)"
            )
            if attempts
            else "No attempts yet.",
        )
        touched = {"anything": "all", "the table": "table", "an object": "object", "nothing": "nothing"}
        idx = self.session.filter_attempts(
            outcome=self.f_outcome.value,
            reason=self.f_reason.value,
            touched=touched[str(self.f_touched.value)],
        )
        opts = tuple(f"#{i} {attempts[i].describe()}" for i in idx) or ("(none)",)
        if tuple(self.f_list.options) != opts:
            self.f_list.options = opts
        chosen = str(self.f_list.value).startswith("#")
        self.btn_open.disabled = self.btn_replay.disabled = bool(self.session.busy) or not chosen

    _plot_key = None

    def _draw_plot(self) -> None:
        key = tuple(sorted(self.session.outcomes.items()))
        if key == self._plot_key:
            return
        self._plot_key = key
        import io

        import matplotlib

        matplotlib.use("Agg")
        import imageio.v3 as iio
        import matplotlib.pyplot as plt

        names = (Outcome.SUCCESS,) + FAILURE_REASONS
        vals = [self.session.outcomes.get(n, 0) for n in names]
        fig, ax = plt.subplots(figsize=(4, 2.2), dpi=80)
        ax.barh([n.replace("_", " ") for n in names], vals, color=["#2a2"] + ["#c33"] * len(FAILURE_REASONS))
        ax.set_xlabel("attempts")
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        plt.close(fig)
        self.plot.image = iio.imread(buf.getvalue())[..., :3]

    # replay --------------------------------------------------------------------------------------------
    def replay(self, res) -> None:
        """Animate a recorded execution (the hand and the objects move as simulated), then
        leave it on the timeline: the Execute tab's "Motion frame" scrubs it, "Play motion"
        plays it again, "Back to the scene" returns to the scene as it is now."""
        rec = res.recording if res is not None else None
        if rec is None or not rec.gripper:
            return
        self.close_motion(redraw=False)
        a = rec.arrays()
        sc = self.server.scene
        names = rec.object_names
        # draw the objects as they were at the start of the motion
        for h in self._drawn_objects.values():
            h.remove()
        self._drawn_objects = {}
        handles = []
        scene_before = self.session.state_before_execute or {"objects": []}
        tmp = World(egl=False)
        try:
            for k, o in enumerate(scene_before["objects"][: len(names)]):
                body = tmp.load_urdf(resolve_path(o["urdf"]), Transform(), scale=o["scale"])
                handles.append(self._draw_body(f"/replay/o{k}", tmp, body.uid))
        finally:
            tmp.close()
        # only the motion on screen: the detections belong to the scene before the grasp
        for name in ("/grasps", "/rejected", "/compare", "/selected", "/quality", "/quality_slice", "/tsdf"):
            sc.remove_by_name(name)
        self._grasp_handles, self._rejected_handles, self._hand, self._grippers_cap = [], [], None, 0
        self._compare_handles, self._rejected_cap, self._compare_cap = [], 0, 0
        self.invalidate()  # the next redraw sends those layers again
        frame, left, right = self._draw_hand(
            "/replay/hand", Transform.from_list(a["gripper"][0]), float(a["width"][0]), color=(240, 150, 40)
        )
        self._motion = {"arrays": a, "objects": handles, "hand": (frame, left, right), "dt": rec.dt}
        n = len(a["gripper"])
        self.timeline.max = max(n - 1, 1)
        self.timeline.value = 0  # type: ignore[misc]  # viser's stubs: a read-only property
        for ctl in (self.timeline, self.btn_play, self.btn_pause, self.btn_close_motion):
            ctl.disabled = False
        self._play_motion(start=0)

    def _play_clicked(self, _) -> None:
        self.worker.submit(self._play_motion)

    def _show_frame(self, f: int) -> None:
        """Put the motion's hand and objects where they were at frame ``f``."""
        m = self._motion
        if m is None:
            return
        a = m["arrays"]
        f = int(np.clip(f, 0, len(a["gripper"]) - 1))
        frame, left, right = m["hand"]
        T = Transform.from_list(a["gripper"][f])
        w = float(a["width"][f])
        with self.server.atomic():
            frame.position, frame.wxyz = tuple(T.translation), _wxyz(T)
            left.position, right.position = (0.0, w / 2, 0.0), (0.0, -w / 2, 0.0)
            for k, h in enumerate(m["objects"]):
                p = a["objects"][f, k]
                if np.isnan(p[0]):
                    h.visible = False
                else:
                    h.visible = True
                    h.position, h.wxyz = tuple(p[4:]), tuple(xyzw_to_wxyz(p[:4]))

    def _play_motion(self, start: int | None = None) -> None:
        """Play the motion on screen from ``start`` (default: the timeline's frame, or the
        beginning at its end) until its end or Pause."""
        m = self._motion
        if m is None:
            return
        n = len(m["arrays"]["gripper"])
        f = int(self.timeline.value) if start is None else start
        if f >= n - 1:
            f = 0
        self._pause.clear()
        dt = m["dt"] / max(float(self.replay_speed.value), 1e-3)
        while f < n and not self._pause.is_set() and self._motion is m:
            t0 = time.perf_counter()
            self._show_frame(f)
            self.timeline.value = f  # type: ignore[misc]  # the slider follows (its callback shows the same frame)
            time.sleep(max(0.0, dt - (time.perf_counter() - t0)))
            f += 1

    def close_motion(self, *, redraw: bool = True) -> None:
        """Leave the timeline: the scene as it is now is drawn again."""
        self._pause.set()
        if self._motion is not None:
            self.server.scene.remove_by_name("/replay")
            self._motion = None
            self.invalidate()  # every layer is drawn again at the next redraw
        for ctl in (self.timeline, self.btn_play, self.btn_pause, self.btn_close_motion):
            ctl.disabled = True
        if redraw:
            self.invalidate()
            self.redraw()
