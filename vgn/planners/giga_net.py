"""GIGA's network (Jiang et al., "Synergies Between Affordance and Geometry", RSS 2021) in
plain PyTorch, with the module layout and parameter names of the original release, so its
``giga_pile.pt`` and ``giga_packed.pt`` (bare state_dicts) load with ``strict=True``.

Architecture (the original's ``GIGA()`` configuration: a convolutional occupancy network
with three feature planes):

- **Encoder** (``encoder``): one ``Conv3d(1, 32, 3, padding=1)`` and a ReLU over the TSDF
  grid (B, N, N, N) give a 32-channel feature per voxel. Voxel ``(i, j, k)`` is placed at
  ``linspace(-0.5, 0.5, N)[(i, j, k)]``, i.e. ``i / (N - 1) - 0.5`` (both ends included),
  and its feature is averaged (scatter-mean; cells that receive no voxel stay 0) into
  the cells of three 40 x 40 planes ``xz``, ``xy`` and ``yz``: projected coordinates
  ``u = p / (1 + 1e-5) + 0.5`` (``u >= 1`` set to ``1 - 1e-5``, ``u < 0`` to 0), cell
  ``floor(40 u)``; for N = 40 voxel index ``i`` lands in cell ``i``, so each cell is the
  mean of the 40 voxels along the axis the plane drops. Plane ``ab`` is stored
  (B, 32, H, W) with W along the first named axis and H along the second:
  ``xz[:, :, z, x]``, ``xy[:, :, y, x]``, ``yz[:, :, z, y]``. Each plane then goes
  through one shared 2D U-Net (depth 3, 32-64-128 filters, max pooling, transposed-conv
  upsampling, skip connections concatenated, a final 1x1 conv to 32 channels).
- **Decoders** (``decoder_qual``, ``decoder_rot``, ``decoder_width``, ``decoder_tsdf``):
  for each query point the three planes are sampled bilinearly at its projection
  (``grid_sample`` with ``align_corners=True`` and border padding: the plane's pixel
  ``(0, 0)`` sits at ``u = 0``, pixel 39 at ``u = 1``) and the three 32-channel features
  concatenated (96) in the order xz, xy, yz. Each decoder is an MLP of hidden size 32:
  ``fc_p`` embeds the raw point (3 -> 32), then five blocks each add ``fc_c[i]`` of the
  feature (96 -> 32) and apply a pre-activation residual block (ReLU, 32 -> 32, ReLU,
  32 -> 32, plus the input); ``fc_out`` follows a final ReLU. The four decoders share the
  plane features and nothing else.

Frames and units: the TSDF grid is indexed ``[x, y, z]`` (axis 1 of (B, N, N, N) is x) over
a cube of side ``size`` (0.3 m in the benchmark). Query points are in that cube normalised
to ``[-0.5, 0.5]``: ``p = position / size - 0.5`` (GIGA's grasp detector queries voxel
``i`` at ``i / 40 - 0.5``; note that this is not where the encoder placed voxel ``i``,
see above, and the released weights were trained with exactly these conventions).
Points outside the cube are clamped to its faces for the feature lookup (the MLP still sees
the raw point). Outputs per point:

- quality: grasp success probability in [0, 1] (sigmoid of ``decoder_qual``);
- rotation: unit quaternions in scalar-last order **xyzw** (the original feeds them to
  scipy's ``Rotation.from_quat``), ``decoder_rot`` normalised by ``F.normalize`` (divided by
  ``max(norm, 1e-12)``); a quaternion and its negative are the same rotation;
- width: gripper opening in units of the cube's side (multiply by ``size`` for metres);
- occupancy: logits of the probability that the point is inside an object
  (``decoder_tsdf``; the original trains it with binary cross-entropy on occupancy,
  despite its name).

``tests/test_giga_net.py`` checks all four against the original code's outputs (the
fixture in ``tests/fixtures/giga``) within 1e-5.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, cast

import torch
import torch.nn.functional as F
from torch import nn

from vgn.network import CHECKPOINT_FORMAT, CheckpointError, file_sha256

__all__ = [
    "GIGANet",
    "Planes",
    "load_giga",
    "scatter_mean",
    "PLANES",
    "PLANE_RESOLUTION",
    "FEATURE_DIM",
    "HIDDEN_SIZE",
    "DEFAULT_CHUNK",
    "query_points",
]

#: the feature planes, in the order the decoders concatenate them
PLANES: tuple[str, ...] = ("xz", "xy", "yz")
#: which coordinates of a point each plane keeps: (its W axis, its H axis)
_PLANE_AXES: dict[str, tuple[int, int]] = {"xz": (0, 2), "xy": (0, 1), "yz": (1, 2)}
#: cells per side of each plane
PLANE_RESOLUTION = 40
#: channels of each plane (the original's ``c_dim``)
FEATURE_DIM = 32
#: width of the decoders' MLPs
HIDDEN_SIZE = 32
_N_BLOCKS = 5
_UNET_DEPTH = 3
#: the original's margin in normalize_coordinate (written ``10e-6`` there, = 1e-5):
#: ``u = p / (1 + padding + eps) + 0.5`` with padding 0, clamped to ``[0, 1 - eps]``
_EPS = 1e-5
#: query points per decoder pass (bounds the memory of large queries)
DEFAULT_CHUNK = 32768

#: the three planes by name, each (B, FEATURE_DIM, 40, 40)
Planes = dict[str, torch.Tensor]


# building blocks ----------------------------------------------------------------------------


def _normalize(points: torch.Tensor, plane: str) -> torch.Tensor:
    """The projection ``u`` in [0, 1) of ``points`` (B, M, 3) onto ``plane`` (B, M, 2)."""
    u = points[..., list(_PLANE_AXES[plane])] / (1.0 + _EPS) + 0.5
    # as the original: u >= 1 becomes 1 - eps (u in (1 - eps, 1) stays) and u < 0 becomes 0
    u = torch.where(u >= 1.0, torch.full_like(u, 1.0 - _EPS), u)
    return u.clamp_min(0.0)


def query_points(resolution: int) -> torch.Tensor:
    """The R³ query grid's points in the normalised cube, (1, R³, 3), ordered [x, y, z] (C
    order): point ``i`` at ``i / R - 1/2`` on each axis (where VGN's voxel ``i`` lies)."""
    a = torch.arange(resolution, dtype=torch.float32) / resolution - 0.5
    x, y, z = torch.meshgrid(a, a, a, indexing="ij")
    return torch.stack((x, y, z), dim=-1).reshape(1, -1, 3)


def _sample_plane(plane: torch.Tensor, points: torch.Tensor, name: str) -> torch.Tensor:
    """The features (B, C, M) of one plane (B, C, H, W) at ``points`` (B, M, 3), bilinear at
    the points' projections onto it."""
    grid = 2.0 * _normalize(points, name)[:, :, None] - 1.0  # (B, M, 1, 2) in [-1, 1]
    return F.grid_sample(plane, grid, mode="bilinear", padding_mode="border", align_corners=True)[..., 0]


def scatter_mean(src: torch.Tensor, index: torch.Tensor, num_cells: int) -> torch.Tensor:
    """The mean of ``src`` (B, C, L) over the entries that ``index`` (B, L) sends to each of
    ``num_cells`` cells: (B, C, num_cells), 0 where a cell receives nothing (as
    ``torch_scatter.scatter_mean`` into a zero ``out``)."""
    b, c, _ = src.shape
    out = src.new_zeros(b, c, num_cells)
    idx = index[:, None, :].expand(b, c, index.shape[-1])
    return out.scatter_reduce(2, idx, src, reduce="mean", include_self=False)


def _line_mean(features: torch.Tensor, axis: int) -> torch.Tensor:
    """The mean of ``features`` along ``axis``, summed one slice after the other in index order
    (as a serial scatter adds them, which :func:`scatter_mean` is on one thread)."""
    total = features.select(axis, 0).clone()
    for i in range(1, features.shape[axis]):
        total += features.select(axis, i)
    return total / features.shape[axis]


class _ResnetBlockFC(nn.Module):
    """Pre-activation residual block: ``x + fc_1(relu(fc_0(relu(x))))``."""

    def __init__(self, size: int) -> None:
        super().__init__()
        self.fc_0 = nn.Linear(size, size)
        self.fc_1 = nn.Linear(size, size)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.fc_1(F.relu(self.fc_0(F.relu(x))))


class _LocalDecoder(nn.Module):
    """The MLP from a point and its sampled plane features to ``out_dim`` values."""

    def __init__(self, out_dim: int) -> None:
        super().__init__()
        c_dim = FEATURE_DIM * len(PLANES)
        self.fc_c = nn.ModuleList(nn.Linear(c_dim, HIDDEN_SIZE) for _ in range(_N_BLOCKS))
        self.fc_p = nn.Linear(3, HIDDEN_SIZE)
        self.blocks = nn.ModuleList(_ResnetBlockFC(HIDDEN_SIZE) for _ in range(_N_BLOCKS))
        self.fc_out = nn.Linear(HIDDEN_SIZE, out_dim)

    def forward(self, points: torch.Tensor, features: torch.Tensor) -> torch.Tensor:
        """``points`` (B, M, 3) and their features (B, M, 96) -> (B, M, out_dim)."""
        net = self.fc_p(points)
        for fc_c, block in zip(self.fc_c, self.blocks):
            net = block(net + fc_c(features))
        return self.fc_out(F.relu(net))


class _DownConv(nn.Module):
    def __init__(self, cin: int, cout: int, *, pooling: bool) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, padding=1)
        self.conv2 = nn.Conv2d(cout, cout, 3, padding=1)
        self.pooling = pooling

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(pooled output, output before pooling)."""
        x = F.relu(self.conv2(F.relu(self.conv1(x))))
        return (F.max_pool2d(x, 2, 2) if self.pooling else x), x


class _UpConv(nn.Module):
    def __init__(self, cin: int, cout: int) -> None:
        super().__init__()
        self.upconv = nn.ConvTranspose2d(cin, cout, 2, stride=2)
        self.conv1 = nn.Conv2d(2 * cout, cout, 3, padding=1)
        self.conv2 = nn.Conv2d(cout, cout, 3, padding=1)

    def forward(self, skip: torch.Tensor, x: torch.Tensor) -> torch.Tensor:
        x = torch.cat((self.upconv(x), skip), 1)
        return F.relu(self.conv2(F.relu(self.conv1(x))))


class _UNet(nn.Module):
    """2D U-Net: depth 3, 32-64-128 filters, merge by concatenation, 1x1 conv out."""

    def __init__(self, channels: int, *, depth: int = _UNET_DEPTH, start_filts: int = 32) -> None:
        super().__init__()
        widths = [start_filts * 2**i for i in range(depth)]
        ins = [channels, *widths[:-1]]
        self.down_convs = nn.ModuleList(
            _DownConv(i, o, pooling=k < depth - 1) for k, (i, o) in enumerate(zip(ins, widths))
        )
        self.up_convs = nn.ModuleList(_UpConv(w, w // 2) for w in reversed(widths[1:]))
        self.conv_final = nn.Conv2d(widths[0], channels, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        skips = []
        for down in self.down_convs:
            x, before_pool = down(x)
            skips.append(before_pool)
        for up, skip in zip(self.up_convs, reversed(skips[:-1])):
            x = up(skip, x)
        return self.conv_final(x)


class _VoxelEncoder(nn.Module):
    """TSDF grid -> three feature planes (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__()
        self.conv_in = nn.Conv3d(1, FEATURE_DIM, 3, padding=1)
        self.unet = _UNet(FEATURE_DIM)

    @staticmethod
    def voxel_points(n: int, *, device: torch.device | str = "cpu") -> torch.Tensor:
        """Where the encoder places the voxels of an (N, N, N) grid: (N^3, 3), C order."""
        c = torch.linspace(-0.5, 0.5, n, device=device)
        return torch.stack(torch.meshgrid(c, c, c, indexing="ij"), -1).reshape(-1, 3)

    def scatter(self, features: torch.Tensor) -> Planes:
        """Voxel features (B, C, N, N, N) averaged onto the planes (before the U-Net).

        Where each line of voxels meets a cell of its own (N equal to the planes' resolution:
        VGN's 40³ grid), a plane is the mean along the axis it drops, summed in the order the
        scatter adds, so the two give the same numbers; the mean costs a fraction of it."""
        b, c, n = features.shape[0], features.shape[1], features.shape[-1]
        line = torch.linspace(-0.5, 0.5, n, device=features.device)[None, :, None].expand(1, n, 3)
        cells = (_normalize(line, "xy")[0, :, 0] * PLANE_RESOLUTION).long()
        if n == PLANE_RESOLUTION and torch.equal(cells, torch.arange(n, device=features.device)):
            dropped = {"xz": 3, "xy": 4, "yz": 2}  # the axis of (B, C, X, Y, Z) each plane drops
            return {name: _line_mean(features, dropped[name]).transpose(-1, -2) for name in PLANES}
        p = self.voxel_points(n, device=features.device)[None]
        flat = features.reshape(b, c, -1)
        planes = {}
        for name in PLANES:
            cell = (_normalize(p, name) * PLANE_RESOLUTION).long()
            index = (cell[..., 0] + PLANE_RESOLUTION * cell[..., 1]).expand(b, -1)
            fea = scatter_mean(flat, index, PLANE_RESOLUTION**2)
            planes[name] = fea.reshape(b, c, PLANE_RESOLUTION, PLANE_RESOLUTION)
        return planes

    def forward(self, tsdf: torch.Tensor) -> Planes:
        """``tsdf`` (B, 1, N, N, N) -> planes."""
        planes = self.scatter(F.relu(self.conv_in(tsdf)))
        # one U-Net pass per plane, as the original: stacking the three planes into one batch
        # computes the same function but rounds differently (2e-5 on features of ~30)
        return {k: self.unet(v) for k, v in planes.items()}


# the network ----------------------------------------------------------------------------------


class GIGANet(nn.Module):
    """GIGA's network (581,863 parameters); see the module docstring for what it computes.

    ``forward(tsdf, points)`` returns ``(quality, rotation, width)`` as the original does,
    and with ``occupancy_points`` also the occupancy logits there.
    """

    #: set by :func:`load_giga`: the checkpoint's path and its sha256
    metadata: dict[str, Any]

    def __init__(self) -> None:
        super().__init__()
        # registration order as in the original (its state_dict lists the keys in this order)
        self.decoder_qual = _LocalDecoder(1)
        self.decoder_rot = _LocalDecoder(4)
        self.decoder_width = _LocalDecoder(1)
        self.decoder_tsdf = _LocalDecoder(1)
        self.encoder = _VoxelEncoder()
        self.metadata = {}

    # encoding -------------------------------------------------------------------------------
    def encode(self, tsdf: torch.Tensor) -> Planes:
        """The three feature planes of a TSDF grid, (B, N, N, N) or (B, 1, N, N, N) float32,
        indexed [x, y, z]: a dict ``{"xz", "xy", "yz"}`` of (B, 32, 40, 40) tensors."""
        if tsdf.dim() == 4:
            tsdf = tsdf[:, None]
        if tsdf.dim() != 5 or tsdf.shape[1] != 1 or not (tsdf.shape[2] == tsdf.shape[3] == tsdf.shape[4]):
            raise ValueError(
                f"expected a TSDF of shape (B, N, N, N) or (B, 1, N, N, N), got {tuple(tsdf.shape)}"
            )
        return self.encoder(tsdf.float())

    # decoding -------------------------------------------------------------------------------
    @staticmethod
    def plane_features(points: torch.Tensor, planes: Mapping[str, torch.Tensor]) -> torch.Tensor:
        """The features (B, M, 96) at ``points`` (B, M, 3): the planes xz, xy, yz sampled
        bilinearly at the points' projections, concatenated."""
        return torch.cat([_sample_plane(planes[name], points, name) for name in PLANES], 1).transpose(1, 2)

    def _check_points(self, points: torch.Tensor, planes: Mapping[str, torch.Tensor]) -> torch.Tensor:
        if points.dim() != 3 or points.shape[-1] != 3:
            raise ValueError(f"expected query points of shape (B, M, 3), got {tuple(points.shape)}")
        missing = [k for k in PLANES if k not in planes]
        if missing:
            raise ValueError(f"the planes lack {missing}: expected the dict that encode() returns")
        b = planes[PLANES[0]].shape[0]
        if points.shape[0] != b:
            raise ValueError(f"{points.shape[0]} sets of query points for {b} encoded grids")
        return points.float()

    def _run(
        self, points: torch.Tensor, planes: Mapping[str, torch.Tensor], heads: tuple[str, ...], chunk: int
    ) -> dict[str, torch.Tensor]:
        """The raw outputs (B, M, out_dim) of the decoders ``heads``, ``chunk`` points at a time."""
        if chunk < 1:
            raise ValueError(f"chunk must be at least 1, got {chunk}")
        decoders = self._decoders()
        parts: dict[str, list[torch.Tensor]] = {h: [] for h in heads}
        for s in range(0, max(points.shape[1], 1), chunk):
            p = points[:, s : s + chunk]
            f = self.plane_features(p, planes)
            for h in heads:
                parts[h].append(decoders[h](p, f))
        return {h: torch.cat(v, 1) for h, v in parts.items()}

    def _decoders(self) -> dict[str, _LocalDecoder]:
        return {
            "qual": self.decoder_qual,
            "rot": self.decoder_rot,
            "width": self.decoder_width,
            "tsdf": self.decoder_tsdf,
        }

    def run_grid(
        self,
        resolution: int,
        planes: Mapping[str, torch.Tensor],
        heads: tuple[str, ...],
        *,
        chunk: int = DEFAULT_CHUNK,
    ) -> dict[str, torch.Tensor]:
        """The raw outputs (B, R³, out_dim) of the decoders ``heads`` at every point of the R³
        query grid (:func:`query_points`), as :meth:`_run` gives them there, computed faster.

        The first layer each residual block applies to the sampled features (``fc_c``) is
        linear, and bilinear sampling is linear too, so it is applied to each plane first and
        sampled after. A grid's points project onto only R² places of each plane: the
        layer's outputs are sampled there once and added across the planes by broadcasting
        (the same sums in another order), instead of sampling and multiplying at all R³ points.
        """
        if chunk < 1:
            raise ValueError(f"chunk must be at least 1, got {chunk}")
        r, b = resolution, planes[PLANES[0]].shape[0]
        decoders = [self._decoders()[h] for h in heads]
        width = FEATURE_DIM
        a = torch.arange(r, dtype=torch.float32) / r - 0.5
        uu, vv = torch.meshgrid(a, a, indexing="ij")
        shape = {"xz": (b, r, 1, r, -1), "xy": (b, r, r, 1, -1), "yz": (b, 1, r, r, -1)}
        per_plane = []
        for k, name in enumerate(PLANES):
            u, v = _PLANE_AXES[name]
            pts = torch.zeros(1, r * r, 3)
            pts[0, :, u], pts[0, :, v] = uu.reshape(-1), vv.reshape(-1)
            f = _sample_plane(planes[name], pts.expand(b, -1, -1), name).transpose(1, 2)  # (B, R², C)
            fcs: list[nn.Linear] = [fc for d in decoders for fc in d.fc_c]  # type: ignore[misc]
            w = torch.cat([fc.weight[:, k * width : (k + 1) * width] for fc in fcs])
            per_plane.append((f @ w.t()).reshape(shape[name]))
        bias = torch.cat([cast(torch.Tensor, fc.bias) for d in decoders for fc in d.fc_c])
        points = query_points(r).reshape(1, r, r, r, 3).expand(b, -1, -1, -1, -1)
        slabs = max(1, chunk // (r * r))
        parts: dict[str, list[torch.Tensor]] = {h: [] for h in heads}
        n_blocks, hidden = len(decoders[0].blocks), HIDDEN_SIZE
        for x0 in range(0, r, slabs):
            sl = slice(x0, x0 + slabs)
            xz, xy, yz = per_plane[0][:, sl], per_plane[1][:, sl], per_plane[2]  # yz spans every x
            p = points[:, sl].reshape(b, -1, 3)
            for j, (h, d) in enumerate(zip(heads, decoders)):
                net = d.fc_p(p)
                for i, block in enumerate(d.blocks):
                    c = slice((j * n_blocks + i) * hidden, (j * n_blocks + i + 1) * hidden)
                    first = ((xz[..., c] + xy[..., c]) + yz[..., c]) + bias[c]  # (B, s, R, R, hidden)
                    net = block(net + first.reshape(net.shape))
                parts[h].append(d.fc_out(F.relu(net)))
        return {h: torch.cat(v, 1) for h, v in parts.items()}

    def decode(
        self, points: torch.Tensor, planes: Mapping[str, torch.Tensor], *, chunk: int = DEFAULT_CHUNK
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Grasp predictions at ``points`` (B, M, 3) in the normalised cube:
        quality (B, M) in [0, 1], rotation (B, M, 4) unit quaternions xyzw, width (B, M) in
        units of the cube's side. ``chunk``: points per decoder pass (the result does not
        depend on it)."""
        points = self._check_points(points, planes)
        return _grasps(self._run(points, planes, ("qual", "rot", "width"), chunk))

    def decode_grid(
        self, resolution: int, planes: Mapping[str, torch.Tensor], *, chunk: int = DEFAULT_CHUNK
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """:meth:`decode` at every point of the R³ query grid (:func:`query_points`), through
        :meth:`run_grid`: the same values within float rounding, several times faster."""
        return _grasps(self.run_grid(resolution, planes, ("qual", "rot", "width"), chunk=chunk))

    def occupancy_logits(
        self, points: torch.Tensor, planes: Mapping[str, torch.Tensor], *, chunk: int = DEFAULT_CHUNK
    ) -> torch.Tensor:
        """Occupancy logits (B, M) at ``points`` (B, M, 3) (sigmoid: the probability that
        the point lies inside an object)."""
        points = self._check_points(points, planes)
        return self._run(points, planes, ("tsdf",), chunk)["tsdf"][..., 0]

    def occupancy_logits_grid(
        self, resolution: int, planes: Mapping[str, torch.Tensor], *, chunk: int = DEFAULT_CHUNK
    ) -> torch.Tensor:
        """:meth:`occupancy_logits` at every point of the R³ query grid, through :meth:`run_grid`."""
        return self.run_grid(resolution, planes, ("tsdf",), chunk=chunk)["tsdf"][..., 0]

    def forward(
        self,
        tsdf: torch.Tensor,
        points: torch.Tensor,
        occupancy_points: torch.Tensor | None = None,
        *,
        chunk: int = DEFAULT_CHUNK,
    ) -> tuple[torch.Tensor, ...]:
        """As the original's forward: ``(quality, rotation, width)`` at ``points``, and the
        occupancy logits at ``occupancy_points`` appended when they are given."""
        planes = self.encode(tsdf)
        qual, rot, width = self.decode(points, planes, chunk=chunk)
        if occupancy_points is None:
            return qual, rot, width
        return qual, rot, width, self.occupancy_logits(occupancy_points, planes, chunk=chunk)


def _grasps(out: Mapping[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """The decoders' raw outputs -> quality in [0, 1], unit quaternions, widths (cube sides)."""
    return torch.sigmoid(out["qual"][..., 0]), F.normalize(out["rot"], dim=2), out["width"][..., 0]


# checkpoints ---------------------------------------------------------------------------------


def _reason(exc: Exception) -> str:
    """torch.load's failure in words (a truncated file or a text file raises internal errors
    such as ``KeyError`` or ``EOFError`` with unhelpful messages)."""
    text = str(exc)
    if isinstance(exc, KeyError | IndexError | EOFError) or not text:
        return "it is truncated or of another format"
    return text.splitlines()[0][:200]


def _few(keys: list[str], n: int = 4) -> str:
    shown = ", ".join(keys[:n])
    return shown + (f" and {len(keys) - n} more" if len(keys) > n else "")


def _check_state_dict(obj: object, path: Path) -> dict[str, torch.Tensor]:
    if isinstance(obj, dict) and obj.get("format") == CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path}: this is a VGN checkpoint of this project, not GIGA's weights")
    if not isinstance(obj, dict) or not obj or not all(isinstance(v, torch.Tensor) for v in obj.values()):
        raise CheckpointError(f"{path}: not a GIGA checkpoint (expected a state_dict of tensors)")
    sd: dict[str, torch.Tensor] = dict(obj)
    ref = GIGANet().state_dict()
    missing = [k for k in ref if k not in sd]
    extra = [k for k in sd if k not in ref]
    if missing or extra:
        parts = []
        if missing:
            parts.append(f"{len(missing)} missing keys ({_few(missing)})")
        if extra:
            parts.append(f"{len(extra)} unexpected keys ({_few(extra)})")
        raise CheckpointError(f"{path}: the weights do not fit GIGA's network: {'; '.join(parts)}")
    wrong = [
        f"{k} {tuple(sd[k].shape)} (expected {tuple(v.shape)})"
        for k, v in ref.items()
        if tuple(sd[k].shape) != tuple(v.shape)
    ]
    if wrong:
        raise CheckpointError(f"{path}: {len(wrong)} parameters have the wrong shape: {_few(wrong, 3)}")
    bad = [k for k, v in sd.items() if not (v.is_floating_point() and bool(torch.isfinite(v).all()))]
    if bad:
        raise CheckpointError(f"{path}: parameters that are not finite floats: {_few(bad)}")
    return sd


def load_giga(path: str | Path, *, device: str | torch.device = "cpu") -> GIGANet:
    """A released GIGA checkpoint (a bare state_dict, e.g. ``giga_pile.pt``) in a
    :class:`GIGANet` in eval mode on ``device``.

    Raises :class:`~vgn.network.CheckpointError` (a :class:`~vgn.errors.VGNError`) naming
    the file when it is missing, is not a PyTorch file or is cut short, or holds weights
    that are not GIGA's (missing or unexpected keys, wrong shapes, non-finite values).
    """
    path = Path(path)
    if path.is_dir():
        raise CheckpointError(f"{path}: is a folder, not a GIGA checkpoint file")
    if not path.is_file():
        raise CheckpointError(f"{path}: GIGA checkpoint file not found")
    try:
        # the release was saved from CUDA tensors: map them to the CPU
        obj = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # truncated, not a torch file, unsafe pickle ...
        raise CheckpointError(
            f"{path}: not a checkpoint file (PyTorch cannot read it: {_reason(exc)})"
        ) from exc
    sd = _check_state_dict(obj, path)
    net = GIGANet()
    net.load_state_dict(sd, strict=True)
    net.eval()
    net.to(device)
    net.metadata = {"path": str(path), "sha256": file_sha256(path)}
    return net
