#!/usr/bin/env bash
# Speed of this checkout against another revision (default: main), measured in one script, alternating
# runs so that both see the same machine load:
#   - `Sas::step` tail latency (benches/step_latency.rs), twice each;
#   - the IK criterion benches (benches/kinematics.rs, groups ik_all and ik_near), once each.
# The revision is exported with `git archive` (the repository is not changed); this checkout's benchmark
# sources are copied into it, so both sides run the same benchmark code on their own library.
# Usage: scripts/speed_vs_rev.sh [REV] [WORKDIR]   (WORKDIR default: a new temporary directory)
# For a branch, REV is usually where it left main: scripts/speed_vs_rev.sh "$(git merge-base HEAD main)"
set -euo pipefail
cd "$(dirname "$0")/.."
rev="${1:-main}"
work="${2:-$(mktemp -d)}"
mkdir -p "$work/src"
git archive "$rev" | tar -x -C "$work/src"
cp -r crates/wristpass/benches/. "$work/src/crates/wristpass/benches/"
if ! grep -q step_latency "$work/src/crates/wristpass/Cargo.toml"; then
  cat >> "$work/src/crates/wristpass/Cargo.toml" <<'TOML'

[[bench]]
name = "step_latency"
harness = false

[target.'cfg(target_os = "linux")'.dev-dependencies]
libc = "0.2"
TOML
fi

bench_bins() { # $1 = source dir, $2 = target dir, $3 = lock flag → the kinematics and step_latency executables
  (cd "$1" && CARGO_TARGET_DIR="$2" cargo bench -p wristpass --no-run "$3" --message-format=json) |
    python3 -c 'import json,sys
for l in sys.stdin:
    m=json.loads(l)
    if m.get("reason")=="compiler-artifact" and m["target"]["name"] in ("kinematics","step_latency") and m.get("executable"):
        print(m["target"]["name"], m["executable"])'
}
declare -A base mine
while read -r n e; do base[$n]="$e"; done < <(bench_bins "$work/src" "$work/target" --offline) # its lock may lack libc
while read -r n e; do mine[$n]="$e"; done < <(bench_bins "$PWD" "${CARGO_TARGET_DIR:-$PWD/target}" --locked)

echo "load: $(uptime)"
for round in 1 2; do
  for side in base mine; do
    if [ "$side" = base ]; then exe="${base[step_latency]}"; else exe="${mine[step_latency]}"; fi
    echo "== step_latency, $side ($rev = base), round $round"
    "$exe" --bench | tail -n 4
  done
done
for side in base mine; do
  if [ "$side" = base ]; then exe="${base[kinematics]}"; else exe="${mine[kinematics]}"; fi
  echo "== kinematics ik_all / ik_near, $side (median per 64 poses)"
  "$exe" --bench ik_ --warm-up-time 1 --measurement-time 3 --noplot 2>&1 |
    awk '/change:/ {skip = 1; next}
         /time:/ {if (skip) skip = 0; else print ($1 == "time:" ? name : $1), $(NF-3), $(NF-2); next}
         NF == 1 {name = $1}'
done
echo "load: $(uptime)"
