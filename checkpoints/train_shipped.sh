#!/usr/bin/env bash
# Retrain the shipped checkpoint from the datasets made by checkpoints/make_data.sh (and
# make_data_b.sh); checkpoints/bench_shipped.sh then benchmarks it beside the original.
#   usage: checkpoints/train_shipped.sh [ROOT=~/.cache/vgn/data] [EPOCHS=70]
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=${1:-$HOME/.cache/vgn/data}
EPOCHS=${2:-70}
dirs=()
for d in pile_train packed_train blocks pile_train_b packed_train_b everyday_pile; do
  [ -d "$ROOT/$d/shards" ] && dirs+=("$ROOT/$d")
done
.venv/bin/vgn train --data "${dirs[@]}" --out checkpoints/vgn_ours.pt --epochs "$EPOCHS" --lr 1e-3 --batch-size 4 --seed 0 --balance global
