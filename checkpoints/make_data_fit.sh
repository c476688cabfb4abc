#!/usr/bin/env bash
# Piles and packed scenes of the original family without its held-out fifth (original/pile/fit,
# original/packed/fit; scenes/splits/original_family.json, issue 33), labelling procedure 3, for
# the candidates trained from scratch after the split. Both datasets at once, one worker (core)
# each; re-running resumes (a shard's content depends only on the seed and its index). Stop it at
# any time (kill the process group); a stopped shard is redone on the next run.
#   usage: checkpoints/make_data_fit.sh [ROOT=~/.cache/vgn/data] [LABELS=2000000]
set -euo pipefail
ROOT=${1:-$HOME/.cache/vgn/data}
LABELS=${2:-2000000}
VGN=${VGN:-vgn}
$VGN generate --out "$ROOT/fit_pile_s101" --scene pile --objects original/pile/fit --grasps "$LABELS" --seed 101 --workers 1 --no-progress &
pile=$!
$VGN generate --out "$ROOT/fit_packed_s102" --scene packed --objects original/packed/fit --grasps "$LABELS" --seed 102 --workers 1 --no-progress &
packed=$!
wait "$pile"  # each one's exit status, so that a failed generation fails the script
wait "$packed"
