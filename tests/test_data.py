"""Data generation: labels mean what execution says; shards are seeded, resumable, parallel."""

import dataclasses
import itertools
import json
import re

import numpy as np
import pytest

from vgn.data.generate import DatasetError, GenerateConfig, generate, read_manifest, read_shard, shard_path
from vgn.data.labels import SceneLabels, label_scene
from vgn.data.trials import GraspTrials, SceneMotion
from vgn.errors import ConfigError
from vgn.geometry import Rotation, Transform
from vgn.sim.execution import execute_grasp, pregrasp_pose
from vgn.sim.scene import ClutterSim


@pytest.fixture
def trials():
    """Data generation's trials in a simulator of piles of blocks, both closed afterwards."""
    t = GraspTrials(ClutterSim("pile", "blocks", egl=False))
    yield t
    t.close()
    t.sim.close()


def test_labels_mean_what_the_execution_says(trials):
    sim = trials.sim
    res = label_scene(trials, np.random.default_rng(4), 30)
    assert res is not None and len(res.labels) == 30
    assert res.grid.shape == (1, 40, 40, 40) and len(res.extrinsics) >= 1
    state = sim.world.save_state()
    agree = 0
    for p, q, label in zip(res.positions, res.orientations, res.labels):
        sim.world.restore_state(state)
        # the benchmark's execution path: dynamic approach, no early exit (contact rule of data generation)
        out = execute_grasp(sim, Transform(Rotation.from_quat(q), p), allow_contact=False, remove=False)
        agree += int(out.success) == int(label)
    assert res.labels.sum() >= 1
    assert agree >= 27  # the fast paths (sweep, early exit) agree with full execution


def test_the_approach_test_without_stepping_the_scene_answers_as_the_dynamic_approach(trials):
    from vgn.data.labels import grasp_frame

    sim = trials.sim
    rng = np.random.default_rng(3)
    sim.reset(5, rng)
    # toss one block up, so that it moves during the approach
    uid = next(iter(sim.objects))
    sim.world.p.resetBaseVelocity(uid, [0.0, 0.0, 1.2], [0.0, 0.0, 0.0])
    state = sim.world.save_state()
    motion = SceneMotion(sim, state)
    centre = sim.world.get_pose(uid).translation
    outcomes = {}
    for k in range(60):
        normal = rng.normal(size=3)
        normal[2] = abs(normal[2]) + 0.3
        normal /= np.linalg.norm(normal)
        pose = Transform(
            grasp_frame(normal) * Rotation.from_euler("z", rng.uniform(0, np.pi)),
            centre + rng.uniform(-0.04, 0.04, 3) + normal * rng.uniform(0.0, 0.08),
        )
        sim.world.restore_state(state)
        fast = trials.approach_collision(pose, motion)
        sim.world.restore_state(state)
        g = sim.gripper
        g.reset(pregrasp_pose(pose))
        sim.world.update_contacts()
        slow: str | None
        if g.in_contact():
            slow = "collision_pregrasp"
        else:
            slow = "collision_approach" if g.move_tcp_xyz(pose, abort_on_contact=True) else None
        outcomes[k] = (fast, slow)
    kinds = {slow for _, slow in outcomes.values()}
    assert {None, "collision_approach", "collision_pregrasp"} <= kinds  # all three cases occur
    assert sum(fast != slow for fast, slow in outcomes.values()) <= 1


def small_cfg(out, **kw):
    return GenerateConfig(
        out=str(out),
        scene="pile",
        objects="blocks",
        grasps=kw.pop("grasps", 16),
        seed=7,
        workers=1,
        grasps_per_scene=8,
        scenes_per_shard=1,
        progress=False,
        **kw,
    )


def test_shards_manifest_resume_and_determinism(tmp_path):
    a = tmp_path / "a"
    m = generate(small_cfg(a))
    assert m["labels"] == 16 and len(m["shards"]) == 2
    assert m["positives"] == sum(int(read_shard(shard_path(a, i))["labels"].sum()) for i in range(2))
    s1 = read_shard(shard_path(a, 1))
    assert s1["grids"].dtype == np.float16 and s1["grids"].shape == (1, 40, 40, 40)
    assert s1["meta"]["scenes"][0]["scene"]["format"] == "vgn-scene"
    # a killed run: one shard lost, a temp file left behind; the same command resumes
    shard_path(a, 1).unlink()
    (a / "shards" / "shard_000001.npz.123.tmp").write_bytes(b"partial")
    m2 = generate(small_cfg(a))
    assert m2["labels"] == 16 and not list((a / "shards").glob("*.tmp"))
    s1b = read_shard(shard_path(a, 1))
    for k in ("grids", "positions", "orientations", "widths", "labels"):
        np.testing.assert_array_equal(s1[k], s1b[k])  # a shard depends only on its seed
    # a truncated shard: the resume says what it found and did, and makes it again
    s0 = read_shard(shard_path(a, 0))
    full = shard_path(a, 0).read_bytes()
    shard_path(a, 0).write_bytes(full[: len(full) // 2])
    said: list[str] = []
    generate(small_cfg(a), log=said.append)
    assert len(said) == 1 and "shard_000000.npz: unreadable" in said[0] and "made again" in said[0]
    assert (a / "shards" / "shard_000000.corrupt").exists()
    s0b = read_shard(shard_path(a, 0))
    for k in ("grids", "positions", "labels"):
        np.testing.assert_array_equal(s0[k], s0b[k])
    # growing the target appends shards
    m3 = generate(small_cfg(a, grasps=24))
    assert m3["labels"] == 24 and read_manifest(a)["labels"] == 24


def test_resume_with_other_settings_is_refused(tmp_path):
    generate(small_cfg(tmp_path / "a", grasps=8))
    bad = GenerateConfig(
        out=str(tmp_path / "a"),
        scene="pile",
        objects="blocks",
        grasps=8,
        seed=8,
        workers=1,
        grasps_per_scene=8,
        scenes_per_shard=1,
        progress=False,
    )
    with pytest.raises(DatasetError, match="other settings"):
        generate(bad)


def test_a_dataset_of_the_older_labelling_procedure_is_not_resumed(tmp_path):
    generate(small_cfg(tmp_path / "a", grasps=8))
    mpath = tmp_path / "a" / "manifest.json"
    doc = json.loads(mpath.read_text())
    del doc["config"]["generator"]  # what datasets of version 1 look like
    mpath.write_text(json.dumps(doc))
    with pytest.raises(DatasetError, match="labelling procedure version 1"):
        generate(small_cfg(tmp_path / "a", grasps=16))
    assert json.loads(mpath.read_text()) == doc  # untouched
    assert sorted(p.name for p in (tmp_path / "a" / "shards").iterdir()) == ["shard_000000.npz"]


def test_a_dataset_keeps_one_renderer(tmp_path):
    m = generate(small_cfg(tmp_path / "a", grasps=8))
    assert m["config"]["renderer"] == "raycast"  # the test session's renderer (conftest)
    assert read_shard(shard_path(tmp_path / "a", 0))["meta"]["renderer"] == "raycast"
    other = dataclasses.replace(small_cfg(tmp_path / "a", grasps=16), renderer="tiny")
    with pytest.raises(DatasetError, match="rendered with 'raycast'"):
        generate(other)
    assert json.loads((tmp_path / "a" / "manifest.json").read_text())["labels"] == 8  # untouched


@pytest.mark.xdist_group("ray")  # one Ray cluster at a time (tests/conftest.py)
def test_ray_local_cluster_makes_the_same_shards(tmp_path):
    pytest.importorskip("ray")
    ref = generate(small_cfg(tmp_path / "local", grasps=8))
    cfg = GenerateConfig(
        out=str(tmp_path / "ray"),
        scene="pile",
        objects="blocks",
        grasps=8,
        seed=7,
        workers=1,
        ray="auto",
        grasps_per_scene=8,
        scenes_per_shard=1,
        progress=False,
    )
    m = generate(cfg)
    assert m["labels"] == ref["labels"] == 8
    a, b = read_shard(shard_path(tmp_path / "local", 0)), read_shard(shard_path(tmp_path / "ray", 0))
    np.testing.assert_array_equal(a["labels"], b["labels"])
    np.testing.assert_array_equal(a["positions"], b["positions"])
    assert json.loads((tmp_path / "ray" / "manifest.json").read_text())["labels"] == 8


def test_widest_run_is_what_find_peaks_picks():
    from scipy import signal

    from vgn.data.labels import widest_run

    for bits in itertools.product((False, True), repeat=6):
        s = np.asarray(bits, dtype=float)
        run = widest_run(bits)
        if s.sum() == 0:
            assert run is None
            continue
        assert run is not None
        peaks, props = signal.find_peaks(np.r_[0.0, s, 0.0], height=1, width=1)
        assert run[0] + (run[1] - 1) // 2 == peaks[np.argmax(props["widths"])] - 1


def test_stopping_early_gives_the_result_of_trying_every_yaw():
    from vgn.data.labels import decided, widest_run

    # every outcome pattern, with every set of yaws already known to fail at the approach
    for bits in itertools.product((False, True), repeat=6):
        for blocked in itertools.product((False, True), repeat=6):
            if any(b and s for b, s in zip(blocked, bits)):
                continue
            known = [False if b else None for b in blocked]
            tried = 0
            for i in range(6):
                if known[i] is not None:
                    continue
                if decided(known):
                    break
                known[i] = bits[i]
                tried += 1
            assert widest_run(known) == widest_run(bits)
            run = widest_run(bits)
            if run is not None:
                start, length = run
                assert all(known[k] for k in range(start, start + length))
    # and it does save trials: three successes, then a failure, leave nothing to try
    assert decided([True, True, True, False, None, None])
    assert not decided([True, True, False, None, None, None])


def test_object_count_option_sets_the_scene_size_and_is_part_of_the_dataset(tmp_path):
    from vgn.data.labels import draw_object_count

    rng = np.random.default_rng(0)
    assert {draw_object_count("1-3", rng) for _ in range(200)} == {1, 2, 3}
    assert {draw_object_count("2", rng) for _ in range(20)} == {2}
    # the default is the original's Poisson(4) + 1, drawn with the same call as before the option
    assert (
        draw_object_count("poisson", np.random.default_rng(7)) == int(np.random.default_rng(7).poisson(4)) + 1
    )
    for bad in ("0", "3-1", "many", "1-30"):
        with pytest.raises(ConfigError, match="object count"):
            GenerateConfig(out=str(tmp_path / "x"), object_count=bad)
    assert not (tmp_path / "x").exists()

    one = dataclasses.replace(small_cfg(tmp_path / "one", grasps=8), object_count="1")
    m = generate(one)
    assert m["config"]["object_count"] == "1"
    meta = read_shard(shard_path(tmp_path / "one", 0))["meta"]
    assert all(len(s["scene"]["objects"]) == 1 for s in meta["scenes"])
    # resuming it with the default object count is refused; a default dataset records no key
    with pytest.raises(DatasetError, match="other settings"):
        generate(dataclasses.replace(one, grasps=16, object_count="poisson"))
    assert "object_count" not in small_cfg(tmp_path / "d", grasps=8).identity()


def two_blocks(trials: GraspTrials, gap_y: float):
    """In ``trials.sim``: a bar at the workspace centre and a cube ``gap_y`` m beside it
    along y (block faces apart), both at rest; and a top-down grasp across the bar's 3 cm
    width."""
    from vgn.sim.objects import get_object_set
    from vgn.workspace import TABLE_HEIGHT

    blocks = get_object_set("blocks")
    path = {u.stem: u for u in blocks.urdfs}
    sim = trials.sim
    sim.clear()
    bar = sim.add_object(
        path["block_bar"], Transform(translation=[0.15, 0.15, TABLE_HEIGHT + 0.0155]), 1.0
    ).uid
    cube_y = 0.15 + 0.03 + gap_y + 0.015  # the bar is 6 cm along y, the cube 3 cm
    cube = sim.add_object(
        path["block_cube"], Transform(translation=[0.15, cube_y, TABLE_HEIGHT + 0.0155]), 1.0
    ).uid
    sim.wait_for_rest()
    # TCP 3 cm above the bar's top: lower, the fingertips touch the table on the way in
    grasp = Transform(
        Rotation.from_euler("x", np.pi) * Rotation.from_euler("z", np.pi / 2),
        [0.15, 0.15, TABLE_HEIGHT + 0.06],
    )
    return sim, bar, cube, grasp


def test_the_objects_a_trial_cannot_reach_are_left_out_and_the_outcome_stays(trials):
    sim, bar, cube, grasp = two_blocks(trials, 0.03)
    state = sim.world.save_state()
    full = trials.trial(grasp, state, isolate=False)
    assert trials.isolation == {"closes": 0, "lifts_alone": 0, "run_again": 0}
    alone = trials.trial(grasp, state, isolate=True)
    assert full.success and alone.success
    assert alone.width == pytest.approx(full.width, abs=5e-4)
    # the cube, 3 cm away, was left out of the close, and the lift finished with the bar alone
    assert trials.isolation == {"closes": 1, "lifts_alone": 1, "run_again": 0}
    assert alone.steps == full.steps
    # what the closing fingers can reach: the bar, and what lies within 1 cm of it
    sim.world.restore_state(state)
    assert trials.approach_collision(grasp) is None  # the hand where the close begins
    assert trials.bystanders() == {cube}
    near, nbar, ncube, ngrasp = two_blocks(trials, 0.005)
    assert trials.approach_collision(ngrasp) is None
    assert trials.bystanders() == set()  # 5 mm from the bar: it might be pushed, so it stays


def test_a_trial_that_comes_near_an_object_left_out_runs_again_in_full(trials):
    sim, bar, cube, grasp = two_blocks(trials, 0.03)
    state = sim.world.save_state()
    p = sim.world.p
    cube_pose = p.getBasePositionAndOrientation(cube)
    # the check: an object left out comes back where it was, and a body that stayed and now
    # lies within half the gap of it is caught
    saved = trials.set_aside({bar})
    assert set(saved) == {cube} and p.getBasePositionAndOrientation(cube)[0][2] > 50
    p.resetBasePositionAndOrientation(bar, cube_pose[0], cube_pose[1])
    assert not trials.bring_back(saved)
    back = p.getBasePositionAndOrientation(cube)
    assert np.allclose(back[0], cube_pose[0], atol=1e-12) and np.allclose(back[1], cube_pose[1], atol=1e-12)
    sim.world.restore_state(state)
    assert trials.bring_back(trials.set_aside({bar}))
    # a trial whose check fails is run again from the caller's state, in full
    full = trials.trial(grasp, state, isolate=False)
    trials.bring_back = lambda saved: False
    again = trials.trial(grasp, state, isolate=True)
    assert trials.isolation["run_again"] == 1
    assert (again.success, again.reason, again.steps) == (full.success, full.reason, full.steps)
    assert again.width == pytest.approx(full.width, abs=1e-6)


def test_leaving_objects_out_keeps_the_labels_of_piles(trials):
    runs: dict[bool, list[SceneLabels]] = {}
    left_out: dict[bool, dict[str, int]] = {}
    for isolate in (True, False):
        before = dict(trials.isolation)
        labelled = [label_scene(trials, np.random.default_rng(s), 40, isolate=isolate) for s in (2, 5)]
        runs[isolate] = [r for r in labelled if r is not None]
        assert len(runs[isolate]) == 2  # both seeds give a scene with visible objects
        left_out[isolate] = {k: trials.isolation[k] - before[k] for k in before}
    on, off = (np.concatenate([r.labels for r in runs[k]]) for k in (True, False))
    for a, b in zip(runs[True], runs[False]):
        assert np.array_equal(a.positions, b.positions)  # the same scenes and grasp points
    assert left_out[False] == {"closes": 0, "lifts_alone": 0, "run_again": 0}
    assert left_out[True]["closes"] > 0 and left_out[True]["lifts_alone"] > 0
    assert on.sum() >= 5
    assert np.sum(on != off) <= 1


def test_bench_datagen_judges_physics_changes_by_the_agreement_rule(capsys, monkeypatch):
    """The throughput bench at toy size: its physics options, the agreement it reports against
    procedure 2, and the rule's verdict per row (a close with 5 solver iterations is not
    procedure 2's physics: it may not pass for it unless its labels and widths agree)."""
    from conftest import load_bench

    bd = load_bench("bench_datagen", monkeypatch)
    assert bd.parse_physics("close:numSolverIterations=75") == ("close", {"numSolverIterations": 75})
    assert bd.parse_physics("solverResidualThreshold=1e-4") == ("trial", {"solverResidualThreshold": 1e-4})
    for bad in ("numSolverIterations", "grip:numSolverIterations=5", "contactERP=0.5"):
        with pytest.raises(ValueError, match="--physics"):
            bd.parse_physics(bad)
    a = (np.array([1, 1, 0, 0], np.uint8), np.array([0.04, 0.05, 0.08, 0.08], np.float32))
    b = (np.array([1, 1, 1, 0], np.uint8), np.array([0.04, 0.0515, 0.03, 0.08], np.float32))
    labels_equal, widths_within, differ, far, both = bd.agreement(a, b)
    assert (labels_equal, widths_within, differ, far, both) == (0.75, 0.5, 1, 1, 2)
    assert "NOT met" in bd.describe_agreement((labels_equal, widths_within, differ, far, both), "p2", True)

    bd.main(["--scene", "pile", "--objects", "blocks", "--scenes", "1", "--skip-original"]
            + ["--physics", "close:numSolverIterations=5"])  # fmt: skip
    out = capsys.readouterr().out
    rows = {line.split("  ")[1]: line for line in out.splitlines() if line.startswith("  ")}
    ours = next(v for k, v in rows.items() if k.startswith("ours (procedure 3"))
    assert "labels/core-hour" in ours and "rule (99.5 % / 95 %): " in ours
    changed = next(v for k, v in rows.items() if k.startswith("ours, close:numSolverIterations=5"))
    m = re.search(r"([\d.]+) % of labels as procedure 2 .* within 1 mm ([\d.]+) %", changed)
    assert m, changed
    passes = float(m.group(1)) >= 99.5 and float(m.group(2)) >= 95.0
    assert "rule (99.5 % / 95 %): " in changed and ("NOT met" in changed) == (not passes)
