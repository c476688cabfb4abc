import json
import subprocess
import sys

import numpy as np
import pytest

from vgn.cli import main
from vgn.detect import load_observation
from vgn.grasp import load_grasps
from vgn.observation import Observation, ObservationError, save_observation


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
    # the width limits in metres too, as every width of the file is (the settings stay in voxels)
    d = json.loads(out.read_text())["detection"]
    assert d["voxel_size"] == pytest.approx(0.3 / 40)
    assert d["min_width_m"] == pytest.approx(d["min_width"] * 0.3 / 40)
    assert d["max_width_m"] == pytest.approx(d["max_width"] * 0.3 / 40) and 0.06 < d["max_width_m"] < 0.08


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


def test_every_option_has_its_whole_help():
    """Every option of every command has help, and none is cut short: each ends its
    sentence (a wrapped docstring line that holds a colon once cut the help there)."""
    import argparse

    from vgn.cli import _CONFIG_COMMANDS, build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    seen = 0
    for name in _CONFIG_COMMANDS:
        for action in sub.choices[name]._actions:
            if action.dest == "help":
                continue
            text = action.help or ""
            text = text.removesuffix(f" (default: {action.default})")  # what the CLI adds
            assert text.endswith((".", ")")), f"vgn {name} {action.option_strings[0]}: {action.help!r}"
            seen += 1
    assert seen > 40


def test_help_and_objects_start_without_the_heavy_parts():
    code = "import sys; from vgn.cli import main; main(['objects']); print(sorted(m for m in ('torch', 'open3d') if m in sys.modules))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "[]"
    assert "pybullet build time" not in r.stdout + r.stderr and "argv[0]" not in r.stdout + r.stderr


def test_record_then_detect_in_two_commands(tmp_path, good_ckpt, capsys):
    obs = tmp_path / "obs.npz"
    assert main(["record", "--out", str(obs), "--n-objects", "3", "--seed", "4"]) == 0
    scene = json.loads(obs.with_suffix(".scene.json").read_text())
    assert scene["format"] == "vgn-scene" and scene["seed"] == 4 and 1 <= len(scene["objects"]) <= 3
    out = tmp_path / "g.json"
    argv = ["detect", "--observation", str(obs), "--checkpoint", str(good_ckpt), "--out", str(out)]
    assert main(argv + ["--threshold", "0.5"]) == 0
    det, _ = load_grasps(out)
    assert len(det) > 0


def test_cli_takes_the_detection_settings():
    from vgn.cli import _config, build_parser
    from vgn.detect import DetectConfig

    p = build_parser("detect")
    base = ["detect", "--observation", "o.npz", "--checkpoint", "c.pt", "--out", "g.json"]
    cfg = _config(DetectConfig, p.parse_args(base))
    assert (cfg.collision, cfg.border, cfg.floor, cfg.tta) == ("reject", 3, 0.5, 1)  # the defaults
    args = p.parse_args(base + ["--collision", "off", "--border", "0", "--floor", "off", "--tta", "4"])
    cfg = _config(DetectConfig, args)
    assert (cfg.collision, cfg.border, cfg.floor, cfg.tta) == ("off", 0, None, 4)
    assert cfg.detection_params().floor is None
    with pytest.raises(SystemExit):
        p.parse_args(base + ["--collision", "maybe"])


def test_record_with_an_object_whose_mesh_is_missing_gives_one_line(tmp_path, capsys):
    """An object folder whose URDF names a mesh that is not there: one line naming the file, exit 2, nothing written."""
    objs = tmp_path / "objs"
    objs.mkdir()
    (objs / "ghost.urdf").write_text(
        '<?xml version="1.0"?><robot name="ghost"><link name="base"><inertial><mass value="0.1"/>'
        '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>'
        '<collision><geometry><mesh filename="gone.obj"/></geometry></collision></link></robot>'
    )
    obs = tmp_path / "obs.npz"
    assert main(["record", "--out", str(obs), "--objects", str(objs), "--n-objects", "2", "--seed", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "vgn record: error: PyBullet cannot load" in err[0] and "ghost.urdf" in err[0]
    assert not obs.exists() and not obs.with_suffix(".scene.json").exists()


def test_benchmark_runs_on_the_shipped_checkpoint_when_none_is_given(tmp_path, good_ckpt):
    from vgn.network import file_sha256

    out = tmp_path / "run"
    argv = [
        "benchmark",
        "--rounds",
        "1",
        "--objects-per-round",
        "2",
        "--seed",
        "2",
        "--out",
        str(out),
        "--no-progress",
    ]
    assert main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["checkpoint_sha256"] == file_sha256(good_ckpt)


def test_detect_with_another_planner(observation, tmp_path, good_ckpt):
    """``vgn detect --planner``: the grasp file names the planner and its identity; the vgn
    planner without --checkpoint takes the shipped one; a checkpoint another planner's is
    refused with the file named, and nothing is written."""
    from conftest import SHARED, SHIPPED

    out = tmp_path / "anti.json"
    assert (
        main(["detect", "--observation", str(observation), "--planner", "antipodal", "--out", str(out)]) == 0
    )
    doc = json.loads(out.read_text())
    assert doc["planner"]["planner"] == "antipodal" and doc["checkpoint_sha256"] is None and doc["grasps"]
    out = tmp_path / "vgn.json"
    assert main(["detect", "--observation", str(observation), "--out", str(out), "--threshold", "0.5"]) == 0
    doc = json.loads(out.read_text())
    assert doc["planner"] == {
        "planner": "vgn",
        "checkpoint": SHIPPED.name,
        "sha256": doc["checkpoint_sha256"],
    }
    giga = SHARED / "reference" / "giga" / "giga_packed.pt"
    if giga.is_file():
        out = tmp_path / "giga.json"
        argv = ["detect", "--observation", str(observation), "--planner", "giga", "--out", str(out)]
        assert main([*argv, "--checkpoint", str(giga), "--threshold", "0.5"]) == 0
        assert json.loads(out.read_text())["planner"]["checkpoint"] == "giga_packed.pt"
        bad = tmp_path / "bad.json"
        assert main([*argv[:-1], str(bad), "--checkpoint", str(good_ckpt)]) == 2
        assert not bad.exists()
