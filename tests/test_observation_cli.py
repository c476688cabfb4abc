import json
import subprocess
import sys

import numpy as np
import pytest

from vgn.cli import main
from vgn.grasp import load_grasps
from vgn.observation import Observation, ObservationError, load_observation, save_observation


@pytest.fixture(scope="module")
def observation(blocks_scene, tmp_path_factory):
    sim, depth, views, _ = blocks_scene
    p = tmp_path_factory.mktemp("obs") / "obs.npz"
    save_observation(p, Observation(depth, sim.intrinsic, views, 0.3))
    return p


def test_detect_cli_writes_grasps(observation, tmp_path, good_ckpt, capsys):
    out = tmp_path / "g.json"
    rc = main(
        [
            "detect",
            "--observation",
            str(observation),
            "--checkpoint",
            str(good_ckpt),
            "--out",
            str(out),
            "--threshold",
            "0.5",
            "--strategy",
            "quality",
        ]
    )
    assert rc == 0
    det, rest = load_grasps(out)
    assert len(det) > 0
    assert det[0].quality >= det[-1].quality
    assert rest["checkpoint_sha256"] and len(rest["checkpoint_sha256"]) == 64
    assert all(0 <= g.pose.translation[0] <= 0.3 for g in det)


def test_original_raw_scene_layout(blocks_scene, tmp_path, good_ckpt):
    sim, depth, views, _ = blocks_scene
    root = tmp_path / "raw"
    (root / "scenes").mkdir(parents=True)
    (root / "setup.json").write_text(
        json.dumps(
            {
                "size": 0.3,
                "intrinsic": sim.intrinsic.to_dict(),
                "max_opening_width": 0.08,
                "finger_depth": 0.05,
            }
        )
    )
    np.savez_compressed(
        root / "scenes" / "abc.npz", depth_imgs=depth, extrinsics=np.stack([v.to_list() for v in views])
    )
    obs = load_observation(root / "scenes" / "abc.npz")
    assert obs.depth_imgs.shape == depth.shape
    np.testing.assert_allclose(obs.extrinsics[1].as_matrix(), views[1].as_matrix(), atol=1e-9)
    out = tmp_path / "g.json"
    assert (
        main(
            [
                "detect",
                "--observation",
                str(root / "scenes" / "abc.npz"),
                "--checkpoint",
                str(good_ckpt),
                "--out",
                str(out),
                "--threshold",
                "0.5",
            ]
        )
        == 0
    )


def bad(tmp_path, **arrays):
    p = tmp_path / f"bad{len(list(tmp_path.glob('bad*.npz')))}.npz"
    np.savez(p, **arrays)
    return p


def test_bad_observations(tmp_path, blocks_scene):
    sim, depth, views, _ = blocks_scene
    ex = np.stack([v.as_matrix() for v in views])
    intr = np.asarray(sim.intrinsic.to_list())
    cases = [
        (bad(tmp_path, depth_imgs=depth, extrinsics=ex), "no 'intrinsic'"),
        (bad(tmp_path, depth_imgs=depth[0], extrinsics=ex, intrinsic=intr), r"\(n, H, W\)"),
        (
            bad(tmp_path, depth_imgs=depth, extrinsics=ex[:2], intrinsic=intr),
            "6 depth images but 2 extrinsics",
        ),
        (bad(tmp_path, depth_imgs=depth, extrinsics=ex[:, :3], intrinsic=intr), "extrinsics must be"),
        (bad(tmp_path, depth_imgs=depth[:, :100], extrinsics=ex, intrinsic=intr), "intrinsic says"),
        (bad(tmp_path, extrinsics=ex, intrinsic=intr), "missing array 'depth_imgs'"),
    ]
    for path, msg in cases:
        with pytest.raises(ObservationError, match=msg):
            load_observation(path)
    nan_ex = ex.copy()
    nan_ex[0, 0, 0] = np.nan
    with pytest.raises(ObservationError, match="NaN"):
        load_observation(bad(tmp_path, depth_imgs=depth, extrinsics=nan_ex, intrinsic=intr))
    p = tmp_path / "junk.npz"
    p.write_bytes(b"junk")
    with pytest.raises(ObservationError, match="not a readable"):
        load_observation(p)


def test_cli_errors_are_clear_and_write_nothing(tmp_path, observation):
    out = tmp_path / "g.json"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "vgn.cli",
            "detect",
            "--observation",
            str(observation),
            "--checkpoint",
            str(tmp_path / "missing.pt"),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2
    assert "missing.pt: checkpoint file not found" in r.stderr
    assert not out.exists()


def test_cli_help_comes_from_whole_attribute_docs():
    """Every --help text is its attribute's whole description: each documented name is a field
    (a wrapped line that holds a colon is not taken for a new attribute) and is not cut short."""
    import dataclasses

    from vgn.benchmark import BenchmarkConfig
    from vgn.cli import _field_docs
    from vgn.data.generate import GenerateConfig
    from vgn.train import TrainConfig

    for cls in (GenerateConfig, TrainConfig, BenchmarkConfig):
        docs = _field_docs(cls)
        assert set(docs) <= {f.name for f in dataclasses.fields(cls)}, cls.__name__
    assert _field_docs(TrainConfig)["positive_scale"].endswith("balanced quality 0.857).")
