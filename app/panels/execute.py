"""The Execute tab: execute the selected grasp, undo it, its outcome, and the recorded motion's
timeline."""

from __future__ import annotations

from collections.abc import Callable

import viser

from app.panels import set_content

__all__ = ["ExecutePanel"]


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
            self.btn_reset = gui.add_button("Reset scene (undo last grasp)", icon=viser.Icon.ARROW_BACK)
            self.replay_speed = gui.add_slider("Replay speed", 0.25, 4.0, 0.25, 1.0)
            self.outcome = gui.add_markdown("No grasp executed yet.")
            # the timeline of the last recorded motion: scrub it, play it, pause it
            self.timeline = gui.add_slider("Motion frame", 0, 1, 1, 0, disabled=True,
                                           hint="the recorded motion of the last execution or replay")  # fmt: skip
            self.btn_play = gui.add_button("Play motion", icon=viser.Icon.PLAYER_PLAY, disabled=True)
            self.btn_pause = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE, disabled=True)
            self.btn_close_motion = gui.add_button("Back to the scene", icon=viser.Icon.X, disabled=True)
        self.btn_exec.on_click(lambda _: on_execute())
        self.btn_reset.on_click(lambda _: on_reset())
        self.timeline.on_update(lambda _: on_frame(int(self.timeline.value)))
        self.btn_play.on_click(lambda _: on_play())
        self.btn_pause.on_click(lambda _: on_pause())
        self.btn_close_motion.on_click(lambda _: on_close())
        self.long_buttons = [self.btn_exec, self.btn_reset]

    @property
    def speed(self) -> float:
        return float(self.replay_speed.value)

    def motion(self, frames: int | None) -> None:
        """The timeline for a motion of ``frames`` frames, at its start (None: no motion)."""
        if frames is not None:
            self.timeline.max = max(frames - 1, 1)
            self.timeline.value = 0  # type: ignore[misc]  # viser's stubs: a read-only property
        for ctl in (self.timeline, self.btn_play, self.btn_pause, self.btn_close_motion):
            ctl.disabled = frames is None

    def at_frame(self, f: int) -> None:
        self.timeline.value = f  # type: ignore[misc]  # (its callback shows the same frame)

    def show(self, text: str, *, can_execute: bool, can_undo: bool) -> None:
        set_content(self.outcome, text)
        self.btn_exec.disabled = not can_execute
        self.btn_reset.disabled = not can_undo
