"""Benchmark of the Python package's IK: batched continuity ("nearest") IK of 100 000 poses, and the Python
overhead per call.

    python crates/wristpass-py/benches/ik_batch.py [--poses 100000] [--repeats 21]

(with the wheel installed, e.g. in target/venv after scripts/test-all.sh). It prints medians over the
repeats of one process:

* ``robot.ik(T, near=Q)`` with T ``(n, 4, 4)`` and per-pose hints, the number of issue #16;
* ``chain=True`` along a smooth path of n poses (sequential, one core), and every solution ``robot.ik(T)``;
* ``robot.fk(Q)`` of the same joints;
* one-pose calls ``robot.ik(T[i], near=q)`` and an empty batch: the per-call cost that is not IK.

Set RAYON_NUM_THREADS=1 to measure on one core (batches run on every core by default).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

import wristpass as wp


def median_seconds(f, repeats: int) -> float:
    f()  # warm-up
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=100_000)
    parser.add_argument("--repeats", type=int, default=21)
    parser.add_argument("--robot", default="comau-smart-six")
    args = parser.parse_args()

    robot = wp.Robot(args.robot)
    rng = np.random.default_rng(16)
    lo, hi = robot.limits
    q = rng.uniform(np.maximum(lo, -np.pi), np.minimum(hi, np.pi), (args.poses, 6))
    T = robot.fk(q)
    hints = q + rng.normal(0.0, 0.01, q.shape)  # the previous cycle's joints, a little off
    got = robot.ik(T, near=hints)
    assert np.isfinite(got).all(), "every random pose is reachable"

    n = args.poses
    rows = []
    t_near = median_seconds(lambda: robot.ik(T, near=hints), args.repeats)
    rows.append((f"ik(T, near=Q), {n} poses", t_near, t_near / n))
    # A chain follows a path: a smooth joint motion of n samples (random poses would unwrap the joints by
    # 2π again and again, beyond the ±1000 rad that a hint may have).
    s = np.linspace(0.0, 2.0 * np.pi, n)[:, None]
    path_q = 0.5 * (lo + hi).clip(-1, 1) + 0.6 * np.sin(s * np.array([1.0, 0.7, 1.3, 2.0, 1.1, 2.5]))
    path_T = robot.fk(path_q)
    t_chain = median_seconds(lambda: robot.ik(path_T, near=path_q[0], chain=True), args.repeats)
    rows.append((f"ik(T, near=q0, chain=True) along a path, {n} poses", t_chain, t_chain / n))
    t_all = median_seconds(lambda: robot.ik(T), args.repeats)
    rows.append((f"ik(T) all solutions, {n} poses", t_all, t_all / n))
    t_fk = median_seconds(lambda: robot.fk(q), args.repeats)
    rows.append((f"fk(Q), {n} poses", t_fk, t_fk / n))

    calls = 2000
    T1, h1 = T[:calls].copy(), hints[:calls].copy()

    def singles():
        for i in range(calls):
            robot.ik(T1[i], near=h1[i])

    t_single = median_seconds(singles, max(3, args.repeats // 3)) / calls
    rows.append(("ik(T[i], near=q) one pose per call", None, t_single))
    empty, e6 = np.zeros((0, 4, 4)), np.zeros(6)
    t_empty = median_seconds(lambda: [robot.ik(empty, near=e6) for _ in range(calls)], max(3, args.repeats // 3)) / calls
    rows.append(("ik(empty batch, near=q): call overhead", None, t_empty))

    threads = os.environ.get("RAYON_NUM_THREADS", f"all {os.cpu_count()}")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"robot {args.robot}, {n} random reachable poses, median of {args.repeats} repeats, threads: {threads}, "
          f"load average at the end {load:.1f}")
    print()
    print("| call | median of the call | per pose (per call for single calls) |")
    print("|---|---|---|")
    for name, total, per in rows:
        call = "" if total is None else f"{total * 1e3:.1f} ms"
        print(f"| {name} | {call} | {per * 1e6:.2f} µs |")
    print()
    # The chained batch runs on one core, as a single call does: its per-pose time is the IK itself.
    print(f"Python overhead of one single-pose call, beyond its IK (one-core chained batch per pose): "
          f"{(t_single - t_chain / n) * 1e6:.2f} µs")


if __name__ == "__main__":
    main()
