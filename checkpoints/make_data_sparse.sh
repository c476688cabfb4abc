#!/usr/bin/env bash
# Sparse piles (1 to 3 objects, uniform): the scenes a clutter-removal round ends in, which
# the original's Poisson(4) + 1 draws rarely (1.8 % of its scenes hold one object). Same
# labelling procedure as make_data_v2.sh. One worker per core: WORKER a (pile/train) or
# b (blocks). Re-running resumes; a shard's content depends only on the seed and its index.
#   usage: checkpoints/make_data_sparse.sh WORKER [ROOT=~/.cache/vgn/data] [GRASPS=48000]
set -euo pipefail
WORKER=${1:?usage: make_data_sparse.sh a|b [ROOT] [GRASPS]}
ROOT=${2:-$HOME/.cache/vgn/data}
GRASPS=${3:-48000}
SHARED=$(cd "$(dirname "$0")/../.." && pwd)/shared/vgn-data/urdfs
VGN=${VGN:-vgn}
case "$WORKER" in
  a) $VGN generate --out "$ROOT/sp_pile_train_a" --scene pile --objects "$SHARED/pile/train" --object-count 1-3 \
       --grasps "$GRASPS" --seed 51 --workers 1 --no-progress ;;
  b) $VGN generate --out "$ROOT/sp_blocks_b" --scene pile --objects blocks --object-count 1-3 \
       --grasps "$GRASPS" --seed 52 --workers 1 --no-progress ;;
  *) echo "WORKER must be a or b" >&2; exit 2 ;;
esac
