#!/usr/bin/env python
"""Replay every attempt of benchmark runs from their records and count those that reproduce
(the same outcome, the finger gap at the close within 1 mm: vgn.replay). Records of version 3
and later should all reproduce; older ones (executed from the simulator as the scan left it)
are the baseline.
    usage: python bench/replay_check.py RUN_DIR [RUN_DIR ...] [--show N]
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from vgn.replay import replay_run  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--show", type=int, default=5, help="print this many differing attempts per run")
    args = ap.parse_args(argv)
    for run in args.runs:
        reps = replay_run(run)
        ok = [r for r in reps if r.reproduced]
        versions = Counter(r.attempt.record_version for r in reps)
        outcome = sum(r.same_outcome for r in reps)
        print(f"{run}: {len(ok)} of {len(reps)} attempts reproduced ({100 * len(ok) / max(1, len(reps)):.1f} %), "
              f"same outcome {outcome}; record versions {dict(sorted(versions.items()))}")  # fmt: skip
        for r in [r for r in reps if not r.reproduced][: args.show]:
            print(f"  round {r.attempt.round}, attempt {r.attempt.attempt}: {r.describe()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
