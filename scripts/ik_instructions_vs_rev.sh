#!/usr/bin/env bash
# Instruction counts of the IK (callgrind, deterministic under any load) of this checkout against another
# revision, and whether both give the same results bit for bit.
#
# Both sides run this checkout's `examples/ik_calls.rs` (with `benches/common/`, copied into the other
# revision's sources, exported by `git archive`; the repository is not changed) on their own library:
#   - `all`, `near`: `inverse_matrix` / `inverse_near_matrix` on the kinematics bench's poses (ABB, KUKA);
#   - `fig10`: `inverse_near_matrix` along the Fig. 10 line, hinted by the previous solution;
#   - `rs-opw-all`, `rs-opw-near`: rs-opw-kinematics' `inverse` / `inverse_continuing` on the bench's poses
#     (this checkout only: the same for both);
#   - `checksum`: the hash of every output bit over 200 000 varied inputs (no callgrind).
# It prints, per mode, the instructions per call inside the solver (callgrind_annotate, inclusive) and the
# output hashes of both sides.
# Usage: scripts/ik_instructions_vs_rev.sh [REV] [CALLS] [WORKDIR]   (REV default main, CALLS 100000)
set -euo pipefail
cd "$(dirname "$0")/.."
rev="${1:-main}"
calls="${2:-100000}"
work="${3:-$(mktemp -d)}"
mkdir -p "$work/src"
git archive "$rev" | tar -x -C "$work/src"
mkdir -p "$work/src/crates/wristpass/examples" "$work/src/crates/wristpass/benches"
cp crates/wristpass/examples/ik_calls.rs "$work/src/crates/wristpass/examples/"
cp -r crates/wristpass/benches/common "$work/src/crates/wristpass/benches/"

example() { # $1 = source dir, $2 = target dir, $3 = lock flag → the ik_calls executable
  (cd "$1" && CARGO_TARGET_DIR="$2" cargo build --release -p wristpass --example ik_calls "$3" \
    --message-format=json) |
    python3 -c 'import json,sys
for l in sys.stdin:
    m=json.loads(l)
    if m.get("reason")=="compiler-artifact" and m["target"]["name"]=="ik_calls" and m.get("executable"):
        print(m["executable"])'
}
# Separate target dirs: the two sides' artifacts have the same names (the first run of a new WORKDIR
# builds the other revision's dependencies once).
cp "$(example "$PWD" "${CARGO_TARGET_DIR:-$PWD/target}" --locked)" "$work/ik_calls.mine"
cp "$(example "$work/src" "$work/target" --offline)" "$work/ik_calls.base"

# Instructions per call of the solver entry point `$3` in mode `$2` of binary `$1`. callgrind_annotate lists
# a function once in total and once more per source file its inlined code comes from (f64.rs, math.rs, …):
# the largest of those counts is the function's inclusive total.
count() {
  valgrind --tool=callgrind --callgrind-out-file="$work/cg.out" "$1" "$2" "$calls" > "$work/hash" 2> /dev/null
  per_call=$(callgrind_annotate --inclusive=yes "$work/cg.out" 2> /dev/null |
    awk -v f="$3" -v n="$calls" 'index($0, f) && $1 ~ /^[0-9,]+$/ {gsub(",", "", $1); if ($1 + 0 > m) m = $1 + 0}
      END {if (m > 0) printf "%.0f", m / n}')
  echo "$per_call instructions/call; $(cat "$work/hash")"
}
for mode in all near fig10; do
  fn=$([ "$mode" = all ] && echo "Robot>::inverse_matrix " || echo "Robot>::inverse_near_matrix ")
  echo "== $mode, $rev:  $(count "$work/ik_calls.base" $mode "$fn")"
  echo "== $mode, this:  $(count "$work/ik_calls.mine" $mode "$fn")"
done
echo "== rs-opw-all:   $(count "$work/ik_calls.mine" rs-opw-all "as rs_opw_kinematics::kinematic_traits::Kinematics>::inverse ")"
echo "== rs-opw-near:  $(count "$work/ik_calls.mine" rs-opw-near "Kinematics>::inverse_continuing ")"
echo "== checksum, $rev: $("$work/ik_calls.base" checksum 200000)"
echo "== checksum, this: $("$work/ik_calls.mine" checksum 200000)"
