"""The Failures tab: which attempts are browsed, filters, open or replay one, and a run set
beside another."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import viser

from app.errors import AppError
from app.panels import set_content
from vgn.sim.execution import FAILURE_REASONS, Outcome

__all__ = ["FailuresPanel"]

#: the "Touched on the approach" choices, as :meth:`app.runs.RunBrowser.filter` takes them
TOUCHED = {"anything": "all", "the table": "table", "an object": "object", "nothing": "nothing"}


class FailuresPanel:
    """``on_filter()`` (a filter changed), ``on_open()`` and ``on_replay()`` (of the attempt
    :meth:`chosen`), ``on_frame()`` (the camera on the attempt shown), ``on_compare(path)``."""

    def __init__(
        self,
        gui: viser.GuiApi,
        tabs: viser.GuiTabGroupHandle,
        *,
        on_filter: Callable[[], None],
        on_open: Callable[[], None],
        on_replay: Callable[[], None],
        on_frame: Callable[[], None],
        on_compare: Callable[[str], None],
    ) -> None:
        with tabs.add_tab("Failures", viser.Icon.BUG):
            self.outcome = gui.add_dropdown("Outcome", ("all", "failure", "success", "differs"), initial_value="failure",
                                            hint="differs: the attempts whose outcome differs in the run compared with (below)")  # fmt: skip
            self.reason = gui.add_dropdown(
                "Reason", ("all", *FAILURE_REASONS, Outcome.SUCCESS), initial_value="all"
            )
            self.touched = gui.add_dropdown("Touched on the approach", tuple(TOUCHED), initial_value="anything",
                                            hint="what the hand touched before the fingers closed (recorded contacts, record version 2)")  # fmt: skip
            self.counts = gui.add_markdown("")
            self.attempt = gui.add_dropdown("Attempt", ("(none)",))
            self.btn_open = gui.add_button("Open attempt", icon=viser.Icon.EYE)
            self.btn_replay = gui.add_button("Replay attempt (re-simulate)", icon=viser.Icon.PLAYER_PLAY)
            self.btn_frame = gui.add_button("Frame this attempt", icon=viser.Icon.FOCUS_CENTERED,
                                            hint="the camera on the hand, from its pre-grasp pose to the grasp, and its contacts")  # fmt: skip
            self.attempt_info = gui.add_markdown("")
            self.run_info = gui.add_markdown("")
            self.other_run = gui.add_text("Compare with run (path)", "",
                                          hint="another benchmark run of the same scenes, under --run / --data-root")  # fmt: skip
            self.btn_compare = gui.add_button("Compare runs", icon=viser.Icon.ARROWS_DIFF)
            self.run_compare_info = gui.add_markdown("")
        for h in (self.outcome, self.reason, self.touched):
            h.on_update(lambda _: on_filter())
        self.btn_open.on_click(lambda _: on_open())
        self.btn_replay.on_click(lambda _: on_replay())
        self.btn_frame.on_click(lambda _: on_frame())
        self.btn_compare.on_click(lambda _: on_compare(self.other_run.value))
        self.long_buttons = [self.btn_compare, self.btn_open, self.btn_replay]

    def show_attempt(self, text: str) -> None:
        """The attempt opened or replayed, in words."""
        set_content(self.attempt_info, text)

    def filters(self) -> dict[str, Any]:
        """The filters as :meth:`app.runs.RunBrowser.filter` takes them."""
        return {"outcome": str(self.outcome.value), "reason": str(self.reason.value),
                "touched": TOUCHED[str(self.touched.value)]}  # fmt: skip

    def chosen(self) -> int:
        """The index of the attempt chosen in the list."""
        v = str(self.attempt.value)
        if not v.startswith("#"):
            raise AppError("no attempt chosen")
        return int(v[1:].split(" ")[0])

    def show_list(self, counts: str, items: Sequence[str], *, busy: bool) -> None:
        """The counts by reason and the attempts listed (``items``, each starting "#i ")."""
        set_content(self.counts, counts)
        opts = tuple(items) or ("(none)",)
        if tuple(self.attempt.options) != opts:
            self.attempt.options = opts
        self.btn_open.disabled = self.btn_replay.disabled = busy or not str(self.attempt.value).startswith(
            "#"
        )

    def show_runs(self, run: str, comparison: str) -> None:
        set_content(self.run_info, run)
        set_content(self.run_compare_info, comparison)
