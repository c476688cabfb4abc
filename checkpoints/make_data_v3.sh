#!/usr/bin/env bash
# Data of labelling procedure 3 (vgn.data.generate.LABELLING_VERSION) beside ../shared/data, for
# the next checkpoint: packed/train first (the held-out packed rows are where the shipped
# checkpoint is behind), then pile/train, round-robin in chunks so that a run stopped at
# any time holds a mix; re-running resumes (a shard's content depends only on the seed and
# its index). Seeds 61 and 62 are taken by ../shared/data's packed datasets.
#   usage: checkpoints/make_data_v3.sh [ROOT=~/.cache/vgn/data] [CHUNK=2400] [ROUNDS=100]
set -euo pipefail
ROOT=${1:-$HOME/.cache/vgn/data}
CHUNK=${2:-2400}
ROUNDS=${3:-100}
SHARED=$(cd "$(dirname "$0")/../.." && pwd)/shared/vgn-data/urdfs
VGN=${VGN:-vgn}
for k in $(seq 1 "$ROUNDS"); do
  n=$((k * CHUNK))
  $VGN generate --out "$ROOT/packed_train_s63" --scene packed --objects "$SHARED/packed/train" --grasps $((2 * n)) --seed 63 --workers 1 --no-progress
  $VGN generate --out "$ROOT/pile_train_s71" --scene pile --objects "$SHARED/pile/train" --grasps "$n" --seed 71 --workers 1 --no-progress
done
