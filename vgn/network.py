"""The VGN network and its checkpoints.

The module layout and parameter names match the original release key for key, so its
``vgn_conv.pth`` loads unchanged. ``forward(x)`` takes a (B, 1, 40, 40, 40) grid and
returns ``(quality, rotation, width)``: quality in [0, 1] (B, 1, 40, 40, 40), unit
quaternions xyzw (B, 4, 40, 40, 40), widths in voxel units (B, 1, 40, 40, 40).

Two faster paths compute the same numbers:

- :meth:`ConvNet.heads_at` evaluates the three 5x5x5 heads only at chosen voxels, by
  gathering 5x5x5 patches of the 16-channel features (training: one forward pass per
  scene, heads only at its labelled voxels);
- :meth:`ConvNet.predict` folds each convolution that follows a nearest 2x upsampling into
  one on the coarse grid (:func:`fold_upsampled`) and runs the three heads as one
  convolution, in channels_last_3d; fp32, or bf16 autocast where that is this CPU's faster
  path. The same sums in another order: its outputs equal the dense path's within float
  rounding (``bench/bench_planning.py`` times both, ``tests/test_network.py`` compares them).
"""

from __future__ import annotations

import hashlib
import io
import time
from pathlib import Path
from typing import Any, cast

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from vgn.errors import VGNError
from vgn.files import write_atomic
from vgn.precision import Precision, cpu_precision

__all__ = [
    "ConvNet",
    "fold_upsampled",
    "CheckpointError",
    "load_network",
    "save_checkpoint",
    "read_checkpoint",
    "file_sha256",
    "default_device",
    "CHECKPOINT_FORMAT",
]

CHECKPOINT_FORMAT = "vgn-checkpoint"
CHECKPOINT_VERSION = 1
ARCHITECTURE = "conv"


class CheckpointError(VGNError):
    """A checkpoint file is missing, corrupt or does not fit the network."""


def _conv(cin: int, cout: int, k: int, stride: int = 1) -> nn.Conv3d:
    return nn.Conv3d(cin, cout, k, stride=stride, padding=k // 2)


def _fold_taps(k: int, parity: int) -> torch.Tensor:
    """(3, k): which of a coarse grid's taps -1, 0, +1 each fine tap -k//2..k//2 reads, for an
    output voxel of ``parity`` (0 or 1) along one axis after nearest 2x upsampling."""
    m = torch.zeros(3, k)
    for t, d in enumerate(range(-(k // 2), k // 2 + 1)):
        m[(parity + d) // 2 + 1, t] = 1.0
    return m


def fold_upsampled(weight: torch.Tensor) -> torch.Tensor:
    """The kernels (O, C, k, k, k) of a stride-1, zero-padded 'same' convolution applied to a
    volume upsampled 2x by nearest neighbour, as kernels (8 O, C, 3, 3, 3) of a padding-1
    convolution on the coarse volume. Output channel ``((ax * 2 + ay) * 2 + az) * O + o`` holds
    channel ``o`` at the fine voxels of parity (ax, ay, az); :func:`_unfold_parity` puts them
    back. Exact for odd k <= 5: every fine tap reads coarse offset -1, 0 or +1, and the fine
    grid's zero padding is the coarse grid's."""
    k = weight.shape[-1]
    if weight.shape[-3:] != (k, k, k) or k % 2 == 0 or k > 5:
        raise ValueError(f"expected odd cubic kernels of size <= 5, got {tuple(weight.shape)}")
    taps = [_fold_taps(k, a).double() for a in (0, 1)]
    w64 = weight.double()  # (the sums of taps rounded once)
    folded = torch.cat(
        [
            torch.einsum("ix,jy,lz,ocxyz->ocijl", taps[ax], taps[ay], taps[az], w64)
            for ax in (0, 1)
            for ay in (0, 1)
            for az in (0, 1)
        ],
        0,
    )
    return folded.to(weight.dtype)


def _unfold_parity(x: torch.Tensor) -> torch.Tensor:
    """(B, 8 O, n, n, n) parity channels of :func:`fold_upsampled` -> (B, O, 2n, 2n, 2n)."""
    b, c, n = x.shape[0], x.shape[1] // 8, x.shape[-1]
    x = x.reshape(b, 2, 2, 2, c, n, n, n).permute(0, 4, 5, 1, 6, 2, 7, 3)
    return x.reshape(b, c, 2 * n, 2 * n, 2 * n)


def _conv_folded(x: torch.Tensor, folded: tuple[torch.Tensor, torch.Tensor]) -> torch.Tensor:
    """``conv3d(interpolate(x, 2n), weight, bias, padding=k//2)`` computed on the coarse grid,
    from ``(fold_upsampled(weight), bias repeated 8 times)``."""
    w, b = folded
    return _unfold_parity(F.conv3d(x, w, b, padding=1))


class Encoder(nn.Module):
    def __init__(self) -> None:
        super().__init__()
        self.conv1 = _conv(1, 16, 5, 2)
        self.conv2 = _conv(16, 32, 3, 2)
        self.conv3 = _conv(32, 64, 3, 2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = F.relu(self.conv1(x))
        x = F.relu(self.conv2(x))
        return F.relu(self.conv3(x))


class Decoder(nn.Module):
    def __init__(self) -> None:
        super().__init__()
        self.conv1 = _conv(64, 64, 3)
        self.conv2 = _conv(64, 32, 3)
        self.conv3 = _conv(32, 16, 5)

    def forward(self, x: torch.Tensor, n: int) -> torch.Tensor:
        x = F.interpolate(F.relu(self.conv1(x)), n // 4)
        x = F.interpolate(F.relu(self.conv2(x)), n // 2)
        return F.interpolate(F.relu(self.conv3(x)), n)


class ConvNet(nn.Module):
    """VGN's fully convolutional network (313,238 parameters)."""

    #: the checkpoint's metadata (:func:`load_network` sets it; sha256 among it)
    metadata: dict[str, Any]

    def __init__(self) -> None:
        super().__init__()
        self.encoder = Encoder()
        self.decoder = Decoder()
        self.conv_qual = _conv(16, 1, 5)
        self.conv_rot = _conv(16, 4, 5)
        self.conv_width = _conv(16, 1, 5)
        # (parameter state, the folded kernels): see _folded_layers
        self._folded: tuple[tuple, list[tuple[torch.Tensor, torch.Tensor]]] | None = None

    # dense reference path ------------------------------------------------------------
    def features(self, x: torch.Tensor) -> torch.Tensor:
        """The 16-channel feature volume (B, 16, N, N, N) before the heads."""
        if x.dim() != 5 or x.shape[1] != 1:
            raise ValueError(f"expected input of shape (B, 1, N, N, N), got {tuple(x.shape)}")
        return self.decoder(self.encoder(x), x.shape[-1])

    def forward(self, x: torch.Tensor):
        f = self.features(x)
        qual = torch.sigmoid(self.conv_qual(f))
        rot = F.normalize(self.conv_rot(f), dim=1)
        width = self.conv_width(f)
        return qual, rot, width

    # sparse heads ------------------------------------------------------------------------
    def heads_at(
        self,
        f: torch.Tensor,
        index: torch.Tensor,
        batch: torch.Tensor | None = None,
        *,
        heads: tuple[str, ...] = ("qual", "rot", "width"),
    ) -> dict[str, torch.Tensor]:
        """Evaluate the heads at voxels ``index`` (M, 3) of scenes ``batch`` (M,).

        Returns a dict with ``qual`` (M,), ``rot`` (M, 4) and ``width`` (M,), equal to the
        dense heads at those voxels.
        """
        b, c, n = f.shape[0], f.shape[1], f.shape[-1]
        if batch is None:
            batch = torch.zeros(index.shape[0], dtype=torch.long, device=f.device)
        k = self.conv_qual.kernel_size[0]
        p = k // 2
        m = n + 2 * p
        fp = F.pad(f, (p, p, p, p, p, p)).permute(0, 2, 3, 4, 1).reshape(b * m * m * m, c)
        ar = torch.arange(k, device=f.device)
        offs = (ar[:, None, None] * m * m + ar[None, :, None] * m + ar[None, None, :]).reshape(-1)
        index = index.long()
        base = ((batch.long() * m + index[:, 0]) * m + index[:, 1]) * m + index[:, 2]
        patches = fp[base[:, None] + offs[None, :]].reshape(index.shape[0], -1)  # (M, k^3 * C)
        convs = {"qual": self.conv_qual, "rot": self.conv_rot, "width": self.conv_width}
        w = torch.cat([convs[h].weight for h in heads], 0)  # (O, C, k, k, k)
        bias = torch.cat([cast(torch.Tensor, convs[h].bias) for h in heads], 0)  # every conv has a bias
        w = w.permute(0, 2, 3, 4, 1).reshape(w.shape[0], -1).to(patches.dtype)
        out = (patches @ w.t() + bias.to(patches.dtype)).float()
        res, i = {}, 0
        for h in heads:
            o = convs[h].out_channels
            v = out[:, i : i + o]
            i += o
            if h == "qual":
                res[h] = torch.sigmoid(v[:, 0])
            elif h == "rot":
                res[h] = F.normalize(v, dim=1)
            else:
                res[h] = v[:, 0]
        return res

    # fast inference ---------------------------------------------------------------------
    def head_logits(self, x: torch.Tensor) -> torch.Tensor:
        """The three heads' raw outputs as one (B, 6, N, N, N) volume (channel 0 quality
        logits, 1-4 the unnormalised quaternion, 5 width), the same sums as :meth:`forward`'s
        in another order: the decoder's and the heads' convolutions after an upsampling run
        on the coarse grid (:func:`fold_upsampled`), the heads as one convolution, in
        channels_last_3d. Falls back to the dense layers where N is not a multiple of 8."""
        n = x.shape[-1]
        x = x.contiguous(memory_format=torch.channels_last_3d)
        e = self.encoder(x)
        heads = (self.conv_qual, self.conv_rot, self.conv_width)
        w = torch.cat([h.weight for h in heads], 0)
        b = torch.cat([cast(torch.Tensor, h.bias) for h in heads], 0)  # (cheap; the folds are kept)
        if n % 8 or e.shape[-1] * 8 != n:
            f = self.decoder(e, n)
            return F.conv3d(f, w.contiguous(memory_format=torch.channels_last_3d), b, padding=2)
        conv2, conv3, heads_folded = self._folded_layers(w, b)
        y = F.relu(self.decoder.conv1(e))
        y = F.relu(_conv_folded(y, conv2))
        y = F.relu(_conv_folded(y, conv3))
        return _conv_folded(y, heads_folded)

    def _folded_layers(
        self, heads_w: torch.Tensor, heads_b: torch.Tensor
    ) -> list[tuple[torch.Tensor, torch.Tensor]]:
        """The folded kernels (channels_last_3d) and repeated biases of the decoder's conv2 and
        conv3 and of the stacked heads. Folding costs about half a forward pass on a CPU, so
        without autograd they are kept and made again only when a parameter changed (its
        version: an optimiser step or ``load_state_dict`` bumps it), moved or was replaced."""
        d = self.decoder
        layers = [
            (d.conv2.weight, cast(torch.Tensor, d.conv2.bias)),
            (d.conv3.weight, cast(torch.Tensor, d.conv3.bias)),
            (heads_w, heads_b),
        ]
        convs = (d.conv2, d.conv3, self.conv_qual, self.conv_rot, self.conv_width)
        params = [t for c in convs for t in (c.weight, cast(torch.Tensor, c.bias))]
        key = tuple((p.data_ptr(), p._version, p.dtype, p.device) for p in params)
        keep = not torch.is_grad_enabled()
        if keep and self._folded is not None and self._folded[0] == key:
            return self._folded[1]
        folded = [
            (fold_upsampled(w).contiguous(memory_format=torch.channels_last_3d), b.repeat(8))
            for w, b in layers
        ]
        if keep:
            self._folded = (key, folded)
        return folded

    def precision_for(self, fast: bool | None) -> Precision:
        """The arithmetic :meth:`predict` uses with ``fast``: bf16 only on a CPU device, where
        asked (``True``) or, for None, where it is this CPU's faster path."""
        if next(self.parameters()).device.type != "cpu":
            return "fp32"
        return "bf16" if (cpu_precision() == "bf16" if fast is None else fast) else "fp32"

    @torch.no_grad()
    def predict(
        self, grid: np.ndarray, *, fast: bool | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Network volumes for one (1, N, N, N) grid as numpy arrays:
        quality (N, N, N), rotation (4, N, N, N) unit quaternions xyzw, width (N, N, N)
        in voxels.

        The layers run as :meth:`head_logits` does. ``fast`` runs them in bf16 autocast on CPU;
        None (the default) does where that is the faster path on this CPU
        (:func:`vgn.precision.cpu_precision`; ``bench/bench_planning.py`` measures the speed and
        the difference in quality).
        """
        grid = np.asarray(grid, dtype=np.float32)
        if grid.ndim == 3:
            grid = grid[None]
        if grid.ndim != 4 or grid.shape[0] != 1:
            raise ValueError(f"expected a grid of shape (1, N, N, N), got {grid.shape}")
        if not np.all(np.isfinite(grid)):
            raise ValueError("the grid contains NaN or inf values")
        device = next(self.parameters()).device
        x = torch.from_numpy(grid[None]).to(device)
        use_bf16 = self.precision_for(fast) == "bf16"
        with torch.autocast(device.type, dtype=torch.bfloat16, enabled=use_bf16):
            out = self.head_logits(x).float()
        qual = torch.sigmoid(out[0, 0])
        rot = out[0, 1:5]
        # (faster here than F.normalize over the channel dim)
        rot = rot / torch.sqrt((rot * rot).sum(0, keepdim=True)).clamp_min(1e-12)
        width = out[0, 5]
        return tuple(v.contiguous().cpu().numpy() for v in (qual, rot, width))  # type: ignore[return-value]


# checkpoints ------------------------------------------------------------------------------


def file_sha256(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _check_state_dict(sd: Any, path: Path) -> dict[str, torch.Tensor]:
    if not isinstance(sd, dict) or not all(isinstance(v, torch.Tensor) for v in sd.values()):
        raise CheckpointError(f"{path}: not a VGN checkpoint (no state_dict of tensors found)")
    ref = ConvNet().state_dict()
    missing = sorted(set(ref) - set(sd))
    extra = sorted(set(sd) - set(ref))
    if missing or extra:
        raise CheckpointError(
            f"{path}: the weights do not fit VGN's ConvNet (missing keys {missing[:4]}, "
            f"unexpected keys {extra[:4]})"
        )
    for key, value in ref.items():
        if tuple(sd[key].shape) != tuple(value.shape):
            raise CheckpointError(
                f"{path}: parameter {key} has shape {tuple(sd[key].shape)}, expected {tuple(value.shape)}"
            )
        if not torch.all(torch.isfinite(sd[key])):
            raise CheckpointError(f"{path}: parameter {key} holds NaN or inf values")
    return sd


def _reason(exc: Exception) -> str:
    """What torch.load's failure says about the file, in words (for a text file or a
    truncated one it raises internal errors such as ``KeyError: 101``)."""
    text = str(exc)
    if isinstance(exc, KeyError | IndexError | EOFError) or not text:
        return "it is truncated or of another format"
    return text.splitlines()[0][:200]


def read_checkpoint(path: str | Path) -> tuple[dict[str, torch.Tensor], dict]:
    """Read a checkpoint file: ``(state_dict, metadata)``.

    Accepts this project's format (a dict with ``format == "vgn-checkpoint"``) and a bare
    state_dict of the original release. Raises :class:`CheckpointError` naming the file.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: checkpoint file not found")
    try:
        obj = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # truncated, not a torch file, unsafe pickle ...: none is a checkpoint
        raise CheckpointError(
            f"{path}: not a checkpoint file (PyTorch cannot read it: {_reason(exc)})"
        ) from exc
    if isinstance(obj, dict) and obj.get("format") == CHECKPOINT_FORMAT:
        version = obj.get("version")
        if version != CHECKPOINT_VERSION:
            raise CheckpointError(f"{path}: checkpoint format version {version} is not supported")
        if obj.get("architecture") != ARCHITECTURE:
            raise CheckpointError(f"{path}: architecture {obj.get('architecture')!r} is not {ARCHITECTURE!r}")
        sd = _check_state_dict(obj.get("state_dict"), path)
        meta = dict(obj.get("metadata") or {})
    else:
        sd = _check_state_dict(obj, path)
        meta = {"note": "bare state_dict (original release format)"}
    meta["sha256"] = file_sha256(path)
    meta["path"] = str(path)
    return sd, meta


def default_device() -> str:
    """``cuda`` when a GPU is present, else ``cpu``."""
    return "cuda" if torch.cuda.is_available() else "cpu"


def load_network(path: str | Path, device: str | torch.device = "cpu") -> ConvNet:
    """Load a checkpoint into a :class:`ConvNet` in eval mode; ``net.metadata`` holds its
    metadata (including ``sha256``). ``device="auto"`` picks CUDA when present."""
    if device == "auto":
        device = default_device()
    sd, meta = read_checkpoint(path)
    net = ConvNet()
    net.load_state_dict(sd, strict=True)
    net.eval()
    net.to(device)
    net.metadata = meta
    return net


def save_checkpoint(
    path: str | Path, net: ConvNet, metadata: dict | None = None, *, extra: dict | None = None
) -> None:
    """Write a checkpoint atomically (temp file + rename): the weights and ``metadata``
    (plain JSON-like values). ``extra`` (optimizer state etc.) is stored alongside."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    obj = {
        "format": CHECKPOINT_FORMAT,
        "version": CHECKPOINT_VERSION,
        "architecture": ARCHITECTURE,
        "state_dict": {k: v.detach().cpu().clone() for k, v in net.state_dict().items()},
        "metadata": dict(metadata or {}, saved_at=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())),
    }
    if extra:
        obj.update(extra)
    buf = io.BytesIO()
    torch.save(obj, buf)
    write_atomic(path, buf.getvalue())
