#!/usr/bin/env bash
# A refactor's behaviour check: the same 10-round benchmarks (pile / blocks seed 1, packed /
# packed/train seed 2) and 2-shard generations (pile/train seed 5, packed/train seed 6) with a
# given `vgn` command, into OUT; compare two such folders with bench/compare_outputs.py.
#   usage: bench/behaviour_check.sh OUT [VGN_COMMAND=vgn]
set -euo pipefail
OUT=$1
VGN=${2:-vgn}
S=$(cd "$(dirname "$0")/../.." && pwd)/shared/vgn-data/urdfs
CK=$(cd "$(dirname "$0")/.." && pwd)/checkpoints/vgn_ours.pt
rm -rf "$OUT"; mkdir -p "$OUT"
$VGN benchmark --checkpoint "$CK" --scene pile --objects blocks --rounds 10 --seed 1 --out "$OUT/bench_pile" --no-progress
$VGN benchmark --checkpoint "$CK" --scene packed --objects "$S/packed/train" --rounds 10 --seed 2 --out "$OUT/bench_packed" --no-progress
$VGN generate --out "$OUT/gen_pile" --scene pile --objects "$S/pile/train" --grasps 960 --seed 5 --workers 1 --no-progress
$VGN generate --out "$OUT/gen_packed" --scene packed --objects "$S/packed/train" --grasps 960 --seed 6 --workers 1 --no-progress
