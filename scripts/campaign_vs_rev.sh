#!/usr/bin/env bash
# Campaign throughput of this checkout against another revision (or binary), measured in one script:
# the same `wristpass campaign` command is run by both binaries, alternating, ROUNDS times each, so that
# both see the same machine load; prints every wall time, the medians, their ratio (base / this) and
# whether the two records.csv are byte for byte identical.
#
# Usage: scripts/campaign_vs_rev.sh BASE [CAMPAIGN ARGS...]
#   BASE: a git revision (exported with `git archive` and built with `cargo build --release --offline`
#         in WORKDIR, the repository is not changed) or the path of a `wristpass` executable.
#   CAMPAIGN ARGS: passed to both sides after `campaign --out DIR -q` (default: none, the full default
#         campaign: 211 152 trajectories).
# Environment:
#   BASE_ARGS / THIS_ARGS: extra arguments of one side only, e.g. THIS_ARGS="--preset v1
#         --ignore-position-limits" to run this version with the settings an older binary has by default;
#   ROUNDS (default 2); WORKDIR (default: a new temporary directory);
#   CALLGRIND=1: run each side once under `valgrind --tool=callgrind` instead and compare instruction
#         counts (deterministic, usable on a loaded machine; use a small subsample, e.g. `--poses 6
#         --limit-lines 10 --threads 1`).
# This side is `target/release/wristpass` of this checkout (built here with `cargo build --release -p
# wristpass-cli`).
set -euo pipefail
cd "$(dirname "$0")/.."
base="${1:?usage: scripts/campaign_vs_rev.sh BASE [CAMPAIGN ARGS...]}"
shift
work="${WORKDIR:-$(mktemp -d)}"
rounds="${ROUNDS:-2}"
mkdir -p "$work"
cargo build --release -p wristpass-cli --locked -q
this_bin="${CARGO_TARGET_DIR:-$PWD/target}/release/wristpass"
if [ -x "$base" ] && [ -f "$base" ]; then
  base_bin="$(realpath "$base")"
else
  mkdir -p "$work/src"
  git archive "$base" | tar -x -C "$work/src"
  (cd "$work/src" && CARGO_TARGET_DIR="$work/target" cargo build --release -p wristpass-cli --offline -q)
  base_bin="$work/target/release/wristpass"
fi
read -r -a base_extra <<< "${BASE_ARGS:-}"
read -r -a this_extra <<< "${THIS_ARGS:-}"

run() { # $1 = side, $2 = output dir; the command line of that side
  local side="$1" out="$2"
  shift 2
  rm -rf "$out"
  if [ "$side" = base ]; then
    "$base_bin" campaign --out "$out" -q "$@" "${base_extra[@]}"
  else
    "$this_bin" campaign --out "$out" -q "$@" "${this_extra[@]}"
  fi
}
args=("$@")
echo "base: $base_bin ${BASE_ARGS:-}"
echo "this: $this_bin ${THIS_ARGS:-}"
echo "command: wristpass campaign --out DIR -q ${args[*]:-}"
echo "load: $(uptime)"

if [ "${CALLGRIND:-0}" = 1 ]; then
  declare -A ir
  for side in base this; do
    out="$work/$side"
    rm -rf "$out"
    if [ "$side" = base ]; then bin="$base_bin"; extra=("${base_extra[@]}"); else bin="$this_bin"; extra=("${this_extra[@]}"); fi
    valgrind --tool=callgrind --callgrind-out-file="$work/$side.callgrind" \
      "$bin" campaign --out "$out" -q "${args[@]}" "${extra[@]}" > "$work/$side.log" 2> "$work/$side.valgrind"
    ir[$side]=$(awk '/^(summary|totals):/ {print $2; exit}' "$work/$side.callgrind")
    echo "== $side: ${ir[$side]} instructions (callgrind_annotate $work/$side.callgrind)"
  done
  python3 -c "import sys; b,t=map(int,sys.argv[1:]); print(f'instructions base / this: {b/t:.3f}')" "${ir[base]}" "${ir[this]}"
else
  declare -a tb tt
  for round in $(seq 1 "$rounds"); do
    for side in base this; do
      t0=$(date +%s.%N)
      run "$side" "$work/$side" "${args[@]}" > "$work/$side.log"
      t1=$(date +%s.%N)
      w=$(python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.2f}')" "$t0" "$t1")
      if [ "$side" = base ]; then tb+=("$w"); else tt+=("$w"); fi
      echo "== round $round, $side: ${w} s wall"
    done
  done
  python3 - "${#tb[@]}" "${tb[@]}" "${tt[@]}" <<'PY'
import statistics, sys
n = int(sys.argv[1]); b = [float(x) for x in sys.argv[2:2 + n]]; t = [float(x) for x in sys.argv[2 + n:]]
mb, mt = statistics.median(b), statistics.median(t)
print(f"median wall: base {mb:.2f} s, this {mt:.2f} s; base / this = {mb / mt:.2f}x")
PY
fi
if cmp -s "$work/base/records.csv" "$work/this/records.csv"; then
  echo "records.csv: identical"
elif python3 - "$work/base/records.csv" "$work/this/records.csv" <<'PY'
# Identical but for columns one side appends (e.g. a newer version's extra columns at the end)?
import csv, sys
a, b = (list(csv.reader(open(f, newline=""))) for f in sys.argv[1:3])
n = min(len(a[0]), len(b[0]))
same = len(a) == len(b) and all(x[:n] == y[:n] for x, y in zip(a, b))
if same:
    extra = (a[0] if len(a[0]) > n else b[0])[n:]
    print(f"records.csv: identical in the {n} columns both have (only one side has: {', '.join(extra) or 'none'})")
sys.exit(0 if same else 1)
PY
then
  :
else
  echo "records.csv: differ (expected when the two sides run different settings)"
fi
echo "load: $(uptime)"
