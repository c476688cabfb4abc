#!/usr/bin/env bash
# The quality gate of the shipped checkpoint (bench/gate.py): our clutter-removal benchmark
# (5 objects, eps 0.9, strategy random, 6 views) on blocks, pile/train and packed/train (100
# rounds) and on our held-out everyday/test objects (50 rounds), seeds 1 and 2, for CKPT and,
# when ../shared has it, for the original checkpoint through the same harness; then the table
# and the verdict. Resumes: runs already in OUT with the same checkpoint and settings are read.
#   usage: checkpoints/bench_shipped.sh [CKPT=checkpoints/vgn_ours.pt] [OUT=runs/gate] [WORKERS=2] [SEEDS="1 2"]
set -euo pipefail
cd "$(dirname "$0")/.."
CKPT=${1:-checkpoints/vgn_ours.pt}
OUT=${2:-runs/gate}
WORKERS=${3:-2}
SEEDS=${4:-1 2}
# shellcheck disable=SC2086
.venv/bin/python bench/gate.py --checkpoint "$CKPT" --out "$OUT" --workers "$WORKERS" --seeds $SEEDS
