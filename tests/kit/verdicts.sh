#!/usr/bin/env bash
# [conformance.kit] over the whole suite: the kit's Python runner and `chalk conformance` give the
# same verdict (status, first divergence's step, quantity and entity) on every row, against
# `chalk trace` and against two corrupting wrappers (one drops a trace's last line, one changes
# a count and a time), in trajectory mode and, for the honest one, in step mode with batches.
# tests/it/kit.rs checks the same on a subset inside `cargo test`; this runs the release build
# over everything (about a minute). Usage: tests/kit/verdicts.sh [CHALK]
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
chalk=${1:-"$here/target/release/chalk"}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$chalk" conformance --export "$work/kit" >/dev/null
cat >"$work/short.sh" <<SH
#!/bin/sh
"$chalk" trace "\$1" | sed '\$d'
SH
cat >"$work/edit.sh" <<SH
#!/bin/sh
"$chalk" trace "\$1" | sed 's/"corrections":\([0-9]\)/"corrections":9\1/; s/"t":0.1,/"t":0.1000001,/'
SH
chmod +x "$work/short.sh" "$work/edit.sh"
same() {
  python3 - "$1" "$2" <<'PY'
import json, sys
def rows(p):
    out = []
    for r in json.load(open(p))["rows"]:
        d = r["first_divergence"]
        out.append((r["scene"], r["reading"], r["status"], None if d is None else (d["step"], d["field"], d["entity"])))
    return out
a, b = rows(sys.argv[1]), rows(sys.argv[2])
bad = [(x, y) for x, y in zip(a, b) if x != y]
if len(a) != len(b) or bad or not a:
    sys.exit(f"verdicts differ ({len(a)} rows against {len(b)}): {bad[:5]}")
print(f"{len(a)} rows, the same verdicts; statuses {sorted(set(x[2] for x in a))}")
PY
}
run() {
  local name=$1 impl=$2
  shift 2
  "$chalk" conformance --impl "$impl" --out "$work/$name-chalk" "$@" >/dev/null || true
  python3 "$work/kit/run.py" --impl "$impl" --out "$work/$name-kit" "$@" >/dev/null || true
  printf '%s: ' "$name"
  same "$work/$name-chalk/report.json" "$work/$name-kit/report.json"
}
run honest "$chalk trace"
run short "$work/short.sh"
run edit "$work/edit.sh"
run honest-step "$chalk trace" --mode step --batch
