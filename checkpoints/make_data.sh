#!/usr/bin/env bash
# Regenerate the training data of the shipped checkpoint (see checkpoints/README.md).
# Round-robin over the three datasets in chunks, so that a run stopped at any time holds a
# balanced mix; re-running resumes (shards that exist are skipped; shard content depends
# only on the seed and the shard index).
#   usage: checkpoints/make_data.sh [ROOT=~/.cache/vgn/data] [CHUNK=2400] [ROUNDS=100] [WORKERS=1]
# These datasets were made by labelling procedure 1 (vgn.data.generate.LABELLING_VERSION): to
# resume or regenerate them exactly, run this script from commit c8ad03e. New data:
# checkpoints/make_data_v2.sh.
set -euo pipefail
ROOT=${1:-$HOME/.cache/vgn/data}
CHUNK=${2:-2400}
ROUNDS=${3:-100}
WORKERS=${4:-1}
SHARED=$(cd "$(dirname "$0")/../.." && pwd)/shared/vgn-data/urdfs
VGN=${VGN:-vgn}
# The shipped data was rendered with PyBullet's EGL plugin (the default renderer until the
# ray-casting one): keep it, so that resumed runs append shards made the same way.
export VGN_RENDERER=${VGN_RENDERER:-egl}
for k in $(seq 1 "$ROUNDS"); do
  n=$((k * CHUNK))
  $VGN generate --out "$ROOT/pile_train" --scene pile --objects "$SHARED/pile/train" --grasps $((2 * n)) --seed 11 --workers "$WORKERS" --no-progress
  $VGN generate --out "$ROOT/packed_train" --scene packed --objects "$SHARED/packed/train" --grasps "$n" --seed 12 --workers "$WORKERS" --no-progress
  $VGN generate --out "$ROOT/blocks" --scene pile --objects blocks --grasps "$n" --seed 13 --workers "$WORKERS" --no-progress
done
