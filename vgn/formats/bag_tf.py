"""A ROS bag's tf tree (:class:`TfTree`): each frame's parent with its static transform or its
timed samples, a camera's pose in the base frame at a stamp (dynamic links interpolated), the
base frame picked, and the spans of bag time whose ``/tf`` is read (:mod:`vgn.formats.bag`
reads the messages into it)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from vgn.geometry import Rotation, Transform
from vgn.observation import ObservationError

__all__ = ["NS", "TF_TOLERANCE", "TF_WINDOW", "TfTree", "TfGapError", "tf_windows", "base_frame", "listing"]

#: nanoseconds a second (bag time and stamps are in ns)
NS = 10**9
#: a frame farther than this (s) from every tf sample of a dynamic link on its chain is an error
TF_TOLERANCE = 0.1
#: ``/tf`` is read only within this many seconds (bag time) of a chosen frame
TF_WINDOW = 1.0


class TfGapError(ObservationError):
    """A frame too far in time from every sample of a dynamic link (internal: turned into an
    ObservationError naming the message and the link)."""


class TfTree:
    """The tf tree of a bag: each child frame's parent, with its static transform or its
    timed samples."""

    def __init__(self, src: str) -> None:
        self.src = src
        self.parent: dict[str, str] = {}
        self.conflict: dict[str, set[str]] = {}
        self.static: dict[str, Transform] = {}
        self.samples: dict[str, list[tuple[int, Transform]]] = {}
        self._arrays: dict[str, tuple[np.ndarray, list[Transform]]] = {}

    def add(self, parent: str, child: str, stamp: int, T: Transform, static: bool) -> None:
        old = self.parent.setdefault(child, parent)
        if old != parent:
            self.conflict.setdefault(child, {old}).add(parent)
            return
        if static:
            self.static[child] = T
        else:
            self.samples.setdefault(child, []).append((stamp, T))

    @property
    def frames(self) -> set[str]:
        return set(self.parent) | set(self.parent.values())

    @property
    def roots(self) -> list[str]:
        return sorted(set(self.parent.values()) - set(self.parent))

    def chain(self, frame: str) -> list[str]:
        """``frame`` and its ancestors up to its root."""
        out = [frame]
        while out[-1] in self.parent:
            out.append(self.parent[out[-1]])
            if len(out) > len(self.parent) + 1:
                raise ObservationError(f"{self.src}: tf holds a loop through {out[-1]}")
        return out

    def link(self, child: str, t: int) -> Transform:
        """T_parent_child at stamp ``t`` (ns)."""
        if child in self.conflict:
            raise ObservationError(
                f"{self.src}: tf gives frame {child} several parents "
                f"({', '.join(sorted(self.conflict[child]))}; tf is a tree)"
            )
        if child not in self.samples:
            return self.static[child]
        if child not in self._arrays:
            pairs = sorted(self.samples[child], key=lambda p: p[0])
            self._arrays[child] = (np.array([p[0] for p in pairs], dtype=np.int64), [p[1] for p in pairs])
        stamps, Ts = self._arrays[child]
        i = int(np.searchsorted(stamps, t))
        near = min(abs(int(stamps[j]) - t) for j in (i - 1, i) if 0 <= j < len(stamps))
        if near > TF_TOLERANCE * NS:
            raise TfGapError(
                f"the nearest tf of {self.parent[child]} -> {child} is {near / NS:.3f} s away "
                f"(more than {TF_TOLERANCE} s)"
            )
        if i == 0:
            return Ts[0]
        if i == len(stamps):
            return Ts[-1]
        t0, t1 = int(stamps[i - 1]), int(stamps[i])
        a = 0.0 if t1 == t0 else (t - t0) / (t1 - t0)
        A, B = Ts[i - 1], Ts[i]
        rotation = A.rotation * Rotation.from_rotvec(a * (A.rotation.inv() * B.rotation).as_rotvec())
        return Transform(rotation, (1 - a) * A.translation + a * B.translation)

    def pose(self, base: str, frame: str, t: int) -> Transform:
        """T_base_frame at stamp ``t``, composed through their lowest common ancestor."""
        up_frame, up_base = self.chain(frame), self.chain(base)
        common = next(f for f in up_frame if f in set(up_base))

        def to_common(chain: list[str]) -> Transform:
            T = Transform.identity()
            for f in chain[: chain.index(common)]:
                T = self.link(f, t) * T
            return T

        return to_common(up_base).inverse() * to_common(up_frame)


def tf_windows(times: Sequence[int]) -> list[tuple[int, int]]:
    """Disjoint [start, stop) spans of bag time within :data:`TF_WINDOW` of ``times``."""
    out: list[tuple[int, int]] = []
    pad = int(TF_WINDOW * NS)
    for t in sorted(times):
        lo, hi = max(t - pad, 0), t + pad + 1
        if out and lo <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], hi))
        else:
            out.append((lo, hi))
    return out


def base_frame(tf: TfTree, src: str, camera: str, base: str | None) -> str:
    frames = tf.frames
    if camera not in frames:
        raise ObservationError(
            f"{src}: the camera frame {camera!r} (the depth images' frame_id) is not in tf "
            f"(frames: {listing(frames)})"
        )
    cam_root = tf.chain(camera)[-1]
    if base is None:
        roots = tf.roots
        if len(roots) != 1:
            raise ObservationError(
                f"{src}: tf has {len(roots)} roots ({', '.join(roots) or 'none: a loop'}); pick the base frame "
                f"with base_frame (the camera frame {camera} hangs under {cam_root})"
            )
        return roots[0]
    if base not in frames:
        raise ObservationError(
            f"{src}: no tf path from the camera frame {camera} to the base frame {base!r}: {base!r} is not in "
            f"tf (frames: {listing(frames)})"
        )
    if tf.chain(base)[-1] != cam_root:
        raise ObservationError(
            f"{src}: no tf path from the camera frame {camera} to the base frame {base} (the camera hangs "
            f"under {cam_root}, the base under {tf.chain(base)[-1]}: two separate tf trees)"
        )
    return base


def listing(names: Iterable[str], most: int = 12) -> str:
    """``names`` sorted and comma-separated, the first ``most`` of them when there are more."""
    out = sorted(names)
    if not out:
        return "none"
    if len(out) > most:
        return ", ".join(out[:most]) + f", ... ({len(out)} in all)"
    return ", ".join(out)
