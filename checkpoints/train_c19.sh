#!/usr/bin/env bash
# Candidate c19 (issue 40): one network for one noisy side view and for six views, trained from
# scratch on ../shared's datasets (their scenes without a held-out object of
# scenes/splits/original_family.json; vgn train drops the others) seen again from other cameras
# at training time (vgn train --views: the generator's random 1-6 views, GIGA's side view, one
# view on the upper hemisphere; the Dex-Net noise on half the renders; 3 renders a scene).
#   usage: checkpoints/train_c19.sh [OUT=runs/c19.pt] [EPOCHS=30] [CACHE=~/.cache/vgn/renders]
# (a relative OUT is taken from the repository root; $VGN replaces .venv/bin/vgn). The renders
# are kept in CACHE (16 kB each): a second run of the same mix reads them (6,322 renders; 29 minutes on two
# workers of a loaded 2-core machine on 2026-12-22). It trains on a view of the first shards of
# each directory, as many as listed below (all they had on 2026-12-22), in this order.
set -euo pipefail
cd "$(dirname "$0")/.."
source checkpoints/train_lib.sh
OUT=${1:-runs/c19.pt}
EPOCHS=${2:-30}
CACHE=${3:-$HOME/.cache/vgn/renders}
SHARED=$(realpath -m ../shared/data)
used=("$SHARED/fit_pile_s111:294" "$SHARED/packed_train_s61:239" "$SHARED/packed_train_s62:246"
      "$SHARED/pile_train_s91:99")
VIEW=$(mktemp -d -t vgn_c19_data.XXXXXX)
trap 'rm -rf "$VIEW"' EXIT
view_datasets "$VIEW" train_c19 "../shared/data holds them" "${used[@]}"
mkdir -p "$(dirname "$OUT")"
"${VGN:-.venv/bin/vgn}" train --data "${dirs[@]}" --out "$OUT" --epochs "$EPOCHS" --lr 1e-3 --batch-size 4 \
  --seed 0 --balance objects --positive-scale pile=1.5 --threads 2 \
  --views random=0.35,side=0.4,sphere=0.25 --noise-share 0.5 --render-variants 3 --render-workers 2 \
  --render-cache "$CACHE"
