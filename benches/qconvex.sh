#!/usr/bin/env bash
# Our exact hull against Debian's qconvex (Qhull) on the same files, in the same run.
# Usage: benches/qconvex.sh [RUNS]   (default 5; medians over RUNS, ratios ours / qconvex)
# Installs qhull-bin if qconvex is missing. Three ratios per set, each ours over Qhull's:
#   in-process: the hull's CPU time after input. Ours: the `cpu` of `chalk hull`'s summary line
#     (this thread's CPU time around the library call, parse and write excluded); Qhull's:
#     `CPU seconds to compute hull (after input)` of `qconvex Qt Ts`. CPU, not wall, time, so
#     that a busy machine charges neither side for the other programs it runs.
#   whole process: wall time of `chalk hull FILE --vertices hull -o OUT --force` (the OUT of
#     the run before replaced) against
#     `qconvex Qt i <FILE >OUT` (parse, hull, write).
#   memory: maximum resident set size of those two commands (`/usr/bin/time -v`).
# Ratios below 1 mean chalk is faster or smaller. Each output is checked by `chalk check-hull`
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
chalk="${CARGO_TARGET_DIR:-$here/target}/release/chalk"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$chalk" points ball 1000000 >"$work/ball-1e6.txt"
"$chalk" points sphere 100000 >"$work/sphere-1e5.txt"
"$chalk" points chalk-tip-rings 100000 >"$work/chalk-tip-rings-1e5.txt"
"$chalk" points chalk-uniform 100000 >"$work/chalk-uniform-1e5.txt"
rbox 100000 s D3 >"$work/rbox-s-1e5.txt"
rbox 100000 s W1e-13 D3 >"$work/rbox-s-W1e-13-1e5.txt"

median() { sort -g | sed -n "$(((runs + 1) / 2))p"; }
ratio() { echo "$1 / $2" | bc -l | xargs printf '%.2f'; }
valid() { "$chalk" check-hull "$@" >"$work/check.txt" 2>&1 && echo valid || echo "INVALID"; }

printf '| set | qhull cpu ms | ours cpu ms | in-process | qconvex wall ms | ours wall ms | whole process | qconvex MiB | ours MiB | memory | ours valid | qconvex valid |\n'
printf '|---|---|---|---|---|---|---|---|---|---|---|---|\n'
for f in "$work"/*.txt; do
  name=$(basename "$f" .txt)
  : >"$work/q_cpu" ; : >"$work/e_cpu" ; : >"$work/q_wall" ; : >"$work/e_wall" ; : >"$work/q_rss" ; : >"$work/e_rss"
  for _ in $(seq "$runs"); do
    # in-process, Qhull's own statistic (ms)
    qconvex Qt Ts <"$f" 2>&1 | sed -n 's/.*CPU seconds to compute hull (after input): *//p' | awk '{print $1 * 1000}' >>"$work/q_cpu"
    # whole process and memory, qconvex
    s=$(date +%s%N)
    /usr/bin/time -v -o "$work/tq" sh -c "qconvex Qt i <'$f' >'$work/q.i'"
    e=$(date +%s%N)
    echo $(((e - s) / 1000000)) >>"$work/q_wall"
    sed -n 's/.*Maximum resident set size (kbytes): //p' "$work/tq" >>"$work/q_rss"
    # ours: one command gives all three
    s=$(date +%s%N)
    /usr/bin/time -v -o "$work/te" "$chalk" hull "$f" --vertices hull -o "$work/e.obj" --force 2>"$work/e.err"
    e=$(date +%s%N)
    echo $(((e - s) / 1000000)) >>"$work/e_wall"
    sed -n 's/.*(cpu \([0-9.]*\) ms).*/\1/p' "$work/e.err" >>"$work/e_cpu"
    sed -n 's/.*Maximum resident set size (kbytes): //p' "$work/te" >>"$work/e_rss"
  done
  qc=$(median <"$work/q_cpu"); ec=$(median <"$work/e_cpu")
  qw=$(median <"$work/q_wall"); ew=$(median <"$work/e_wall")
  qr=$(median <"$work/q_rss"); er=$(median <"$work/e_rss")
  printf '| %s | %.1f | %.1f | %s | %d | %d | %s | %.0f | %.0f | %s | %s | %s |\n' "$name" "$qc" "$ec" "$(ratio "$ec" "$qc")" "$qw" "$ew" "$(ratio "$ew" "$qw")" \
    "$(echo "$qr / 1024" | bc -l)" "$(echo "$er / 1024" | bc -l)" "$(ratio "$er" "$qr")" "$(valid "$f" "$work/e.obj")" "$(valid "$f" "$work/q.i" --flip)"
done
