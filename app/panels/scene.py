"""The Scene tab: simulate a scene, load one (upload or path), reset the view."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import viser

__all__ = ["ScenePanel", "SceneRequest"]


@dataclass(frozen=True)
class SceneRequest:
    """The scene the user asks for."""

    kind: str
    objects: str
    n_objects: int
    seed: int


class ScenePanel:
    """``on_new(request)``, ``on_upload_scene(name, data)``, ``on_upload_observation(name, data)``,
    ``on_open_path(text)``, ``on_reset_view()``."""

    def __init__(
        self,
        gui: viser.GuiApi,
        tabs: viser.GuiTabGroupHandle,
        *,
        request: SceneRequest,
        object_sets: Sequence[str],
        on_new: Callable[[SceneRequest], None],
        on_upload_scene: Callable[[str, bytes], None],
        on_upload_observation: Callable[[str, bytes], None],
        on_open_path: Callable[[str], None],
        on_reset_view: Callable[[], None],
    ) -> None:
        sets = list(object_sets)
        if request.objects not in sets:
            sets.append(request.objects)
        with tabs.add_tab("Scene", viser.Icon.BOX):
            self.kind = gui.add_dropdown("Scene kind", ("pile", "packed"), initial_value=request.kind)
            self.objects = gui.add_dropdown("Object set", tuple(sets), initial_value=request.objects)
            self.n_objects = gui.add_slider("Objects", 1, 12, 1, request.n_objects)
            self.seed = gui.add_number("Seed", request.seed, step=1)
            self.btn_new = gui.add_button("New scene", icon=viser.Icon.REFRESH)
            self.up_scene = gui.add_upload_button(
                "Load scene JSON", mime_type="application/json", icon=viser.Icon.UPLOAD
            )
            self.up_obs = gui.add_upload_button("Load observation (.npz)", icon=viser.Icon.UPLOAD)
            self.path = gui.add_text("Path (under --data-root / --run)", "")
            self.btn_path = gui.add_button("Open path as scene / observation / run")
            self.btn_view = gui.add_button("Reset view", icon=viser.Icon.FOCUS_2)
        self.btn_new.on_click(lambda _: on_new(self.request()))
        self.up_scene.on_upload(lambda ev: on_upload_scene(ev.target.value.name, ev.target.value.content))
        self.up_obs.on_upload(lambda ev: on_upload_observation(ev.target.value.name, ev.target.value.content))
        self.btn_path.on_click(lambda _: on_open_path(self.path.value))
        self.btn_view.on_click(lambda _: on_reset_view())
        #: the buttons disabled while long work runs
        self.long_buttons = [self.btn_new, self.btn_path]

    def request(self) -> SceneRequest:
        return SceneRequest(
            str(self.kind.value), str(self.objects.value), int(self.n_objects.value), int(self.seed.value)
        )
