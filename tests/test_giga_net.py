"""GIGA's network (vgn.planners.giga_net) against the original code's outputs, and its
checkpoint errors. The fixture and how it was made: tests/fixtures/giga/README.md."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import SHARED, SHIPPED

from vgn.errors import VGNError
from vgn.network import CheckpointError, ConvNet
from vgn.planners.giga_net import PLANE_RESOLUTION, PLANES, GIGANet, load_giga, scatter_mean

GIGA_DIR = (
    SHARED / "reference" / "giga"
)  # Path(__file__).resolve().parents[2] / "shared" / "reference" / "giga"
FIXTURE = Path(__file__).resolve().parent / "fixtures" / "giga" / "giga_reference.npz"
CHECKPOINTS = ("giga_pile", "giga_packed")
OUTPUTS = ("qual", "rot", "width", "occ")
ATOL = 1e-5


@pytest.fixture(scope="module", autouse=True)
def one_thread():
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


@pytest.fixture(scope="module")
def reference() -> dict[str, np.ndarray]:
    with np.load(FIXTURE) as f:
        return {k: f[k] for k in f.files}


def giga_checkpoint(name: str) -> Path:
    path = GIGA_DIR / f"{name}.pt"
    if not path.is_file():
        pytest.skip(f"GIGA's released checkpoint {path} is absent (../shared/reference/giga)")
    return path


def grid_points(n: int) -> torch.Tensor:
    """GIGA's detector query points: voxel i at i / n - 0.5, (1, n^3, 3)."""
    c = torch.arange(n, dtype=torch.float32) / n - 0.5
    return torch.stack(torch.meshgrid(c, c, c, indexing="ij"), -1).reshape(1, -1, 3)


@pytest.fixture(scope="module")
def random_net() -> GIGANet:
    torch.manual_seed(0)
    return GIGANet().eval()


# against the original ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", CHECKPOINTS)
def test_outputs_equal_the_original(name, reference):
    """On the fixture's three grids and 1600 points each (voxel centres the detector picks
    or would consider, random voxels, off-grid points, points on and beyond the faces):
    quality, rotation, width and occupancy logits within 1e-5 of the original's."""
    net = load_giga(giga_checkpoint(name))
    meta = json.loads(str(reference["meta"]))
    assert net.metadata["sha256"] == meta["checkpoint_sha256"][name], (
        "the fixture was made with other weights"
    )
    assert not net.training
    grids = torch.from_numpy(reference["grids"])
    points = torch.from_numpy(reference["points"])
    for g in range(len(grids)):  # one grid at a time, as GIGA's detector calls it
        with torch.no_grad():
            out = net(grids[g], points[g : g + 1], points[g : g + 1])
        assert len(out) == 4
        for key, value in zip(OUTPUTS, out):
            want = reference[f"{name}_{key}"][g]
            assert tuple(value.shape) == (1, *want.shape), key
            diff = float(np.abs(value[0].numpy() - want).max())
            assert diff <= ATOL, f"{meta['grids'][g]}: {key} differs from the original by {diff:.3g}"


def test_the_state_dict_is_the_release_s(reference):
    sd = torch.load(giga_checkpoint("giga_pile"), map_location="cpu", weights_only=True)
    ours = GIGANet().state_dict()
    assert list(ours) == list(sd)
    assert {k: tuple(v.shape) for k, v in ours.items()} == {k: tuple(v.shape) for k, v in sd.items()}


def test_a_batch_gives_what_one_grid_at_a_time_gives(reference):
    """Three grids in one batch: the same outputs up to rounding (the convolutions round
    differently by batch size, so the tolerance is wider than the original's 1e-5)."""
    net = load_giga(giga_checkpoint("giga_pile"))
    grids = torch.from_numpy(reference["grids"])[:, 0]  # (B, N, N, N) also accepted
    points = torch.from_numpy(reference["points"])
    with torch.no_grad():
        batched = net(grids, points, points)
        for g in range(len(grids)):
            single = net(grids[g : g + 1], points[g : g + 1], points[g : g + 1])
            for b, s in zip(batched, single):
                assert torch.allclose(b[g : g + 1], s, atol=1e-3, rtol=0)


# the network on its own -------------------------------------------------------------------------


def test_parameter_count(random_net):
    assert sum(p.numel() for p in random_net.parameters()) == 581_863


def test_a_whole_40_cube_query_does_not_depend_on_the_chunk(random_net):
    """64,000 points (the detector's 40^3 query) decoded in chunks of 32768 (the default)
    and of 5000: the same values; quality in [0, 1], unit quaternions, one value a point."""
    torch.manual_seed(1)
    tsdf = torch.rand(1, 40, 40, 40)
    points = grid_points(40)
    with torch.no_grad():
        planes = random_net.encode(tsdf)
        assert set(planes) == set(PLANES)
        assert all(tuple(v.shape) == (1, 32, PLANE_RESOLUTION, PLANE_RESOLUTION) for v in planes.values())
        qual, rot, width = random_net.decode(points, planes)
        again = random_net.decode(points, planes, chunk=5000)
        occ = random_net.occupancy_logits(points, planes)
        occ_again = random_net.occupancy_logits(points, planes, chunk=5000)
    assert qual.shape == width.shape == occ.shape == (1, 64000) and rot.shape == (1, 64000, 4)
    for a, b in zip((qual, rot, width, occ), (*again, occ_again)):
        assert torch.allclose(a, b, atol=1e-6, rtol=0)
    # the quality is the sigmoid of the quality decoder's logits, here at a sample of the points
    pick = torch.from_numpy(np.random.default_rng(0).choice(64000, 2000, replace=False))
    with torch.no_grad():
        p = points[:, pick]
        logit = random_net.decoder_qual(p, random_net.plane_features(p, planes))[0, :, 0].numpy()
    np.testing.assert_allclose(
        qual[0, pick].numpy(), 1.0 / (1.0 + np.exp(-logit.astype(np.float64))), atol=1e-6
    )
    assert torch.allclose(rot.norm(dim=-1), torch.ones(1, 64000), atol=1e-5)


def test_forward_without_occupancy_points_gives_three_outputs(random_net):
    with torch.no_grad():
        out = random_net(torch.zeros(2, 1, 40, 40, 40), torch.zeros(2, 5, 3))
    assert len(out) == 3 and out[0].shape == (2, 5) and out[1].shape == (2, 5, 4)


def test_bad_inputs_are_refused(random_net):
    with pytest.raises(ValueError, match=r"\(B, N, N, N\)"):
        random_net.encode(torch.zeros(40, 40, 40))
    planes = random_net.encode(torch.zeros(1, 40, 40, 40))
    with pytest.raises(ValueError, match=r"\(B, M, 3\)"):
        random_net.decode(torch.zeros(1, 5, 2), planes)
    with pytest.raises(ValueError, match="2 sets of query points for 1"):
        random_net.decode(torch.zeros(2, 5, 3), planes)


# the scatter-mean -------------------------------------------------------------------------------


def test_scatter_mean_averages_and_leaves_empty_cells_zero():
    src = torch.tensor([[[1.0, 3.0, 2.0, 4.0, 9.0], [-1.0, -3.0, 0.0, 0.0, 3.0]]])  # (1, 2, 5)
    index = torch.tensor([[0, 0, 2, 2, 2]])
    out = scatter_mean(src, index, 4)
    want = torch.tensor([[[2.0, 0.0, 5.0, 0.0], [-2.0, 0.0, 1.0, 0.0]]])
    assert torch.equal(out, want)


def test_the_encoder_leaves_the_cells_no_voxel_falls_in_zero(random_net):
    """A 20^3 grid covers only 20 x 20 of each plane's 40 x 40 cells (the encoder spreads
    its voxels over the whole cube): the others are 0, the hit ones the voxels' mean."""
    features = torch.ones(1, 3, 20, 20, 20)
    features[:, 1] = torch.arange(20.0)[None, :, None, None]  # varies along x only
    planes = random_net.encoder.scatter(features)
    for name, plane in planes.items():
        hit = plane[0, 0] != 0
        assert int(hit.sum()) == 400, name
        assert torch.equal(plane[0, 0][hit], torch.ones(400))
        assert torch.all(plane[0, :, ~hit] == 0)
    # which axis is which: x is the W axis of xz and xy; yz averages over x
    for name in ("xz", "xy"):
        hit = planes[name][0, 0] != 0
        rows, cols = torch.nonzero(hit.any(1)).flatten(), torch.nonzero(hit.any(0)).flatten()
        assert torch.equal(planes[name][0, 1][rows][:, cols], torch.arange(20.0).expand(20, 20)), name
    yz = planes["yz"][0]
    assert torch.equal(yz[1][yz[0] != 0], torch.full((400,), 9.5))


# checkpoint errors ------------------------------------------------------------------------------


def _raises_naming(path: Path, match: str) -> CheckpointError:
    with pytest.raises(CheckpointError, match=match) as info:
        load_giga(path)
    assert str(path) in str(info.value)
    assert isinstance(info.value, VGNError)
    return info.value


def test_a_missing_file(tmp_path):
    _raises_naming(tmp_path / "nope.pt", "not found")
    _raises_naming(tmp_path, "is a folder")


def test_a_text_file(tmp_path):
    path = tmp_path / "giga_pile.pt"
    path.write_text("not a checkpoint\n")
    _raises_naming(path, "not a checkpoint file")


def test_a_truncated_file(tmp_path):
    whole = tmp_path / "whole.pt"
    torch.save(GIGANet().state_dict(), whole)
    path = tmp_path / "cut.pt"
    path.write_bytes(whole.read_bytes()[: whole.stat().st_size // 2])
    _raises_naming(path, "not a checkpoint file")
    assert isinstance(load_giga(whole), GIGANet)  # the whole one loads


def test_vgn_s_checkpoints_are_not_giga_s(tmp_path):
    _raises_naming(SHIPPED, "VGN checkpoint")
    bare = tmp_path / "vgn_bare.pt"
    torch.save(ConvNet().state_dict(), bare)
    err = _raises_naming(bare, "do not fit GIGA's network")
    assert "missing keys" in str(err) and "unexpected keys" in str(err) and "encoder.conv1.weight" in str(err)


def test_a_state_dict_with_a_key_missing_or_a_wrong_shape(tmp_path):
    sd = GIGANet().state_dict()
    del sd["decoder_rot.fc_out.bias"]
    path = tmp_path / "missing.pt"
    torch.save(sd, path)
    _raises_naming(path, r"1 missing keys \(decoder_rot.fc_out.bias\)")
    sd = GIGANet().state_dict()
    sd["encoder.conv_in.weight"] = torch.zeros(16, 1, 3, 3, 3)
    torch.save(sd, path)
    _raises_naming(path, r"encoder.conv_in.weight \(16, 1, 3, 3, 3\) \(expected \(32, 1, 3, 3, 3\)\)")
    sd = GIGANet().state_dict()
    sd["decoder_qual.fc_p.bias"][0] = float("nan")
    torch.save(sd, path)
    _raises_naming(path, "not finite floats: decoder_qual.fc_p.bias")
    torch.save({"weights": [1, 2]}, path)
    _raises_naming(path, "expected a state_dict of tensors")


@pytest.mark.parametrize("name", ["pile", "packed"])
@pytest.mark.parametrize("resolution", [40, 60])
def test_the_grid_decoder_gives_the_point_decoders_values(name, resolution, reference):
    """decode_grid / occupancy_logits_grid (the planner's path: the first layers applied to the
    planes, sampled at R² places) against decode / occupancy_logits at the R³ grid's points, on
    the released weights and the fixture's grids; in two chunk sizes."""
    from vgn.planners.giga_net import query_points

    net = load_giga(giga_checkpoint(f"giga_{name}"))
    tsdf = torch.from_numpy(reference["grids"][0])
    points = query_points(resolution)
    with torch.no_grad():
        planes = net.encode(tsdf)
        want = (*net.decode(points, planes), net.occupancy_logits(points, planes))
        for chunk in (32768, 3000):
            got = (
                *net.decode_grid(resolution, planes, chunk=chunk),
                net.occupancy_logits_grid(resolution, planes, chunk=chunk),
            )
            # float rounding of logits that reach ~500 (rotation) and ~30 (occupancy): the quaternions
            # differ by up to 6e-5 on all voxels, 1.3e-5 on the surface mask (the fixture, 2026-12-22)
            for a, b, tol in zip(got, want, (1e-6, 1e-4, 1e-6, 1e-4)):
                assert a.shape == b.shape
                assert torch.allclose(a, b, atol=tol, rtol=0), float((a - b).abs().max())


def test_the_planes_of_a_40_grid_equal_the_scatters():
    """On VGN's 40³ grid each line of voxels meets a cell of its own: the encoder's plane means
    equal scatter_mean's bit for bit."""
    from vgn.planners.giga_net import _normalize

    torch.manual_seed(4)
    f = torch.rand(2, 3, 40, 40, 40)
    enc = GIGANet().encoder
    planes = enc.scatter(f)
    p = enc.voxel_points(40)[None]
    for plane in PLANES:
        cell = (_normalize(p, plane) * PLANE_RESOLUTION).long()
        index = (cell[..., 0] + PLANE_RESOLUTION * cell[..., 1]).expand(2, -1)
        want = scatter_mean(f.reshape(2, 3, -1), index, PLANE_RESOLUTION**2).reshape(2, 3, 40, 40)
        assert torch.equal(planes[plane], want)
