"""The Grasps tab: the list of grasps and the selected grasp's panel."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import viser

from app.panels import set_content
from app.texts import SECOND
from app.views import HAND_OPACITY

__all__ = ["GraspsPanel", "NO_PICK"]

NO_PICK = "(pick a grasp)"


class GraspsPanel:
    """``on_pick(index)``: the user picked grasp ``index`` from the list; ``on_second(index)``:
    the second planner's grasp ``index``."""

    def __init__(
        self,
        gui: viser.GuiApi,
        tabs: viser.GuiTabGroupHandle,
        *,
        on_pick: Callable[[int], None],
        on_deselect: Callable[[], None],
        on_hand: Callable[[], None],
        on_second: Callable[[int], None],
    ) -> None:
        with tabs.add_tab("Grasps", viser.Icon.HAND_GRAB):
            self.grasp_list = gui.add_dropdown("Grasp", (NO_PICK,))
            self.btn_deselect = gui.add_button("Deselect", icon=viser.Icon.X)
            self.hand_opacity = gui.add_slider("Hand opacity", 0.0, 1.0, 0.05, HAND_OPACITY,
                                               hint="the selected grasp's Panda hand; 0 hides it")  # fmt: skip
            self.grasp_info = gui.add_markdown("Click a gripper or pick one from the list.")
        self._filling = False
        self._on_pick, self._on_second = on_pick, on_second
        self.grasp_list.on_update(lambda _: self._picked())
        self.btn_deselect.on_click(lambda _: on_deselect())
        self.hand_opacity.on_update(lambda _: on_hand())

    @property
    def opacity(self) -> float:
        """The selected hand's opacity (0: hidden)."""
        return float(self.hand_opacity.value)

    def _picked(self) -> None:
        if self._filling:
            return  # a programmatic change of the options, not the user's pick
        v = str(self.grasp_list.value)
        if v.startswith("#"):
            self._on_pick(int(v[1:].split(" ")[0]))
        elif v.startswith(SECOND + "#"):  # the second planner's: shown, not selected
            self._on_second(int(v[len(SECOND) + 1 :].split(" ")[0]))

    def show(self, labels: Sequence[str], selected: int | None, text: str) -> None:
        """The list (``labels``, each starting "#i "), the selection and the panel's text."""
        self.btn_deselect.disabled = selected is None
        self._filling = True
        try:
            opts = (NO_PICK, *labels)
            if tuple(self.grasp_list.options) != opts:
                self.grasp_list.options = opts
            want = NO_PICK if selected is None else labels[selected]
            if self.grasp_list.value != want:
                self.grasp_list.value = want  # type: ignore[misc]  # viser's stubs: a read-only property
            set_content(self.grasp_info, text)
        finally:
            self._filling = False

    def show_text(self, text: str) -> None:
        set_content(self.grasp_info, text)
