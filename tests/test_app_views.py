"""What the page draws, computed headless (app/views.py)."""

import numpy as np
import pytest

from app.views import (
    COMPARE,
    FAILURE_COLOR,
    HIGHLIGHT,
    OBJECT_COLORS,
    SUCCESS_COLOR,
    colorbar_html,
    depth_picture,
    framing,
    object_color,
    quality_colors,
    rank_colors,
    slice_image,
    volume_colors,
)
from vgn.geometry import Rotation

VS = 0.3 / 40


@pytest.mark.parametrize("axis", ["x", "y", "z"])
def test_a_slice_pixel_lies_on_its_voxel(axis):
    """viser draws an image in its frame's xy plane, centred, column 0 at -x and row 0 at +y:
    every lit pixel's centre must land on the voxel it shows."""
    q = np.zeros((40, 40, 40), np.float32)
    voxel = {"x": (12, 7, 30), "y": (3, 12, 25), "z": (9, 33, 12)}[axis]
    q[voxel] = 0.9
    image, position, wxyz, (w, h) = slice_image(q, axis, 12, VS, lo=0.5)
    assert image.shape == (40, 40, 4) and (w, h) == pytest.approx((0.3, 0.3))
    rows, cols = np.nonzero(image[..., 3])
    assert len(rows) == 1  # below lo is transparent
    r, c = rows[0], cols[0]
    local = np.array([(c + 0.5) / 40 * w - w / 2, h / 2 - (r + 0.5) / 40 * h, 0.0])
    R = Rotation.from_quat([*wxyz[1:], wxyz[0]])
    np.testing.assert_allclose(R.apply(local) + position, np.array(voxel) * VS, atol=1e-9)
    assert abs(np.linalg.det(R.as_matrix()) - 1) < 1e-9


def test_colour_maps_differ_and_span():
    q = np.linspace(0, 1, 11)
    g, v = quality_colors(q), volume_colors(q)
    assert g.dtype == np.uint8 and g.shape == (11, 3)
    assert tuple(g[0]) == (230, 0, 0) and tuple(g[-1]) == (0, 230, 0)
    assert not np.array_equal(g, v)  # the grippers and the volume never share a scale
    assert tuple(volume_colors(np.array([0.5]), lo=0.5)[0]) == tuple(volume_colors(np.array([0.0]))[0])
    r = rank_colors(5)
    assert r.shape == (5, 3) and r[0].sum() > r[-1].sum()  # the first is the brightest
    assert "linear-gradient" in colorbar_html("volume", 0.7, 1.0) and "0.70" in colorbar_html(
        "volume", 0.7, 1.0
    )


def test_framing_sees_every_point():
    pts = np.random.default_rng(0).uniform([0.05, 0.05, 0.05], [0.25, 0.25, 0.15], (200, 3))
    fov = np.radians(50)
    position, look_at = framing(pts, fov, shift=0.0)
    forward = (look_at - position) / np.linalg.norm(look_at - position)
    rel = pts - position
    angles = np.arccos(rel @ forward / np.linalg.norm(rel, axis=1))
    assert angles.max() < fov / 2  # all in the view
    assert angles.max() > 0.4 * fov / 2  # and they fill a good part of it
    p0, _ = framing(np.zeros((0, 3)), fov)  # no points: the workspace
    assert np.all(np.isfinite(p0))


def test_depth_picture_marks_missing_pixels():
    d = np.full((4, 5), 0.5, np.float32)
    d[0, 0], d[1, 1], d[2, 2] = np.nan, 0.0, 0.3
    img = depth_picture(d)
    assert img.shape == (4, 5, 3) and img.dtype == np.uint8
    assert img[0, 0].sum() == 0 and img[1, 1].sum() == 0
    assert img[2, 2].sum() > img[3, 3].sum()  # near is brighter than far


def test_object_colours_stay_apart_from_the_grasps_colours():
    """Objects are drawn in muted colours that none of the grasps' colours come close to (the
    quality map's reds to greens, the outcome's red and green, the selection's magenta, the
    second checkpoint's orange, the rank map's cyans), and apart from each other."""
    grasp_side = np.concatenate(
        [
            quality_colors(np.linspace(0, 1, 50)).reshape(-1, 3),
            rank_colors(20).reshape(-1, 3),
            np.array([COMPARE, HIGHLIGHT, SUCCESS_COLOR, FAILURE_COLOR]),
        ]
    ).astype(float)
    objs = np.array(OBJECT_COLORS, float)
    assert np.linalg.norm(objs[:, None] - grasp_side[None], axis=2).min() > 60
    between = np.linalg.norm(objs[:, None] - objs[None], axis=2)
    assert between[~np.eye(len(objs), dtype=bool)].min() > 25
    # fixed by the name: the same object keeps its colour, a second one of its kind may differ
    assert object_color("block_disc") == object_color("block_disc") in OBJECT_COLORS
    assert len({object_color(f"block_disc#{k}") for k in range(2, 12)}) > 3


def test_an_attempt_is_framed_with_its_hand_and_contacts():
    """ "Frame this attempt": the points hold the hand from its pre-grasp pose to the grasp and
    every contact, and the camera framing them sees all of them."""
    from app.views import attempt_points
    from vgn.geometry import Transform
    from vgn.grasp import Grasp

    down = Rotation.from_euler("x", np.pi)  # approach straight down
    g = Grasp(Transform(down, [0.12, 0.18, 0.08]), 0.05, 0.9)
    contacts = [
        {"phase": "approach", "body": "x", "point": [0.2, 0.1, 0.06], "normal": [0, 0, 1], "force": 1.0}
    ]
    pts = attempt_points(g, contacts)
    assert any(np.allclose(p, [0.2, 0.1, 0.06]) for p in pts)
    assert any(np.allclose(p, [0.12, 0.18, 0.13]) for p in pts)  # the pre-grasp TCP, 5 cm up
    assert pts[:, 2].max() >= 0.08 + 0.05 + 0.1  # the hand's back above it
    fov = np.radians(50)
    position, look_at = framing(pts, fov, aspect=1.6, fill=0.8)
    axis = (look_at - position) / np.linalg.norm(look_at - position)
    for p in pts:
        d = (p - position) / np.linalg.norm(p - position)
        assert np.degrees(np.arccos(np.clip(d @ axis, -1, 1))) < np.degrees(fov / 2) * 1.6
    assert np.linalg.norm(position - pts.mean(0)) < 0.8  # close: the attempt fills the view


@pytest.mark.parametrize("outcomes", [{}, {"success": 3, "slipped": 1}])
def test_the_outcomes_plot_says_what_it_counts_and_never_goes_below_zero(outcomes):
    import matplotlib.pyplot as plt

    from app.draw.plot import outcomes_figure, outcomes_plot

    fig = outcomes_figure(outcomes)
    try:
        ax = fig.axes[0]
        assert ax.get_title() == "Outcomes: every attempt of this session"
        lo, hi = ax.get_xlim()
        ticks = [t for t in ax.get_xticks() if lo <= t <= hi]
        assert lo == 0 and hi >= max([1, *outcomes.values()]) and all(t >= 0 and t == int(t) for t in ticks)
    finally:
        plt.close(fig)
    assert outcomes_plot(outcomes).ndim == 3


def test_contact_labels_name_each_body_once_and_do_not_overlap():
    from app.views import LABEL_SPACING, contact_labels

    def c(phase, body, p):
        return {"phase": phase, "body": body, "point": p, "normal": [0, 0, 1], "force": 1.0}

    contacts = [
        c("close", "block_disc", [0.1, 0.1, 0.06]),
        c("approach", "block_disc", [0.1, 0.102, 0.06]),
        c("lift", "block_disc", [0.1, 0.1, 0.1]),
        c("approach", "block_disc#2", [0.1, 0.105, 0.065]),  # right beside the first one
        c("approach", "table", [0.2, 0.2, 0.05]),
    ]
    labels = contact_labels(contacts)
    texts = [t for t, _ in labels]
    assert texts == ["block_disc: approach, close, lift", "block_disc#2: approach", "table: approach"]
    at = np.array([p for _, p in labels])
    gaps = np.linalg.norm(at[:, None] - at[None], axis=2)[~np.eye(len(at), dtype=bool)]
    assert gaps.min() >= LABEL_SPACING - 1e-9
    assert contact_labels([]) == []


def test_grasp_colours_span_the_qualities_shown():
    """Grasps all above ε 0.9 are not all one green: the colours are stretched over the range
    shown, and the legend's colour bar is labelled with it."""
    from app.texts import grasp_legend
    from app.views import MIN_QUALITY_SPAN, grasp_colors, quality_range
    from vgn.geometry import Transform
    from vgn.grasp import Detections, Grasp

    det = Detections([Grasp(Transform(), 0.05, q) for q in (0.99, 0.95, 0.91)])
    assert quality_range(det.qualities) == pytest.approx((0.91, 0.99))
    c = grasp_colors(det, "quality").astype(int)
    np.testing.assert_array_equal(c[0], quality_colors(np.array([1.0]))[0])  # the best: green
    np.testing.assert_array_equal(c[2], quality_colors(np.array([0.0]))[0])  # the worst shown: red
    assert np.abs(c[0] - c[2]).sum() > 200
    legend = grasp_legend("quality", det)
    assert "0.91" in legend and "0.99" in legend
    # one grasp, or none: a range of at least MIN_QUALITY_SPAN, inside [0, 1]
    lo, hi = quality_range(np.array([0.97]))
    assert (lo, hi) == pytest.approx((0.97 - MIN_QUALITY_SPAN, 0.97))
    assert quality_range(np.array([0.01])) == pytest.approx((0.0, MIN_QUALITY_SPAN))
    assert quality_range(np.zeros(0)) == (0.0, 1.0)
