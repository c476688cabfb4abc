from typing import cast

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from vgn.detection import surface_mask
from vgn.network import CheckpointError, ConvNet, load_network, read_checkpoint, save_checkpoint


def reference_forward(sd: dict, x: torch.Tensor, *, logits: bool = False):
    """The architecture as FACTS.md writes it, with plain functional ops (``logits``: the
    quality head before its sigmoid)."""

    def conv(name, x, stride=1):
        w = sd[name + ".weight"]
        return F.conv3d(x, w, sd[name + ".bias"], stride=stride, padding=w.shape[-1] // 2)

    x = F.relu(conv("encoder.conv1", x, 2))
    x = F.relu(conv("encoder.conv2", x, 2))
    x = F.relu(conv("encoder.conv3", x, 2))
    x = F.interpolate(F.relu(conv("decoder.conv1", x)), 10)
    x = F.interpolate(F.relu(conv("decoder.conv2", x)), 20)
    x = F.interpolate(F.relu(conv("decoder.conv3", x)), 40)
    qual = conv("conv_qual", x)
    return (
        qual if logits else torch.sigmoid(qual),
        F.normalize(conv("conv_rot", x), dim=1),
        conv("conv_width", x),
    )


def test_parameter_count_and_shapes():
    net = ConvNet()
    assert sum(p.numel() for p in net.parameters()) == 313_238
    x = torch.rand(2, 1, 40, 40, 40)
    with torch.no_grad():
        q, r, w = net(x)
    assert q.shape == (2, 1, 40, 40, 40) and r.shape == (2, 4, 40, 40, 40) and w.shape == (2, 1, 40, 40, 40)
    assert torch.allclose(r.norm(dim=1), torch.ones(2, 40, 40, 40), atol=1e-5)
    # the quality is the sigmoid of the quality head's logits, as the functional forward gives them
    with torch.no_grad():
        logit = reference_forward(net.state_dict(), x, logits=True)[0]
    np.testing.assert_allclose(q.numpy(), 1.0 / (1.0 + np.exp(-logit.numpy().astype(np.float64))), atol=1e-6)


def test_reference_checkpoint_loads_strictly_and_matches(reference_ckpt):
    net = load_network(reference_ckpt)
    sd = torch.load(reference_ckpt, map_location="cpu", weights_only=True)
    assert set(sd) == set(net.state_dict())
    x = torch.rand(1, 1, 40, 40, 40, generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        ours = net(x)
        ref = reference_forward(sd, x)
    for a, b in zip(ours, ref):
        assert torch.allclose(a, b, atol=1e-5)
    assert net.metadata["sha256"].startswith("ba3391d0")


def test_heads_at_equal_dense_heads():
    torch.manual_seed(1)
    net = ConvNet()
    x = torch.rand(2, 1, 40, 40, 40)
    idx = torch.tensor([[0, 0, 0], [39, 39, 39], [5, 17, 30], [20, 20, 2]])
    b = torch.tensor([0, 1, 1, 0])
    with torch.no_grad():
        q, r, w = net(x)
        out = net.heads_at(net.features(x), idx, b)
    i, j, k = idx.T
    assert torch.allclose(out["qual"], q[b, 0, i, j, k], atol=1e-5)
    assert torch.allclose(out["rot"], r[b, :, i, j, k], atol=1e-5)
    assert torch.allclose(out["width"], w[b, 0, i, j, k], atol=1e-5)


def test_fast_inference_stays_within_001_on_the_surface(blocks_scene):
    *_, grid = blocks_scene
    torch.manual_seed(2)
    net = ConvNet().eval()
    q_fast, r_fast, _ = net.predict(grid, fast=True)
    q32, r32, _ = net.predict(grid, fast=False)
    m = surface_mask(grid)
    assert np.abs(q_fast - q32)[m].max() < 0.01
    np.testing.assert_allclose(np.linalg.norm(r_fast, axis=0), 1.0, atol=1e-4)


def test_predict_rejects_bad_grids():
    net = ConvNet().eval()
    with pytest.raises(ValueError, match="shape"):
        net.predict(np.zeros((2, 40, 40, 40), np.float32))
    g = np.zeros((1, 40, 40, 40), np.float32)
    g[0, 1, 2, 3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        net.predict(g)


def test_checkpoint_round_trip(tmp_path):
    torch.manual_seed(3)
    net = ConvNet()
    p = tmp_path / "c.pt"
    save_checkpoint(p, net, {"epoch": 3, "history": [{"loss": 1.0}]})
    sd, meta = read_checkpoint(p)
    assert meta["epoch"] == 3 and len(meta["sha256"]) == 64
    for k, v in net.state_dict().items():
        assert torch.equal(sd[k], v)
    assert not list(tmp_path.glob("*.tmp"))


@pytest.mark.parametrize("kind", ["text", "truncated", "wrong_shape", "wrong_keys", "missing", "nan"])
def test_bad_checkpoints_name_the_file(tmp_path, kind):
    p = tmp_path / f"{kind}.pt"
    net = ConvNet()
    if kind == "text":
        p.write_text("not a checkpoint")
    elif kind == "truncated":
        save_checkpoint(p, net)
        p.write_bytes(p.read_bytes()[:5000])
    elif kind == "wrong_shape":
        sd = net.state_dict()
        sd["conv_qual.weight"] = torch.zeros(1, 16, 3, 3, 3)
        torch.save(sd, p)
    elif kind == "wrong_keys":
        torch.save({"layer.weight": torch.zeros(3)}, p)
    elif kind == "nan":
        sd = net.state_dict()
        sd["conv_qual.bias"] = torch.tensor([float("nan")])
        torch.save(sd, p)
    with pytest.raises(CheckpointError) as e:
        load_network(p)
    assert str(p) in str(e.value)


@pytest.mark.parametrize("k", [3, 5])
def test_a_convolution_after_upsampling_folds_onto_the_coarse_grid(k):
    """fold_upsampled: the same numbers as the convolution of the upsampled volume."""
    from vgn.network import _unfold_parity, fold_upsampled

    g = torch.Generator().manual_seed(k)
    x = torch.randn(2, 3, 6, 6, 6, generator=g, dtype=torch.float64)
    w = torch.randn(5, 3, k, k, k, generator=g, dtype=torch.float64)
    b = torch.randn(5, generator=g, dtype=torch.float64)
    fine = F.conv3d(F.interpolate(x, 12), w, b, padding=k // 2)
    coarse = _unfold_parity(F.conv3d(x, fold_upsampled(w), b.repeat(8), padding=1))
    assert coarse.shape == fine.shape
    assert torch.allclose(coarse, fine, atol=1e-10)  # in float64: the same sums, in another order
    with pytest.raises(ValueError, match="odd cubic"):
        fold_upsampled(torch.zeros(1, 1, 4, 4, 4))


@pytest.mark.parametrize("n", [40, 36])
def test_predict_gives_the_dense_networks_volumes(reference_ckpt, blocks_scene, n):
    """The fast path (folded, fused heads, channels_last_3d; fp32) against the plain layers: on
    the original checkpoint and a real scan, and on a grid of 36 voxels (no folding there)."""
    *_, grid = blocks_scene
    grid = np.ascontiguousarray(grid[:, :n, :n, :n])
    net = load_network(reference_ckpt)
    sd = torch.load(reference_ckpt, map_location="cpu", weights_only=True)
    q, r, w = net.predict(grid, fast=False)
    with torch.no_grad():
        qd, rd, wd = net(torch.from_numpy(grid[None]))
    np.testing.assert_allclose(q, qd[0, 0].numpy(), atol=1e-5, rtol=0)
    np.testing.assert_allclose(r, rd[0].numpy(), atol=1e-5, rtol=0)
    np.testing.assert_allclose(w, wd[0, 0].numpy(), atol=1e-4, rtol=1e-5)  # widths in voxels, up to ~80
    if n == 40:
        qr, *_ = reference_forward(sd, torch.from_numpy(grid[None]))
        np.testing.assert_allclose(q, qr[0, 0].numpy(), atol=1e-5, rtol=0)


def test_the_folded_kernels_are_made_again_when_the_weights_change():
    """predict keeps the folded kernels between calls; a changed weight (in place, as an
    optimiser step or load_state_dict does) gives the new network's volumes, not stale ones."""
    torch.manual_seed(5)
    net = ConvNet().eval()
    grid = np.random.default_rng(5).random((1, 40, 40, 40)).astype(np.float32)
    q1, *_ = net.predict(grid, fast=False)
    np.testing.assert_array_equal(net.predict(grid, fast=False)[0], q1)  # kept: the same numbers
    with torch.no_grad():
        net.conv_qual.weight.mul_(2.0)
        cast(torch.Tensor, net.decoder.conv3.bias).add_(0.1)
    q2, *_ = net.predict(grid, fast=False)
    with torch.no_grad():
        qd, *_ = net(torch.from_numpy(grid[None]))
    assert np.abs(q2 - q1).max() > 1e-3
    np.testing.assert_allclose(q2, qd[0, 0].numpy(), atol=1e-5, rtol=0)
    other = ConvNet().eval()
    other.load_state_dict(net.state_dict())
    net.load_state_dict(ConvNet().state_dict())  # new weights copied in place
    with torch.no_grad():
        qn, *_ = net(torch.from_numpy(grid[None]))
    np.testing.assert_allclose(net.predict(grid, fast=False)[0], qn[0, 0].numpy(), atol=1e-5, rtol=0)
