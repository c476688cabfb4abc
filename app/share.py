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
import json
from pathlib import Path
from typing import TYPE_CHECKING

import viser

from app.texts import planner_text
from vgn.files import write_atomic

if TYPE_CHECKING:
    from app.gui import GraspApp

__all__ = [
    "caption_text",
    "record_view",
    "page_html",
    "write_shared_folder",
    "shared_zip",
    "export_view",
    "MAX_FPS",
]

#: the motion is recorded at most this many frames a second of simulated time
MAX_FPS = 30.0
CAPTION_NODE = "/caption"


def caption_text(app: GraspApp) -> str:
    """The checkpoint, the planner, the detection settings, and the attempt shown with its outcome."""
    s = app.session
    with s.lock:
        who = planner_text(s.detection.identity) if s.detection.detector is not None else "no planner running"
        p = s.params
        settings = f"ε {p.threshold:.2f}, σ {p.sigma:g}, strategy {p.strategy}, collision check {p.collision}"
        scene = (
            f"{s.kind} / {s.objects_name}"
            + ("" if s.sim is None or s.sim.seed is None else f", seed {s.sim.seed}")
            if s.mode == "sim"
            else f"recording {s.view.source}"
        )
        a = s.explained
        outcome = ""
        if a is not None:
            outcome = f"; {a.where}: {a.reason} ({a.verdict()})"
        return f"{scene}; {who}; {settings}{outcome}"


def record_view(app: GraspApp, *, caption: str | None = None, label: bool = True) -> bytes:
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
        '<div id="vgn-caption" style="position:fixed;left:0;right:0;bottom:0;z-index:1000;padding:6px 10px;'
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


def shared_zip(app: GraspApp) -> bytes:
    """The folder of :func:`write_shared_folder` for the view now, zipped (folder ``vgn-view/``)."""
    import io
    import tempfile
    import zipfile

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


def export_view(
    out: str | Path,
    *,
    run: str | Path | None = None,
    attempt: int = 0,
    observation: str | Path | None = None,
    checkpoint: str | Path | None = None,
    threshold: float | None = None,
) -> Path:
    """``vgn export-view``: the folder of :func:`write_shared_folder` for a benchmark run's
    attempt (its scene, detections and motion, replayed from its record) or for the
    detections on a recorded observation, drawn by a server of its own on 127.0.0.1 that no
    page visits. ``checkpoint`` and the detection settings default to the run's (its
    summary's), else the shipped checkpoint and the defaults; ``threshold`` overrides ε."""
    from app.errors import AppError
    from app.main import start

    if (run is None) == (observation is None):
        raise AppError("export-view: give a run directory (with an attempt) or an observation")
    import dataclasses

    from vgn.params import DetectionParams

    argv = ["--port", "0", "--n-objects", "1"]
    run_params: dict = {}
    if run is not None:
        try:
            config = json.loads((Path(run) / "summary.json").read_text())["config"]
        except (OSError, ValueError, KeyError, TypeError):
            config = {}
        names = {f.name for f in dataclasses.fields(DetectionParams)}
        run_params = {k: v for k, v in (config or {}).items() if k in names}  # the run's detection settings
        if (config or {}).get("planner"):
            argv += ["--planner", str(config["planner"])]
        if checkpoint is None:
            checkpoint = (config or {}).get("checkpoint")
        if checkpoint is not None and not Path(checkpoint).is_file():
            checkpoint = None
    if checkpoint is not None:
        argv += ["--checkpoint", str(checkpoint)]
    if run is not None:
        argv += ["--run", str(run)]
    else:
        argv += ["--data-root", str(Path(observation).resolve().parent)]  # type: ignore[arg-type]
    server, session, app = start(argv)
    try:
        if session.problems and run is not None and any("--run" in p for p in session.problems):
            raise AppError("; ".join(session.problems))
        if run_params:
            session.set_params(**run_params)
        if threshold is not None:
            session.set_params(threshold=threshold)
        if run is not None:
            rep = session.replay_attempt(int(attempt))
            app.redraw()
            app.replay(rep.result, play=False)
        else:
            session.load_observation(Path(observation).resolve())  # type: ignore[arg-type]
            app.redraw()
        caption = caption_text(app)
        recording = record_view(app, caption=caption)
        return write_shared_folder(out, recording, caption, record_view(app, caption=caption, label=False))
    finally:
        server.stop()
        session.close()
