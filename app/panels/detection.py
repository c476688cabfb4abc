"""The Detection tab, in four parts: the planner and its checkpoint (:class:`PlannerPicker`),
its settings (:class:`DetectionSettings`), the grasps drawn and a second planner on the same
scan (:class:`Comparison`), and how the quality volume and a network's occupancy are drawn
(:class:`VolumeControls`)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import viser

from app.draw.quality import QualityMode
from app.panels import set_content
from app.views import GRASP_COLORINGS, SLICE_AXES, GraspColoring
from vgn.params import COLLISION_MODES, DEFAULT_BORDER, STRATEGIES, DetectionParams
from vgn.volumes import TTA_CHOICES

__all__ = [
    "DetectionPanel",
    "PlannerPicker",
    "DetectionSettings",
    "Comparison",
    "VolumeControls",
    "QualityView",
    "GraspsDrawn",
    "NO_COMPARE",
    "ITS_DEFAULT",
    "OCCUPANCY_VIEWS",
]

NO_COMPARE = "(none)"
#: the checkpoint box for a planner without one (or none loaded)
NO_CHECKPOINT = "(none)"
#: the compared planner's checkpoint: the one it last ran on, or its default
ITS_DEFAULT = "(its own)"
#: how a network's occupancy is drawn: its 0.5 surface, its outline in the quality's slice, or not
OCCUPANCY_VIEWS = ("surface", "slice", "off")


@dataclass(frozen=True)
class QualityView:
    """How the quality volume is drawn: as ``mode``, the values above ``lo``; a slice is the
    plane ``axis = index`` (voxels)."""

    mode: QualityMode
    lo: float
    axis: str
    index: int


@dataclass(frozen=True)
class GraspsDrawn:
    """Which grasps are drawn (the first planner's, its rejected ones, the second planner's),
    coloured how, and whether with their frames."""

    coloring: GraspColoring
    first: bool
    rejected: bool
    second: bool
    frames: bool


class PlannerPicker:
    """The planner and its checkpoint: ``on_planner(name)``, ``on_checkpoint(path)`` (picked),
    ``on_load_checkpoint(path)`` (a file by path)."""

    def __init__(
        self,
        gui: viser.GuiApi,
        *,
        planner: str,
        planners: Sequence[str],
        checkpoints: Sequence[str],
        checkpoint: str | None,
        on_planner: Callable[[str], None],
        on_checkpoint: Callable[[str], None],
        on_load_checkpoint: Callable[[str], None],
        on_typed_checkpoint: Callable[[str], None] | None = None,
        on_upload_checkpoint: Callable[[str, bytes], None] | None = None,
    ) -> None:
        self.planner = gui.add_dropdown(
            "Planner", tuple(planners), initial_value=planner,
            hint="who plans the grasps (vgn planners lists them): vgn and giga are networks with the "
            "settings below; antipodal is the geometric baseline; installed plugins add more",
        )  # fmt: skip
        opts = tuple(checkpoints) or (NO_CHECKPOINT,)
        self.ckpt = gui.add_dropdown("Checkpoint", opts, initial_value=checkpoint or opts[0],
                                     hint="the checkpoint the planner runs on; (none) for a planner without one")  # fmt: skip
        self.ckpt_path = gui.add_text("Checkpoint file", "",
                                      hint="a checkpoint's path under --data-root or --run: loaded once it names "
                                      "a checkpoint file (or with the button); loaded, it joins the lists")  # fmt: skip
        self.btn_ckpt = gui.add_button("Load checkpoint file", icon=viser.Icon.FOLDER_OPEN,
                                       hint="load the path typed above (the reason, if it cannot)")  # fmt: skip
        self.up_ckpt = gui.add_upload_button("Upload a checkpoint", icon=viser.Icon.UPLOAD,
                                             hint="a checkpoint file from this computer (any planner's: the current "
                                             "planner runs on it, or vgn for a planner without one)")  # fmt: skip
        self._filling = False
        self.ckpt.on_update(
            lambda _: (
                None
                if self._filling or self.ckpt.value == NO_CHECKPOINT
                else on_checkpoint(str(self.ckpt.value))
            )
        )
        self.btn_ckpt.on_click(lambda _: on_load_checkpoint(str(self.ckpt_path.value)))
        if on_typed_checkpoint is not None:
            self.ckpt_path.on_update(lambda _: on_typed_checkpoint(str(self.ckpt_path.value)))
        if on_upload_checkpoint is not None:
            self.up_ckpt.on_upload(
                lambda ev: on_upload_checkpoint(ev.target.value.name, ev.target.value.content)
            )
        self.planner.on_update(lambda _: None if self._filling else on_planner(str(self.planner.value)))

    def show(
        self, name: str, checkpoints: Sequence[Path], current: Path | None, *, needs_checkpoint: bool = True
    ) -> None:
        """The planner in use (after a change that failed: the one still in use), the
        checkpoints to pick from, ``current`` shown (None: (none)), without loading anything;
        the box is disabled for a planner that runs no checkpoint."""
        opts = tuple(str(c) for c in checkpoints)
        if current is None or not opts:
            opts = (NO_CHECKPOINT, *opts)
        shown = NO_CHECKPOINT if current is None else str(current)
        self._filling = True
        try:
            if tuple(self.ckpt.options) != opts:
                self.ckpt.options = opts
            if self.ckpt.value != shown:
                self.ckpt.value = shown  # type: ignore[misc]  # viser's stubs: a read-only property
            self.ckpt.disabled = not needs_checkpoint
            if self.planner.value != name:
                self.planner.value = name  # type: ignore[misc]  # viser's stubs: a read-only property
        finally:
            self._filling = False


class DetectionSettings:
    """The network's settings: ``on_params(changes)`` (:attr:`params`) when one changes."""

    def __init__(
        self, gui: viser.GuiApi, *, params: DetectionParams, on_params: Callable[[dict[str, Any]], None]
    ) -> None:
        p = params
        self.eps = gui.add_slider("Quality threshold ε", 0.5, 1.0, 0.01, p.threshold)
        self.sigma = gui.add_slider("Smoothing σ (voxels)", 0.0, 3.0, 0.1, p.sigma)
        self.nms = gui.add_slider("NMS size (voxels)", 1, 9, 1, p.nms_size)
        self.strategy = gui.add_dropdown("Strategy", STRATEGIES, initial_value=p.strategy)
        self.top_k = gui.add_slider("Top-k (0 = all)", 0, 100, 1, p.top_k or 0)
        self.collision = gui.add_dropdown(
            "Collision check", COLLISION_MODES, initial_value=p.collision,
            hint="The open hand's motion against the observed surface: off (the original), "
            "rank (grasps that would hit go last) or reject (left out, drawn faded)",
        )  # fmt: skip
        self.border = gui.add_checkbox(
            "Drop grasps at the grid's sides", p.border > 0,
            hint=f"the outer {DEFAULT_BORDER} voxels, where the network sees zero padding and scores the bare table",
        )  # fmt: skip
        self.floor = gui.add_slider(
            "Adaptive floor (0 = off)", 0.0, 0.9, 0.05, p.floor or 0.0,
            hint="when no grasp reaches ε, the clear grasps at or above this quality, best first",
        )  # fmt: skip
        self.tta = gui.add_dropdown(
            "Test-time augmentation", tuple(str(t) for t in TTA_CHOICES), initial_value=str(p.tta),
            hint="network passes on the grid turned about z (and mirrored), averaged",
        )  # fmt: skip
        self.controls = (self.eps, self.sigma, self.nms, self.strategy, self.top_k,
                         self.collision, self.border, self.floor, self.tta)  # fmt: skip
        for h in self.controls:
            h.on_update(lambda _: on_params(self.params))

    @property
    def params(self) -> dict[str, Any]:
        """The settings as :class:`DetectionParams` fields (top-k 0: all; the floor at 0: off)."""
        return {
            "threshold": float(self.eps.value),
            "sigma": float(self.sigma.value),
            "nms_size": int(self.nms.value),
            "strategy": str(self.strategy.value),
            "top_k": int(self.top_k.value) or None,
            "collision": str(self.collision.value),
            "border": DEFAULT_BORDER if self.border.value else 0,
            "floor": float(self.floor.value) or None,
            "tta": int(self.tta.value),
        }

    def enable(self, on: bool) -> None:
        """The settings enabled (for a planner that predicts volumes; they do not apply to candidates)."""
        for h in self.controls:
            h.disabled = not on


class Comparison:
    """The grasps drawn and a second planner detecting on the same scan: ``on_compare(planner
    or None, checkpoint or None)``, ``on_change()`` (what is drawn changed)."""

    def __init__(
        self,
        gui: viser.GuiApi,
        *,
        planners: Sequence[str],
        checkpoints: Sequence[str],
        on_compare: Callable[[str | None, str | None], None],
        on_change: Callable[[], None],
    ) -> None:
        self.show_rejected = gui.add_checkbox("Show rejected grasps", True)
        self.compare = gui.add_dropdown("Compare with", (NO_COMPARE, *planners), initial_value=NO_COMPARE,
                                        hint="a second planner detecting on the same scan with the same settings, drawn orange")  # fmt: skip
        self.compare_ckpt = gui.add_dropdown(
            "Its checkpoint", (ITS_DEFAULT, *checkpoints), initial_value=ITS_DEFAULT,
            hint="the second planner's checkpoint: two checkpoints of one network, or another network's",
        )  # fmt: skip
        self.show_first = gui.add_checkbox("Show the first planner's grasps", True)
        self.show_second = gui.add_checkbox("Show the second planner's grasps", True)
        self.compare_info = gui.add_markdown("")
        self.grasp_colour = gui.add_dropdown(
            "Colour grasps by", GRASP_COLORINGS, initial_value="quality",
            hint="quality: red (0) to green (1); rank: bright cyan (executed first) to dark blue; "
            "outcome: an opened attempt's executed grasp green (success) or red, the others grey",
        )  # fmt: skip
        self.grasp_bar = gui.add_markdown("")
        self.show_frames = gui.add_checkbox("Show grasp frames", False)
        self._filling = False

        def compare(_: Any) -> None:
            name = None if self.compare.value == NO_COMPARE else str(self.compare.value)
            ckpt = None if self.compare_ckpt.value == ITS_DEFAULT else str(self.compare_ckpt.value)
            if not self._filling:
                on_compare(name, ckpt)

        self.compare.on_update(compare)
        self.compare_ckpt.on_update(compare)
        for h in (self.show_rejected, self.show_first, self.show_second, self.grasp_colour, self.show_frames):
            h.on_update(lambda _: on_change())

    @property
    def drawn(self) -> GraspsDrawn:
        return GraspsDrawn(
            cast(GraspColoring, str(self.grasp_colour.value)),
            bool(self.show_first.value),
            bool(self.show_rejected.value),
            bool(self.show_second.value),
            bool(self.show_frames.value),
        )

    def show_checkpoints(self, checkpoints: Sequence[Path]) -> None:
        """The checkpoints the second planner may run on, without comparing anew."""
        opts = (ITS_DEFAULT, *(str(c) for c in checkpoints))
        if tuple(self.compare_ckpt.options) != opts:
            self._filling = True
            try:
                self.compare_ckpt.options = opts
            finally:
                self._filling = False

    def show(self, info: str, legend: str) -> None:
        """The two planners' grasps compared (``info``, empty: no comparison) and the colours' legend."""
        set_content(self.compare_info, info)
        set_content(self.grasp_bar, legend)


class VolumeControls:
    """How the quality volume and a network's occupancy are drawn: ``on_change()``,
    ``on_slice_here()`` (the slice through the selected grasp asked for)."""

    def __init__(
        self, gui: viser.GuiApi, *, on_change: Callable[[], None], on_slice_here: Callable[[], None]
    ) -> None:
        self.quality_view = gui.add_dropdown(
            "Quality volume", ("points", "slice", "off"), initial_value="points",
            hint="the post-processed quality: voxels above the lower bound, or one plane of them",
        )  # fmt: skip
        self.quality_min = gui.add_slider("Show quality above", 0.0, 1.0, 0.05, 0.7)
        self.slice_axis = gui.add_dropdown("Slice axis", SLICE_AXES, initial_value="z")
        self.slice_index = gui.add_slider("Slice position (voxel)", 0, 39, 1, 12)
        self.btn_slice_here = gui.add_button("Slice through the selected grasp", icon=viser.Icon.CROSSHAIR)
        self.volume_bar = gui.add_markdown("")
        self.occupancy_view = gui.add_dropdown(
            "Occupancy (GIGA)", OCCUPANCY_VIEWS, initial_value="surface",
            hint="where the network believes matter is: its occupancy's 0.5 surface (violet), or its "
            "outline in the quality volume's slice; against the scan's surface",
        )  # fmt: skip
        for h in (
            self.occupancy_view,
            self.quality_view,
            self.quality_min,
            self.slice_axis,
            self.slice_index,
        ):
            h.on_update(lambda _: on_change())
        self.btn_slice_here.on_click(lambda _: on_slice_here())

    @property
    def occupancy(self) -> str:
        """How the occupancy is drawn (:data:`OCCUPANCY_VIEWS`)."""
        return str(self.occupancy_view.value)

    @property
    def quality(self) -> QualityView:
        """How the quality is drawn; the slice's controls show where a slice is drawn (of the
        quality, or the occupancy's outline)."""
        mode = cast(QualityMode, str(self.quality_view.value))
        self.slice_axis.visible = self.slice_index.visible = mode == "slice" or self.occupancy == "slice"
        return QualityView(
            mode, float(self.quality_min.value), str(self.slice_axis.value), int(self.slice_index.value)
        )

    def show(self, legend: str, *, can_slice_here: bool) -> None:
        """The volume's colour bar (empty: none drawn); the slice through the selection offered."""
        set_content(self.volume_bar, legend)
        self.btn_slice_here.disabled = not can_slice_here

    def show_slice(self, voxel: tuple[int, int, int]) -> None:
        """The slice through ``voxel`` along the chosen axis."""
        self.quality_view.value = "slice"  # type: ignore[misc]  # viser's stubs: read-only
        self.slice_index.value = int(voxel[SLICE_AXES.index(str(self.slice_axis.value))])  # type: ignore[misc]


class DetectionPanel:
    """The tab: :attr:`picker`, :attr:`settings`, :attr:`comparison` and :attr:`volume`, in
    that order on the page (their callbacks: theirs)."""

    def __init__(
        self,
        gui: viser.GuiApi,
        tabs: viser.GuiTabGroupHandle,
        *,
        params: DetectionParams,
        planner: str,
        planners: Sequence[str],
        checkpoints: Sequence[str],
        checkpoint: str | None,
        on_checkpoint: Callable[[str], None],
        on_load_checkpoint: Callable[[str], None],
        on_typed_checkpoint: Callable[[str], None] | None = None,
        on_upload_checkpoint: Callable[[str, bytes], None] | None = None,
        on_params: Callable[[dict[str, Any]], None],
        on_planner: Callable[[str], None],
        on_compare: Callable[[str | None, str | None], None],
        on_change: Callable[[], None],
        on_slice_here: Callable[[], None],
    ) -> None:
        with tabs.add_tab("Detection", viser.Icon.TARGET):
            self.picker = PlannerPicker(gui, planner=planner, planners=planners, checkpoints=checkpoints,
                                        checkpoint=checkpoint, on_planner=on_planner, on_checkpoint=on_checkpoint,
                                        on_load_checkpoint=on_load_checkpoint, on_typed_checkpoint=on_typed_checkpoint,
                                        on_upload_checkpoint=on_upload_checkpoint)  # fmt: skip
            self.settings = DetectionSettings(gui, params=params, on_params=on_params)
            self.comparison = Comparison(
                gui, planners=planners, checkpoints=checkpoints, on_compare=on_compare, on_change=on_change
            )
            self.volume = VolumeControls(gui, on_change=on_change, on_slice_here=on_slice_here)

    def show_planner(
        self,
        name: str,
        checkpoints: Sequence[Path],
        current: Path | None,
        *,
        volumes: bool,
        needs_checkpoint: bool = True,
    ) -> None:
        """The planner in use and its checkpoint, the lists to pick from, its settings enabled
        where it predicts volumes."""
        self.picker.show(name, checkpoints, current, needs_checkpoint=needs_checkpoint)
        self.comparison.show_checkpoints(checkpoints)
        self.settings.enable(volumes)
