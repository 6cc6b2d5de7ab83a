#!/usr/bin/env python3
"""Classify the paper SAS's failures in a campaign's records.csv (docs/sas.md, "Where the failures come from").

Usage: scripts/classify_failures.py RECORDS.csv [--method paper] [--markdown]

Python standard library only. Every line of the test set runs at constant speed v from s = 0, so the arc
length of the first violation is s_f = failure_sample * T * v (T = 2 ms). The activation window is
[s* - d_a, s* + d_a] (eq. 25). Classes, checked in this order:

  ik                  the nominal path or the SAS lost the IK (workspace, shoulder singularity)
  unmanaged           no singular point was planned (none detected, so no window)
  several             two or more singular points on the line (one activation cannot serve both)
  clipped             the window would start before s = 0 (s* - d_a < 0): too little lead
  before window       the first violation precedes the window: the nominal path fails upstream
  after window        the first violation follows the window: the return transient (window too short)
  in window, static ok      inside the window, but the static test (constant theta on the whole line,
                            method `static`, same axis) passes: the dynamic part (filter, bound evaluator,
                            window) loses what theta and the axis allow
  in window, static fails   inside the window and the static test fails too: theta too small or the axis
                            (direction) wrong
  in window             inside the window, no static record to tell the two apart

Near-miss shares: `slope` reports the median |q5'(s*)| of failures and successes per offset.
"""
import csv
import statistics
import sys
from collections import Counter, defaultdict

SAMPLE_TIME = 0.002
ORDER = ["ik", "unmanaged", "several", "clipped", "before window", "after window",
         "in window, static ok", "in window, static fails", "in window"]


def num(text):
    return float(text) if text not in ("", None) else None


def classify(r, static_ok):
    if r["failure"] == "ik":
        return "ik"
    theta, d_a, s_star = num(r["theta"]), num(r["activation_distance"]), num(r["s_star"])
    if theta is None or d_a is None or s_star is None or int(r["singularities"] or 0) == 0:
        return "unmanaged"
    if int(r["singularities"]) >= 2:
        return "several"
    if s_star - d_a < 0.0:
        return "clipped"
    s_fail = float(r["failure_sample"]) * SAMPLE_TIME * float(r["speed"])
    if s_fail < s_star - d_a:
        return "before window"
    if s_fail > s_star + d_a:
        return "after window"
    if static_ok is None:
        return "in window"
    return "in window, static ok" if static_ok else "in window, static fails"


def main(argv):
    if len(argv) < 2:
        print(__doc__)
        return 2
    path, method = argv[1], "paper"
    if "--method" in argv:
        method = argv[argv.index("--method") + 1]
    rows = list(csv.DictReader(open(path, newline="")))
    static = {r["id"]: r["success"] == "true" for r in rows if r["method"] == "static"}
    cells = defaultdict(Counter)
    slopes = defaultdict(lambda: ([], []))
    for r in rows:
        if r["method"] != method:
            continue
        key = (float(r["offset_mm"]), float(r["speed"]))
        cells[key]["total"] += 1
        ok = r["success"] == "true"
        if r["q5_slope"]:
            slopes[key[0]][0 if ok else 1].append(float(r["q5_slope"]))
        if ok:
            cells[key]["ok"] += 1
        else:
            cells[key][classify(r, static.get(r["id"]))] += 1
    used = [c for c in ORDER if any(cells[k][c] for k in cells)]
    print(f"failures of `{method}` by class (counts; rate = successes/total), from {path}")
    print("| d (mm) | v (m/s) | rate % | " + " | ".join(used) + " |")
    print("|---|---|---|" + "---|" * len(used))
    for key in sorted(cells):
        c = cells[key]
        rate = 100.0 * c["ok"] / c["total"]
        print(f"| {key[0]:g} | {key[1]:g} | {rate:.1f} | " + " | ".join(str(c[u]) for u in used) + " |")
    print()
    print("| d (mm) | median abs q5'(s*) successes | failures |")
    print("|---|---|---|")
    for d in sorted(slopes):
        ok, bad = slopes[d]
        med = lambda v: f"{statistics.median(v):.3f}" if v else "-"
        print(f"| {d:g} | {med(ok)} | {med(bad)} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
