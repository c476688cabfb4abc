"""The Clutter removal tab: step, run rounds (with progress), and what the last run gave."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import viser

from app.panels import set_content, set_value

__all__ = ["RoundsPanel"]


class RoundsPanel:
    """``on_step()``, ``on_run(rounds, seed)``, ``on_stop()``."""

    def __init__(
        self,
        gui: viser.GuiApi,
        tabs: viser.GuiTabGroupHandle,
        *,
        seed: int,
        on_step: Callable[[], None],
        on_run: Callable[[int, int], None],
        on_stop: Callable[[], None],
    ) -> None:
        with tabs.add_tab("Clutter removal", viser.Icon.CHART_BAR):
            self.btn_step = gui.add_button(
                "Step (execute the strategy's grasp)", icon=viser.Icon.PLAYER_TRACK_NEXT
            )
            self.replay_steps = gui.add_checkbox(
                "Replay each step's motion",
                False,
                hint="off: a step shows its result at once (the Execute tab replays)",
            )
            self.n_rounds = gui.add_number("Rounds", 5, min=1, max=1000, step=1)
            self.rounds_seed = gui.add_number("Rounds seed", seed, step=1,
                                              hint="the seed of the next run (vgn benchmark --seed replays it); each run advances it by one")  # fmt: skip
            self.btn_rounds = gui.add_button("Run rounds", icon=viser.Icon.PLAYER_PLAY)
            self.btn_stop = gui.add_button("Stop", icon=viser.Icon.PLAYER_STOP)
            self.progress = gui.add_progress_bar(0.0)
            self.metrics = gui.add_markdown("")
            self.plot = gui.add_image(np.full((8, 8, 3), 255, np.uint8), label="Outcomes", format="png")
        self.btn_step.on_click(lambda _: on_step())
        self.btn_rounds.on_click(lambda _: on_run(int(self.n_rounds.value), int(self.rounds_seed.value)))
        self.btn_stop.on_click(lambda _: on_stop())
        self.long_buttons = [self.btn_step, self.btn_rounds]
        self._plot_key: tuple | None = None

    @property
    def replay_each_step(self) -> bool:
        """Whether a step's motion is replayed."""
        return bool(self.replay_steps.value)

    def show_seed(self, seed: int) -> None:
        """The seed of the next run."""
        set_value(self.rounds_seed, seed)

    def show(self, text: str, *, can_step: bool, running: bool) -> None:
        set_content(self.metrics, text)
        self.btn_step.disabled = not can_step
        self.btn_stop.disabled = not running

    def show_progress(self, done: int, total: int, text: str) -> None:
        set_value(self.progress, 100.0 * done / total)
        self.metrics.content = text

    def show_plot(self, key: tuple, make: Callable[[], np.ndarray]) -> None:
        """The outcomes plot, made by ``make()`` only when ``key`` (what it shows) changed."""
        if key != self._plot_key:
            self._plot_key = key
            self.plot.image = make()
