"""VGN behind the planner interface: the network's quality, orientation and width at every
voxel of the scan's grid (:func:`vgn.volumes.predict`), post-processed by the shared
:class:`vgn.detection.Detector`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from vgn.planners.base import Prediction, Scan
from vgn.volumes import predict

__all__ = ["VGNPlanner", "load_vgn"]


class VGNPlanner:
    """VGN on a loaded :class:`vgn.network.ConvNet` (``load_network``; its ``metadata`` names
    the checkpoint). ``fast``: bf16 + channels_last_3d on CPU; None: where that is this CPU's
    faster path (:func:`vgn.precision.cpu_precision`)."""

    name = "vgn"

    def __init__(self, net, *, fast: bool | None = None) -> None:
        self.net = net
        self.fast = fast

    def identity(self) -> dict[str, Any]:
        meta = getattr(self.net, "metadata", {}) or {}
        path = meta.get("path")
        return {
            "planner": self.name,
            "checkpoint": None if path is None else Path(path).name,
            "sha256": meta.get("sha256"),
        }

    def predict(self, scan: Scan, *, rng: np.random.Generator, tta: int = 1) -> Prediction:
        vol = predict(self.net, scan.fused.grid, scan.fused.voxel_size, fast=self.fast, tta=tta)
        return Prediction(volumes=vol, timings_ms={"network": vol.network_ms}, precision=vol.precision)


def load_vgn(checkpoint: Path | None, *, fast: bool | None = None, device: str = "auto") -> VGNPlanner:
    """The VGN planner on ``checkpoint`` (a :class:`vgn.network.CheckpointError` names a bad file)."""
    from vgn.network import load_network  # torch only where a network is loaded

    assert checkpoint is not None  # the registry gives the default
    return VGNPlanner(load_network(checkpoint, device=device), fast=fast)
