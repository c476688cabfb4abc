"""An attempt's recorded contacts (:class:`vgn.sim.execution.ContactRecord` dicts): points
coloured by the phase they were recorded in, their normals, and one label per body touched
with its phases, kept apart (:func:`app.views.contact_labels`).

Frames and units: points and normals in the world frame, metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import viser

from app.views import CONTACT_COLORS, contact_labels

__all__ = ["ContactsLayer"]


class ContactsLayer:
    """Everything under ``/contacts``."""

    def __init__(self, scene: viser.SceneApi) -> None:
        self.scene = scene

    def draw(self, contacts: Sequence[dict[str, Any]] | None) -> None:
        """Draw ``contacts`` (None or empty: none)."""
        sc = self.scene
        sc.remove_by_name("/contacts")
        if not contacts:
            return
        pts = np.array([c["point"] for c in contacts], np.float32)
        normals = np.array([c["normal"] for c in contacts], np.float32)
        cols = np.array([CONTACT_COLORS.get(c["phase"], (255, 255, 255)) for c in contacts], np.uint8)
        sc.add_point_cloud("/contacts/points", pts, cols, point_size=0.006, point_shape="circle")
        segs = np.stack([pts, pts + 0.02 * normals], axis=1)
        sc.add_line_segments(
            "/contacts/normals", segs, np.repeat(cols[:, None, :], 2, axis=1), thickness=0.0015
        )
        for k, (text, at) in enumerate(contact_labels(contacts)):
            sc.add_label(f"/contacts/label_{k}", text, position=tuple(at))
