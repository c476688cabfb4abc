"""Compare checkpoints on the validation scenes that ``vgn train`` holds out.

Same split (by scene, ``--val-fraction``, ``--seed``) and the same loss as training, so the
rows are comparable with the logged curves; fp32 unless ``--bf16``. The positive weights are
those of the training split (``--balance`` as in ``vgn train``), so with a ``--val-fraction``
near 1 the loss column rests on a few scenes' weights; the ``--reliability`` tables use the
validation labels' own ratio and do not depend on it.

    python bench/compare_val.py --data DIR [DIR ...] --checkpoint A.pt [B.pt ...]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch
from scipy.stats import rankdata

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import table  # noqa: E402

from vgn.network import load_network  # noqa: E402
from vgn.train import BALANCE_MODES, dataset_weights, evaluate, load_scenes, split_scenes  # noqa: E402

RECALLS = (0.4, 0.5, 0.6, 0.7)


def roc_auc(q: np.ndarray, y: np.ndarray) -> float:
    """Probability that a random positive is scored above a random negative (ties count half)."""
    ranks = rankdata(q)  # tied scores share their mean rank
    pos = y > 0.5
    n_pos, n_neg = int(pos.sum()), int((~pos).sum())
    return float((ranks[pos].sum() - n_pos * (n_pos + 1) / 2) / max(n_pos * n_neg, 1))


def precision_at_recall(q: np.ndarray, y: np.ndarray, recalls) -> list[float]:
    """Raw precision of the highest-scored labels that hold each share of the positives."""
    order = np.argsort(-q, kind="stable")
    tp = np.cumsum(y[order] > 0.5)
    n_pos = max(int(tp[-1]) if len(tp) else 0, 1)
    out = []
    for r in recalls:
        k = int(np.searchsorted(tp, np.ceil(r * n_pos)))
        out.append(float(tp[min(k, len(tp) - 1)] / (k + 1)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", nargs="+", required=True)
    ap.add_argument("--checkpoint", nargs="+", required=True)
    ap.add_argument("--val-fraction", type=float, default=0.1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--width-weight", type=float, default=0.01)
    ap.add_argument("--bf16", action="store_true")
    ap.add_argument(
        "--balance",
        choices=BALANCE_MODES,
        default="dataset",
        help="positive weights of the loss, as vgn train --balance (from the training split)",
    )
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument(
        "--reliability",
        action="store_true",
        help="also tabulate, per band of predicted quality, the positive share of the "
        "labels there, weighted as in training (what a calibrated quality would equal)",
    )
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    tr, val = split_scenes(load_scenes(args.data), args.val_fraction, args.seed)
    pos_weight = dataset_weights(tr, args.balance)
    n_val = sum(len(s.label) for s in val)
    rows = [("checkpoint", "loss", "acc@0.5", "prec@0.9", "rec@0.9", "rot err (deg)")]
    bands = [0.0, 0.5, 0.7, 0.8, 0.85, 0.9, 0.95, 1.0001]
    rel = [("checkpoint", *[f"[{a:.2f}, {min(b, 1.0):.2f})" for a, b in zip(bands[:-1], bands[1:])])]
    ranking = [("checkpoint", "ROC AUC", *[f"precision at recall {r:.2f}" for r in RECALLS])]
    for ck in args.checkpoint:
        m = evaluate(
            load_network(ck),
            val,
            torch.device("cpu"),
            pos_weight=pos_weight,
            width_weight=args.width_weight,
            bf16_channels_last=args.bf16,
            keep_predictions=args.reliability,
        )
        if args.reliability:
            q, y = m["predictions"]
            w_val = float((y < 0.5).sum()) / max(float((y > 0.5).sum()), 1.0)
            ranking.append(
                (ck, f"{roc_auc(q, y):.3f}", *[f"{p:.3f}" for p in precision_at_recall(q, y, RECALLS)])
            )
            cells = []
            for a, b in zip(bands[:-1], bands[1:]):
                sel = (q >= a) & (q < b)
                pos, neg = float(y[sel].sum()), float(sel.sum() - y[sel].sum())
                share = pos * w_val / max(pos * w_val + neg, 1e-9)
                cells.append(f"{share:.2f} (n={int(sel.sum())})" if sel.any() else "-")
            rel.append((ck, *cells))
        rows.append(
            (
                ck,
                f"{m['val_loss']:.3f}",
                f"{m['val_accuracy@0.5']:.3f}",
                f"{m['val_precision@0.9']:.3f}",
                f"{m['val_recall@0.9']:.3f}",
                f"{m['val_rot_err_deg']:.1f}",
            )
        )
    weights = ", ".join(f"{Path(k).name} {v:.2f}" for k, v in pos_weight.items())
    table(f"validation: {len(val)} scenes, {n_val} labels (positive weights {weights})", rows)
    if args.reliability:
        table(
            "positive share of the labels per band of predicted quality, positives weighted by "
            "n_neg / n_pos of these labels (a quality calibrated to a balanced set equals it)",
            rel,
        )
        table("ranking (independent of calibration)", ranking)


if __name__ == "__main__":
    main()
