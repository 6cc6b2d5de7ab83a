#!/usr/bin/env python3
"""One-line summaries of a campaign's table2.json, for the sensitivity tables of docs/sas.md.

Usage: scripts/table2_summary.py OUT_DIR [METHOD]   (METHOD: paper (default), static, predictive, ...)

Prints, per offset d, the success rates (%) at each speed, then the count of the 20 Table II cells at or
above the paper's NTP - 3 points and at or above NTP, and whether d = 10 mm >= d = 1 mm at every speed.
Python standard library only.
"""
import json
import sys


def main(argv):
    out = argv[1]
    method = argv[2] if len(argv) > 2 else "paper"
    cells = json.load(open(f"{out}/table2.json"))["cells"]
    by = {}
    for c in cells:
        s = c if method == "paper" else c.get(method)
        if s is None:
            continue
        by[(c["offset_mm"], c["speed"])] = (100.0 * s["rate"] if s["rate"] <= 1.0 else s["rate"], c["paper_ntp_percent"],
                                            s.get("false_positives"))
    offsets = sorted({k[0] for k in by})
    speeds = sorted({k[1] for k in by})
    parts = []
    for d in offsets:
        parts.append(f"d={d:g}: " + " / ".join(f"{by[(d, v)][0]:.1f}" for v in speeds if (d, v) in by))
    # Cells without a paper value (an offset or speed the paper did not run) are not compared.
    paper = [(r, ntp) for r, ntp, _ in by.values() if ntp is not None]
    near = sum(1 for r, ntp in paper if r >= ntp - 3.0)
    above = sum(1 for r, ntp in paper if r >= ntp)
    fp = sum(f or 0 for _, _, f in by.values())
    trend = ""
    if 1.0 in offsets and 10.0 in offsets:
        ok = all(by[(10.0, v)][0] >= by[(1.0, v)][0] for v in speeds if (10.0, v) in by and (1.0, v) in by)
        trend = f"; d10>=d1 at every speed: {'yes' if ok else 'no'}"
    print(f"{method} [{'/'.join(f'{v:g}' for v in speeds)} m/s] " + "; ".join(parts)
          + f"; cells >= NTP-3: {near}/{len(paper)}; >= NTP: {above}/{len(paper)}; FP: {fp}{trend}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
