"""ROS bags: ROS 1 ``.bag`` files (RealSense Viewer's recordings included), ROS 2 bag folders
(``metadata.yaml`` with sqlite3 or MCAP storage) and bare ``.mcap`` / ``.db3`` files, read
with rosbags' ``AnyReader``.

What is read:

- depth: the ``sensor_msgs/Image`` messages of one topic (``depth_topic``; left out, the
  bag's only Image topic whose encoding is depth). Encodings ``16UC1`` and ``mono16`` are
  16-bit millimetres (RealSense Viewer writes ``mono16``; its ``Depth Units`` option,
  ``/device_<d>/sensor_<s>/option/Depth Units/value``, gives the metres a unit when it is
  in the bag, e.g. 0.0001 for a D405), ``32FC1`` is metres (REP 118). Any other encoding
  (``rgb8``, ``bgr8``, ``mono8``, ...) is refused; ``sensor_msgs/CompressedImage``
  (``compressedDepth``) is not read.
- intrinsics: ``K``, width and height of the ``sensor_msgs/CameraInfo`` of the depth topic,
  found as ``<ns>/camera_info`` beside ``<ns>/<image>`` (ROS drivers), as
  ``<stream>/info/camera_info`` beside ``<stream>/image/data`` (RealSense Viewer), or else
  as the CameraInfo whose ``header.frame_id`` is the images' ``frame_id``. Its first
  message is used. Lens distortion (``D``) is not undone (ROS depth topics are rectified,
  ``image_rect_raw``), and binning / ROI are not applied: the CameraInfo must be of the
  images' size.
- camera poses: ``/tf`` and ``/tf_static`` (``tf2_msgs/TFMessage``). Each frame's camera is
  the image's ``header.frame_id`` (the optical frame, OpenCV axes) at the image's
  ``header.stamp`` (the bag's receive time when the stamp is zero), composed along the tf
  tree into ``base_frame`` (left out: the root of the tf tree; a forest of several roots
  needs ``base_frame``). A dynamic link (one on ``/tf``) is interpolated between the two tf
  samples around the stamp (linear in translation, slerp in rotation), or held from the
  nearest one at either end; a frame more than :data:`TF_TOLERANCE` from every sample of
  one of its links is an error (pick another span with ``start`` / ``end``), as is a camera
  frame with no tf path to the base frame. A bag with neither tf topic is read in the
  camera's frame (the camera is the world), which is only taken for a single frame
  (``frames=1``): frames of a camera without poses are not fused.
- frames: the depth messages from ``start`` to ``end`` (seconds after the bag's first
  message), spread evenly to ``frames`` of them (all of them up to
  :data:`~vgn.formats.options.MAX_FRAMES` when left out).

The result's cameras are ``T_cam_base``: the base frame is the observation's world frame
(``T_base_workspace`` identity; the caller places the workspace).

Messages are read lazily: a first pass takes the depth topic's timestamps (from a ROS 1
bag's index without reading a message; from the storage otherwise, dropping each message
as it is read), then only the chosen frames are read and deserialized. Of ``/tf`` only the
messages within :data:`TF_WINDOW` of a chosen frame are read; ``/tf_static`` is read whole.

RealSense Viewer's recordings carry no tf: they are read as one frame in the camera's
frame; their own extrinsics between streams (``.../tf/<n>``, ``geometry_msgs/Transform``),
stream infos and a T265's pose stream are not read.
"""

from __future__ import annotations

import re
import shutil
import struct
from bisect import bisect_left
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, NamedTuple

import numpy as np

from vgn.camera import CameraIntrinsic
from vgn.formats.depth import depth_metres
from vgn.formats.options import MAX_FRAMES, ReadOptions, spread_frames
from vgn.geometry import Rotation, Transform
from vgn.observation import Observation, ObservationError

if TYPE_CHECKING:
    from rosbags.highlevel import AnyReader
    from rosbags.interfaces import Connection, TopicInfo
    from rosbags.typesys.store import Typestore

__all__ = [
    "TF_TOLERANCE",
    "TF_WINDOW",
    "BagKind",
    "BagMessage",
    "read_bag",
    "write_bag",
    "depth_messages",
    "write_messages",
    "image_message",
    "camera_info_message",
    "tf_message",
    "float32_message",
]

#: the files of a bag (ROS 1 ``.bag``; ROS 2's storage files)
BAG_SUFFIXES = (".bag", ".mcap", ".db3")
#: a frame farther than this (s) from every tf sample of a dynamic link on its chain is an error
TF_TOLERANCE = 0.1
#: ``/tf`` is read only within this many seconds (bag time) of a chosen frame
TF_WINDOW = 1.0

IMAGE = "sensor_msgs/msg/Image"
COMPRESSED_IMAGE = "sensor_msgs/msg/CompressedImage"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
FLOAT32 = "std_msgs/msg/Float32"
TF_TOPICS = ("/tf", "/tf_static")

#: depth encodings: numpy type (little-endian) and whether it is millimetres (else metres)
DEPTH_ENCODINGS = {"16uc1": ("u2", True), "mono16": ("u2", True), "32fc1": ("f4", False)}

_NS = 10**9

Topics = dict[str, "TopicInfo"]


def _listing(names: Iterable[str], most: int = 12) -> str:
    """``names`` sorted and comma-separated, the first ``most`` of them when there are more."""
    out = sorted(names)
    if not out:
        return "none"
    if len(out) > most:
        return ", ".join(out[:most]) + f", ... ({len(out)} in all)"
    return ", ".join(out)


def _is_depth_encoding(encoding: str) -> bool:
    return encoding.lower() in DEPTH_ENCODINGS


# reading ---------------------------------------------------------------------------------------


def _bag_errors() -> tuple[type[BaseException], ...]:
    """What rosbags and its storage libraries raise on a file that is not a readable bag."""
    from rosbags.highlevel import AnyReaderError
    from rosbags.rosbag1 import ReaderError as ReaderError1
    from rosbags.rosbag2 import ReaderError as ReaderError2
    from rosbags.serde import SerdeError
    from rosbags.typesys import TypesysError

    errors: list[type[BaseException]] = [
        AnyReaderError,
        ReaderError1,
        ReaderError2,
        SerdeError,
        TypesysError,
        struct.error,
        EOFError,
        OSError,
        ValueError,  # numpy's and the storages' checks (UnicodeDecodeError too)
        KeyError,
        IndexError,
        AssertionError,  # rosbag1's checks of a damaged index
        RuntimeError,  # lz4
    ]
    try:
        import apsw

        errors.append(apsw.Error)
    except ImportError:  # pragma: no cover
        pass
    try:
        import zstandard

        errors.append(zstandard.ZstdError)
    except ImportError:  # pragma: no cover
        pass
    return tuple(errors)


@contextmanager
def _open(path: Path) -> Iterator[AnyReader]:
    """An open AnyReader of ``path``; raises :class:`ObservationError` naming the file for
    anything that is not a readable bag (also while the caller reads from it)."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    src = str(path)
    if not path.exists():
        raise ObservationError(f"{src}: file not found")
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            raise ObservationError(f"{src}: a folder without metadata.yaml is not a ROS 2 bag")
    elif path.suffix not in BAG_SUFFIXES:
        raise ObservationError(
            f"{src}: a ROS bag's name ends in .bag (ROS 1), .mcap or .db3 (ROS 2), in lower case"
        )
    ros1 = path.is_file() and path.suffix == ".bag"
    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    try:
        with AnyReader([path], default_typestore=store) as reader:
            yield reader
    except ObservationError:
        raise
    except FileNotFoundError as exc:
        raise ObservationError(f"{src}: file not found ({exc})") from None
    except _bag_errors() as exc:
        why = str(exc) or type(exc).__name__
        raise ObservationError(f"{src}: not a readable ROS bag ({why})") from None


def _conns(topics: Topics, topic: str, msgtype: str) -> list[Connection]:
    info = topics.get(topic)
    return [] if info is None else [c for c in info.connections if c.msgtype == msgtype]


def _first(reader: AnyReader, conns: Sequence[Connection]) -> tuple[Any, int] | None:
    """The first message of ``conns`` deserialized, with its bag time; None when there is none."""
    gen = reader.messages(connections=conns)
    try:
        for conn, t, raw in gen:
            return reader.deserialize(raw, conn.msgtype), t
    finally:
        gen.close()
    return None


def _timestamps(
    reader: AnyReader, conns: Sequence[Connection], start: int | None, stop: int | None
) -> list[int]:
    """The bag times of the messages of ``conns`` in [start, stop), without keeping (or, for
    ROS 1, reading) the messages."""
    from rosbags.rosbag1 import Reader as Reader1

    if all(isinstance(c.owner, Reader1) for c in conns):
        times = []
        for c in conns:
            owner: Any = c.owner
            times += [
                e.time
                for e in owner.indexes.get(c.id, [])
                if (start is None or e.time >= start) and (stop is None or e.time < stop)
            ]
        return sorted(times)
    return [t for _, t, _ in reader.messages(connections=conns, start=start, stop=stop)]


def _message_at(reader: AnyReader, conns: Sequence[Connection], t: int, nth: int) -> Any:
    """The ``nth`` message (0: the first) of ``conns`` at bag time ``t``, deserialized."""
    gen = reader.messages(connections=conns, start=t, stop=t + 1)
    try:
        for k, (conn, _, raw) in enumerate(gen):
            if k == nth:
                return reader.deserialize(raw, conn.msgtype)
    finally:
        gen.close()
    raise ObservationError(f"message at {t} ns vanished between two reads")  # pragma: no cover


def _stamp(header: Any) -> int:
    return int(header.stamp.sec) * _NS + int(header.stamp.nanosec)


def _frame(frame_id: str) -> str:
    return frame_id.lstrip("/")  # tf1's "/base_link" is tf2's "base_link"


def _pick_depth_topic(reader: AnyReader, topics: Topics, src: str) -> str:
    """The bag's only Image topic of a depth encoding (its first message tells)."""
    images = sorted(name for name, info in topics.items() if info.msgcount and _conns(topics, name, IMAGE))
    if not images:
        compressed = sorted(
            n for n, info in topics.items() if info.msgcount and _conns(topics, n, COMPRESSED_IMAGE)
        )
        extra = (
            f"; compressed images ({', '.join(compressed)}) are not read: record the raw depth topic"
            if compressed
            else ""
        )
        raise ObservationError(
            f"{src}: no sensor_msgs/Image topic with messages (topics: {_listing(topics)}){extra}"
        )
    encodings = {}
    for name in images:
        first = _first(reader, _conns(topics, name, IMAGE))
        encodings[name] = "" if first is None else str(first[0].encoding)
    depth = [name for name in images if _is_depth_encoding(encodings[name])]
    if not depth:
        seen = ", ".join(f"{n} is {encodings[n] or 'empty'}" for n in images)
        raise ObservationError(
            f"{src}: no depth image topic ({seen}; depth is 16UC1 or mono16 millimetres, or 32FC1 metres)"
        )
    if len(depth) > 1:
        raise ObservationError(
            f"{src}: several depth image topics ({', '.join(depth)}); pick one with depth_topic (--depth-topic)"
        )
    return depth[0]


def _depth_image(msg: Any, where: str, scale: float) -> np.ndarray:
    """A sensor_msgs/Image of a depth encoding as float32 metres."""
    encoding = str(msg.encoding)
    if not _is_depth_encoding(encoding):
        raise ObservationError(
            f"{where}: encoding {encoding or 'empty'!r} is not depth (expected 16UC1 or mono16 "
            "millimetres, or 32FC1 metres)"
        )
    kind, mm = DEPTH_ENCODINGS[encoding.lower()]
    dtype = np.dtype(kind).newbyteorder(">" if msg.is_bigendian else "<")
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    data = np.asarray(msg.data, dtype=np.uint8).reshape(-1)
    if h <= 0 or w <= 0:
        raise ObservationError(f"{where}: an empty {w}x{h} image")
    if step < w * dtype.itemsize or data.size < h * step:
        raise ObservationError(
            f"{where}: a {w}x{h} {encoding} image needs rows of {w * dtype.itemsize} bytes, but step is "
            f"{step} and the data holds {data.size} bytes"
        )
    rows = data[: h * step].reshape(h, step)[:, : w * dtype.itemsize]
    img = np.ascontiguousarray(rows).view(dtype).reshape(h, w).astype(dtype.newbyteorder("="))
    return depth_metres(img, where, scale=scale if mm else 0.001)


def _realsense_depth_units(reader: AnyReader, topics: Topics, depth_topic: str) -> float | None:
    """RealSense Viewer's ``Depth Units`` option of the depth stream's sensor (m a unit)."""
    m = re.match(r"^(/device_\d+/sensor_\d+)/[^/]+/image/data$", depth_topic)
    if not m:
        return None
    conns = _conns(topics, f"{m[1]}/option/Depth Units/value", FLOAT32)
    first = _first(reader, conns) if conns else None
    if first is None:
        return None
    v = float(first[0].data)
    return v if np.isfinite(v) and 0 < v <= 0.1 else None


def _intrinsic(
    reader: AnyReader, topics: Topics, src: str, depth_topic: str, frame_id: str, size: tuple[int, int]
) -> CameraIntrinsic:
    """The intrinsics of the depth topic's CameraInfo (see the module docstring)."""
    infos = sorted(n for n, i in topics.items() if i.msgcount and _conns(topics, n, CAMERA_INFO))
    names = [depth_topic.rsplit("/", 1)[0] + "/camera_info"]
    if m := re.match(r"^(.*)/image/data$", depth_topic):
        names.append(m[1] + "/info/camera_info")
    found: tuple[str, Any] | None = None
    for name in names:
        if name in infos:
            first = _first(reader, _conns(topics, name, CAMERA_INFO))
            if first is not None:
                found = (name, first[0])
                break
    if found is None and frame_id:
        for name in infos:
            first = _first(reader, _conns(topics, name, CAMERA_INFO))
            if first is not None and _frame(str(first[0].header.frame_id)) == frame_id:
                found = (name, first[0])
                break
    if found is None:
        raise ObservationError(
            f"{src}: no sensor_msgs/CameraInfo for the depth topic {depth_topic} (looked for "
            f"{' and '.join(names)}, and for one of frame_id {frame_id!r}; camera_info topics: "
            f"{_listing(infos)})"
        )
    name, info = found
    where = f"{src}: {name} (the camera info of {depth_topic})"
    k = np.asarray(info.k if hasattr(info, "k") else info.K, dtype=np.float64).reshape(-1)  # ROS 2, ROS 1
    if k.shape != (9,) or not np.any(k):
        raise ObservationError(
            f"{where}: K is all zero (the camera is not calibrated), so the depth cannot be placed"
        )
    w, h = int(info.width), int(info.height)
    if (w, h) == (0, 0):
        w, h = size
    if (w, h) != size:
        raise ObservationError(
            f"{where}: the camera info is for {w}x{h} but the depth images are {size[0]}x{size[1]}"
        )
    try:
        return CameraIntrinsic(w, h, float(k[0]), float(k[4]), float(k[2]), float(k[5]))
    except ValueError as exc:
        raise ObservationError(f"{where}: bad K ({exc})") from None


class _TfGapError(ObservationError):
    """A frame too far in time from every sample of a dynamic link (internal: turned into an
    ObservationError naming the message and the link)."""


class _Tf:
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
        if near > TF_TOLERANCE * _NS:
            raise _TfGapError(
                f"the nearest tf of {self.parent[child]} -> {child} is {near / _NS:.3f} s away "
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


def _read_tf(reader: AnyReader, topics: Topics, src: str, windows: list[tuple[int, int]]) -> _Tf | None:
    """/tf_static whole and /tf within ``windows`` (bag time); None when the bag has neither."""
    static = _conns(topics, "/tf_static", TF_MESSAGE)
    dynamic = _conns(topics, "/tf", TF_MESSAGE)
    if not static and not dynamic:
        return None
    tf = _Tf(src)

    def take(conns: list[Connection], start: int | None, stop: int | None, is_static: bool) -> None:
        for conn, _, raw in reader.messages(connections=conns, start=start, stop=stop):
            msg: Any = reader.deserialize(raw, conn.msgtype)
            for tr in msg.transforms:
                parent, child = _frame(str(tr.header.frame_id)), _frame(str(tr.child_frame_id))
                q, p = tr.transform.rotation, tr.transform.translation
                try:
                    T = Transform(Rotation.from_quat([q.x, q.y, q.z, q.w]), [p.x, p.y, p.z])
                except ValueError as exc:
                    raise ObservationError(
                        f"{src}: {conn.topic}: the tf {parent} -> {child} ({exc})"
                    ) from None
                if not np.all(np.isfinite(T.translation)):
                    raise ObservationError(
                        f"{src}: {conn.topic}: the tf {parent} -> {child} holds NaN or inf"
                    )
                tf.add(parent, child, _stamp(tr.header), T, is_static)

    if static:
        take(static, None, None, True)
    if dynamic:
        for start, stop in windows:
            take(dynamic, start, stop, False)
    return tf


def _windows(times: Sequence[int]) -> list[tuple[int, int]]:
    """Disjoint [start, stop) spans of bag time within :data:`TF_WINDOW` of ``times``."""
    out: list[tuple[int, int]] = []
    pad = int(TF_WINDOW * _NS)
    for t in sorted(times):
        lo, hi = max(t - pad, 0), t + pad + 1
        if out and lo <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], hi))
        else:
            out.append((lo, hi))
    return out


def _base_frame(tf: _Tf, src: str, camera: str, base: str | None) -> str:
    frames = tf.frames
    if camera not in frames:
        raise ObservationError(
            f"{src}: the camera frame {camera!r} (the depth images' frame_id) is not in tf "
            f"(frames: {_listing(frames)})"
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
            f"tf (frames: {_listing(frames)})"
        )
    if tf.chain(base)[-1] != cam_root:
        raise ObservationError(
            f"{src}: no tf path from the camera frame {camera} to the base frame {base} (the camera hangs "
            f"under {cam_root}, the base under {tf.chain(base)[-1]}: two separate tf trees)"
        )
    return base


def read_bag(path: Path, options: ReadOptions | None = None) -> Observation:
    """A ROS bag (see the module docstring) as an observation, its cameras ``T_cam_base``."""
    options = options or ReadOptions()
    path = Path(path)
    src = str(path)
    with _open(path) as reader:
        topics = reader.topics  # computed on each access: once here
        topic = options.depth_topic or _pick_depth_topic(reader, topics, src)
        conns = _conns(topics, topic, IMAGE)
        if not conns:
            info = topics.get(topic)
            if info is None:
                images = sorted(n for n in topics if _conns(topics, n, IMAGE))
                raise ObservationError(f"{src}: no topic {topic} (image topics: {_listing(images)})")
            raise ObservationError(f"{src}: {topic} is {info.msgtype}, not sensor_msgs/Image")
        t_first = reader.start_time
        start = None if options.start is None else t_first + int(round(options.start * _NS))
        stop = None if options.end is None else t_first + int(round(options.end * _NS))
        times = _timestamps(reader, conns, start, stop)
        if not times:
            span = reader.duration / _NS if reader.message_count else 0.0
            within = (
                ""
                if start is None and stop is None
                else f" from {options.start or 0:g} s to {'the end' if options.end is None else f'{options.end:g} s'}"
            )
            raise ObservationError(f"{src}: {topic}: no depth image{within} (the bag lasts {span:.3f} s)")
        keep = spread_frames(len(times), options.frames)
        if len(keep) > MAX_FRAMES:
            raise ObservationError(
                f"{src}: {topic}: {len(keep)} depth images; at most {MAX_FRAMES} are fused (pick some with "
                "frames, --frames, or a span with start/end)"
            )
        scale = _realsense_depth_units(reader, topics, topic) or 0.001
        depths: list[np.ndarray] = []
        frame_ids: list[str] = []
        stamps: list[int] = []
        for i in keep:
            t = times[i]
            nth = i - bisect_left(times, t)  # messages sharing one bag time are taken in order
            msg = _message_at(reader, conns, t, nth)
            where = f"{src}: {topic}: message {i} (at {(t - t_first) / _NS:.3f} s)"
            units = float(getattr(msg, "depth_units", 0.0) or 0.0)  # RealSense's own Image field
            depth = _depth_image(msg, where, units if 0 < units <= 0.1 else scale)
            if depths and depth.shape != depths[0].shape:
                raise ObservationError(
                    f"{where}: a {depth.shape[1]}x{depth.shape[0]} image among {depths[0].shape[1]}x"
                    f"{depths[0].shape[0]} ones (frames of one camera are fused)"
                )
            depths.append(depth)
            frame_ids.append(_frame(str(msg.header.frame_id)))
            stamps.append(_stamp(msg.header) or t)
        h, w = depths[0].shape
        intrinsic = _intrinsic(reader, topics, src, topic, frame_ids[0], (w, h))
        tf = _read_tf(reader, topics, src, _windows([times[i] for i in keep]))
        extrinsics = _extrinsics(
            tf, src, topic, options, keep, frame_ids, stamps, [times[i] - t_first for i in keep]
        )
    return Observation(np.stack(depths), intrinsic, extrinsics, source=src)


def _extrinsics(
    tf: _Tf | None,
    src: str,
    topic: str,
    options: ReadOptions,
    keep: list[int],
    frame_ids: list[str],
    stamps: list[int],
    offsets: list[int],
) -> list[Transform]:
    if tf is None:
        if len(keep) > 1:
            raise ObservationError(
                f"{src}: no /tf or /tf_static, so the {len(keep)} depth images of {topic} have no camera "
                "poses; read one (frames=1, --frames 1), which is taken in the camera's frame"
            )
        return [Transform.identity()]
    base_opt = None if options.base_frame is None else _frame(options.base_frame)
    extrinsics, base = [], None
    for i, frame_id, stamp, offset in zip(keep, frame_ids, stamps, offsets):
        where = f"{src}: {topic}: message {i} (at {offset / _NS:.3f} s)"
        if not frame_id:
            raise ObservationError(
                f"{where}: the image has no header.frame_id, so tf cannot place its camera"
            )
        base = _base_frame(tf, src, frame_id, base_opt if base is None else base)
        try:
            T_base_cam = tf.pose(base, frame_id, stamp)
        except _TfGapError as exc:
            raise ObservationError(
                f"{where}: no pose of {frame_id} in {base} at its stamp: {exc} (pick a span with start/end)"
            ) from None
        extrinsics.append(T_base_cam.inverse())
    return extrinsics


# writing (test fixtures) -------------------------------------------------------------------------

BagKind = Literal["ros1", "ros2", "mcap"]


class BagMessage(NamedTuple):
    """One message to write, independent of the ROS version: its topic, type, bag time (ns)
    and fields (see the ``*_message`` builders)."""

    topic: str
    msgtype: str
    stamp: int
    fields: dict[str, Any]


def image_message(topic: str, stamp: int, frame_id: str, img: np.ndarray, encoding: str) -> BagMessage:
    """A sensor_msgs/Image of ``img`` ((H, W) or (H, W, C)), stamped ``stamp``."""
    return BagMessage(
        topic, IMAGE, stamp, {"frame_id": frame_id, "img": np.asarray(img), "encoding": encoding}
    )


def camera_info_message(
    topic: str, stamp: int, frame_id: str, K: np.ndarray | Sequence[float], width: int, height: int
) -> BagMessage:
    """A sensor_msgs/CameraInfo with ``K`` (3x3 or 9 values), no distortion."""
    k = np.asarray(K, dtype=np.float64).reshape(9)
    return BagMessage(
        topic, CAMERA_INFO, stamp, {"frame_id": frame_id, "K": k, "width": width, "height": height}
    )


def tf_message(topic: str, stamp: int, transforms: Sequence[tuple[str, str, Transform]]) -> BagMessage:
    """A tf2_msgs/TFMessage of (parent, child, T_parent_child), each stamped ``stamp``."""
    return BagMessage(topic, TF_MESSAGE, stamp, {"transforms": list(transforms)})


def float32_message(topic: str, stamp: int, value: float) -> BagMessage:
    """A std_msgs/Float32 (RealSense Viewer's option values)."""
    return BagMessage(topic, FLOAT32, stamp, {"data": float(value)})


def _typestore(ros1: bool) -> Typestore:
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    if not ros1:
        return get_typestore(Stores.ROS2_HUMBLE)
    store = get_typestore(Stores.ROS1_NOETIC)
    # Noetic's store lacks tf2_msgs; its ROS 1 definition is this one line
    store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", TF_MESSAGE))
    return store


def _build(store: Typestore, ros1: bool, m: BagMessage) -> Any:
    T = store.types
    f = m.fields

    def header(stamp: int, frame_id: str) -> Any:
        time = T["builtin_interfaces/msg/Time"](sec=stamp // _NS, nanosec=stamp % _NS)
        if ros1:
            return T["std_msgs/msg/Header"](seq=0, stamp=time, frame_id=frame_id)
        return T["std_msgs/msg/Header"](stamp=time, frame_id=frame_id)

    if m.msgtype == IMAGE:
        img = np.asarray(f["img"])
        img = np.ascontiguousarray(img.astype(img.dtype.newbyteorder("<")))
        h, w = img.shape[:2]
        return T[IMAGE](
            header=header(m.stamp, f["frame_id"]),
            height=h,
            width=w,
            encoding=f["encoding"],
            is_bigendian=0,
            step=img.strides[0],
            data=np.frombuffer(img.tobytes(), dtype=np.uint8),
        )
    if m.msgtype == CAMERA_INFO:
        k = np.asarray(f["K"], dtype=np.float64)
        p = np.zeros((3, 4))
        p[:, :3] = k.reshape(3, 3)
        values = {
            "d": np.zeros(5),
            "k": k,
            "r": np.eye(3).reshape(9),
            "p": p.reshape(12),
        }
        if ros1:
            values = {key.upper(): v for key, v in values.items()}
        roi = T["sensor_msgs/msg/RegionOfInterest"](
            x_offset=0, y_offset=0, height=0, width=0, do_rectify=False
        )
        return T[CAMERA_INFO](
            header=header(m.stamp, f["frame_id"]),
            height=int(f["height"]),
            width=int(f["width"]),
            distortion_model="plumb_bob",
            binning_x=0,
            binning_y=0,
            roi=roi,
            **values,
        )
    if m.msgtype == TF_MESSAGE:
        out = []
        for parent, child, Tpc in f["transforms"]:
            q, p = Tpc.rotation.as_quat(), Tpc.translation
            out.append(
                T["geometry_msgs/msg/TransformStamped"](
                    header=header(m.stamp, parent),
                    child_frame_id=child,
                    transform=T["geometry_msgs/msg/Transform"](
                        translation=T["geometry_msgs/msg/Vector3"](x=p[0], y=p[1], z=p[2]),
                        rotation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
                    ),
                )
            )
        return T[TF_MESSAGE](transforms=out)
    if m.msgtype == FLOAT32:
        return T[FLOAT32](data=f["data"])
    raise ValueError(f"cannot write a {m.msgtype}")


def write_messages(path: str | Path, kind: BagKind, messages: Sequence[BagMessage]) -> Path:
    """Write ``messages`` (in time order) as a ROS 1 bag (``kind`` ros1, ``path`` ending in
    .bag), a ROS 2 bag folder with sqlite3 storage (ros2) or a bare MCAP file (mcap, ``path``
    ending in .mcap); returns ``path``."""
    path = Path(path)
    ros1 = kind == "ros1"
    store = _typestore(ros1)
    ordered = sorted(messages, key=lambda m: m.stamp)
    if kind == "ros1":
        from rosbags.rosbag1 import Writer as Writer1

        with Writer1(path) as w1:
            conns1: dict[tuple[str, str], Any] = {}
            for m in ordered:
                key = (m.topic, m.msgtype)
                if key not in conns1:
                    conns1[key] = w1.add_connection(m.topic, m.msgtype, typestore=store)
                w1.write(conns1[key], m.stamp, store.serialize_ros1(_build(store, True, m), m.msgtype))
        return path
    from rosbags.rosbag2 import StoragePlugin
    from rosbags.rosbag2 import Writer as Writer2

    folder = path if kind == "ros2" else path.with_name(path.name + ".folder")
    plugin = StoragePlugin.SQLITE3 if kind == "ros2" else StoragePlugin.MCAP
    with Writer2(folder, version=8, storage_plugin=plugin) as w2:
        conns2: dict[tuple[str, str], Any] = {}
        for m in ordered:
            key = (m.topic, m.msgtype)
            if key not in conns2:
                conns2[key] = w2.add_connection(m.topic, m.msgtype, typestore=store)
            w2.write(conns2[key], m.stamp, store.serialize_cdr(_build(store, False, m), m.msgtype))
    if kind == "mcap":
        (inner,) = folder.glob("*.mcap")
        inner.replace(path)
        shutil.rmtree(folder)
    return path


#: the fixed displacement of the camera's mount in the base frame that :func:`write_bag` writes by default
DEFAULT_MOUNT = Transform(Rotation.from_euler("xyz", [0.1, -0.2, 0.6]), [0.5, -0.2, 0.8])


def depth_messages(
    obs: Observation,
    *,
    encoding: Literal["16UC1", "32FC1"] = "16UC1",
    mount: Transform | None = None,
    interval: float = 0.5,
    t0: int = 1_700_000_000 * _NS,
    depth_topic: str = "/camera/depth/image_rect_raw",
    info_topic: str = "/camera/depth/camera_info",
    frame_id: str = "camera_depth_optical_frame",
    base_frame: str = "base_link",
    mount_frame: str = "camera_mount",
) -> list[BagMessage]:
    """The messages :func:`write_bag` writes: per frame (``interval`` s apart from ``t0`` ns)
    a depth image, a camera info and the tf ``mount_frame -> frame_id``, and once the static
    tf ``base_frame -> mount_frame`` (``mount``), so that the composed pose of each camera in
    ``base_frame`` is the observation's (``T_base_cam = T_base_workspace T_cam_ws^-1``)."""
    T_base_mount = DEFAULT_MOUNT if mount is None else mount
    k = obs.intrinsic
    out = [tf_message("/tf_static", t0, [(base_frame, mount_frame, T_base_mount)])]
    for i, (depth, T_cam_ws) in enumerate(zip(obs.depth_imgs, obs.extrinsics)):
        stamp = t0 + int(round(i * interval * _NS))
        valid = np.isfinite(depth) & (depth > 0)
        if encoding == "16UC1":
            img = np.clip(np.where(valid, np.round(depth * 1000.0), 0), 0, 65535).astype(np.uint16)
        else:
            img = np.where(valid, depth, np.nan).astype(np.float32)
        T_base_cam = obs.T_base_workspace * T_cam_ws.inverse()
        out += [
            image_message(depth_topic, stamp, frame_id, img, encoding),
            camera_info_message(info_topic, stamp, frame_id, k.K, k.width, k.height),
            tf_message("/tf", stamp, [(mount_frame, frame_id, T_base_mount.inverse() * T_base_cam)]),
        ]
    return out


def write_bag(
    path: str | Path,
    obs: Observation,
    *,
    kind: BagKind,
    encoding: Literal["16UC1", "32FC1"] = "16UC1",
    mount: Transform | None = None,
    interval: float = 0.5,
) -> Path:
    """Write ``obs`` (its cameras in its base frame) as a bag of ``kind`` (see
    :func:`depth_messages` and :func:`write_messages`); returns ``path``."""
    return write_messages(path, kind, depth_messages(obs, encoding=encoding, mount=mount, interval=interval))
