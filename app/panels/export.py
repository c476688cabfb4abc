"""The Export tab: the grasps (with the scene they were detected on) and the scene, as JSON."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import viser

__all__ = ["ExportPanel"]


class ExportPanel:
    """``on_grasps(event)`` and ``on_scene(event)``: the download buttons were clicked (the event
    names the page that asked)."""

    def __init__(
        self,
        gui: viser.GuiApi,
        tabs: viser.GuiTabGroupHandle,
        *,
        on_grasps: Callable[[Any], None],
        on_scene: Callable[[Any], None],
    ) -> None:
        with tabs.add_tab("Export", viser.Icon.DOWNLOAD):
            self.btn_grasps = gui.add_button("Download grasps (JSON)", icon=viser.Icon.DOWNLOAD)
            self.btn_scene = gui.add_button("Download scene (JSON)", icon=viser.Icon.DOWNLOAD)
        self.btn_grasps.on_click(on_grasps)
        self.btn_scene.on_click(on_scene)
