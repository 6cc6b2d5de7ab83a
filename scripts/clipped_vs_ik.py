#!/usr/bin/env python3
"""The paper SAS against the plain IK on the lines whose first window is clipped, by the width of the
minimum in samples (docs/sas.md, "Fifth round").

Usage: clipped_vs_ik.py RECORDS.csv [MORE.csv ...]

The records must hold the `paper` and `bypass` methods (the plain IK with continuity, no orientation
change) for the same lines, e.g. `wristpass campaign --methods bypass --preset v5 --ignore-position-limits
--out DIR`. A line's first window is clipped when s* - d_a < 0 (records.csv's `s_star` and
`activation_distance` of the paper SAS). The half-width of its first minimum is estimated from the records
as w = min_abs_q5 / q5_slope, and compared with the path's travel in one 2 ms sample at the line's speed,
v*T. Per half-decade of w/(v*T): the lines where the plain IK passes and the paper SAS fails ("IK only"),
the other way round ("SAS only"), and the rest. Python standard library only.

Use records of a preset that plans clipped windows (v1-v5): with v6 a line's first plan (`theta`,
`activation_distance`) can be a later singular point's. `min_abs_q5` is the smallest |q5| of the whole
segment, so on a line whose later minimum is deeper, w is an estimate of the wrong point's width.
"""
import collections
import math
import sys

import records

SAMPLE_TIME = 0.002


def number(text):
    try:
        return float(text)
    except ValueError:
        return math.nan


def main(paths):
    rows = records.by_method(paths, ("paper", "bypass"))
    paper, bypass = rows["paper"], rows["bypass"]
    if not paper or not bypass:
        sys.exit("need `paper` and `bypass` records: run `wristpass campaign --methods bypass ...`")
    bins = collections.defaultdict(collections.Counter)
    for i, r in paper.items():
        b = bypass.get(i)
        if b is None or not number(r["s_star"]) - number(r["activation_distance"]) < 0:
            continue
        slope = abs(number(r["q5_slope"]))
        ratio = number(r["min_abs_q5"]) / slope / (number(r["speed"]) * SAMPLE_TIME) if slope > 0 else math.nan
        if ratio == 0:
            key = -math.inf
        elif math.isnan(ratio):
            key = math.nan
        else:
            key = math.floor(2 * math.log10(ratio)) / 2
        sas, ik = r["success"] == "true", b["success"] == "true"
        bins[key]["IK only" if ik and not sas else "SAS only" if sas and not ik else "same"] += 1
    print("| w/(v*T) | clipped lines | IK only | SAS only | same |")
    print("|---|---|---|---|---|")
    total = collections.Counter()
    for key in sorted(bins, key=lambda k: (math.isnan(k), k)):
        c = bins[key]
        label = "0 (crossing)" if key == -math.inf else "unknown" if math.isnan(key) else f"[{10**key:.3g}, {10**(key + 0.5):.3g})"
        print(f"| {label} | {sum(c.values())} | {c['IK only']} | {c['SAS only']} | {c['same']} |")
        # A width the records cannot give (no slope) is in neither total.
        side = "unknown" if math.isnan(key) else "below 1" if key < 0 else "1 and up"
        total[(side, "IK only")] += c["IK only"]
        total[(side, "SAS only")] += c["SAS only"]
    for side in ("below 1", "1 and up", "unknown"):
        print(f"w/(v*T) {side}: IK only {total[(side, 'IK only')]}, SAS only {total[(side, 'SAS only')]}")


if __name__ == "__main__":
    main(sys.argv[1:])
