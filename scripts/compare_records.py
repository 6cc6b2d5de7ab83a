#!/usr/bin/env python3
"""Compares two campaign records.csv files row by row (matched on id and method).

Usage: scripts/compare_records.py BEFORE/records.csv AFTER/records.csv

Compares the columns both files have (a column only one of them has, e.g. one added since, is named and
not compared). Prints how many rows differ and in which columns, whether any success verdict or any peak ratio's side of
1 changed, and the largest relative change of the peak ratios on successful rows; then, per method and
file, the distribution of the look-ahead's simulated samples (`lookahead_samples`: p50, p90, p99, max,
nearest rank), the mean orientation deviation of the successful rows and the false positives (predicted
manageable, then failed). Exit status 1 if a success verdict changed. Standard library only.
"""
import csv
import math
import sys


def load(path):
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        return {(r["id"], r["method"]): r for r in reader}, reader.fieldnames


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    before, cols_b = load(sys.argv[1])
    after, cols_a = load(sys.argv[2])
    if before.keys() != after.keys():
        sys.exit("the two files do not have the same rows")
    common = [c for c in cols_b if c in cols_a]
    for name, cols, other in (("BEFORE", cols_b, cols_a), ("AFTER", cols_a, cols_b)):
        only = [c for c in cols if c not in other]
        if only:
            print(f"columns only in {name} (not compared): {', '.join(only)}")
    differing, per_col, flips, crossings, ok_rel = 0, {}, [], 0, 0.0
    for key, b in before.items():
        a = after[key]
        cols = [c for c in common if b[c] != a[c]]
        if not cols:
            continue
        differing += 1
        for c in cols:
            per_col[c] = per_col.get(c, 0) + 1
        if b["success"] != a["success"]:
            flips.append((key, b["success"], a["success"]))
        for c in ("peak_velocity_ratio", "peak_acceleration_ratio"):
            x, y = float(b[c]), float(a[c])
            # The strict criterion's threshold (docs/campaign.md): a ratio up to 1 + 1e-9 passes.
            crossings += (x <= 1.0 + 1e-9) != (y <= 1.0 + 1e-9)
            if b["success"] == "true" and x != y:
                ok_rel = max(ok_rel, abs(x - y) / abs(x) if x != 0 else math.inf)
    print(f"{len(before)} rows, {differing} differ")
    for c, n in sorted(per_col.items()):
        print(f"  {c}: {n} rows")
    print(f"success verdicts changed: {len(flips)}")
    for f in flips[:20]:
        print(f"  {f}")
    print(f"peak ratios crossing 1: {crossings}")
    print(f"largest relative change of a peak ratio on a successful row: {ok_rel:.3e}")
    for method in sorted({key[1] for key in before}):
        for name, rows in (("before", before), ("after", after)):
            summarise(method, name, [r for key, r in rows.items() if key[1] == method])
    sys.exit(1 if flips else 0)


def summarise(method, name, rows):
    """One line per method and file: look-ahead samples, mean deviation, false positives."""
    samples = sorted(int(r["lookahead_samples"]) for r in rows)
    rank = lambda q: samples[max(1, math.ceil(q * len(samples))) - 1]
    ok = [float(r["max_deviation"]) for r in rows if r["success"] == "true"]
    fp = sum(r["predicted_manageable"] == "true" and r["success"] != "true" for r in rows)
    print(
        f"{method} {name}: samples p50 {rank(0.5)} p90 {rank(0.9)} p99 {rank(0.99)} max {samples[-1]}"
        f" mean {sum(samples) / len(samples):.0f}; successes {len(ok)}/{len(rows)}, mean max_deviation"
        f" {sum(ok) / max(len(ok), 1):.4f} rad; false positives {fp}"
    )


if __name__ == "__main__":
    main()
