#!/usr/bin/env bash
# CPU of a writing run in the wear reading against the same scene in the physical reading
# (issue 31's budget: at most 3x), measured in the same call, the two commands in turn.
# Usage: benches/writing.sh [RUNS] [SCENE]   (default 5 runs, the built-in scene)
# Prints the median CPU seconds (user + system, GNU time) of `chalk trace` and `chalk run` in
# each reading and the ratios wear / physical, pair by pair. GNU time counts in 10 ms, so on the
# built-in scene (physical about 0.05 s) a ratio is good to about 20 %; `farm-bench --vs` is finer.
set -euo pipefail
runs=${1:-5}
scene=${2:-}
here=$(cd "$(dirname "$0")/.." && pwd)
cargo build --locked --release --manifest-path "$here/Cargo.toml" >/dev/null 2>&1
bin="$here/target/release/chalk"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cpu() { /usr/bin/time -f "%U %S" -o "$work/t" "$@" >/dev/null 2>"$work/err" || { cat "$work/err" >&2; exit 1; }; awk '{print $1 + $2}' "$work/t"; }
median() { sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
for what in trace run; do
  : >"$work/wear" ; : >"$work/phys"; : >"$work/ratio"
  for _ in $(seq "$runs"); do
    if [ "$what" = trace ]; then
      w=$(cpu "$bin" trace $scene); p=$(cpu "$bin" trace $scene --reading physical)
    else
      rm -rf "$work/w" "$work/p"
      w=$(cpu "$bin" run $scene --out "$work/w"); p=$(cpu "$bin" run $scene --reading physical --out "$work/p")
    fi
    echo "$w" >>"$work/wear"; echo "$p" >>"$work/phys"; awk -v a="$w" -v b="$p" 'BEGIN {print a / b}' >>"$work/ratio"
  done
  printf 'chalk %-5s wear %.3f s  physical %.3f s  wear / physical %.2f (median of %d pairs)\n' \
    "$what" "$(median <"$work/wear")" "$(median <"$work/phys")" "$(median <"$work/ratio")" "$runs"
done
