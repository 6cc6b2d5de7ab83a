#!/usr/bin/env python3
"""Classify the paper SAS's failures in a campaign's records.csv (docs/sas.md, "Where the failures come from").

Usage: scripts/classify_failures.py RECORDS.csv [--method paper] [--by-pose] [--slope-bins]
                                    [--window-end star|singular] [--width-factor F]

Python standard library only. Every line of the test set runs at constant speed v from s = 0, so the arc
length of the first violation is s_f = failure_sample * T * v (T = 2 ms). The activation window is
[s* - d_a, s* + d_a] (eq. 25; presets v1, v2: `--window-end star`, the default of this script). With
`--window-end singular` (preset v3, the SAS default: s_d = s_sing - delta + d_a) the end is estimated as
s* + F*w + d_a with w = min|q5| / |q5'(s*)| and F = `--width-factor` (v3: 4); records.csv has no s_sing, so
this end is an estimate for near misses (exact for crossings, w = 0). Classes, checked in this order:

  ik                  the nominal path or the SAS lost the IK (workspace, shoulder singularity)
  unmanaged           no singular point was planned (none detected, so no window)
  several             two or more singular points on the line (one activation cannot serve both)
  clipped             the window would start before s = 0 (s* - d_a < 0): too little lead
  before window       the first violation precedes the window: the nominal path fails upstream
  bounds infeasible   the equivalent bound evaluator found no filter acceleration meeting every joint
                      bound at or before the first violation (`first_bounds_infeasible_sample` <=
                      `failure_sample`; the SAS took the least-violating one): the bounds, not the
                      window's timing, are what failed. Needs the records' `first_bounds_infeasible_sample`
                      column; older records without it never get this class
  after window        the first violation follows the window: the return transient (window too short)
  in window, static ok      inside the window, but the static test (constant theta on the whole line,
                            method `static`, same axis) passes: the dynamic part (filter, bound evaluator,
                            window) loses what theta and the axis allow
  in window, static fails   inside the window and the static test fails too: theta too small or the axis
                            (direction) wrong
  in window             inside the window, no static record to tell the two apart

Near-miss shares: `slope` reports the median |q5'(s*)| of failures and successes per offset.

What would have worked (only when the records also hold the `predictive` method, which commits to a
plan that passes the strict checker): each paper-SAS failure that the predictive SAS solves is put in the
first class that fits, comparing the plan it committed to with the paper's plan of the same trajectory:

  not needed          the predictive SAS kept the nominal path (theta = 0): the line is feasible without the
                      SAS, and the paper's activation spoilt it
  direction only      same theta and same d_a, another gamma: the axis pointed the wrong way
  theta too small     a larger theta (any gamma, any d_a)
  theta too large     a smaller theta
  window length       same theta, another d_a (and possibly another gamma)
  unsolved            the predictive SAS fails too

With `bypass` records (plain IK, no SAS) the first table gets a column `bypass ok`: the failures on
lines that the nominal path passes without any orientation change.

`--by-pose` adds the failure count per singular pose for every cell, and `--slope-bins` the success rate
per |q5'(s*)| bin (the saturation c = 1.6 rad/m of eq. 23 is a bin edge).
"""
import csv
import statistics
import sys
from collections import Counter, defaultdict

SAMPLE_TIME = 0.002
RESCUE = ["not needed", "direction only", "theta too small", "theta too large", "window length", "unsolved"]
SLOPE_EDGES = [0.0, 0.4, 0.8, 1.2, 1.6, 2.4, float("inf")]
ORDER = ["ik", "unmanaged", "several", "clipped", "before window", "bounds infeasible", "after window",
         "in window, static ok", "in window, static fails", "in window"]


def num(text):
    return float(text) if text not in ("", None) else None


WINDOW = {"end": "star", "factor": 4.0}


def window_end(r, s_star, d_a):
    if WINDOW["end"] == "star":
        return s_star + d_a
    mu, slope = num(r["min_abs_q5"]) or 0.0, num(r["q5_slope"]) or 0.0
    width = mu / slope if slope > 0.0 else 0.0
    return s_star + WINDOW["factor"] * width + d_a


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
    first_infeasible = r.get("first_bounds_infeasible_sample") or ""
    if first_infeasible != "" and int(first_infeasible) <= int(r["failure_sample"]):
        return "bounds infeasible"
    if s_fail > window_end(r, s_star, d_a):
        return "after window"
    if static_ok is None:
        return "in window"
    return "in window, static ok" if static_ok else "in window, static fails"


def rescue(paper, pred):
    """The class of what the predictive SAS did on a paper-SAS failure (module docstring)."""
    if pred["success"] != "true":
        return "unsolved"
    theta_p, theta_q = num(paper["theta"]) or 0.0, num(pred["theta"]) or 0.0
    d_p, d_q = num(paper["activation_distance"]) or 0.0, num(pred["activation_distance"]) or 0.0
    if theta_q == 0.0:
        return "not needed"
    same_theta = abs(theta_q - theta_p) <= 1e-12 * max(1.0, theta_p)
    if same_theta and abs(d_q - d_p) <= 1e-12 * max(1.0, d_p):
        return "direction only"
    if not same_theta:
        return "theta too small" if theta_q > theta_p else "theta too large"
    return "window length"


def slope_bin(x):
    for lo, hi in zip(SLOPE_EDGES, SLOPE_EDGES[1:]):
        if lo <= x < hi:
            return f"{lo:g}-{hi:g}"
    return "?"


def table(title, cells, columns, rate=True):
    print(title)
    print("| d (mm) | v (m/s) | " + ("rate % | " if rate else "") + " | ".join(map(str, columns)) + " |")
    print("|---|---|" + ("---|" if rate else "") + "---|" * len(columns))
    for key in sorted(cells):
        c = cells[key]
        head = f"| {key[0]:g} | {key[1]:g} | " + (f"{100.0 * c['ok'] / c['total']:.1f} | " if rate else "")
        print(head + " | ".join(str(c[u]) for u in columns) + " |")
    print()


def main(argv):
    if len(argv) < 2:
        print(__doc__)
        return 2
    path, method = argv[1], "paper"
    if "--method" in argv:
        method = argv[argv.index("--method") + 1]
    if "--window-end" in argv:
        WINDOW["end"] = argv[argv.index("--window-end") + 1]
        if WINDOW["end"] not in ("star", "singular"):
            print(f"--window-end: `{WINDOW['end']}` is not star or singular")
            return 2
    if "--width-factor" in argv:
        WINDOW["factor"] = float(argv[argv.index("--width-factor") + 1])
    rows = list(csv.DictReader(open(path, newline="")))
    static = {r["id"]: r["success"] == "true" for r in rows if r["method"] == "static"}
    predictive = {r["id"]: r for r in rows if r["method"] == "predictive"}
    bypass = {r["id"]: r["success"] == "true" for r in rows if r["method"] == "bypass"}
    cells = defaultdict(Counter)
    rescues = defaultdict(Counter)
    poses = defaultdict(Counter)
    bins = defaultdict(Counter)
    slopes = defaultdict(lambda: ([], []))
    for r in rows:
        if r["method"] != method:
            continue
        key = (float(r["offset_mm"]), float(r["speed"]))
        cells[key]["total"] += 1
        ok = r["success"] == "true"
        if r["q5_slope"]:
            slopes[key[0]][0 if ok else 1].append(float(r["q5_slope"]))
            b = slope_bin(float(r["q5_slope"]))
            bins[key][b + " n"] += 1
            bins[key][b + " ok"] += ok
        if ok:
            cells[key]["ok"] += 1
            continue
        cells[key][classify(r, static.get(r["id"]))] += 1
        cells[key]["bypass ok"] += bypass.get(r["id"], False)
        poses[key][f"pose {int(r['pose'])}"] += 1
        if r["id"] in predictive:
            rescues[key][rescue(r, predictive[r["id"]])] += 1
    used = [c for c in ORDER if any(cells[k][c] for k in cells)] + (["bypass ok"] if bypass else [])
    table(f"failures of `{method}` by class (counts; rate = successes/total), from {path}", cells, used)
    if rescues:
        for key in cells:
            rescues[key]["ok"], rescues[key]["total"] = cells[key]["ok"], cells[key]["total"]
        table(f"failures of `{method}` by what the predictive SAS committed to instead (counts)", rescues, RESCUE)
    if "--by-pose" in argv:
        pose_ids = sorted({p for k in poses for p in poses[k]}, key=lambda p: int(p.split()[1]))
        table("failures per singular pose (counts)", poses, pose_ids, rate=False)
    if "--slope-bins" in argv:
        names = [f"{lo:g}-{hi:g}" for lo, hi in zip(SLOPE_EDGES, SLOPE_EDGES[1:])]
        print("success per |q5'(s*)| bin (rad/m): successes/lines")
        print("| d (mm) | v (m/s) | " + " | ".join(names) + " |")
        print("|---|---|" + "---|" * len(names))
        for key in sorted(bins):
            c = bins[key]
            print(f"| {key[0]:g} | {key[1]:g} | " + " | ".join(f"{c[n + ' ok']}/{c[n + ' n']}" for n in names) + " |")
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
