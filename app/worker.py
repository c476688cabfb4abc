"""Long work off viser's callback threads: one worker thread, and notifications in every page.

viser runs callbacks in a thread pool; a new scene, a scan, an execution or a run of rounds
runs here instead, one at a time, with the session's ``busy`` naming it, so that the buttons
that would clash can be disabled while the sliders stay live.
"""

from __future__ import annotations

import logging
from collections import deque
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, TypeVar

import viser

from app.session import Session
from vgn.errors import VGNError

__all__ = ["Worker"]

log = logging.getLogger("vgn.app")
T = TypeVar("T")


class Worker:
    """``on_busy(busy)`` is called when work starts and ends; ``after()`` after each piece of work
    (the page redraws there)."""

    def __init__(
        self,
        server: viser.ViserServer,
        session: Session,
        *,
        on_busy: Callable[[bool], None],
        after: Callable[[], None],
    ) -> None:
        self.server, self.session = server, session
        self.on_busy, self.after = on_busy, after
        self.pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="vgn-work")
        #: the labels of the last long jobs run, oldest first (what the busy sign said)
        self.done: deque[str] = deque(maxlen=20)

    def notify(self, title: str, body: str, *, error: bool = False) -> None:
        """A notification in every connected page (errors stay until closed)."""
        for client in self.server.get_clients().values():
            client.add_notification(
                title, body, color="red" if error else "blue", auto_close_seconds=None if error else 5.0
            )

    def guard(self, fn: Callable[..., T], *args: Any, title: str = "Error", **kw: Any) -> T | None:
        """Run a callback's work: a problem with the user's input (:class:`VGNError`, or an
        :class:`OSError` naming a file) is shown as it is; anything else is a bug, logged with its
        traceback and shown as one, so that a callback never dies silently."""
        try:
            return fn(*args, **kw)
        except (VGNError, OSError) as exc:
            self.notify(title, str(exc), error=True)
        except Exception as exc:
            log.exception("%s failed", title)
            self.notify(
                title,
                f"internal error (a bug; the server log has the traceback): {type(exc).__name__}: {exc}",
                error=True,
            )
        return None

    def run(self, label: str, fn: Callable[..., Any], *args: Any, **kw: Any) -> Future | None:
        """Run ``fn`` on the worker thread as ``label`` (None if other work is running: it says so)."""
        if self.session.busy:
            self.notify("Busy", f"wait for '{self.session.busy}' to finish")
            return None

        def job() -> Any:
            self.session.busy = label
            self.on_busy(True)
            try:
                return self.guard(fn, *args, title=label, **kw)
            finally:
                self.session.busy = None
                self.done.append(label)
                self.on_busy(False)
                self.after()

        return self.pool.submit(job)

    def submit(self, fn: Callable[[], Any]) -> None:
        """Run ``fn`` on the worker thread without the busy state (playing a motion)."""
        self.pool.submit(fn)
