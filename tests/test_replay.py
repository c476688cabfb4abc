"""Attempts replay from their records alone (vgn.replay): the benchmark's records, run again
in a fresh simulator, give the same outcome and the same finger gap, step for step."""

import json
from dataclasses import replace

import pytest

from vgn.attempts import RECORD_VERSION, REPLAYABLE_VERSION, Attempt, load_attempts
from vgn.benchmark import BenchmarkConfig, run_benchmark
from vgn.replay import GAP_TOLERANCE, replay, replay_run
from vgn.sim.scene import ClutterSim
from vgn.sim.scene_file import SceneError


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory, good_ckpt):
    out = tmp_path_factory.mktemp("replay") / "run"
    cfg = BenchmarkConfig(
        checkpoint=str(good_ckpt), out=str(out), scene="pile", objects="blocks", rounds=3, seed=4,
        objects_per_round=4, threshold=0.5, progress=False,
    )  # fmt: skip
    run_benchmark(cfg, print_table=False)
    return out


def test_every_attempt_of_a_run_replays_exactly(run_dir):
    reps = replay_run(run_dir)
    assert len(reps) >= 6 and {r.attempt.record_version for r in reps} == {RECORD_VERSION}
    assert RECORD_VERSION >= REPLAYABLE_VERSION
    # not only within the tolerance: the same physics, so the same numbers
    for r in reps:
        assert r.reproduced and r.expected, r.describe()
        assert str(r.result.reason) == r.attempt.reason and r.result.close_width == r.attempt.close_width
        assert r.result.removed == r.attempt.removed
        assert [c.to_dict() for c in r.result.contacts] == r.attempt.contacts
    # the run's failures are among them when it has any: a replay is not only of successes
    assert "reproduced the record" in reps[0].describe()


def test_a_replay_that_differs_says_so_and_shows_both(run_dir):
    a = load_attempts(run_dir)[0]
    assert a.close_width is not None
    sim = ClutterSim("pile", "blocks")
    try:
        # a record whose gap the physics does not give (as a run from another version would be)
        shifted = a.close_width + 3 * GAP_TOLERANCE
        off = replace(a, close_width=shifted)
        rep = replay(sim, off)
        assert not rep.reproduced and rep.same_outcome and rep.expected
        text = rep.describe()
        assert "differs from the record" in text and "please report it" in text
        assert f"{1000 * shifted:.1f} mm" in text and f"{1000 * a.close_width:.1f} mm" in text
        # an older record promises nothing: the sentence says why it may differ
        old = Attempt.from_json(dict(off.to_json(), record_version=2))
        assert old.record_version == 2
        assert "version 2" in replay(sim, old).describe()
        # a record of version 1 has no gap to compare
        v1 = Attempt.from_json(
            {k: v for k, v in a.to_json().items() if k not in ("record_version", "close_width")}
        )
        assert v1.record_version == 1 and not replay(sim, v1).reproduced
    finally:
        sim.close()


def test_a_record_whose_scene_does_not_load_names_the_field(run_dir, tmp_path):
    lines = (run_dir / "attempts.jsonl").read_text().splitlines()
    rec = json.loads(lines[0])
    rec["scene"]["objects"][0]["urdf"] = str(tmp_path / "gone.urdf")
    bad = tmp_path / "bad_run"
    bad.mkdir()
    (bad / "attempts.jsonl").write_text(json.dumps(rec) + "\n")
    with pytest.raises(SceneError, match=r"objects\[0\]\.urdf: file .*gone\.urdf not found"):
        replay_run(bad)
