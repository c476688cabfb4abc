import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import SHARED, load_bench, unchecked

from vgn.attempts import RECORD_VERSION, AttemptError, load_attempts
from vgn.benchmark import ROUND_ENDS, BenchmarkConfig, run_benchmark
from vgn.errors import ConfigError
from vgn.network import CheckpointError


def cfg(out, ckpt, **kw):
    base: dict[str, Any] = dict(
        checkpoint=str(ckpt),
        out=str(out),
        scene="pile",
        objects="blocks",
        rounds=2,
        seed=3,
        objects_per_round=3,
        threshold=0.5,
        strategy="quality",
        progress=False,
    )
    base.update(kw)
    return BenchmarkConfig(**base)


@pytest.fixture(scope="module")
def toy_run(tmp_path_factory, good_ckpt) -> tuple[Path, dict]:
    """The toy benchmark (cfg's 2 rounds of 3 blocks, seed 3) run once for the tests that read
    it: its folder and its summary."""
    out = tmp_path_factory.mktemp("toy") / "w1"
    return out, run_benchmark(cfg(out, good_ckpt), print_table=False)


def test_toy_benchmark_output_and_determinism(toy_run, tmp_path, good_ckpt):
    w1, s1 = toy_run
    for key in (
        "success_rate",
        "percent_cleared",
        "planning_time_ms",
        "integration_time_ms",
        "rounds",
        "attempts",
        "outcomes",
        "config",
        "mean_ms_per_round",
    ):
        assert key in s1
    assert s1["rounds"] == 2 and s1["config"]["seed"] == 3
    assert s1["renderer"] == "raycast"  # what rendered (the test session's renderer)
    assert sum(s1["outcomes"].values()) == s1["attempts"]
    recs = load_attempts(w1)
    assert len(recs) == s1["attempts"] > 0  # at ε 0.5 the shipped checkpoint finds grasps in piles of blocks
    with np.load(w1 / recs[0].file) as z:
        assert z["grid"].shape == (1, 40, 40, 40) and z["positions"].shape[1] == 3
    payload = recs[0].load_payload()
    assert payload is not None and len(payload.detections) == recs[0].n_detections
    assert recs[0].scene["format"] == "vgn-scene"
    rounds = [json.loads(x) for x in (w1 / "rounds.jsonl").read_text().splitlines()]
    assert [r["round"] for r in rounds] == [0, 1]
    # the rates are the records': the attempts' successes, the rounds' objects removed
    assert s1["success_rate"] == 100 * sum(a.success for a in recs) / len(recs)
    assert s1["percent_cleared"] == 100 * sum(r["removed"] for r in rounds) / sum(r["placed"] for r in rounds)
    # and this seeded run's: each of the 3 blocks of each round is removed at the first try
    # (record version 2, executed from the simulator as the scan left it, had a collision on
    # the approach in round 1: 6 of 7)
    assert (s1["successes"], s1["attempts"], s1["objects_removed"], s1["objects_placed"]) == (6, 6, 6, 6)
    assert s1["success_rate"] == 100.0 and s1["percent_cleared"] == 100.0
    # each round says why it ended, consistently with its attempts, and the summary counts them
    for rd in rounds:
        tried = [a.success for a in recs if a.round == rd["round"]]
        assert rd["end"] in ROUND_ENDS and len(tried) == rd["attempts"]
        if rd["end"] == "two_failures":
            assert tried[-2:] == [False, False]
        elif tried[-2:] == [False, False]:
            assert rd["end"] == "cleared"  # the second failure pushed the last object out
        if rd["end"] in ("no_grasp", "nothing_visible"):
            assert rd["removed"] < rd["placed"]
    ends = s1["round_ends"]
    assert sum(v["rounds"] for v in ends.values()) == 2
    assert sum(v["objects_left"] for v in ends.values()) == s1["objects_placed"] - s1["objects_removed"]
    # the same seed and a deterministic strategy give the same results with 2 workers
    s2 = run_benchmark(cfg(tmp_path / "w2", good_ckpt, workers=2), print_table=False)
    assert s2["success_rate"] == s1["success_rate"] and s2["percent_cleared"] == s1["percent_cleared"]
    assert [(a.round, a.reason) for a in load_attempts(tmp_path / "w2")] == [
        (a.round, a.reason) for a in recs
    ]


def test_bad_checkpoint_fails_before_any_work(tmp_path):
    bad = tmp_path / "bad.pt"
    bad.write_text("nope")
    with pytest.raises(CheckpointError, match="bad.pt"):
        run_benchmark(cfg(tmp_path / "out", bad), print_table=False)
    assert not (tmp_path / "out").exists()


def test_config_validation():
    with pytest.raises(ConfigError, match="scene"):
        BenchmarkConfig(checkpoint="x", out="y", scene=unchecked("tower"))
    with pytest.raises(ConfigError, match="strategy"):
        BenchmarkConfig(checkpoint="x", out="y", strategy=unchecked("best"))


def test_gate_verdict_needs_every_group_and_both_measures(monkeypatch):
    gate = load_bench("gate", monkeypatch)
    ref = {
        "held-out pile": [
            {"success_rate": 80.0, "percent_cleared": 80.0},
            {"success_rate": 90.0, "percent_cleared": 70.0},
        ],
        "held-out packed": [{"success_rate": 90.0, "percent_cleared": 60.0}],
    }
    ours = {
        "held-out pile": [{"success_rate": 88.0, "percent_cleared": 75.0}] * 2,
        "held-out packed": [{"success_rate": 93.0, "percent_cleared": 60.0}],
    }
    ok, lines = gate.verdict(ours, ref)
    assert ok and len(lines) == 2
    ours["held-out pile"] = [{"success_rate": 87.9, "percent_cleared": 75.0}] * 2  # 2.9 points: not enough
    ok, lines = gate.verdict(ours, ref)
    assert not ok and "success 87.9 against 85.0 (+2.9, not met" in lines[0]
    ours["held-out pile"] = [{"success_rate": 95.0, "percent_cleared": 74.0}] * 2
    ok, lines = gate.verdict(ours, ref)
    assert not ok and "cleared 74.0 against 75.0 (-1.0, not met)" in lines[0] and "met" in lines[1]


def test_gate_candidate_keeps_every_train_row_in_both_measures(monkeypatch):
    gate = load_bench("gate", monkeypatch)
    shipped = {
        "blocks": [{"success_rate": 90.0, "percent_cleared": 90.0}] * 3,
        "pile": [{"success_rate": 80.0, "percent_cleared": 70.0}] * 3,
    }
    cand = {
        "blocks": [{"success_rate": 88.0, "percent_cleared": 95.0}] * 3,  # 2 below: kept
        "pile": [{"success_rate": 85.0, "percent_cleared": 68.5}] * 3,
    }
    ok, lines = gate.train_rows_kept(cand, shipped)
    assert ok and len(lines) == 2 and "kept" in lines[0]
    cand["pile"] = [{"success_rate": 85.0, "percent_cleared": 67.9}] * 3  # cleared 2.1 below
    ok, lines = gate.train_rows_kept(cand, shipped)
    assert not ok and "(+5.0 / -2.1; not kept" in lines[1]
    ok, line = gate.held_out_not_worse(cand["pile"], shipped["pile"])  # 76.45 against 75.0
    assert ok and "not worse" in line
    assert not gate.held_out_not_worse(shipped["pile"], cand["pile"])[0]


GATE_ROWS = ["blocks", "random_pile", "random_packed"]
FAMILY_ROWS = ["family_pile", "family_packed"]


def gate_argv(good_ckpt, reference_ckpt, out, rows) -> list[str]:
    """The toy gate: seed 3, one round a cell, one worker, the rows ``rows``, into ``out``."""
    return ["--checkpoint", str(good_ckpt), "--reference", str(reference_ckpt), "--seeds", "3", "--rounds", "1",
            "--workers", "1", "--only", *rows, "--out", str(out)]  # fmt: skip


@pytest.fixture(scope="module")
def gate_matrix(tmp_path_factory, vgn_data, reference_ckpt, good_ckpt) -> dict[str, Any]:
    """One gate matrix for the three gate tests, run once: every column on the toy rows, and
    ours_new and reference_new on the original family's rows, in one folder (``dir``), with
    what each call printed (``toy``, ``family``). Each test copies the cells it reads into its
    own folder, where the gate reuses them."""
    import contextlib
    import io

    out = tmp_path_factory.mktemp("gate_matrix")
    printed = {}
    with pytest.MonkeyPatch.context() as mp:
        gate = load_bench("gate", mp)
        for name, argv in (
            ("toy", gate_argv(good_ckpt, reference_ckpt, out, GATE_ROWS)),
            ("family", [*gate_argv(good_ckpt, reference_ckpt, out, FAMILY_ROWS), "--columns", "ours_new",
                        "reference_new"]),
        ):  # fmt: skip
            buf = io.StringIO()
            with contextlib.redirect_stdout(buf):
                assert gate.main(argv) == 0
            printed[name] = buf.getvalue()
    return {"dir": out, **printed}


def copy_cells(matrix: Path, to: Path, columns, rows) -> None:
    """The matrix's cells of ``columns`` x ``rows`` copied into ``to``."""
    import shutil

    for column in columns:
        for row in rows:
            shutil.copytree(matrix / f"{column}_s3_{row}", to / f"{column}_s3_{row}")


def test_gate_candidate_column_and_its_verdicts(
    gate_matrix, tmp_path, vgn_data, reference_ckpt, good_ckpt, capsys, monkeypatch
):
    gate = load_bench("gate", monkeypatch)
    argv = [*gate_argv(good_ckpt, reference_ckpt, tmp_path, GATE_ROWS), "--candidate", str(good_ckpt)]
    assert gate.main([*argv, "--columns", "candidate_new", "nonsense"]) == 2
    assert "nonsense: not a column" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())  # refused before anything ran
    # the shipped checkpoint's and the reference's cells as the matrix ran them; the candidate's run here
    copy_cells(gate_matrix["dir"], tmp_path, ["ours_new", "reference_orig"], GATE_ROWS)
    assert gate.main([*argv, "--columns", "candidate_new", "ours_new", "reference_orig"]) == 0
    out = capsys.readouterr().out
    reused = [x.split()[0] for x in out.splitlines() if x.endswith("(reused)")]
    assert sorted(reused) == sorted(["ours_new", "reference_orig"] * 3)  # and candidate_new's 3 ran
    assert sorted(d.name.split("_s3_")[0] for d in tmp_path.iterdir()) == sorted(
        ["candidate_new", "ours_new", "reference_orig"] * 3
    )
    assert "(candidate_new against reference_orig)" in out and "(ours_new against reference_orig)" in out
    # the same checkpoint as candidate and shipped: the train row is kept exactly
    assert "train rows KEPT" in out and "blocks: " in out.split("train rows KEPT")[1]
    assert "(mean of the two" in out and ": not worse)" in out
    assert "replace the shipped checkpoint with the candidate: " in out
    # without the shipped checkpoint's column there is no replacement verdict, and it says so
    assert gate.main([*argv, "--columns", "candidate_new", "reference_orig"]) == 0
    out = capsys.readouterr().out
    assert "no verdict on replacing the shipped checkpoint: ours_new not run" in out
    assert "train rows" not in out and "replace the shipped" not in out


def test_gate_toy_run_reports_and_resumes(
    gate_matrix, tmp_path, vgn_data, reference_ckpt, good_ckpt, capsys, monkeypatch
):
    gate = load_bench("gate", monkeypatch)
    argv = gate_argv(good_ckpt, reference_ckpt, tmp_path, GATE_ROWS)
    # the first call is the matrix's (the same arguments, its own folder), its cells copied here
    first = gate_matrix["toy"]
    cells = sorted(
        {d.name.split("_s3_")[0] for d in gate_matrix["dir"].iterdir() if d.name.endswith(tuple(GATE_ROWS))}
    )
    copy_cells(gate_matrix["dir"], tmp_path, cells, GATE_ROWS)
    assert "(reused)" not in first and "gate " in first and "| random_pile (held out) |" in first
    columns = ("ours_new", "ours_orig", "reference_new", "reference_orig", "antipodal")
    for column in columns:
        for row in ("blocks", "random_pile", "random_packed"):
            s = json.loads((tmp_path / f"{column}_s3_{row}" / "summary.json").read_text())
            assert s["rounds"] == 1 and s["config"]["seed"] == 3
    cfg = json.loads((tmp_path / "ours_orig_s3_blocks" / "summary.json").read_text())["config"]
    assert (cfg["collision"], cfg["border"], cfg["floor"], cfg["tta"]) == ("off", 0, None, 1)
    assert (
        json.loads((tmp_path / "antipodal_s3_blocks" / "summary.json").read_text())["config"]["planner"]
        == "antipodal"
    )
    # GIGA's columns where its released checkpoints are: its pile one on piles, its packed one packed
    giga = (SHARED / "reference" / "giga" / "giga_pile.pt").is_file()
    if giga:
        for row, kind in (("blocks", "pile"), ("random_pile", "pile"), ("random_packed", "packed")):
            for column in ("giga_new", "giga_orig"):
                s = json.loads((tmp_path / f"{column}_s3_{row}" / "summary.json").read_text())
                assert s["planner"]["planner"] == "giga" and s["planner"]["checkpoint"] == f"giga_{kind}.pt"
        cfg = json.loads((tmp_path / "giga_orig_s3_blocks" / "summary.json").read_text())["config"]
        assert (cfg["surface_threshold"], cfg["min_height"], cfg["strategy"]) == (0.1, 0.055, "quality")
        assert "giga_new" in first and "planning time per scan" in first
    # a second call reads the runs it finds instead of running them again, with the same table
    assert gate.main(argv) == 0
    second = capsys.readouterr().out
    assert second.count("(reused)") == 3 * (len(columns) + (2 if giga else 0))
    assert second.split("\n\n", 1)[1] == first.split("\n\n", 1)[1]
    # another seed is a new run
    assert gate.main(argv[:5] + ["4"] + argv[6:] + ["--columns", "ours_new"]) == 0
    assert "(reused)" not in capsys.readouterr().out


def test_attempt_records_keep_the_deciding_contacts(toy_run):
    """Since record version 2 each attempt keeps the hand's contacts at the moments that decided it
    and the finger gap at the close; a version 1 line (no contacts) still reads."""
    from vgn.attempts import Attempt

    run, _ = toy_run
    lines = [json.loads(x) for x in (run / "attempts.jsonl").read_text().splitlines()]
    assert lines and all(
        x["record_version"] == RECORD_VERSION == 3 and isinstance(x["contacts"], list) for x in lines
    )
    attempts = load_attempts(run)
    for a in attempts:
        assert a.close_width is not None and 0.0 <= a.close_width <= 0.081
        assert a.contacts is not None  # a record of version 2 or later has its contacts
        phases = {c["phase"] for c in a.contacts}
        if a.success:  # it held something after the lift, and the fingers closed on it
            assert "lift" in phases and "close" in phases
            assert any(c["body"] == a.removed for c in a.contacts if c["phase"] == "lift")
        text = a.explain()
        assert any("finger gap at the close" in t for t in text)
    old = dict(lines[0])
    for k in ("record_version", "contacts", "close_width"):
        del old[k]
    a1 = Attempt.from_json(old)
    assert a1.contacts is None and "no contacts recorded" in a1.explain()[0]
    bad = dict(lines[0], contacts=[{"phase": "close", "body": "x", "point": [0, 0]}])
    with pytest.raises(AttemptError, match="contacts\\[0\\]"):
        Attempt.from_json(bad)


def test_a_round_detects_with_the_settings_its_configuration_holds(tmp_path, good_ckpt):
    """run_round takes the detection settings from its configuration, not from the detector it
    is handed (the app hands it a detector of its own): with a threshold of 0.97 and no floor,
    every executed grasp has a quality of at least 0.97, and the attempts' detections were made
    with the configuration's NMS and top-k."""
    from vgn.benchmark import run_round
    from vgn.detection import Detector
    from vgn.network import load_network
    from vgn.params import DetectionParams
    from vgn.planners.vgn import VGNPlanner
    from vgn.sim.scene import ClutterSim

    c = cfg(tmp_path / "r", good_ckpt, threshold=0.97, floor=None, nms_size=2, top_k=3, strategy="quality")
    sim = ClutterSim("pile", "blocks")
    try:
        detector = Detector(VGNPlanner(load_network(good_ckpt, device="cpu")), DetectionParams(threshold=0.5))
        rd = run_round(sim, detector, c, 0)
    finally:
        sim.close()
    assert rd.attempts, "seed 3's first round has a grasp above 0.97"
    for a in rd.attempts:
        assert a.grasp.quality >= 0.97
        assert a.payload is not None  # a round keeps its attempts' payloads in memory
        det = a.payload.detections
        assert len(det) <= 3 and all(g.quality >= 0.97 for g in det)
    assert detector.params.nms_size == 2 and detector.params.top_k == 3


def test_gate_family_rule_needs_success_cleared_and_fewer_failures(monkeypatch):
    """Issue 33's rule on the original family's held-out rows: success 2 points above the
    original under the same planner, cleared not lower, approach collisions and slips per
    attempt not more often, for each scene kind."""
    gate = load_bench("gate", monkeypatch)

    def run(success, cleared, collisions, slips, attempts=100):
        return {"success_rate": success, "percent_cleared": cleared, "attempts": attempts,
                "outcomes": {"collision_approach": collisions, "slipped": slips}}  # fmt: skip

    ref = {"family pile": [run(75.0, 50.0, 8, 16)], "family packed": [run(95.0, 92.0, 2, 1)]}
    cand = {"family pile": [run(77.0, 50.0, 8, 10)], "family packed": [run(97.5, 93.0, 1, 1)]}
    ok, lines = gate.family_verdict(cand, ref)
    assert ok and len(lines) == 2 and "NOT" not in " ".join(lines)
    cand["family pile"] = [run(76.9, 50.0, 8, 10)]  # 1.9 points: not enough
    ok, lines = gate.family_verdict(cand, ref)
    assert not ok and "success NOT met" in lines[0] and "NOT" not in lines[1]
    cand["family pile"] = [run(80.0, 55.0, 8, 17)]  # one slip more per hundred attempts
    ok, lines = gate.family_verdict(cand, ref)
    assert not ok and "slips 17.0 against 16.0 %" in lines[0] and "slips NOT met" in lines[0]
    cand["family pile"] = [run(80.0, 55.0, 9, 10, attempts=200)]  # 4.5 collisions per hundred: fewer
    assert gate.family_verdict(cand, ref)[0]


def test_gate_runs_the_original_familys_held_out_rows(
    gate_matrix, tmp_path, vgn_data, reference_ckpt, good_ckpt, capsys, monkeypatch
):
    gate = load_bench("gate", monkeypatch)
    argv = gate_argv(good_ckpt, reference_ckpt, tmp_path, FAMILY_ROWS)
    # the matrix ran these cells with these arguments (what it printed: ``out``); read back
    # here, the table is the same
    out = gate_matrix["family"]
    assert "(reused)" not in out
    copy_cells(gate_matrix["dir"], tmp_path, ["ours_new", "reference_new"], FAMILY_ROWS)
    assert gate.main([*argv, "--columns", "ours_new", "reference_new"]) == 0
    again = capsys.readouterr().out
    assert again.count("(reused)") == 4 and again.split("\n\n", 1)[1] == out.split("\n\n", 1)[1]
    assert "| family_pile (held out, original family) |" in out
    assert "family rule " in out and "(ours_new against reference_new, the same planner)" in out
    cfg = json.loads((tmp_path / "ours_new_s3_family_packed" / "summary.json").read_text())["config"]
    assert cfg["objects"] == "original/packed/heldout" and cfg["scene"] == "packed"


def test_explanations_agree_with_the_outcome(toy_run):
    """The explanation ends with the rule that decided the outcome, so contacts after the lift
    beside a failure, or objects left in a cleared round, do not read as a contradiction."""
    from vgn.attempts import Attempt
    from vgn.benchmark import format_round_end

    run, _ = toy_run
    line = json.loads((run / "attempts.jsonl").read_text().splitlines()[0])
    a = Attempt.from_json(line)
    assert a.success and a.explain()[-1].startswith(
        f"held: after the lift the fingers still hold `{a.removed}`"
    )
    touched = {
        "phase": "lift",
        "body": "block_disc",
        "point": [0.1, 0.1, 0.1],
        "normal": [0, 0, 1],
        "force": 1.0,
    }
    approach = dict(touched, phase="approach")
    failed = Attempt.from_json(
        dict(line, success=False, reason="collision_approach", removed=None, contacts=[approach, touched])
    )
    why = failed.explain()
    assert "after the lift: the hand touched block_disc (1 point)" in why
    assert why[-1] == (
        "not held: after the lift the hand still touches something, but the fingers are 10 % of the opening "
        "apart or less, which the rule counts as holding nothing (a part thinner than 8 mm, a rim or a handle, "
        "counts so too); collision_approach: the hand hit something on the way in, stopped there and closed"
    )
    slipped = Attempt.from_json(dict(line, success=False, reason="slipped", removed=None, contacts=[]))
    assert slipped.explain()[-1].startswith("not held: after the lift the hand touches nothing; slipped:")
    assert format_round_end("cleared", {"rounds": 5, "objects_left": 2}) == (
        "cleared (no object left): 5 rounds, 2 objects pushed out of the workspace, not grasped"
    )
    assert format_round_end("two_failures", {"rounds": 1, "objects_left": 3}).endswith(
        "1 round, 3 objects left"
    )
