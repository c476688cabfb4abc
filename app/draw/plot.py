"""The Clutter removal tab's plot: attempts counted by outcome, as a picture."""

from __future__ import annotations

import io
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from vgn.sim.execution import FAILURE_REASONS, Outcome

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["outcomes_plot", "outcomes_figure"]


def outcomes_plot(outcomes: Mapping[str, int], *, title: str = "every attempt of this session") -> np.ndarray:
    """:func:`outcomes_figure` as a picture: (H, W, 3) uint8."""
    import imageio.v3 as iio
    import matplotlib.pyplot as plt

    fig = outcomes_figure(outcomes, title=title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return iio.imread(buf.getvalue())[..., :3]


def outcomes_figure(outcomes: Mapping[str, int], *, title: str = "every attempt of this session") -> Figure:
    """A horizontal bar per outcome (success green, the failure reasons red), titled with what
    it counts, whole attempts on the axis from 0 (also when there are none)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    names = (Outcome.SUCCESS,) + FAILURE_REASONS
    vals = [outcomes.get(n, 0) for n in names]
    fig, ax = plt.subplots(figsize=(4, 2.2), dpi=80)
    ax.barh([n.replace("_", " ") for n in names], vals, color=["#2a2"] + ["#c33"] * len(FAILURE_REASONS))
    ax.set_xlabel("attempts")
    ax.set_title(f"Outcomes: {title}", fontsize=9)
    ax.set_xlim(0, max(1, max(vals)) * 1.05)
    ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    fig.tight_layout()
    return fig
