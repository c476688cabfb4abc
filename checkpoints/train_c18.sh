#!/usr/bin/env bash
# Candidate c18 (issue 33): trained from scratch, the first candidate that has seen none of the
# held-out fifth of the original family (vgn train drops every scene that holds one of them;
# scenes/splits/original_family.json): ../shared's packed/train and pile/train datasets and this
# project's fit_pile_s101 (make_data_fit.sh's piles of original/pile/fit), with c15's recipe.
#   usage: checkpoints/train_c18.sh [ROOT=~/.cache/vgn/data] [OUT=runs/c18.pt] [EPOCHS=20]
# (a relative ROOT or OUT is taken from the repository root; $VGN replaces .venv/bin/vgn)
# It trains on a view of the first shards of each directory, as many as listed below (the
# shards each had when generation was stopped for training), in this order (the order fixes
# the split). A directory with fewer shards is an error naming the file.
set -euo pipefail
cd "$(dirname "$0")/.."
source checkpoints/train_lib.sh
ROOT=$(realpath -m "${1:-$HOME/.cache/vgn/data}")
OUT=${2:-runs/c18.pt}
EPOCHS=${3:-20}
SHARED=$(realpath -m ../shared/data)
used=("$SHARED/packed_train_s61:239" "$SHARED/packed_train_s62:246" "$SHARED/pile_train_s91:99"
      "$ROOT/fit_pile_s101:${S101:-94}")
VIEW=$(mktemp -d -t vgn_c18_data.XXXXXX)
trap 'rm -rf "$VIEW"' EXIT
view_datasets "$VIEW" train_c18 "make_data_fit.sh makes it; ../shared/data holds the others" "${used[@]}"
mkdir -p "$(dirname "$OUT")"
"${VGN:-.venv/bin/vgn}" train --data "${dirs[@]}" --out "$OUT" --epochs "$EPOCHS" --lr 1e-3 --batch-size 4 \
  --seed 0 --balance objects --positive-scale pile=1.5 --threads 2
