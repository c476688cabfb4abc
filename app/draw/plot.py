"""The Clutter removal tab's plot: attempts counted by outcome, as a picture."""

from __future__ import annotations

import io
from collections.abc import Mapping

import numpy as np

from vgn.sim.execution import FAILURE_REASONS, Outcome

__all__ = ["outcomes_plot"]


def outcomes_plot(outcomes: Mapping[str, int]) -> np.ndarray:
    """A horizontal bar per outcome (success green, the failure reasons red): (H, W, 3) uint8."""
    import imageio.v3 as iio
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = (Outcome.SUCCESS,) + FAILURE_REASONS
    vals = [outcomes.get(n, 0) for n in names]
    fig, ax = plt.subplots(figsize=(4, 2.2), dpi=80)
    ax.barh([n.replace("_", " ") for n in names], vals, color=["#2a2"] + ["#c33"] * len(FAILURE_REASONS))
    ax.set_xlabel("attempts")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return iio.imread(buf.getvalue())[..., :3]
