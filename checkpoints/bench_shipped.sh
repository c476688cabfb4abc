#!/usr/bin/env bash
# The quality gate of the shipped checkpoint: our clutter-removal benchmark (5 objects,
# eps 0.9, strategy random, 6 views, seed 1) on blocks, pile/train and packed/train (100
# rounds) and on our held-out everyday/test objects (50 rounds), for CKPT and, when
# ../shared has it, for the original checkpoint through the same harness.
#   usage: checkpoints/bench_shipped.sh [CKPT=checkpoints/vgn_ours.pt] [OUT=runs/gate] [WORKERS=2]
set -euo pipefail
cd "$(dirname "$0")/.."
CKPT=${1:-checkpoints/vgn_ours.pt}
OUT=${2:-runs/gate}
WORKERS=${3:-2}
SHARED=$(cd .. && pwd)/shared
VGN=${VGN:-.venv/bin/vgn}
run() {  # tag checkpoint
  local S=$SHARED/vgn-data/urdfs
  $VGN benchmark --checkpoint "$2" --scene pile --objects "$S/blocks" --rounds 100 --seed 1 --workers "$WORKERS" --out "$OUT/$1_blocks" --no-progress --no-save-attempts
  $VGN benchmark --checkpoint "$2" --scene pile --objects "$S/pile/train" --rounds 100 --seed 1 --workers "$WORKERS" --out "$OUT/$1_pile" --no-progress --no-save-attempts
  $VGN benchmark --checkpoint "$2" --scene packed --objects "$S/packed/train" --rounds 100 --seed 1 --workers "$WORKERS" --out "$OUT/$1_packed" --no-progress --no-save-attempts
  $VGN benchmark --checkpoint "$2" --scene pile --objects everyday/test --rounds 50 --seed 1 --workers "$WORKERS" --out "$OUT/$1_everyday" --no-progress --no-save-attempts
}
run ours "$CKPT"
if [ -f "$SHARED/reference/vgn_conv.pth" ]; then run reference "$SHARED/reference/vgn_conv.pth"; fi
