"""Which arithmetic the network runs fastest in on this CPU: bf16 autocast with channels_last_3d,
or plain fp32.

bf16 pays only where the CPU has bf16 instructions (AVX512_BF16, AMX): there it was about 4x
faster than fp32. Without them oneDNN emulates it: 2.5-3x slower on a Xeon with AVX-512F but no
bf16 (issue 31), and about 85x slower on an AVX2-only EPYC measured here on 2026-12-16 (26 s
against 0.31 s per 40³ forward pass, one thread). So the choice is made from the machine:
``VGN_PRECISION`` (``fp32``, ``bf16`` or ``auto``) forces it; otherwise fp32 where oneDNN
reports no bf16 support, and else a short measurement of both on a small grid, once per
process. ``bench/bench_planning.py`` measures both paths on a real scan.
"""

from __future__ import annotations

import os
import time
from functools import lru_cache
from typing import Literal, cast

import torch

__all__ = ["Precision", "PRECISIONS", "cpu_precision", "bf16_supported"]

Precision = Literal["fp32", "bf16"]
PRECISIONS: tuple[str, ...] = ("fp32", "bf16")


def bf16_supported() -> bool:
    """Whether oneDNN runs bf16 on this CPU without emulating it in software (its own check)."""
    try:
        return bool(torch.ops.mkldnn._is_mkldnn_bf16_supported())
    except (AttributeError, RuntimeError):
        return False


def _measure(bf16: bool, repeats: int = 3) -> float:
    """Seconds for the convolution that costs the network most (its three heads folded onto
    the 20³ grid: 16 -> 48 channels, 3³, channels_last_3d), in fp32 or bf16 autocast."""
    conv = torch.nn.Conv3d(16, 48, 3, padding=1).eval()
    x = torch.rand(1, 16, 20, 20, 20).contiguous(memory_format=torch.channels_last_3d)
    times = []
    with torch.no_grad(), torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
        for _ in range(repeats + 1):  # the first pass warms up
            t = time.perf_counter()
            conv(x)
            times.append(time.perf_counter() - t)
    return min(times[1:])


@lru_cache(maxsize=1)
def cpu_precision() -> Precision:
    """The precision the network runs in on this CPU (see the module)."""
    forced = os.environ.get("VGN_PRECISION", "auto").strip().lower()
    if forced in PRECISIONS:
        return cast(Precision, forced)
    if not bf16_supported():
        return "fp32"
    return "bf16" if _measure(True) < _measure(False) else "fp32"
