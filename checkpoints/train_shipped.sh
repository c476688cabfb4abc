#!/usr/bin/env bash
# Retrain the shipped checkpoint from the fourteen datasets of its model card (made by
# make_data.sh, make_data_b.sh, make_data_v2.sh a|b and make_data_sparse.sh a|b);
# checkpoints/bench_shipped.sh then benchmarks it beside the original.
#   usage: checkpoints/train_shipped.sh [ROOT=~/.cache/vgn/data] [EPOCHS=70] [OUT=checkpoints/vgn_ours.pt]
# The shipped file was trained on exactly the shard counts below (the order of the
# directories matters too: it fixes the split and the shuffling). With other counts the
# script still trains, but says that the result is not the shipped checkpoint.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=${1:-$HOME/.cache/vgn/data}
EPOCHS=${2:-70}
OUT=${3:-checkpoints/vgn_ours.pt}
shipped=(pile_train:190 pile_train_b:166 packed_train:91 packed_train_b:80 blocks:90 everyday_pile:80
         v2_pile_train_a:50 v2_pile_train_b:49 v2_packed_train_a:25 v2_packed_train_b:20 v2_blocks_a:20
         v2_everyday_b:20 sp_pile_train_a:100 sp_blocks_b:100)
dirs=()
same=1
for entry in "${shipped[@]}"; do
  d=${entry%%:*}
  want=${entry##*:}
  if [ ! -d "$ROOT/$d/shards" ]; then
    echo "train_shipped: $ROOT/$d is missing: run its make_data script first" >&2
    exit 2
  fi
  have=$(find "$ROOT/$d/shards" -maxdepth 1 -name '*.npz' | wc -l)
  if [ "$have" != "$want" ]; then
    echo "train_shipped: $d has $have shards, the shipped checkpoint used $want" >&2
    same=0
  fi
  dirs+=("$ROOT/$d")
done
[ "$same" = 1 ] || echo "train_shipped: training anyway; the result will differ from the shipped checkpoint" >&2
.venv/bin/vgn train --data "${dirs[@]}" --out "$OUT" --epochs "$EPOCHS" --lr 1e-3 --batch-size 4 --seed 0 --balance dataset --threads 2
