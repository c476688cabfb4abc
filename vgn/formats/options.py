"""How a recording is read (:class:`ReadOptions`, the one place its options are declared) and
which of its frames are kept: every reader of :mod:`vgn.formats` takes them from here."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vgn.observation import ObservationError

__all__ = ["MAX_FRAMES", "ReadOptions", "spread_frames", "check_frame_count"]

#: most frames one observation fuses (more are spread out to this many with ``frames``)
MAX_FRAMES = 200


@dataclass(frozen=True, kw_only=True)
class ReadOptions:
    """How a recording is read.

    Attributes:
        frames: use this many frames, spread evenly over the recording (all of them, up to
            200, when left out).
        depth_topic: a bag's depth image topic (sensor_msgs/Image, 16UC1 millimetres or
            32FC1 metres); left out, the bag's only depth image topic.
        base_frame: the tf frame the bag's camera poses are given in (the robot's base);
            left out, the root of the tf tree.
        start: seconds after the bag's first message where reading starts.
        end: seconds after the bag's first message where reading ends.
    """

    frames: int | None = None
    depth_topic: str | None = None
    base_frame: str | None = None
    start: float | None = None
    end: float | None = None

    def __post_init__(self) -> None:
        if self.frames is not None and not 1 <= self.frames <= MAX_FRAMES:
            raise ObservationError(f"frames must be 1 to {MAX_FRAMES}, got {self.frames}")
        for name in ("start", "end"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v >= 0):
                raise ObservationError(f"{name} must be seconds >= 0, got {v}")
        if self.start is not None and self.end is not None and self.end <= self.start:
            raise ObservationError(f"end ({self.end} s) must come after start ({self.start} s)")
        post = getattr(super(), "__post_init__", None)  # a command's other bases' checks (DetectConfig)
        if post is not None:
            post()


def spread_frames(n: int, frames: int | None) -> list[int]:
    """The indices of ``frames`` of ``n`` frames spread evenly (first and last included);
    all of them when ``frames`` is None or at least ``n``."""
    if frames is None or frames >= n:
        return list(range(n))
    if frames == 1:
        return [0]
    return sorted({int(round(i * (n - 1) / (frames - 1))) for i in range(frames)})


def check_frame_count(path: str | Path, n: int) -> None:
    """Refuse more than :data:`MAX_FRAMES` frames (before they are decoded, where a reader can)."""
    if n > MAX_FRAMES:
        raise ObservationError(
            f"{path}: {n} frames; at most {MAX_FRAMES} are fused (pick some with --frames N, spread evenly)"
        )
