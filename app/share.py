"""What the 3D view shows, shared without the server: a viser recording (``.viser``) of the
scene as drawn (objects, grasps, the quality volume, the selection) and, when a recorded
motion is on screen, that motion played frame by frame with its contacts; and a folder that
a static file server (or a browser, from disk) opens: ``index.html`` (viser's client from
the installed package with the recording inside it and the caption over it),
``recording.viser`` and ``caption.txt``.

The recording holds the scene's nodes only (not the panels); its caption, the checkpoint, the
planner, the detection settings and the attempt's outcome, is a label in the scene and a line
over the page.
"""

from __future__ import annotations

import base64
import html
import io
import json
import tempfile
import zipfile
from pathlib import Path
from typing import Protocol

import viser

from app.draw.motion import MotionPlayer
from app.draw.workspace import WorkspaceLayer
from app.session import Session
from app.texts import planner_text
from vgn.files import write_atomic

__all__ = [
    "caption_text",
    "plain_caption",
    "record_view",
    "page_html",
    "write_shared_folder",
    "shared_zip",
    "Shown",
    "MAX_FPS",
]

#: the motion is recorded at most this many frames a second of simulated time
MAX_FPS = 30.0
CAPTION_NODE = "/caption"


class Shown(Protocol):
    """What is on the page (:class:`app.gui.GraspApp`): the session, the server, the motion
    player and the workspace layer (its gizmo)."""

    session: Session
    server: viser.ViserServer
    motion: MotionPlayer
    workspace: WorkspaceLayer


def caption_text(app: Shown) -> str:
    """The checkpoint, the planner, the detection settings, and the attempt shown with its outcome."""
    s = app.session
    with s.lock:
        who = planner_text(s.detection.identity) if s.detection.detector is not None else "no planner running"
        p = s.params
        settings = f"ε {p.threshold:.2f}, σ {p.sigma:g}, strategy {p.strategy}, collision check {p.collision}"
        scene = s.describe()
        a = s.explained
        outcome = ""
        if a is not None:
            outcome = f"; {a.where}: {a.reason} ({a.verdict()})"
        return plain_caption(f"{scene}; {who}; {settings}{outcome}")


def plain_caption(text: str) -> str:
    """``text`` as the caption shows it: plain text, without the page's Markdown backticks."""
    return text.replace("`", "")


def record_view(app: Shown, *, caption: str | None = None, label: bool = True) -> bytes:
    """A ``.viser`` recording of the 3D view as it is now (the cube's gizmo, which does nothing
    in a recording, left out); with a motion on screen, the motion from its first frame to its
    last at real speed (at most :data:`MAX_FPS` frames a second), left at its last frame.
    ``caption`` (default :func:`caption_text`) is drawn as a label when ``label``."""
    caption = caption_text(app) if caption is None else caption
    scene = app.server.scene
    motion = app.motion
    if motion.active:
        motion.pause()
    gizmo = app.workspace.gizmo
    if gizmo is not None:
        gizmo.visible = False
    if label:
        scene.add_label(CAPTION_NODE, caption, position=(0.0, 0.0, 0.42), font_screen_scale=0.7)
    try:
        serializer = app.server.get_scene_serializer()  # the scene as it is, then what changes
        if motion.active and motion.frames > 1:
            step = max(1, int(round(1.0 / (MAX_FPS * max(motion.dt, 1e-6)))))
            for f in range(0, motion.frames, step):
                motion.show(f)
                serializer.insert_sleep(step * motion.dt)
            motion.show(motion.frames - 1)
        return serializer.serialize()
    finally:
        scene.remove_by_name(CAPTION_NODE)
        if gizmo is not None:
            gizmo.visible = True


def page_html(recording: bytes, caption: str) -> str:
    """viser's client page (from the installed package) with ``recording`` inside it, and the
    caption over the 3D view: one file that opens without a server."""
    client = (Path(viser.__file__).parent / "client" / "build" / "index.html").read_text()
    data = base64.b64encode(recording).decode("ascii")
    script = (
        f'<script>window.__VISER_EMBED_DATA__="{data}";'
        "window.__VISER_EMBED_CONFIG__={darkMode:false};</script>"
    )
    banner = (
        # at the top: viser's playback bar is at the bottom of the page
        '<div id="vgn-caption" style="position:fixed;left:0;right:0;top:0;z-index:1000;padding:6px 10px;'
        'background:rgba(255,255,255,0.85);font:13px sans-serif;color:#222;pointer-events:none">'
        f"{html.escape(caption)}</div>"
    )
    head, body = client.index("</head>"), client.index("<body")
    body_open = client.index(">", body) + 1
    return client[:head] + script + client[head:body_open] + banner + client[body_open:]


def write_shared_folder(out: str | Path, recording: bytes, caption: str, page: bytes | None = None) -> Path:
    """``out/index.html`` (:func:`page_html` of ``page``, the recording without its label: the
    page shows the caption over the view; default ``recording``), ``out/recording.viser`` and
    ``out/caption.txt``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "recording.viser", recording)
    write_atomic(out / "caption.txt", caption + "\n")
    write_atomic(out / "index.html", page_html(recording if page is None else page, caption))
    write_atomic(out / "share.json", json.dumps({"caption": caption, "viser": viser.__version__}))
    return out


def shared_zip(app: Shown) -> bytes:
    """The folder of :func:`write_shared_folder` for the view now, zipped (folder ``vgn-view/``)."""
    caption = caption_text(app)
    recording = record_view(app, caption=caption)
    page = record_view(app, caption=caption, label=False)
    buf = io.BytesIO()
    with tempfile.TemporaryDirectory(prefix="vgn-share-") as tmp:
        folder = write_shared_folder(Path(tmp) / "vgn-view", recording, caption, page)
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            for f in sorted(folder.iterdir()):
                z.write(f, f"vgn-view/{f.name}")
    return buf.getvalue()
