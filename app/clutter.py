"""Clutter-removal rounds played in the app: the benchmark's rounds (:func:`vgn.benchmark.run_round`)
with the session's planner and detection settings, the page following each attempt.

The session (:class:`app.session.Session`) holds the state and its locks; this module plays
rounds on it through them, as the session's own methods would.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING, Any

from app.errors import AppError
from app.scenes import View
from vgn.attempts import Attempt
from vgn.benchmark import BenchmarkConfig, RoundRecord, run_round, summarize
from vgn.detection import Detector

if TYPE_CHECKING:
    from app.session import Session

__all__ = ["play_rounds"]


def play_rounds(
    s: Session,
    n: int,
    *,
    seed: int | None = None,
    progress: Callable[[int, int, dict], None] | None = None,
    stop: threading.Event | None = None,
    on_attempt: Callable[[Attempt], None] | None = None,
) -> dict[str, Any]:
    """Play ``n`` full rounds of the benchmark on new scenes, with the session's planner and
    detection settings (:func:`vgn.benchmark.run_round`); returns their metrics
    (:func:`vgn.benchmark.summarize`) and the run's seed. ``progress(done, n, metrics)`` is
    called after each round and ``on_attempt(attempt)`` after each attempt, in the calling
    thread, holding the simulator's lock. ``seed``: the run's (default :attr:`rounds_seed`);
    afterwards :attr:`rounds_seed` is the next one."""
    if not 1 <= n <= 1000:
        raise AppError(f"rounds must be between 1 and 1000, got {n}")
    with s._both():
        if s.detection.detector is None:
            raise AppError(f"planner {s.planner}: detection is off ({s.checkpoint_error})")
        sim = s._install(s._sim_for(s.kind, s.objects_name), s.objects_name)
        cfg = BenchmarkConfig(
            **s.params.to_dict(),
            checkpoint=None if s.checkpoint is None else str(s.checkpoint),
            planner=s.planner,
            out="",
            scene=sim.kind,
            objects=s.objects_name,
            rounds=n,
            seed=s.rounds_seed if seed is None else int(seed),
            objects_per_round=s.n_objects,
            views=None if s.view_protocol == "side" else s.n_views,
            view_protocol=s.view_protocol,
            progress=False,
        )
        planner = Detector(s.detection.detector.planner, s.params)  # the loaded planner, as it is
        s.rounds_seed = cfg.seed + 1
        s.explained, s.last_result, s._undo, s.replayed = None, None, None, None

    def attempted(a: Attempt) -> None:
        # the scene has moved on unscanned: nothing shown may belong to an earlier scan
        with s.lock:
            s.view = View(size=sim.size, source=f"{a.where} of the rounds (not scanned)")
            s.detection.detect(None)
            s.explained = a
        if on_attempt is not None:
            on_attempt(a)

    records: list[RoundRecord] = []
    for r in range(n):
        if stop is not None and stop.is_set():
            break
        with s.sim_lock:
            rd = run_round(sim, planner, cfg, r, on_attempt=attempted)
        with s.lock:
            for a in rd.attempts:
                s.runs.add(a)
            s.rounds.played(rd)
            s.last_result, s._undo = None, None
            records.append(replace(rd, attempts=[a.written(None) for a in rd.attempts]))  # no payloads
        if progress is not None:
            progress(r + 1, n, summarize(records))
    with s._both():
        s.rounds_summary = summarize(records) | {"seed": cfg.seed}
        s.explained = None
        s.scan()
    return s.rounds_summary
