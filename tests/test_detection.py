import numpy as np
import pytest
from conftest import unchecked

from vgn.detection import Detector, process, select, surface_mask
from vgn.errors import ConfigError
from vgn.grasp import Grasp
from vgn.params import DetectionParams
from vgn.planners.vgn import VGNPlanner
from vgn.volumes import NetworkVolumes

VS = 0.3 / 40


def volumes(quality: np.ndarray, grid: np.ndarray | None = None, width: float = 4.0) -> NetworkVolumes:
    n = quality.shape[0]
    rot = np.zeros((4, n, n, n), np.float32)
    rot[3] = 1.0
    if grid is None:
        grid = np.full((1, n, n, n), 0.75, np.float32)  # every voxel "outside": all valid
    return NetworkVolumes(grid, quality.astype(np.float32), rot, np.full((n, n, n), width, np.float32), VS)


def voxel(g: Grasp) -> tuple[int, int, int]:
    """A detected grasp's voxel (every detection has one)."""
    assert g.voxel_index is not None
    return g.voxel_index


def test_threshold_and_nms_by_hand():
    q = np.zeros((40, 40, 40), np.float32)
    q[10, 10, 10] = 0.95
    q[11, 10, 10] = 0.93  # suppressed by its neighbour
    q[30, 30, 30] = 0.92
    q[20, 20, 20] = 0.85  # below epsilon
    p = DetectionParams(threshold=0.9, sigma=0.0, strategy="quality")
    g = select(volumes(q), process(volumes(q), p), p)
    assert [x.voxel_index for x in g] == [(10, 10, 10), (30, 30, 30)]
    assert g[0].quality == pytest.approx(0.95)
    np.testing.assert_allclose(g[0].pose.translation, np.array([10, 10, 10]) * VS)
    assert g[0].width == pytest.approx(4.0 * VS)
    # a far enough neighbour is not suppressed (maximum filter of size 4)
    q[14, 10, 10] = 0.94
    g = select(volumes(q), process(volumes(q), p), p)
    assert (14, 10, 10) in [x.voxel_index for x in g]
    p2 = DetectionParams(threshold=0.8, sigma=0.0, strategy="quality")
    assert (20, 20, 20) in [x.voxel_index for x in select(volumes(q), process(volumes(q), p2), p2)]


def test_width_limits_drop_grasps():
    q = np.zeros((40, 40, 40), np.float32)
    q[10, 10, 10] = 0.99
    p = DetectionParams(sigma=0.0)
    assert len(select(volumes(q, width=1.0), process(volumes(q, width=1.0), p), p)) == 0
    assert len(select(volumes(q, width=10.0), process(volumes(q, width=10.0), p), p)) == 0
    assert len(select(volumes(q, width=5.0), process(volumes(q, width=5.0), p), p)) == 1


def test_surface_mask_by_hand():
    g = np.zeros((1, 10, 10, 10), np.float32)
    g[0, :, :, 5] = 0.7  # outside, near the surface
    g[0, :, :, 4] = 0.3  # inside
    m = surface_mask(g)
    assert m[:, :, 5].all() and m[:, :, 6].all() and m[:, :, 7].all()  # dilated twice into unknown space
    assert not m[:, :, 8].any()
    assert not m[:, :, 4].any()  # inside voxels are never valid
    assert not m[:, :, 3].any()  # dilation does not pass through the inside


def test_mask_removes_grasps_inside_objects():
    grid = np.zeros((1, 40, 40, 40), np.float32)
    grid[0, :, :, 10] = 0.3  # inside
    grid[0, :, :, 11] = 0.7
    q = np.zeros((40, 40, 40), np.float32)
    q[5, 5, 10] = 0.99  # inside: dropped
    q[20, 20, 12] = 0.99  # in the valid shell
    p = DetectionParams(sigma=0.0)
    vol = volumes(q, grid)
    g = select(vol, process(vol, p), p)
    assert [x.voxel_index for x in g] == [(20, 20, 12)]


def test_smoothing_lowers_isolated_peaks():
    q = np.zeros((40, 40, 40), np.float32)
    q[10, 10, 10] = 0.99
    q[25:30, 25:30, 25:30] = 0.97
    p = DetectionParams(sigma=1.0, strategy="quality")
    g = select(volumes(q), process(volumes(q), p), p)
    assert [x.voxel_index for x in g] == [(27, 27, 27)]
    assert q[10, 10, 10] == pytest.approx(0.99)  # the input was not changed


def test_strategies():
    q = np.zeros((40, 40, 40), np.float32)
    q[5, 5, 30], q[15, 15, 5], q[30, 30, 15] = 0.91, 0.99, 0.95
    vol = volumes(q)
    by: dict[str, list[tuple[int, int, int]]] = {}
    for s in ("quality", "highest", "random"):
        p = DetectionParams(sigma=0.0, strategy=s)
        by[s] = [voxel(x) for x in select(vol, process(vol, p), p, np.random.default_rng(0))]
    assert by["quality"] == [(15, 15, 5), (30, 30, 15), (5, 5, 30)]
    assert by["highest"] == [(5, 5, 30), (30, 30, 15), (15, 15, 5)]
    assert sorted(by["random"]) == sorted(by["quality"])
    p = DetectionParams(sigma=0.0, strategy="random")
    again = [voxel(x) for x in select(vol, process(vol, p), p, np.random.default_rng(0))]
    assert again == by["random"]  # the order is a function of the generator
    p = DetectionParams(sigma=0.0, strategy="quality", top_k=1)
    assert len(select(vol, process(vol, p), p)) == 1


def test_bad_params():
    with pytest.raises(ConfigError, match="strategy"):
        DetectionParams(strategy=unchecked("best"))
    with pytest.raises(ConfigError, match="threshold"):
        DetectionParams(threshold=1.5)


class CountingNet:
    """A stand-in for the network that counts its calls (the post-processing is real)."""

    def __init__(self, q):
        self.q, self.calls = q, 0

    def precision_for(self, fast):
        return "fp32"

    def predict(self, grid, fast=True):
        self.calls += 1
        n = self.q.shape[0]
        rot = np.zeros((4, n, n, n), np.float32)
        rot[3] = 1
        return self.q, rot, np.full((n, n, n), 4.0, np.float32)


def test_redetect_does_not_run_the_network():
    q = np.zeros((40, 40, 40), np.float32)
    q[10, 10, 10], q[30, 30, 30] = 0.97, 0.92
    net = CountingNet(q)
    det = Detector(VGNPlanner(net), DetectionParams(sigma=0.0))
    d1 = det.detect(np.full((1, 40, 40, 40), 0.75, np.float32), VS)
    assert len(d1) == 2 and net.calls == 1
    d2 = det.redetect(DetectionParams(threshold=0.95, sigma=0.0))
    assert len(d2) == 1 and net.calls == 1
    assert set(d2.timings_ms) == {"integration", "network", "postprocess", "collision"}
    with pytest.raises(ValueError, match="shape"):
        det.detect(np.zeros((40, 40, 40), np.float32), VS)


class GridNet:
    """Quality = a function of the input voxel (so turning the grid turns the output);
    ``bias_x`` adds a term that grows with x, which a turned grid does not turn."""

    def __init__(self, bias_x: float = 0.0) -> None:
        self.bias_x, self.calls = bias_x, 0

    def precision_for(self, fast):
        return "fp32"

    def predict(self, grid, fast=True):
        self.calls += 1
        g = np.asarray(grid)[0]
        n = g.shape[0]
        q = (g + self.bias_x * np.arange(n)[:, None, None] / n).astype(np.float32)
        rot = np.zeros((4, n, n, n), np.float32)
        rot[3] = 1
        return q, rot, np.full((n, n, n), 4.0, np.float32)


def test_test_time_augmentation_turns_the_outputs_back_and_averages():
    from vgn.volumes import predict

    grid = np.random.default_rng(0).uniform(0, 1, (1, 12, 12, 12)).astype(np.float32)
    plain = predict(GridNet(), grid, VS)
    for tta in (2, 4, 8):
        net = GridNet()
        aug = predict(net, grid, VS, tta=tta)
        assert net.calls == tta and aug.tta == tta
        np.testing.assert_allclose(aug.quality, plain.quality, atol=1e-6)  # a voxel-wise net: no change
    # a term tied to the grid's x axis is averaged over the turns: half of it is left in the middle
    biased = predict(GridNet(bias_x=1.0), grid, VS, tta=4)
    np.testing.assert_allclose(biased.quality - plain.quality, 0.5 * 11 / 12, atol=1e-5)
    # the detector runs the network again only when tta changes
    net = GridNet()
    det = Detector(VGNPlanner(net), DetectionParams(sigma=0.0))
    det.detect(grid, VS)
    det.redetect(DetectionParams(sigma=0.0, threshold=0.5))
    assert net.calls == 1
    det.redetect(DetectionParams(sigma=0.0, tta=4))
    assert net.calls == 5 and det.volumes is not None and det.volumes.tta == 4
    with pytest.raises(ConfigError, match="tta"):
        DetectionParams(tta=3)


def test_grasp_view_reports_the_networks_numbers():
    q = np.zeros((40, 40, 40), np.float32)
    q[8:13, 8:13, 8:13] = 0.9
    q[10, 10, 10] = 0.97  # a peak the smoothing lowers
    det = Detector(
        VGNPlanner(CountingNet(q)), DetectionParams(sigma=1.0, threshold=0.5, collision="off", border=0)
    )
    d = det.detect(np.full((1, 40, 40, 40), 0.75, np.float32), VS)
    best = max(d, key=lambda g: g.quality)
    v = det.grasp_view(best, d)
    assert v is not None
    assert v["raw_quality"] == pytest.approx(0.97)  # as the network gave it
    assert v["processed_quality"] == pytest.approx(best.quality) and v["processed_quality"] < 0.97  # smoothed
    assert v["predicted_width"] == pytest.approx(4.0 * VS) and v["rank"] == 1 and v["of"] == len(d)


def test_the_unseen_setting_counts_what_no_camera_saw_as_occupied():
    """One side view of a pile: counting the unseen space occupied (all of it, or near the
    surface) rejects grasps whose hand would enter it, saying so, where ``free`` keeps them; on
    six views, or on a bare grid that does not say what was seen, it changes little or nothing."""
    from vgn.planners import Scan, make_planner
    from vgn.sim.scene import ClutterSim
    from vgn.tsdf import fuse_grid

    planner = make_planner("vgn", None)
    sim = ClutterSim("pile", "blocks")
    try:
        sim.reset(5, np.random.default_rng(42))
        depth, views = sim.scan(1, protocol="side")
        fused = fuse_grid(depth, sim.intrinsic, views, size=sim.size)
        scan = Scan(fused, depth, sim.intrinsic, tuple(views))
        found = {}
        for mode in ("free", "near", "occupied"):
            det = Detector(planner, DetectionParams(unseen=mode)).detect_scan(
                scan, rng=np.random.default_rng(0)
            )
            found[mode] = (det, [g.collision or "" for g in det.rejected])
        assert not any("space no camera saw" in r for r in found["free"][1])
        for mode in ("near", "occupied"):
            assert any("space no camera saw" in r for r in found[mode][1]), found[mode][1]
            assert len(found[mode][0].rejected) > len(found["free"][0].rejected)
        bare = Detector(planner, DetectionParams(unseen="occupied")).detect(
            fused.grid, fused.voxel_size, rng=np.random.default_rng(0)
        )
        free = Detector(planner, DetectionParams()).detect(
            fused.grid, fused.voxel_size, rng=np.random.default_rng(0)
        )
        assert [g.pose.translation.tolist() for g in bare] == [g.pose.translation.tolist() for g in free]
        with pytest.raises(ConfigError, match="unknown unseen mode 'behind'"):
            DetectionParams(unseen="behind")  # type: ignore[arg-type]
    finally:
        sim.close()
