"""The grasps on the scan shown: who detects them (the planner and its settings), the
detections, the selection, and a second checkpoint's grasps on the same scan.

State only, without locks (the :class:`app.session.Session` that holds it takes them); the
detection itself is the library's (:class:`vgn.detection.Detector`, :mod:`vgn.antipodal`).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any, cast

import numpy as np

from app.errors import AppError
from vgn.antipodal import AntipodalPlanner
from vgn.benchmark import PLANNERS, Planner
from vgn.detection import DetectionParams, Detector
from vgn.grasp import Detections, Grasp, match_grasps
from vgn.network import ConvNet
from vgn.tsdf import FusedGrid

__all__ = ["DetectionState"]


class DetectionState:
    """The planner, its settings and what it found on the last scan (see the module)."""

    def __init__(self) -> None:
        self.params = DetectionParams()
        #: who proposes grasps: the network (with :attr:`params`) or the geometric baseline
        self.planner: Planner = "vgn"
        self.detector: Detector | None = None
        self.antipodal = AntipodalPlanner()
        self.detections = Detections()
        #: the index into :attr:`detections` of the grasp selected, or None
        self.selected: int | None = None
        #: a second checkpoint detecting on the same scan with the same settings (compare)
        self.compare_checkpoint: Path | None = None
        self.compare_detector: Detector | None = None
        self.compare_detections = Detections()
        #: the scan's seed of the random strategy: the same scan gives the same order
        self.rng_seed = 0
        self._fused: FusedGrid | None = None

    def planner_now(self) -> Detector | AntipodalPlanner | None:
        """What detects grasps now (None: the vgn planner without a checkpoint)."""
        return self.antipodal if self.planner == "antipodal" else self.detector

    def set_network(self, net: ConvNet) -> None:
        self.detector = Detector(net, self.params)

    def detect(self, fused: FusedGrid | None) -> None:
        """Detect on ``fused`` (None: no scan, no grasps); the selection is cleared."""
        self._fused = fused
        self.selected = None
        planner = self.planner_now()
        if planner is None or fused is None:
            self.detections = Detections()
        else:
            self.detections = planner.detect_fused(fused, rng=self._rng(), params=self.params)
        self._detect_compare()

    def redetect(self) -> None:
        """Detect again on the last scan (another planner or checkpoint)."""
        self.detect(self._fused)

    def set_compare(self, path: Path | None, net: ConvNet | None) -> None:
        """Detect with checkpoint ``path`` (its network ``net``) too (None: stop comparing)."""
        if path is None or net is None:
            self.compare_checkpoint, self.compare_detector = None, None
            self.compare_detections = Detections()
            return
        self.compare_checkpoint, self.compare_detector = path, Detector(net, self.params)
        self._detect_compare()

    def _detect_compare(self) -> None:
        if self.compare_detector is None or self._fused is None or self.planner != "vgn":
            self.compare_detections = Detections()
            return
        self.compare_detections = self.compare_detector.detect_fused(
            self._fused, rng=self._rng(), params=self.params
        )

    def _rng(self) -> np.random.Generator:
        return np.random.default_rng(self.rng_seed)

    def comparison(self) -> dict[str, Any]:
        """The two checkpoints' grasps on this scan: counts, and which grasps only one has
        (:func:`vgn.grasp.match_grasps`)."""
        pairs, only_a, only_b = match_grasps(self.detections, self.compare_detections)
        return {"a": len(self.detections), "b": len(self.compare_detections), "both": len(pairs),
                "only_a": only_a, "only_b": only_b}  # fmt: skip

    def set_planner(self, name: str) -> None:
        """Detect with the network ("vgn") or the geometric baseline ("antipodal")."""
        if name not in PLANNERS:
            raise AppError(f"unknown planner {name!r}: expected one of {PLANNERS}")
        self.planner = cast(Planner, name)
        self.redetect()

    def set_params(self, **changes: Any) -> None:
        """Change the detection parameters (:class:`DetectionParams`); only the post-processing
        runs again (the network too for another ``tta``). A floor above ε is taken as ε (it
        changes nothing there)."""
        try:
            params = replace(self.params, **changes)
            if params.floor is not None and params.floor > params.threshold:
                params = replace(params, floor=params.threshold)
        except (TypeError, ValueError) as exc:
            raise AppError(f"bad detection parameter: {exc}") from None
        self.params = params
        if self.planner == "vgn" and self.detector is not None and self.detector.volumes is not None:
            self.detections = self.detector.redetect(params, rng=self._rng())
            self.selected = None
        if self.compare_detector is not None and self.compare_detector.volumes is not None:
            self.compare_detections = self.compare_detector.redetect(params, rng=self._rng())

    def select(self, index: int | None) -> Grasp | None:
        """Select grasp ``index`` of :attr:`detections` (None: none)."""
        if index is not None and not 0 <= index < len(self.detections):
            raise AppError(f"no grasp {index} (there are {len(self.detections)})")
        self.selected = None if index is None else int(index)
        return None if self.selected is None else self.detections[self.selected]

    def show(self, detections: Detections, executed: Grasp) -> None:
        """Show recorded ``detections`` (an opened attempt's) with the ``executed`` grasp
        selected (put first if they do not hold it)."""
        idx = detections.find(executed)
        if idx is None:
            detections = Detections([executed] + list(detections), detections.timings_ms, detections.params)
            idx = 0
        self.detections, self.selected = detections, idx
