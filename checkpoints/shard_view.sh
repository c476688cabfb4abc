# Sourced by the train_*.sh scripts: a training view of a dataset's first shards.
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
