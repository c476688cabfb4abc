#!/usr/bin/env bash
# Candidate c17: c15 (shipped at 5060ae0, trained from scratch by this project) trained on
# piles and packed scenes of random/train objects (make_data_random.sh), on more pile/train
# piles (pile_train_s71) and on packed/train scenes (packed_train_s63), all procedure 3, so
# that pile scenes stay the larger share (c16's were 6.5 %; model card, "Candidate c17").
#   usage: checkpoints/train_c17.sh [ROOT] [OUT] [EPOCHS]   (defaults ~/.cache/vgn/data, runs/c17.pt, 10)
# (a relative ROOT, OUT or $C15 is taken from the repository root; $VGN replaces .venv/bin/vgn)
# (the environment's S63, S71, S81, S82 change the shard counts below: for a toy run only)
# It trains on a view of the first shards of each directory, as many as listed below (the
# directories grow: their generation resumes), in this order (the order fixes the split).
# A directory with fewer shards is an error naming the file. It starts from c15 as shipped
# (git show 5060ae0:checkpoints/vgn_ours.pt, checked by its sha256), or from the file $C15 names.
set -euo pipefail
cd "$(dirname "$0")/.."
source checkpoints/train_lib.sh
ROOT=$(realpath -m "${1:-$HOME/.cache/vgn/data}")
OUT=${2:-runs/c17.pt}
EPOCHS=${3:-10}
used=("$ROOT/pile_train_s71:${S71:-153}" "$ROOT/random_pile_s81:${S81:-308}" "$ROOT/random_packed_s82:${S82:-233}"
      "$ROOT/packed_train_s63:${S63:-50}")
fine_tune_c15 train_c17 "make_data_random.sh / make_data_v3.sh make it" "$OUT" "$EPOCHS" "${used[@]}"
