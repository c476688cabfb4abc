"""``vgn-app export-view``: a benchmark run's attempt (its scene, detections and motion,
replayed from its record) or the detections on a recorded observation, drawn by a server of
its own on 127.0.0.1 that no page visits, written as the folder of
:func:`app.share.write_shared_folder`."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from app.errors import AppError
from app.serve import AppOptions, launch
from app.share import caption_text, record_view, write_shared_folder
from vgn.params import DetectionParams
from vgn.paths import DEFAULT_CHECKPOINT

__all__ = ["export_view"]


def _run_config(run: str | Path) -> dict:
    """The run's configuration (its summary's), or {} when it has none."""
    try:
        config = json.loads((Path(run) / "summary.json").read_text())["config"]
    except (OSError, ValueError, KeyError, TypeError):
        return {}
    return config if isinstance(config, dict) else {}


def export_view(
    out: str | Path,
    *,
    run: str | Path | None = None,
    attempt: int = 0,
    observation: str | Path | None = None,
    checkpoint: str | Path | None = None,
    threshold: float | None = None,
) -> Path:
    """The folder of :func:`app.share.write_shared_folder` for attempt ``attempt`` of the
    benchmark run ``run``, or for the detections on the recording ``observation``.
    ``checkpoint`` and the detection settings default to the run's (its summary's), else the
    shipped checkpoint and the defaults; ``threshold`` overrides ε. No scene is simulated
    beyond the one the attempt replays."""
    if (run is None) == (observation is None):
        raise AppError("export-view: give a run directory (with an attempt) or an observation")
    config = {} if run is None else _run_config(run)
    names = {f.name for f in dataclasses.fields(DetectionParams)}
    run_params = {k: v for k, v in config.items() if k in names}  # the run's detection settings
    if checkpoint is None and run is not None:
        checkpoint = config.get("checkpoint")
        if checkpoint is not None and not Path(checkpoint).is_file():
            checkpoint = None
    opts = AppOptions(
        port=0,
        planner=str(config.get("planner") or "vgn"),
        checkpoints=(Path(checkpoint) if checkpoint is not None else DEFAULT_CHECKPOINT,),
        run=None if run is None else str(run),
        data_root=None if observation is None else str(Path(observation).resolve().parent),
        first_scene=False,
    )
    server, session, app = launch(opts)
    try:
        if run is not None and any("--run" in p for p in session.problems):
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
