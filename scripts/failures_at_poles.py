#!/usr/bin/env python3
"""Failures of one method per Table II cell, split into the vertical lines (elevation ±90°) and the others.

Usage: scripts/failures_at_poles.py RECORDS_CSV [METHOD]   (METHOD: paper (default), predictive, ...)

The protocol's direction grid repeats the vertical direction at each pole for all 37 azimuths
(docs/campaign.md), so one vertical line that fails counts 37 times in its cell (about 0.3 points of a
d > 0 cell). Prints, per offset d and speed, the failures in % of the cell's trajectories: vertical / other.
Python standard library only.
"""
import collections
import csv
import sys


def main(argv):
    if len(argv) < 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    method = argv[2] if len(argv) > 2 else "paper"
    total = collections.Counter()
    failed = collections.Counter()
    with open(argv[1], newline="") as f:
        for r in csv.DictReader(f):
            if r["method"] != method:
                continue
            cell = (float(r["offset_mm"]), float(r["speed"]))
            total[cell] += 1
            if r["success"] != "true":
                failed[cell + (abs(float(r["elevation_deg"])) == 90.0,)] += 1
    print("d (mm)  v (m/s)  failed %: vertical / other lines")
    for d, v in sorted(total):
        n = total[(d, v)]
        print(f"{d:6g}  {v:7g}  {100 * failed[(d, v, True)] / n:6.2f} / {100 * failed[(d, v, False)] / n:6.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
