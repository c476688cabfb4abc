#!/usr/bin/env bash
# Data of labelling procedure 2 (vgn.data.generate.LABELLING_VERSION), for the next checkpoint.
# One worker per core: WORKER a or b (other seeds). Round-robin over pile/train, packed/train
# and piles of blocks (a) or of our everyday/train objects (b) in chunks, so a run stopped at any time holds a balanced mix; re-running
# resumes (a shard's content depends only on the seed and its index).
#   usage: checkpoints/make_data_v2.sh WORKER [ROOT=~/.cache/vgn/data] [CHUNK=2400] [ROUNDS=100]
set -euo pipefail
WORKER=${1:?usage: make_data_v2.sh a|b [ROOT] [CHUNK] [ROUNDS]}
ROOT=${2:-$HOME/.cache/vgn/data}
CHUNK=${3:-2400}
ROUNDS=${4:-100}
case "$WORKER" in
  a) S=31; THIRD=blocks ;;
  b) S=41; THIRD=everyday/train ;;
  *) echo "WORKER must be a or b" >&2; exit 2 ;;
esac
SHARED=$(cd "$(dirname "$0")/../.." && pwd)/shared/vgn-data/urdfs
VGN=${VGN:-vgn}
for k in $(seq 1 "$ROUNDS"); do
  n=$((k * CHUNK))
  $VGN generate --out "$ROOT/v2_pile_train_$WORKER" --scene pile --objects "$SHARED/pile/train" --grasps $((2 * n)) --seed "$S" --workers 1 --no-progress
  $VGN generate --out "$ROOT/v2_packed_train_$WORKER" --scene packed --objects "$SHARED/packed/train" --grasps "$n" --seed $((S + 1)) --workers 1 --no-progress
  $VGN generate --out "$ROOT/v2_${THIRD%%/*}_$WORKER" --scene pile --objects "$THIRD" --grasps "$n" --seed $((S + 2)) --workers 1 --no-progress
done
