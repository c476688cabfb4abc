#!/usr/bin/env bash
# Piles and packed scenes of random/train objects (pybullet_data's procedural objects outside
# random/test's ids; vgn.sim.objects), labelling procedure 3, for candidate c17: the gate's
# weakest held-out rows are random/test's. Both datasets at once, one worker (core) each;
# re-running resumes (a shard's content depends only on the seed and its index). Stop it at
# any time (kill the process group); a stopped shard is redone on the next run.
#   usage: checkpoints/make_data_random.sh [ROOT=~/.cache/vgn/data] [LABELS=400000]
set -euo pipefail
ROOT=${1:-$HOME/.cache/vgn/data}
LABELS=${2:-400000}
VGN=${VGN:-vgn}
$VGN generate --out "$ROOT/random_pile_s81" --scene pile --objects random/train --grasps "$LABELS" --seed 81 --workers 1 --no-progress &
pile=$!
$VGN generate --out "$ROOT/random_packed_s82" --scene packed --objects random/train --grasps "$LABELS" --seed 82 --workers 1 --no-progress &
packed=$!
wait "$pile"  # each one's exit status, so that a failed generation fails the script
wait "$packed"
