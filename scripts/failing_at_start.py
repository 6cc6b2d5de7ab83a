#!/usr/bin/env python3
"""Lines whose nominal path fails at its first checked samples, per (offset, speed) cell.

Usage: failing_at_start.py RECORDS.csv [MORE.csv ...]

The records must hold the `bypass` method (the plain IK with continuity, no orientation change) and may
hold `predictive`, from one or more `records.csv` files of `wristpass campaign` (e.g. one run with
`--methods bypass` and one with `--methods predictive`, same settings). A line "fails at the start" when
the plain IK's first failure is at sample 3 or earlier: the strict checker's first acceleration is that
of samples 0-2, so such a line's nominal path is already infeasible where the SAS has had at most one
sample to act. The last column counts those that the predictive SAS fails as well (docs/sas.md, "Fourth
round"): lines that no plan of the paper's SAS is likely to save.
"""
import collections
import sys

import records


def main(paths):
    rows = records.by_method(paths, ("bypass", "predictive"))
    bypass, predictive = rows["bypass"], rows["predictive"]
    if not bypass:
        sys.exit("no `bypass` records: run `wristpass campaign --methods bypass ...`")
    lines, at_start, also_predictive = collections.Counter(), collections.Counter(), collections.Counter()
    for i, b in bypass.items():
        cell = (float(b["offset_mm"]), float(b["speed"]))
        lines[cell] += 1
        # No failure sample: the run failed before its first sample (e.g. start joints out of limits).
        if b["success"] == "false" and (not b["failure_sample"] or int(b["failure_sample"]) <= 3):
            at_start[cell] += 1
            if i in predictive and predictive[i]["success"] == "false":
                also_predictive[cell] += 1
    print("| d (mm) | v (m/s) | lines | nominal fails at the start | of which the predictive SAS fails too |")
    print("|---|---|---|---|---|")
    for d, v in sorted(lines):
        p = also_predictive[(d, v)] if predictive else "-"
        print(f"| {d:g} | {v:g} | {lines[(d, v)]} | {at_start[(d, v)]} | {p} |")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
