"""Compare checkpoints on the validation scenes that ``vgn train`` holds out.

Same split (by scene, ``--val-fraction``, ``--seed``) and the same loss as training, so the
rows are comparable with the logged curves; fp32 unless ``--bf16``. The positive weight is
that of the training split.

    python bench/compare_val.py --data DIR [DIR ...] --checkpoint A.pt [B.pt ...]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import table  # noqa: E402

from vgn.network import load_network  # noqa: E402
from vgn.train import class_balance, evaluate, load_scenes, split_scenes  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", nargs="+", required=True)
    ap.add_argument("--checkpoint", nargs="+", required=True)
    ap.add_argument("--val-fraction", type=float, default=0.1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--width-weight", type=float, default=0.01)
    ap.add_argument("--bf16", action="store_true")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    tr, val = split_scenes(load_scenes(args.data), args.val_fraction, args.seed)
    _, _, pos_weight = class_balance(tr)
    n_val = sum(len(s.label) for s in val)
    rows = [("checkpoint", "loss", "acc@0.5", "prec@0.9", "rec@0.9", "rot err (deg)")]
    for ck in args.checkpoint:
        m = evaluate(load_network(ck), val, torch.device("cpu"), pos_weight=pos_weight,
                     width_weight=args.width_weight, bf16=args.bf16)
        rows.append((ck, f"{m['val_loss']:.3f}", f"{m['val_accuracy@0.5']:.3f}", f"{m['val_precision@0.9']:.3f}",
                     f"{m['val_recall@0.9']:.3f}", f"{m['val_rot_err_deg']:.1f}"))
    table(f"validation: {len(val)} scenes, {n_val} labels (positive weight {pos_weight:.2f})", rows)


if __name__ == "__main__":
    main()
