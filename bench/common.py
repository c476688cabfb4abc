"""Helpers for the benchmarks: medians of repeated timings, and a table printer."""

from __future__ import annotations

import time

import numpy as np


def timeit(fn, n: int = 20, warmup: int = 2) -> np.ndarray:
    for _ in range(warmup):
        fn()
    out = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        out.append((time.perf_counter() - t) * 1000)
    return np.asarray(out)


def table(title: str, rows: list[tuple]) -> None:
    print(f"\n{title}")
    w = max(len(str(r[0])) for r in rows)
    for r in rows:
        print(f"  {str(r[0]):<{w}}  " + "  ".join(str(x) for x in r[1:]))
