"""The Execute tab: execute the selected grasp, undo it, its outcome, and the recorded motion's
timeline."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import viser

from app.panels import set_content
from vgn.sim.execution import phase_at

__all__ = ["ExecutePanel", "PHASE_NAMES"]

#: the execution's phases (:class:`vgn.sim.execution.GraspExecution`) in words
PHASE_NAMES = {"pregrasp": "pre-grasp pose", "approach": "approach", "close": "close", "lift": "lift"}


class ExecutePanel:
    """``on_execute()``, ``on_reset()``, ``on_frame(f)`` (the timeline moved), ``on_play()``,
    ``on_pause()``, ``on_close()`` (back to the scene)."""

    def __init__(
        self,
        gui: viser.GuiApi,
        tabs: viser.GuiTabGroupHandle,
        *,
        on_execute: Callable[[], None],
        on_reset: Callable[[], None],
        on_frame: Callable[[int], None],
        on_play: Callable[[], None],
        on_pause: Callable[[], None],
        on_close: Callable[[], None],
    ) -> None:
        with tabs.add_tab("Execute", viser.Icon.PLAYER_PLAY):
            self.btn_exec = gui.add_button("Execute selected grasp", icon=viser.Icon.PLAYER_PLAY)
            self.why_not = gui.add_markdown("")  # why Execute is off, when it is
            self.btn_reset = gui.add_button("Reset scene (undo last grasp)", icon=viser.Icon.ARROW_BACK)
            self.replay_speed = gui.add_slider("Replay speed", 0.25, 4.0, 0.25, 1.0)
            self.outcome = gui.add_markdown("No grasp executed yet.")
            # the timeline of the last recorded motion: scrub it, play it, pause it
            self.timeline = gui.add_slider("Motion frame", 0, 1, 1, 0, disabled=True,
                                           hint="the recorded motion of the last execution or replay")  # fmt: skip
            self.phase_info = gui.add_markdown("")
            self.follow = gui.add_checkbox("Follow the hand", False,
                                           hint="while the motion plays, the camera keeps the hand in the middle")  # fmt: skip
            self.btn_play = gui.add_button("Play motion", icon=viser.Icon.PLAYER_PLAY, disabled=True)
            self.btn_pause = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE, disabled=True)
            self.btn_close_motion = gui.add_button("Back to the scene", icon=viser.Icon.X, disabled=True)
        self.btn_exec.on_click(lambda _: on_execute())
        self.btn_reset.on_click(lambda _: on_reset())
        self.timeline.on_update(lambda _: self._scrubbed(on_frame))
        self.btn_play.on_click(lambda _: on_play())
        self.btn_pause.on_click(lambda _: on_pause())
        self.btn_close_motion.on_click(lambda _: on_close())
        self.long_buttons = [self.btn_exec, self.btn_reset]
        self._frames, self._phases = 0, dict[str, int]()

    @property
    def frame(self) -> int:
        """The timeline's frame."""
        return int(self.timeline.value)

    @property
    def speed(self) -> float:
        return float(self.replay_speed.value)

    def if_following(self, follow: Callable[[np.ndarray], None]) -> Callable[[np.ndarray], None] | None:
        """``follow`` (a camera's callback for the hand's position) when "Follow the hand" is on."""
        return follow if self.follow.value else None

    def motion(self, frames: int | None, phases: dict[str, int] | None = None) -> None:
        """The timeline for a motion of ``frames`` frames whose phases begin at ``phases``
        (:attr:`vgn.sim.execution.Recording.phases`), at its start (None: no motion)."""
        self._frames, self._phases = frames or 0, dict(phases or {})
        if frames is not None:
            self.timeline.max = max(frames - 1, 1)
            self.timeline.value = 0  # type: ignore[misc]  # viser's stubs: a read-only property
        for ctl in (self.timeline, self.btn_play, self.btn_pause, self.btn_close_motion):
            ctl.disabled = frames is None
        self._show_phase(0 if frames else None)

    def at_frame(self, f: int) -> None:
        self.timeline.value = f  # type: ignore[misc]  # (its callback shows the same frame)

    def _scrubbed(self, on_frame: Callable[[int], None]) -> None:
        f = int(self.timeline.value)
        self._show_phase(f)
        on_frame(f)

    def _show_phase(self, f: int | None) -> None:
        """Under the timeline: the phase of frame ``f`` and where each phase begins."""
        if f is None or not self._frames:
            set_content(self.phase_info, "")
            return
        phase = phase_at(self._phases, f)
        marks = " · ".join(f"{PHASE_NAMES.get(p, p)} {k}" for p, k in self._phases.items())
        now = f"**{PHASE_NAMES.get(phase, phase)}**" if phase else "before the pre-grasp pose"
        set_content(self.phase_info, f"Frame {f} of {self._frames - 1}: {now}  \nphases begin at: {marks}")

    def show(self, text: str, *, can_execute: bool, can_undo: bool, why_not: str | None = None) -> None:
        """The outcome ``text``; Execute on when ``can_execute``, else ``why_not`` says why."""
        set_content(self.outcome, text)
        set_content(self.why_not, "" if can_execute or not why_not else f"*{why_not}*")
        self.btn_exec.disabled = not can_execute
        self.btn_reset.disabled = not can_undo
