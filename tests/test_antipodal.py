"""The antipodal baseline planner (vgn.planners.antipodal), run in the real simulator."""

import json

import numpy as np
import pytest
from conftest import SHIPPED, unchecked

from vgn.benchmark import BenchmarkConfig, run_benchmark
from vgn.collision import check_grasps, occupied_points
from vgn.detection import Detector
from vgn.errors import ConfigError
from vgn.planners.antipodal import AntipodalParams, AntipodalPlanner
from vgn.sim.execution import execute_grasp
from vgn.tsdf import fuse_grid


def test_antipodal_grasps_pick_up_a_lone_block(make_sim):
    sim = make_sim("pile", "blocks")
    picked = 0
    for seed in range(3):
        sim.reset(1, np.random.default_rng(seed), seed=seed)
        depth, views = sim.scan(6)
        fused = fuse_grid(depth, sim.intrinsic, views, size=sim.size)
        det = Detector(AntipodalPlanner()).detect_fused(fused, rng=np.random.default_rng(0))
        assert len(det) > 0 and det.planner["planner"] == "antipodal"
        q = det.qualities
        assert np.all((q >= 0) & (q <= 1)) and np.all(np.diff(q) <= 1e-12)  # best first
        # every grasp it returns is clear of the observed surface (with its own margin)
        pts = occupied_points(fused.grid, fused.voxel_size)
        assert not check_grasps([g.pose for g in det], pts, AntipodalParams().margin).hit.any()
        # the closing axis of the best grasp is horizontal-ish on a block lying on the table, or
        # the approach is from the side: either way the hand must not come from below
        assert det[0].pose.rotation.as_matrix()[2, 2] < 0.5
        picked += execute_grasp(sim, det[0], allow_contact=True, remove=True).success
    assert picked >= 2


def test_benchmark_runs_the_antipodal_planner_without_a_checkpoint(tmp_path):
    cfg = BenchmarkConfig(
        out=str(tmp_path / "anti"),
        planner="antipodal",
        scene="pile",
        objects="blocks",
        rounds=2,
        seed=3,
        objects_per_round=2,
        progress=False,
    )
    s = run_benchmark(cfg, print_table=False)
    assert s["checkpoint_sha256"] is None and s["config"]["planner"] == "antipodal"
    assert s["attempts"] >= 1
    lines = [json.loads(x) for x in (tmp_path / "anti" / "attempts.jsonl").read_text().splitlines()]
    assert len(lines) == s["attempts"]
    # the vgn planner without a checkpoint takes the shipped one, as the app does
    assert BenchmarkConfig(out=str(tmp_path / "x"), planner="vgn").checkpoint == str(SHIPPED)
    with pytest.raises(ConfigError, match="planner"):
        BenchmarkConfig(out=str(tmp_path / "x"), planner=unchecked("gpd"))
