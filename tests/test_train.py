import io
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import REPO, SHARED, unchecked

from vgn.data.generate import DatasetError
from vgn.errors import ConfigError
from vgn.geometry import Rotation
from vgn.heldout import heldout_names
from vgn.network import ConvNet, file_sha256, read_checkpoint
from vgn.sim.objects import get_object_set
from vgn.train import (
    VOXEL,
    N,
    Scene,
    TrainConfig,
    augment_scene,
    collate,
    dataset_groups,
    dataset_weights,
    load_scenes,
    parse_positive_scale,
    scale_weights,
    scene_loss,
    train,
)


def synthetic_dataset(root, n_scenes=12, seed=0, objects=lambda s: ["slab"]):
    """Scenes where a grasp is good exactly when it sits on a raised slab: learnable. The
    metadata names scene s's objects ``objects(s)`` (URDF stems), as generated shards do."""
    rng = np.random.default_rng(seed)
    (root / "shards").mkdir(parents=True)
    grids, pos, ori, wid, lab, sidx = [], [], [], [], [], []
    for s in range(n_scenes):
        g = np.zeros((40, 40, 40), np.float32)
        x0, y0 = rng.integers(5, 25, 2)
        g[x0 : x0 + 10, y0 : y0 + 10, 8:12] = 0.3
        g[x0 : x0 + 10, y0 : y0 + 10, 12:14] = 0.75
        grids.append(g.astype(np.float16))
        for _ in range(20):
            good = rng.random() < 0.3
            if good:
                v = np.array([x0 + rng.integers(10), y0 + rng.integers(10), 12])
            else:
                v = np.array([rng.integers(3, 37), rng.integers(3, 37), 30])
            pos.append((v * VOXEL).astype(np.float32))
            ori.append(Rotation.from_euler("x", np.pi).as_quat().astype(np.float32))
            wid.append(np.float32(0.03))
            lab.append(np.uint8(good))
            sidx.append(s)
    buf = io.BytesIO()
    np.savez_compressed(
        buf,
        grids=np.stack(grids),
        scene_index=np.array(sidx, np.int32),
        positions=np.stack(pos),
        orientations=np.stack(ori),
        widths=np.array(wid),
        labels=np.array(lab),
        meta=np.array(
            json.dumps(
                {
                    "scenes": [
                        {"scene": {"objects": [{"name": o, "urdf": f"objs/{o}.urdf"} for o in objects(s)]}}
                        for s in range(n_scenes)
                    ],
                    "index": 0,
                }
            )
        ),
    )
    (root / "shards" / "shard_000000.npz").write_bytes(buf.getvalue())
    manifest = {
        "format": "vgn-dataset",
        "version": 1,
        "config": {"scene": "pile", "objects": "synthetic slabs"},
    }
    (root / "manifest.json").write_text(json.dumps(manifest))
    return root


def test_train_refuses_what_is_not_a_dataset(tmp_path):
    """A folder must say what it holds: its manifest names the generator, objects and
    settings; a missing folder and a file are named as such, not as 'no shards'."""
    data = synthetic_dataset(tmp_path / "data")
    (data / "manifest.json").unlink()  # shards, but nothing saying what they are
    with pytest.raises(DatasetError, match="no manifest.json: not a dataset made by vgn generate"):
        load_scenes([data])
    with pytest.raises(DatasetError, match="missing: does not exist"):
        load_scenes([tmp_path / "missing"])
    (tmp_path / "file.npz").write_bytes(b"x")
    with pytest.raises(DatasetError, match="file.npz: is a file, not a dataset folder"):
        load_scenes([tmp_path / "file.npz"])
    out = tmp_path / "ckpt.pt"
    with pytest.raises(DatasetError, match="no manifest.json"):
        train(TrainConfig(data=[str(data)], out=str(out), epochs=1))
    assert not out.exists()


def test_augmentation_moves_grid_and_grasps_together():
    rng = np.random.default_rng(0)
    grid = rng.random((40, 40, 40)).astype(np.float16)
    idx = rng.integers(0, 40, (30, 3))
    idx[:, 2] = rng.integers(10, 30, 30)
    q = Rotation.random(30, random_state=1).as_quat().astype(np.float32)
    sc = Scene(grid, idx, q, np.ones(30, np.float32), np.ones(30, np.float32), "t")
    for _ in range(8):
        g2, i2, q2, _, _ = augment_scene(sc, rng)
        assert len(i2) > 0
        assert np.all((i2 >= 0) & (i2 < N))
        # every kept grasp sees the same grid value as before
        vals = g2[i2[:, 0], i2[:, 1], i2[:, 2]]
        assert np.all(np.isin(vals.astype(np.float16), grid[idx[:, 0], idx[:, 1], idx[:, 2]]))
        # rotations are multiples of 90 degrees about z: each approach keeps its z component
        z_before = np.round(Rotation.from_quat(q).apply([0, 0, 1])[:, 2], 5)
        z_after = np.round(Rotation.from_quat(q2).apply([0, 0, 1])[:, 2], 5)
        assert np.all(np.isin(z_after, z_before))


def grad(param: torch.Tensor) -> torch.Tensor:
    """``param``'s gradient, which the backward pass before must have set."""
    assert param.grad is not None
    return param.grad


def test_sparse_head_loss_equals_dense_heads():
    torch.manual_seed(0)
    net = ConvNet()
    rng = np.random.default_rng(1)
    samples = []
    for _ in range(2):
        idx = rng.integers(0, 40, (5, 3))
        samples.append(
            (
                rng.random((40, 40, 40)).astype(np.float32),
                idx,
                Rotation.random(5, random_state=2).as_quat().astype(np.float32),
                rng.uniform(1, 8, 5).astype(np.float32),
                (rng.random(5) < 0.5).astype(np.float32),
            )
        )
    b = collate(samples, "cpu")
    loss, _ = scene_loss(net, b, pos_weight=2.0, width_weight=0.01)
    loss.backward()
    g_sparse = grad(net.conv_rot.weight).clone()
    net.zero_grad()
    q, r, w = net(b["grid"])
    bi, (i, j, k) = b["batch"], b["index"].T
    qual, rot, width = q[bi, 0, i, j, k], r[bi, :, i, j, k], w[bi, 0, i, j, k]
    lab = b["label"]
    wt = torch.where(lab > 0.5, 2.0, 1.0)
    bce = torch.nn.functional.binary_cross_entropy(qual, lab, reduction="none")
    qq = b["quat"]
    flipped = torch.tensor(
        (Rotation.from_quat(qq.numpy()) * Rotation.from_euler("z", np.pi)).as_quat(), dtype=torch.float32
    )
    lr = torch.minimum(1 - (rot * qq).sum(1).abs(), 1 - (rot * flipped).sum(1).abs())
    dense = (wt * (bce + lab * (lr + 0.01 * (width - b["width"]) ** 2))).sum() / wt.sum()
    assert float(dense) == pytest.approx(float(loss), rel=1e-5)
    dense.backward()
    assert torch.allclose(grad(net.conv_rot.weight), g_sparse, atol=1e-6)


def test_positive_weight_equals_repeating_positives():
    """Weighting positives by k gives the loss (and gradients) of the same labels with every
    positive repeated k times: the class balance the original got from a balanced set,
    for the rotation and width terms as well as the quality."""
    torch.manual_seed(0)
    net = ConvNet()
    rng = np.random.default_rng(3)
    idx = rng.integers(0, 40, (8, 3))
    quat = Rotation.random(8, random_state=4).as_quat().astype(np.float32)
    width = rng.uniform(1, 8, 8).astype(np.float32)
    label = np.array([1, 0, 0, 1, 0, 0, 0, 1], np.float32)
    grid = rng.random((40, 40, 40)).astype(np.float32)
    loss_w, _ = scene_loss(
        net, collate([(grid, idx, quat, width, label)], "cpu"), pos_weight=3.0, width_weight=0.01
    )
    rep = np.where(label > 0.5, 3, 1)
    dup = (
        grid,
        np.repeat(idx, rep, 0),
        np.repeat(quat, rep, 0),
        np.repeat(width, rep),
        np.repeat(label, rep),
    )
    loss_d, _ = scene_loss(net, collate([dup], "cpu"), pos_weight=1.0, width_weight=0.01)
    assert float(loss_w) == pytest.approx(float(loss_d), rel=1e-5)
    # the gradients agree too, the rotation head's included
    loss_w.backward()
    g_w = grad(net.conv_rot.weight).clone()
    net.zero_grad()
    loss_d.backward()
    assert torch.allclose(grad(net.conv_rot.weight), g_w, atol=1e-6)


def test_each_dataset_is_balanced_on_its_own():
    """With --balance dataset, each dataset's positives get that dataset's n_neg / n_pos, and a
    batch mixing datasets has the loss of each scene's positives repeated that many times."""

    def scene(source, labels):
        lab = np.asarray(labels, np.float32)
        return Scene(
            np.zeros((40, 40, 40), np.float16),
            np.zeros((len(lab), 3), np.int64),
            np.tile([0, 0, 0, 1.0], (len(lab), 1)).astype(np.float32),
            np.ones(len(lab), np.float32),
            lab,
            source,
            source,
        )

    scenes = [
        scene("pile", [1, 0, 0, 0, 0, 0, 0, 0]),
        scene("pile", [1, 0, 0, 0]),
        scene("packed", [1, 1, 0, 0, 0, 0]),
    ]
    assert dataset_weights(scenes) == {"pile": 5.0, "packed": 2.0}
    assert dataset_weights(scenes, "global") == {"pile": 3.5, "packed": 3.5}
    # --balance objects: datasets of the same scene kind and object set share one weight
    groups = {"pile": "pile / train", "sparse": "pile / train", "packed": "packed / train"}
    mixed = scenes + [scene("sparse", [1, 1, 0, 0])]
    assert dataset_weights(mixed, "objects", groups) == {"pile": 3.0, "packed": 2.0, "sparse": 3.0}
    assert dataset_weights(mixed)["sparse"] == 1.0
    with pytest.raises(ConfigError, match="balance"):
        dataset_weights(scenes, "per-class")
    with pytest.raises(ConfigError, match="balance"):
        TrainConfig(data=["x"], out="y", balance=unchecked("per-class"))

    torch.manual_seed(0)
    net = ConvNet()
    rng = np.random.default_rng(5)
    samples, dup = [], []
    for k in (5, 2):
        idx = rng.integers(0, 40, (6, 3))
        quat = Rotation.random(6, random_state=k).as_quat().astype(np.float32)
        width = rng.uniform(1, 8, 6).astype(np.float32)
        label = np.array([1, 0, 1, 0, 0, 0], np.float32)
        grid = rng.random((40, 40, 40)).astype(np.float32)
        samples.append((grid, idx, quat, width, label, float(k)))
        rep = np.where(label > 0.5, k, 1)
        dup.append(
            (
                grid,
                np.repeat(idx, rep, 0),
                np.repeat(quat, rep, 0),
                np.repeat(width, rep),
                np.repeat(label, rep),
            )
        )
    loss_w, _ = scene_loss(net, collate(samples, "cpu"), pos_weight=1.0, width_weight=0.01)
    loss_d, _ = scene_loss(net, collate(dup, "cpu"), pos_weight=1.0, width_weight=0.01)
    assert float(loss_w) == pytest.approx(float(loss_d), rel=1e-5)
    # and it is not the loss of one weight for both
    loss_one, _ = scene_loss(net, collate([x[:5] for x in samples], "cpu"), pos_weight=3.5, width_weight=0.01)
    assert float(loss_one) != pytest.approx(float(loss_w), rel=1e-3)


def test_train_learns_logs_and_resumes(tmp_path):
    data = synthetic_dataset(tmp_path / "d")
    assert len(load_scenes([data])) == 12
    out = tmp_path / "ck" / "net.pt"
    cfg = TrainConfig(
        data=[str(data)], out=str(out), epochs=6, batch_size=4, lr=3e-3, val_fraction=0.2, threads=1
    )
    train(cfg, log=lambda *_: None)
    last = out.with_name("net.last.pt")
    _, meta_last = read_checkpoint(last)
    hist = meta_last["history"]
    assert len(hist) == 6 and hist[-1]["train_loss"] < hist[0]["train_loss"]
    assert out.with_suffix(".csv").read_text().startswith("epoch,")
    assert out.with_suffix(".png").stat().st_size > 1000
    assert {"val_precision@0.9", "val_recall@0.5", "val_accuracy@0.9", "val_rot_err_deg"} <= set(hist[-1])
    _, meta = read_checkpoint(out)
    best = min(hist, key=lambda h: h["val_loss"])
    assert meta["epoch"] == best["epoch"]  # `out` holds the epoch with the lowest validation loss
    more = TrainConfig(
        data=[str(data)],
        out=str(out),
        epochs=7,
        batch_size=4,
        lr=3e-3,
        val_fraction=0.2,
        threads=1,
        resume=str(last),
    )
    train(more, log=lambda *_: None)
    _, meta2 = read_checkpoint(last)
    assert [h["epoch"] for h in meta2["history"]] == list(range(1, 8))


def test_fine_tuning_starts_from_the_given_weights(tmp_path):
    data = synthetic_dataset(tmp_path / "d")
    first = tmp_path / "a.pt"
    train(
        TrainConfig(
            data=[str(data)], out=str(first), epochs=3, batch_size=4, lr=3e-3, val_fraction=0.2, threads=1
        ),
        log=lambda *_: None,
    )
    start, _ = read_checkpoint(first.with_name("a.last.pt"))
    tuned = tmp_path / "b.pt"
    train(
        TrainConfig(
            data=[str(data)],
            out=str(tuned),
            epochs=1,
            batch_size=4,
            lr=1e-9,
            val_fraction=0.2,
            threads=1,
            init=str(first.with_name("a.last.pt")),
        ),
        log=lambda *_: None,
    )
    sd, meta = read_checkpoint(tuned.with_name("b.last.pt"))
    assert meta["epoch"] == 1 and len(meta["history"]) == 1  # a fresh run, not a resumed one
    assert meta["training"]["init_sha256"] == file_sha256(first.with_name("a.last.pt"))
    for k in start:  # a step of lr 1e-9 leaves the weights where they started
        assert torch.allclose(sd[k], start[k], atol=1e-6), k
    with pytest.raises(ConfigError, match="not both"):
        TrainConfig(data=[str(data)], out=str(tuned), resume=str(first), init=str(first))


def test_train_errors(tmp_path):
    manifest = json.dumps({"format": "vgn-dataset", "version": 1, "config": {}})
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "manifest.json").write_text(manifest)
    with pytest.raises(DatasetError, match="no shards"):
        train(TrainConfig(data=[str(tmp_path / "empty")], out=str(tmp_path / "x.pt")), log=lambda *_: None)
    bad = tmp_path / "bad"
    (bad / "shards").mkdir(parents=True)
    (bad / "shards" / "shard_000000.npz").write_bytes(b"nope")
    (bad / "manifest.json").write_text(manifest)
    with pytest.raises(DatasetError, match="not a readable dataset shard"):
        train(TrainConfig(data=[str(bad)], out=str(tmp_path / "x.pt")), log=lambda *_: None)
    assert not (tmp_path / "x.pt").exists()


def test_mirrored_grasps_stay_right_handed_and_mirror_the_axes():
    from vgn.train import mirror_grasps

    r = Rotation.random(50, random_state=3)
    m, o = mirror_grasps(r).as_matrix(), r.as_matrix()
    M = np.diag([-1.0, 1.0, 1.0])
    np.testing.assert_allclose(np.linalg.det(m), 1.0, atol=1e-9)
    np.testing.assert_allclose(m[:, :, 2], (M @ o)[:, :, 2], atol=1e-9)  # approach mirrored
    np.testing.assert_allclose(m[:, :, 1], (M @ o)[:, :, 1], atol=1e-9)  # closing axis mirrored


def test_dataset_groups_come_from_the_manifests(tmp_path):
    """--balance objects groups directories by the scene kind and object set their manifests
    record (an object folder by its resolved path); a directory without them is an error that
    names it."""
    objs = tmp_path / "objs"
    objs.mkdir()
    dirs = {}
    for name, scene, objects in [
        ("a", "pile", str(objs)),
        ("b", "pile", str(tmp_path / "." / "objs")),
        ("c", "packed", str(objs)),
        ("d", "pile", "blocks"),
    ]:
        d = tmp_path / name
        d.mkdir()
        (d / "manifest.json").write_text(json.dumps({"config": {"scene": scene, "objects": objects}}))
        dirs[name] = str(d)
    g = dataset_groups(dirs.values())
    assert g[dirs["a"]] == g[dirs["b"]] == f"pile / {objs.resolve()}"
    assert g[dirs["c"]] == f"packed / {objs.resolve()}" and g[dirs["d"]] == "pile / blocks"
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "manifest.json").write_text(json.dumps({"config": {"seed": 1}}))
    with pytest.raises(DatasetError, match="bad/manifest.json"):
        dataset_groups([str(bad)])
    with pytest.raises(DatasetError, match="no manifest"):
        dataset_groups([str(tmp_path / "objs")])


def test_positive_scale_weights_positives_and_raises_quality(tmp_path):
    """--positive-scale s multiplies every positive weight (the metadata records them), and the
    network it trains puts a higher quality on the same grasps than the balanced one."""
    data = synthetic_dataset(tmp_path / "d")
    nets, metas = {}, {}
    for s in (1.0, 3.0):
        out = tmp_path / f"s{s:g}.pt"
        train(
            TrainConfig(
                data=[str(data)],
                out=str(out),
                epochs=6,
                batch_size=4,
                lr=1e-3,
                val_fraction=0.2,
                threads=1,
                balance="global",
                positive_scale=f"{s:g}",
            ),
            log=lambda *_: None,
        )
        sd, metas[s] = read_checkpoint(out.with_name(f"s{s:g}.last.pt"))
        nets[s] = ConvNet()
        nets[s].load_state_dict(sd)
    w1, w3 = (metas[s]["training"]["positive_weights"] for s in (1.0, 3.0))
    assert w1.keys() == w3.keys()
    assert all(w3[k] == pytest.approx(3 * w1[k]) for k in w1)
    assert metas[3.0]["training"]["positive_scale"] == "3"
    scenes = load_scenes([data])
    b = collate([(sc.grid.astype(np.float32), sc.index, sc.quat, sc.width, sc.label) for sc in scenes], "cpu")
    with torch.no_grad():
        q = {s: scene_loss(nets[s], b, pos_weight=1.0, width_weight=0.01)[1]["qual"].float() for s in nets}
    pos = b["label"] > 0.5
    assert float(q[3.0][pos].mean()) > float(q[1.0][pos].mean()) + 0.1
    assert float(q[3.0].mean()) > float(q[1.0].mean())
    for bad in ("0", "-1", "nan", "pile", "pile=1.5,pile=2", "heap=2", "pile=x", "pile=1.5,2", "=2"):
        with pytest.raises(ConfigError, match="positive_scale"):
            TrainConfig(data=["x"], out="y", positive_scale=bad)


def test_positive_scale_per_scene_kind(tmp_path):
    """--positive-scale pile=1.5 scales the pile datasets' positive weights only, by the scene
    kind their manifests record; a manifest without one is an error that names it."""
    dirs = {}
    for name, scene in [("a", "pile"), ("b", "packed"), ("c", "pile")]:
        d = tmp_path / name
        d.mkdir()
        (d / "manifest.json").write_text(json.dumps({"config": {"scene": scene, "objects": "blocks"}}))
        dirs[name] = str(d)
    base = {dirs["a"]: 10.0, dirs["b"]: 5.0, dirs["c"]: 8.0}
    assert parse_positive_scale("pile=1.5") == {"pile": 1.5}
    assert parse_positive_scale(" 2 ") == {"*": 2.0}
    assert scale_weights(base, parse_positive_scale("pile=1.5")) == {
        dirs["a"]: 15.0,
        dirs["b"]: 5.0,
        dirs["c"]: 12.0,
    }
    assert scale_weights(base, parse_positive_scale("pile=2,packed=0.5")) == {
        dirs["a"]: 20.0,
        dirs["b"]: 2.5,
        dirs["c"]: 16.0,
    }
    assert scale_weights(base, parse_positive_scale("3")) == {k: 3 * v for k, v in base.items()}
    (tmp_path / "a" / "manifest.json").write_text(json.dumps({"config": {"objects": "blocks"}}))
    with pytest.raises(DatasetError, match="a/manifest.json"):
        scale_weights(base, parse_positive_scale("pile=1.5"))


#: c15, the checkpoint the candidates c16 and c17 start from (checkpoints/train_lib.sh)
C15_SHA256 = "28eb7e4a7a100b4012d8ce2f8c7f0d9575f5320621d0ec290d3e2d769b43bb63"


def _skip_without_c15_history():
    if subprocess.run(["git", "-C", str(REPO), "cat-file", "-e", "5060ae0"], capture_output=True).returncode:
        pytest.skip("a clone without the history that holds c15")


def _fake_dataset(root, name, n_shards):
    """A dataset folder as the train scripts see it: a manifest and shard files 0..n-1."""
    (root / name / "shards").mkdir(parents=True)
    (root / name / "manifest.json").write_text("{}")
    for i in range(n_shards):
        (root / name / "shards" / f"shard_{i:06d}.npz").write_bytes(b"x")


def _view(tmp_path, *entries):
    """Run checkpoints/train_lib.sh's view_datasets under ``set -e``, as the train_*.sh do."""
    script = REPO / "checkpoints" / "train_lib.sh"
    view = tmp_path / "view"
    view.mkdir(exist_ok=True)
    cmd = f'set -euo pipefail; source "{script}"; view_datasets "{view}" who "make it first" "$@"; printf "%s\\n" "${{dirs[@]}}"'
    return subprocess.run(["bash", "-c", cmd, "view", *entries], capture_output=True, text=True), view


def test_training_view_links_the_first_shards_and_names_what_is_missing(tmp_path):
    for name, n in (("a", 3), ("b", 2)):
        _fake_dataset(tmp_path, name, n)
    r, view = _view(tmp_path, f"{tmp_path}/a:2", f"{tmp_path}/b:2")
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == [str(view / "a"), str(view / "b")]  # in the order given
    assert sorted(p.name for p in (view / "a" / "shards").iterdir()) == [
        "shard_000000.npz",
        "shard_000001.npz",
    ]
    assert (
        view / "a" / "shards" / "shard_000001.npz"
    ).resolve() == tmp_path / "a" / "shards" / "shard_000001.npz"
    assert (view / "b" / "manifest.json").is_file()

    r, _ = _view(tmp_path, f"{tmp_path}/a:4")
    assert r.returncode == 2 and "shard_000003.npz is missing: it uses shards 0-3 of a" in r.stderr
    r, _ = _view(tmp_path, f"{tmp_path}/nope:1")
    assert r.returncode == 2 and f"{tmp_path}/nope is missing: make it first" in r.stderr


def test_candidates_start_from_c15_pinned_by_commit_and_hash(tmp_path):
    """train_c16.sh / train_c17.sh fine-tune c15 whatever checkpoints/vgn_ours.pt holds now."""
    _skip_without_c15_history()
    cmd = f'set -euo pipefail; cd "{REPO}"; source checkpoints/train_lib.sh; c15_weights "{tmp_path}" who'
    r = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == str(tmp_path / "c15.pt")
    assert file_sha256(tmp_path / "c15.pt") == C15_SHA256
    r = subprocess.run(
        ["bash", "-c", cmd.replace("c15_weights", "C15_SHA256=0; c15_weights")],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "is not c15 (sha256 differs)" in r.stderr


def test_train_c17_runs_vgn_train_on_its_view_from_c15(tmp_path):
    """The script behind the shipped checkpoint: what it hands to ``vgn train`` (a stub here)."""
    _skip_without_c15_history()
    names = ["pile_train_s71", "random_pile_s81", "random_packed_s82", "packed_train_s63"]
    for name in names:
        _fake_dataset(tmp_path / "data", name, 2)
    stub = tmp_path / "vgn"
    stub.write_text(
        '#!/usr/bin/env bash\nprintf "%s\\n" "$@" > "$STUB_OUT"\n'
        'while [ $# -gt 0 ]; do [ "$1" = --init ] && sha256sum "$2" | cut -d" " -f1 > "$STUB_OUT.init"; shift; done\n'
    )
    stub.chmod(0o755)
    env = {
        **os.environ,
        "VGN": str(stub),
        "STUB_OUT": str(tmp_path / "args"),
        "S71": "2",
        "S81": "1",
        "S82": "1",
        "S63": "2",
    }
    r = subprocess.run(
        [str(REPO / "checkpoints" / "train_c17.sh"), str(tmp_path / "data"), str(tmp_path / "c17.pt"), "3"],
        env=env, capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    args = (tmp_path / "args").read_text().split("\n")
    data = args[args.index("--data") + 1 : args.index("--out")]
    assert [Path(d).name for d in data] == names  # in the script's order, which fixes the split
    assert args[args.index("--epochs") + 1] == "3" and args[args.index("--out") + 1] == str(
        tmp_path / "c17.pt"
    )
    assert "--balance" in args and args[args.index("--positive-scale") + 1] == "pile=1.5"
    assert (tmp_path / "args.init").read_text().strip() == C15_SHA256  # c15, not whatever vgn_ours.pt is now
    # a dataset short of the shards it uses stops the script before vgn train runs
    (tmp_path / "args").unlink()
    r = subprocess.run(
        [str(REPO / "checkpoints" / "train_c17.sh"), str(tmp_path / "data")],
        env={**env, "S82": "3"}, capture_output=True, text=True,
    )  # fmt: skip
    assert (
        r.returncode == 2 and "shard_000002.npz is missing" in r.stderr and not (tmp_path / "args").exists()
    )


def test_training_never_sees_a_held_out_object(tmp_path):
    """Scenes holding an object of the committed held-out split are dropped from training (and
    the checkpoint says how many); a shard whose metadata does not list a scene's objects is
    refused, since nobody could tell whether it holds one."""
    held = sorted(heldout_names())[0]
    data = synthetic_dataset(tmp_path / "d", objects=lambda s: ["slab", held] if s % 3 == 0 else ["slab"])
    assert len(load_scenes([data])) == 8  # scenes 0, 3, 6, 9 hold a held-out object
    assert len(load_scenes([data], exclude_heldout=False)) == 12
    assert all(not sc.key.endswith(("/0", "/3", "/6", "/9")) for sc in load_scenes([data]))
    out = tmp_path / "net.pt"
    train(TrainConfig(data=[str(data)], out=str(out), epochs=1, batch_size=4, threads=1), log=lambda *_: None)
    training = read_checkpoint(out)[1]["training"]
    assert training["heldout_scenes_dropped"] == 4 and training["train_scenes"] + training["val_scenes"] == 8
    unnamed = synthetic_dataset(tmp_path / "u", objects=lambda s: [])
    shard = unnamed / "shards" / "shard_000000.npz"
    with np.load(shard) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["meta"] = np.array(json.dumps({"scenes": [], "index": 0}))
    np.savez_compressed(shard, **arrays)
    with pytest.raises(DatasetError, match="does not list scene 0's objects"):
        load_scenes([unnamed])


def test_held_out_split_is_the_committed_draw_and_partitions_the_sets(vgn_data):
    """The split file is what scenes/make_split.py draws (seed 33), and the original/* object
    sets partition pile/train and packed/train by it: fit and heldout share no object."""
    subprocess.run(
        [sys.executable, str(REPO / "scenes" / "make_split.py"), "--urdfs", str(vgn_data), "--check"],
        check=True,
    )
    held = heldout_names()
    for kind, n_all, n_held in (("pile", 303, 61), ("packed", 114, 23)):
        fit = {u.stem for u in get_object_set(f"original/{kind}/fit").urdfs}
        out = {u.stem for u in get_object_set(f"original/{kind}/heldout").urdfs}
        assert len(out) == n_held and len(fit) == n_all - n_held and not fit & out
        assert out <= held and not fit & held


def test_train_c19_renders_the_shared_datasets_from_the_mix(tmp_path):
    """Candidate c19's script (issue 40): what it hands to ``vgn train`` (a stub here): the four
    shared datasets in its order, the camera mix, the noise share and the render cache."""
    names = ["fit_pile_s111", "packed_train_s61", "packed_train_s62", "pile_train_s91"]
    if not all((SHARED / "data" / n / "manifest.json").is_file() for n in names):
        pytest.skip("../shared/data lacks c19's datasets")
    stub = tmp_path / "vgn"
    stub.write_text('#!/usr/bin/env bash\nprintf "%s\\n" "$@" > "$STUB_OUT"\n')
    stub.chmod(0o755)
    env = {**os.environ, "VGN": str(stub), "STUB_OUT": str(tmp_path / "args")}
    r = subprocess.run(
        [str(REPO / "checkpoints" / "train_c19.sh"), str(tmp_path / "c19.pt"), "2", str(tmp_path / "cache")],
        env=env, capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    args = (tmp_path / "args").read_text().split("\n")
    data = args[args.index("--data") + 1 : args.index("--out")]
    assert [Path(d).name for d in data] == names
    assert args[args.index("--views") + 1] == "random=0.35,side=0.4,sphere=0.25"
    assert args[args.index("--noise-share") + 1] == "0.5" and args[args.index("--epochs") + 1] == "2"
    assert args[args.index("--render-cache") + 1] == str(tmp_path / "cache")
    TrainConfig(
        data=data, out="x.pt", views="random=0.35,side=0.4,sphere=0.25", noise_share=0.5
    )  # the mix parses
