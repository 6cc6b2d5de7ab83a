"""`run` and `Controller` against `wristpass run` (joints.csv, summary.json), and bad input."""

import csv
import json

import numpy as np
import pytest

import wristpass as wp

from conftest import REPO

TIMING_KEYS = {"planning_time_ns", "step_time_ns", "slice_max_ns"}


def without_timing(value):
    """`value` without the wall-clock entries (they differ from run to run)."""
    if isinstance(value, dict):
        return {k: without_timing(v) for k, v in value.items() if k not in TIMING_KEYS}
    if isinstance(value, list):
        return [without_timing(v) for v in value]
    return value


@pytest.fixture(scope="module", params=[[], ["--predictive"], ["--no-sas"], ["--predictive", "--samples-per-cycle", "300"]])
def cli_run(request, cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "fig10"
    cli("run", "examples/fig10.toml", "--out", str(out), "-q", *request.param)
    with open(out / "joints.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    flags = request.param
    kwargs = dict(
        predictive="--predictive" in flags,
        sas="--no-sas" not in flags,
        samples_per_cycle=int(flags[-1]) if "--samples-per-cycle" in flags else None,
    )
    return rows, json.loads((out / "summary.json").read_text()), kwargs


def test_run_equals_the_cli(cli_run):
    rows, summary, kwargs = cli_run
    r = wp.run(REPO / "examples" / "fig10.toml", **kwargs)
    n = len(rows)
    assert r.t.shape == (n,) and r.joints.shape == (n, 6) and r.theta.shape == (n,)
    assert np.array_equal(r.t, [float(x["t"]) for x in rows])
    for i in range(6):
        assert np.array_equal(r.joints[:, i], [float(x[f"q{i + 1}"]) for x in rows])
        assert np.array_equal(r.qd[:, i], [float(x[f"qd{i + 1}"]) for x in rows])
        assert np.array_equal(r.qdd[:, i], [float(x[f"qdd{i + 1}"]) for x in rows])
    assert np.array_equal(r.theta, [float(x["theta"]) for x in rows])
    assert np.array_equal(r.deviation, [float(x["deviation_rad"]) for x in rows])
    assert np.array_equal(r.position_error, [float(x["position_error_m"]) for x in rows])
    assert np.array_equal(r.active, [x["active"] == "1" for x in rows])
    assert list(r.status) == [x["status"] for x in rows]
    assert np.array_equal(r.segment, [int(x["segment"]) for x in rows])
    assert np.array_equal(r.s, [float(x["s"]) for x in rows])
    assert r.feasible == summary["feasible"]
    want, got = without_timing(summary), without_timing(r.summary)
    assert got.pop("input").endswith("fig10.toml") and want.pop("input").endswith("fig10.toml")
    assert got == want


def test_run_from_text_and_example():
    text = wp.example("fig10")
    assert "fig10" in wp.examples() and wp.example("fig10.toml") == text
    r = wp.run(text)
    assert r.feasible and r.summary["feasible"] and r.summary["input"] == "<toml text>"
    assert np.abs(r.theta).max() <= 0.18 + 1e-12
    plain = wp.run(text, sas=False)
    assert not plain.feasible and np.abs(plain.theta).max() == 0.0


def test_controller_gives_the_runs_joints():
    text = wp.example("fig10")
    for kwargs in ({}, {"predictive": True, "samples_per_cycle": 400}):
        r = wp.run(text, **kwargs)
        c = wp.Controller(text, **kwargs)
        assert c.sample_time == 0.002 and c.sample_count == len(r.t) and c.sample_index == 0
        steps = list(c)
        assert c.finished and c.sample_index == len(r.t)
        assert np.array_equal(np.array([s.q for s in steps]), r.joints)
        assert np.array_equal([s.theta for s in steps], r.theta)
        assert [s.status for s in steps] == list(r.status)
        # One segment, planned by the constructor.
        assert not any(s.started_segment or s.planned_segment for s in steps)
        assert any(s.lookahead_samples for s in steps) == ("samples_per_cycle" in kwargs)
        last = c.update()
        assert last.status == "finished" and np.array_equal(last.q, r.joints[-1]) and np.array_equal(c.joints, last.q)
        p = c.prediction(0)
        assert p["manageability"] == "manageable" and 0 < p["theta"] <= 0.18
        assert c.prediction(5) is None
    spread = wp.Controller(text, predictive=True, samples_per_cycle=400)
    first = spread.update()
    assert first.lookahead_running and spread.lookahead_segment == 0
    assert first.lookahead_samples == 400  # the cycle's whole share: the search goes on
    assert all(s.lookahead_samples <= 400 for s in spread)


def test_numpy_ints_are_counts():
    text = wp.example("fig10")
    a = wp.run(text, predictive=True, samples_per_cycle=np.int64(400))
    b = wp.run(text, predictive=True, samples_per_cycle=400)
    assert np.array_equal(a.joints, b.joints)
    assert wp.Controller(text, predictive=True, samples_per_cycle=np.int32(400)).update().lookahead_samples == 400
    with pytest.raises(ValueError, match="samples_per_cycle: expected an int >= 1"):
        wp.run(text, samples_per_cycle=np.bool_(True))


def test_flags_are_bools_not_truthy_values():
    text = wp.example("fig10")
    with pytest.raises(TypeError, match=r"sas: expected True or False, got 'no'"):
        wp.run(text, sas="no")
    with pytest.raises(TypeError, match=r"predictive: expected True or False, got 0"):
        wp.Controller(text, predictive=0)
    for call in (wp.run, wp.Controller):
        with pytest.raises(ValueError, match=r"predictive=True with sas=False"):
            call(text, predictive=True, sas=False)


def test_a_cycle_that_plans_a_segment_simulates_nothing():
    # Two segments: the second is planned in a cycle of its own (ahead of its first sample, or at it), and
    # that cycle simulates no look-ahead sample.
    steps = list(wp.Controller(wp.example("double_s"), predictive=True, samples_per_cycle=50))
    planned = [s for s in steps if s.planned_segment]
    assert len(planned) == sum(s.started_segment for s in steps) > 0
    assert all(s.lookahead_samples == 0 for s in planned)
    assert any(s.lookahead_samples == 50 for s in steps)


def test_bad_trajectory_files_name_line_and_field(tmp_path):
    text = wp.example("fig10")
    with pytest.raises(ValueError, match=r"<toml text>:\d+:\d+: `limits.joint_velocity`"):
        wp.run(text.replace("joint_velocity = 10.0", "joint_velocity = -10.0"))
    with pytest.raises(ValueError, match=r"unknown field `speedd`"):
        wp.run(text.replace("speed = 0.4", "speedd = 0.4"))
    with pytest.raises(ValueError, match=r"<toml text>:\d+:\d+: `segments\[0\].speed`"):
        wp.Controller(text.replace("speed = 0.4", "speed = nan"))
    with pytest.raises(ValueError, match=r"cannot read the trajectory file"):
        wp.run(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('robot = "comau-smart-six"', 'robot = "nope"'))
    with pytest.raises(ValueError, match=r"bad.toml:\d+:\d+: `robot`: unknown robot preset `nope`"):
        wp.run(bad)
    for f in (wp.run, wp.Controller):
        with pytest.raises(ValueError, match="samples_per_cycle"):
            f(text, samples_per_cycle=0)
        with pytest.raises(TypeError, match="source"):
            f(3.5)
    with pytest.raises(ValueError, match="unknown example"):
        wp.example("nope")


def test_huge_and_negative_counts_name_the_argument():
    text = wp.example("fig10")
    for f in (wp.run, wp.Controller):
        with pytest.raises(ValueError, match=r"^samples_per_cycle: expected an int >= 1 and <= 1000000000, got 18446744073709551616$"):
            f(text, predictive=True, samples_per_cycle=2**64)
    c = wp.Controller(text)
    with pytest.raises(ValueError, match=r"^index: expected an int >= 0, got -1$"):
        c.prediction(-1)
    with pytest.raises(ValueError, match=r"^index: expected an int >= 0, got 0.5$"):
        c.prediction(0.5)
    assert c.prediction(2**64) is None and c.prediction(np.int64(0)) == c.prediction(0)


def test_a_controller_shared_by_two_threads_serializes_its_calls():
    """update() runs without the GIL: another thread's call waits for it instead of failing with
    'Already mutably borrowed', and every cycle is commanded once, in order."""
    import threading

    text = wp.example("fig10")
    kwargs = dict(predictive=True, samples_per_cycle=5)
    want = wp.run(text, **kwargs).joints
    for _ in range(3):
        c = wp.Controller(text, **kwargs)
        errors, steps = [], []

        def drive():
            try:
                while not c.finished:
                    step = c.update()
                    assert c.joints.shape == (6,) and c.sample_index >= step.k
                    if step.status != "finished":
                        steps.append(step)
            except BaseException as e:  # noqa: BLE001 - reported by the main thread
                errors.append(e)

        threads = [threading.Thread(target=drive) for _ in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=60)
        assert not errors, errors
        assert sorted(s.k for s in steps) == list(range(len(want)))
        assert np.array_equal(np.array([s.q for s in sorted(steps, key=lambda s: s.k)]), want)
