# Sourced by the train_*.sh scripts: a training view of datasets' first shards, and the weights
# a fine-tuned candidate starts from.
#
# link_shards VIEW DIR N WHO [HINT]: copy DIR's manifest.json and link its shards 0..N-1 into
# VIEW/<name of DIR>/, and print that folder. A dataset without its manifest, or with fewer
# than N shards, is an error naming the file (prefixed by WHO; HINT follows a missing dataset).
link_shards() {
  local view=$1 want=$3 who=$4 hint=${5:-} d name i f
  d=$(realpath -m "$2")
  name=$(basename "$d")
  if [ ! -f "$d/manifest.json" ]; then
    echo "$who: $d is missing${hint:+: $hint}" >&2
    return 2
  fi
  mkdir -p "$view/$name/shards"
  cp "$d/manifest.json" "$view/$name/"
  for ((i = 0; i < want; i++)); do
    f=$(printf '%s/shards/shard_%06d.npz' "$d" "$i")
    if [ ! -f "$f" ]; then
      echo "$who: $f is missing: it uses shards 0-$((want - 1)) of $name" >&2
      return 2
    fi
    ln -s "$f" "$view/$name/shards/"
  done
  echo "$view/$name"
}

# These return 2 on an error; the train_*.sh call them under `set -e`, outside `if` and `||`, so
# that an error stops the script.
#
# view_datasets VIEW WHO HINT DIR:N ...: link_shards for each DIR:N (DIR may contain ':' only
# before its last one), in the order given (the order fixes the split); the views' folders go
# into the array `dirs`, for `vgn train --data "${dirs[@]}"`.
view_datasets() {
  local view=$1 who=$2 hint=$3 entry
  shift 3
  dirs=()
  for entry in "$@"; do
    dirs+=("$(link_shards "$view" "${entry%:*}" "${entry##*:}" "$who" "$hint")")
  done
}

# c15_weights DIR WHO: write c15, the checkpoint candidates c16 and c17 start from (trained from
# scratch by this project, shipped at commit 5060ae0), to DIR/c15.pt and print that path;
# exit 2 if git cannot give it or its sha256 is not c15's.
C15_COMMIT=5060ae06967ca829e2192e1a5c0bb41a78a5cc17
C15_SHA256=28eb7e4a7a100b4012d8ce2f8c7f0d9575f5320621d0ec290d3e2d769b43bb63
c15_weights() {
  local out=$1/c15.pt who=$2
  if ! git show "$C15_COMMIT:checkpoints/vgn_ours.pt" > "$out"; then
    echo "$who: cannot read c15 (git show ${C15_COMMIT:0:7}:checkpoints/vgn_ours.pt): run it in a clone with history" >&2
    return 2
  fi
  if [ "$(sha256sum "$out" | cut -d' ' -f1)" != "$C15_SHA256" ]; then
    echo "$who: ${C15_COMMIT:0:7}:checkpoints/vgn_ours.pt is not c15 (sha256 differs)" >&2
    return 2
  fi
  echo "$out"
}

# fine_tune_c15 WHO HINT OUT EPOCHS DIR:N ...: the candidates' training (c16, c17): `vgn train`
# ($VGN, default .venv/bin/vgn) from c15 ($C15, or c15_weights) on a view of the first N shards
# of each DIR, in the order given, for EPOCHS epochs, into OUT; the view goes when the script ends.
fine_tune_c15() {
  local who=$1 hint=$2 out=$3 epochs=$4 view init
  shift 4
  view=$(mktemp -d -t "vgn_${who}_data.XXXXXX")
  # shellcheck disable=SC2064  # the folder's name now: $view is local
  trap "rm -rf '$view'" EXIT
  view_datasets "$view" "$who" "$hint" "$@"
  init=${C15:-$(c15_weights "$view" "$who")}
  mkdir -p "$(dirname "$out")"
  "${VGN:-.venv/bin/vgn}" train --data "${dirs[@]}" --out "$out" --init "$init" --epochs "$epochs" \
    --lr 2e-4 --batch-size 4 --seed 0 --balance objects --positive-scale pile=1.5 --threads 2 \
    --no-exclude-heldout  # c16 and c17 were trained before the held-out split (issue 33)
}
