#!/usr/bin/env bash
# Retrain c15 from scratch, the weights the shipped checkpoint (c17, train_c17.sh) starts from,
# on the fourteen datasets of its model card (made by make_data.sh, make_data_b.sh,
# make_data_v2.sh a|b and make_data_sparse.sh a|b); `C15=runs/c15.pt checkpoints/train_c17.sh`
# then trains c17 from it (model card, "Training").
#   usage: checkpoints/train_shipped.sh [ROOT=~/.cache/vgn/data] [EPOCHS=70] [OUT=runs/c15.pt]
# (a relative ROOT or OUT is taken from the repository root; $VGN replaces .venv/bin/vgn)
# c15 was trained on the first shards of each directory, as many as listed
# below, in this order (the order fixes the split and the shuffling). The datasets may have
# grown since (their scripts resume): the script trains on a view of those first shards
# (symbolic links in a temporary folder), so the result is c15 whatever has been added. A
# directory with fewer shards is an error.
set -euo pipefail
cd "$(dirname "$0")/.."
source checkpoints/train_lib.sh
ROOT=${1:-$HOME/.cache/vgn/data}
EPOCHS=${2:-70}
OUT=${3:-runs/c15.pt}
shipped=(pile_train:190 pile_train_b:166 packed_train:91 packed_train_b:80 blocks:90 everyday_pile:80
         v2_pile_train_a:50 v2_pile_train_b:49 v2_packed_train_a:25 v2_packed_train_b:20 v2_blocks_a:20
         v2_everyday_b:20 sp_pile_train_a:100 sp_blocks_b:100)
VIEW=$(mktemp -d -t vgn_ours_data.XXXXXX)
trap 'rm -rf "$VIEW"' EXIT
view_datasets "$VIEW" train_shipped "run its make_data script first" "${shipped[@]/#/"$ROOT"/}"
"${VGN:-.venv/bin/vgn}" train --data "${dirs[@]}" --out "$OUT" --epochs "$EPOCHS" --lr 1e-3 --batch-size 4 --seed 0 --balance objects --positive-scale pile=1.5 --threads 2 --no-exclude-heldout  # c15: made before the split
