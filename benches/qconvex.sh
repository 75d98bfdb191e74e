#!/usr/bin/env bash
# Our hull against Debian's qconvex (Qhull) on the same files, in the same run.
# Usage: benches/qconvex.sh [RUNS]   (default 5; prints medians and ratios ours / qconvex)
# Installs qhull-bin if qconvex is missing. Both programs read the same rbox-format file and
# write a triangle mesh (qconvex `Qt i`: facets as input indices; chalk: OBJ of the hull's
# vertices and faces), so each ratio is whole-command time: parse + hull + write, median of RUNS.
# Ratios below 1 mean chalk is faster. Each output is then checked by `chalk check-hull`
# (qconvex's with --flip: `qconvex i` lists facets clockwise seen from outside).
set -euo pipefail
runs=${1:-5}
here=$(cd "$(dirname "$0")/.." && pwd)
if ! command -v qconvex >/dev/null; then
  echo "installing qhull-bin (qconvex, rbox)" >&2
  (apt-get install -y qhull-bin >/dev/null 2>&1 || { apt-get update >/dev/null 2>&1 && apt-get install -y qhull-bin >/dev/null 2>&1; }) \
    || sudo apt-get install -y qhull-bin >/dev/null
fi
cargo build --release --locked --manifest-path "$here/Cargo.toml" >&2
chalk="$here/target/release/chalk"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$chalk" points ball 1000000 >"$work/ball-1e6.txt"
"$chalk" points chalk-tip-rings 100000 >"$work/chalk-tip-rings-1e5.txt"
"$chalk" points sphere 100000 >"$work/sphere-1e5.txt"
"$chalk" points chalk-uniform 100000 >"$work/chalk-uniform-1e5.txt"
rbox 100000 s W1e-13 D3 >"$work/rbox-s-W1e-13-1e5.txt"

ms() { # median wall ms of "$@" over $runs runs
  local t=()
  for _ in $(seq "$runs"); do
    local s e
    s=$(date +%s%N)
    "$@" >/dev/null 2>&1 || true
    e=$(date +%s%N)
    t+=($(((e - s) / 1000000)))
  done
  printf '%s\n' "${t[@]}" | sort -n | sed -n "$(((runs + 1) / 2))p"
}
valid() { "$chalk" check-hull "$@" >"$work/check.txt" 2>&1 && echo valid || echo "INVALID ($(grep -o '^INVALID [a-z-]*' "$work/check.txt" | cut -d' ' -f2 | paste -sd, -))"; }

printf '| set | qconvex ms | qconvex hull | exact ms | exact / qconvex | exact hull | float ms | float / qconvex | float hull |\n|---|---|---|---|---|---|---|---|---|\n'
for f in "$work"/*.txt; do
  name=$(basename "$f" .txt)
  q=$(ms sh -c "qconvex Qt i <'$f' >'$work/q.i'")
  qv=$(valid "$f" "$work/q.i" --flip)
  e=$(ms "$chalk" hull "$f" --vertices hull -o "$work/e.obj")
  ev=$(valid "$f" "$work/e.obj")
  fl=$(ms "$chalk" hull "$f" --kernel float --vertices hull -o "$work/f.obj")
  if "$chalk" hull "$f" --kernel float --vertices hull -o "$work/f.obj" 2>/dev/null; then fv=$(valid "$f" "$work/f.obj"); else fv="FAILED (inconsistent)"; fi
  printf '| %s | %d | %s | %d | %.2f | %s | %d | %.2f | %s |\n' "$name" "$q" "$qv" "$e" "$(echo "$e / $q" | bc -l)" "$ev" "$fl" "$(echo "$fl / $q" | bc -l)" "$fv"
done
