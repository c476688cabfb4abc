#!/usr/bin/env bash
# The quality gate of the shipped checkpoint (bench/gate.py): our clutter-removal benchmark
# (5 objects, eps 0.9, strategy random, 6 views, ROUNDS rounds) on the train rows (blocks,
# pile/train, packed/train from ../shared) and the held-out rows (everyday/test and
# random/test, as pile and as packed), seeds 11-13, for CKPT and the original checkpoint,
# each with the detection defaults and with the original post-processing, and the antipodal
# baseline; then the table and the verdict. Resumes: runs already in OUT with the same
# checkpoint and settings are read.
#   usage: checkpoints/bench_shipped.sh [CKPT=checkpoints/vgn_ours.pt] [OUT=runs/gate] [WORKERS=2] [SEEDS="11 12 13"] [ROUNDS=50]
set -euo pipefail
cd "$(dirname "$0")/.."
CKPT=${1:-checkpoints/vgn_ours.pt}
OUT=${2:-runs/gate}
WORKERS=${3:-2}
SEEDS=${4:-11 12 13}
ROUNDS=${5:-50}
# shellcheck disable=SC2086
.venv/bin/python bench/gate.py --checkpoint "$CKPT" --out "$OUT" --workers "$WORKERS" --seeds $SEEDS --rounds "$ROUNDS"
