#!/usr/bin/env python3
"""Compares two campaign records.csv files row by row (matched on id and method).

Usage: scripts/compare_records.py BEFORE/records.csv AFTER/records.csv

Prints how many rows differ and in which columns, whether any success verdict or any peak ratio's side of
1 changed, and the largest relative change of the peak ratios on successful rows. Exit status 1 if a
success verdict changed. Standard library only.
"""
import csv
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
    if cols_b != cols_a or before.keys() != after.keys():
        sys.exit("the two files do not have the same columns and rows")
    differing, per_col, flips, crossings, ok_rel = 0, {}, [], 0, 0.0
    for key, b in before.items():
        a = after[key]
        cols = [c for c in cols_b if b[c] != a[c]]
        if not cols:
            continue
        differing += 1
        for c in cols:
            per_col[c] = per_col.get(c, 0) + 1
        if b["success"] != a["success"]:
            flips.append((key, b["success"], a["success"]))
        for c in ("peak_velocity_ratio", "peak_acceleration_ratio"):
            x, y = float(b[c]), float(a[c])
            crossings += (x <= 1.0) != (y <= 1.0)
            if b["success"] == "true" and x != y:
                ok_rel = max(ok_rel, abs(x - y) / abs(x))
    print(f"{len(before)} rows, {differing} differ")
    for c, n in sorted(per_col.items()):
        print(f"  {c}: {n} rows")
    print(f"success verdicts changed: {len(flips)}")
    for f in flips[:20]:
        print(f"  {f}")
    print(f"peak ratios crossing 1: {crossings}")
    print(f"largest relative change of a peak ratio on a successful row: {ok_rel:.3e}")
    sys.exit(1 if flips else 0)


if __name__ == "__main__":
    main()
