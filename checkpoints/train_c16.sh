#!/usr/bin/env bash
# Candidate c16: c15 (shipped at 5060ae0, trained from scratch by this project) trained on
# packed/train scenes (../shared/data's two packed datasets and packed_train_s63) and the
# pile/train scenes of pile_train_s71, made by make_data_v3.sh / vgn generate (procedure 3).
#   usage: checkpoints/train_c16.sh [ROOT] [OUT] [EPOCHS]   (defaults ~/.cache/vgn/data, runs/c16.pt, 10)
# (a relative ROOT, OUT or $C15 is taken from the repository root; $VGN replaces .venv/bin/vgn)
# (the environment's S61, S62, S63, S71 change the shard counts below: for a toy run only)
# It trains on a view of the first shards of each directory, as many as listed below (the
# directories grow: their generation resumes), in this order (the order fixes the split).
# A directory with fewer shards is an error naming the file. It starts from c15 as shipped
# (git show 5060ae0:checkpoints/vgn_ours.pt, checked by its sha256), or from the file $C15 names.
set -euo pipefail
cd "$(dirname "$0")/.."
source checkpoints/train_lib.sh
ROOT=${1:-$HOME/.cache/vgn/data}
OUT=${2:-runs/c16.pt}
EPOCHS=${3:-10}
SHARED_DATA=$(cd .. && pwd)/shared/data
used=("$SHARED_DATA/packed_train_s61:${S61:-239}" "$SHARED_DATA/packed_train_s62:${S62:-246}"
      "$ROOT/packed_train_s63:${S63:-50}" "$ROOT/pile_train_s71:${S71:-37}")
fine_tune_c15 train_c16 "" "$OUT" "$EPOCHS" "${used[@]}"
