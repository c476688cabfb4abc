#!/usr/bin/env bash
# The second data worker of the shipped checkpoint (run beside make_data.sh, one per core):
# more pile/train and packed/train scenes with other seeds, and piles of our everyday objects.
#   usage: checkpoints/make_data_b.sh [ROOT=~/.cache/vgn/data] [CHUNK=2400] [ROUNDS=100]
# These datasets were made by labelling procedure 1 (vgn.data.generate.LABELLING_VERSION): to
# resume or regenerate them exactly, run this script from commit c8ad03e. New data:
# checkpoints/make_data_v2.sh.
set -euo pipefail
ROOT=${1:-$HOME/.cache/vgn/data}
CHUNK=${2:-2400}
ROUNDS=${3:-100}
SHARED=$(cd "$(dirname "$0")/../.." && pwd)/shared/vgn-data/urdfs
VGN=${VGN:-vgn}
# The shipped data was rendered with PyBullet's EGL plugin (the default renderer until the
# ray-casting one): keep it, so that resumed runs append shards made the same way.
export VGN_RENDERER=${VGN_RENDERER:-egl}
for k in $(seq 1 "$ROUNDS"); do
  n=$((k * CHUNK))
  $VGN generate --out "$ROOT/pile_train_b" --scene pile --objects "$SHARED/pile/train" --grasps $((2 * n)) --seed 21 --workers 1 --no-progress
  $VGN generate --out "$ROOT/everyday_pile" --scene pile --objects everyday/train --grasps "$n" --seed 24 --workers 1 --no-progress
  $VGN generate --out "$ROOT/packed_train_b" --scene packed --objects "$SHARED/packed/train" --grasps "$n" --seed 22 --workers 1 --no-progress
done
