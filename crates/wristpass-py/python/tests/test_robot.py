"""Robots, FK and IK: shapes, agreement with the CLI (`wristpass fk/ik --json`), and bad input."""

import json
import os
import pickle
from pathlib import Path

import numpy as np
import pytest

import wristpass as wp

Q = np.array([0.1, -0.5, 0.3, 0.4, 0.5, 0.6])
CUSTOM = """
[robot]
l1 = 0.20
l2 = 0.70
l3 = 0.10
l4 = 0.75
l5 = 0.10
lower_limits_deg = [-170.0, -175.0, -90.0, -210.0, -130.0, -360.0]
upper_limits_deg = [170.0, 65.0, 80.0, 210.0, 130.0, 360.0]
base = { position = [0.0, 0.0, 0.5] }
tool = { position = [0.0, 0.0, 0.12] }
"""


def joints_arg(q):
    return ",".join(repr(float(v)) for v in q)


def test_robots_lists_the_presets_like_the_cli(cli):
    names = [r["name"] for r in json.loads(cli("robots", "--json"))["robots"]]
    assert wp.robots() == names
    assert "comau-smart-six" in names


def test_preset_properties():
    r = wp.Robot("comau-smart-six")
    assert r.name == "comau-smart-six" and repr(r) == "Robot('comau-smart-six')"
    assert r.lengths.shape == (5,) and r.limits.shape == (2, 6)
    assert (r.limits[0] < r.limits[1]).all()


def test_unknown_preset_names_the_argument_and_lists_known():
    with pytest.raises(ValueError, match=r"name: unknown robot preset `nope` \(known: comau-smart-six"):
        wp.Robot("nope")
    with pytest.raises(TypeError, match="name"):
        wp.Robot(3)


@pytest.mark.parametrize("name", wp.robots())
def test_fk_equals_the_cli(cli, name):
    r = wp.Robot(name)
    want = json.loads(cli("fk", "--robot", name, "--joints", joints_arg(Q), "--json"))
    T = r.fk(Q)
    assert T.shape == (4, 4)
    assert np.array_equal(T[:3, :3], np.array(want["rotation"]))
    assert np.array_equal(T[:3, 3], np.array(want["position"]))
    assert np.array_equal(T[3], [0, 0, 0, 1])


@pytest.mark.parametrize("name", wp.robots())
def test_ik_equals_the_cli(cli, name):
    r = wp.Robot(name)
    fk = json.loads(cli("fk", "--robot", name, "--joints", joints_arg(Q), "--json"))
    pos, quat = joints_arg(fk["position"]), joints_arg(fk["quaternion"])
    want = np.array(json.loads(cli("ik", "--robot", name, "--position", pos, "--quaternion", quat, "--json"))["solutions"])
    T = r.fk(Q)
    got = r.ik(T)
    assert got.shape == want.shape and got.shape[1] == 6
    # The CLI starts from the quaternion, the package from the matrix: equal to rounding.
    np.testing.assert_allclose(got, want, atol=1e-9, rtol=0)
    near = json.loads(
        cli("ik", "--robot", name, "--position", pos, "--quaternion", quat, "--near", joints_arg(Q + 0.05), "--json")
    )["solutions"][0]
    np.testing.assert_allclose(r.ik(T, near=Q + 0.05), near, atol=1e-9, rtol=0)
    np.testing.assert_allclose(r.ik(T, near=Q + 0.05), Q, atol=1e-9, rtol=0)


def test_fk_and_ik_batches_match_single_calls():
    r = wp.Robot("kuka-kr6-r900-2")
    qs = np.random.default_rng(1).uniform(-1.0, 1.0, (50, 6))
    T = r.fk(qs)
    assert T.shape == (50, 4, 4)
    assert np.array_equal(T[7], r.fk(qs[7]))
    near = r.ik(T, near=qs + 0.01)
    assert near.shape == (50, 6)
    np.testing.assert_allclose(near, qs, atol=1e-9, rtol=0)
    assert np.array_equal(near[3], r.ik(T[3], near=qs[3] + 0.01))
    one_hint = r.ik(T, near=qs[0])
    assert one_hint.shape == (50, 6)
    assert np.array_equal(one_hint[9], r.ik(T[9], near=qs[0]))
    every = r.ik(T)
    assert every.shape == (50, 8, 6)
    k = np.isfinite(every[:, :, 0]).sum(1)
    assert (k >= 1).all()
    assert np.array_equal(every[5, : k[5]], r.ik(T[5]))
    # Each solution reproduces its pose.
    for i in (0, 17, 49):
        for s in every[i, : k[i]]:
            np.testing.assert_allclose(r.fk(s), T[i], atol=1e-8, rtol=0)


def test_ik_chain_follows_a_path_without_jumps():
    r = wp.Robot("comau-smart-six")
    steps = np.linspace(0.0, 1.0, 200)[:, None]
    qs = Q + steps * np.array([0.5, 0.2, -0.1, 2.0, 0.3, -1.5])
    T = r.fk(qs)
    path = r.ik(T, near=qs[0], chain=True)
    np.testing.assert_allclose(path, qs, atol=1e-8, rtol=0)
    with pytest.raises(ValueError, match="chain"):
        r.ik(T, chain=True)
    with pytest.raises(ValueError, match="near"):
        r.ik(T, near=qs, chain=True)


def test_ik_within_limits_filters():
    r = wp.Robot("comau-smart-six")
    T = r.fk(Q)
    inside = r.ik(T, within_limits=True)
    lo, hi = r.limits
    assert len(inside) <= len(r.ik(T))
    assert ((inside >= lo) & (inside <= hi)).all()
    with pytest.raises(ValueError, match="within_limits"):
        r.ik(T, near=Q, within_limits=True)


def test_ik_of_a_float32_pose_solves_the_nearest_rotation():
    # float32 rotations are about 5e-8 from orthonormal: accepted (within 1e-6), solved for the nearest
    # rotation, and the solution reproduces the pose given.
    r = wp.Robot("comau-smart-six")
    T = r.fk(Q).astype(np.float32).astype(np.float64)
    R = T[:3, :3]
    assert 1e-9 < np.abs(R.T @ R - np.eye(3)).max() < 1e-6
    q = r.ik(T, near=Q)
    assert np.abs(q - Q).max() < 1e-5
    assert np.abs(r.fk(q) - T).max() < 1e-6
    assert len(r.ik(T)) > 0


def test_ik_within_limits_turns_a_wrist_beyond_half_a_turn():
    # A joint whose range reaches past ±π: the configuration inside the limits can be one turn away from
    # the principal solution; it is turned into them, not dropped.
    r = wp.Robot("fanuc-m20ia")
    lo, hi = r.limits
    q = 0.5 * (lo + hi)
    q[4] = 0.5
    q[5] = np.radians(-225.0)  # q6 in [-450°, 90°]: its principal value, 135°, is outside
    inside = r.ik(r.fk(q), within_limits=True)
    assert ((inside >= lo) & (inside <= hi)).all()
    assert np.abs(inside - q).max(axis=1).min() < 1e-7, (inside, q)


def test_unreachable_pose_raises_ik_error_naming_the_index_or_gives_nan():
    r = wp.Robot("comau-smart-six")
    T = r.fk(np.stack([Q, Q, Q]))
    T[1, :3, 3] = [10.0, 0.0, 0.0]
    with pytest.raises(wp.IkError, match=r"T\[1\]: no inverse kinematics: pose unreachable"):
        r.ik(T, near=Q)
    with pytest.raises(wp.IkError, match=r"T\[1\]"):
        r.ik(T)
    assert issubclass(wp.IkError, ValueError)
    out = r.ik(T, near=Q, errors="nan")
    assert np.isnan(out[1]).all() and np.isfinite(out[[0, 2]]).all()
    every = r.ik(T, errors="nan")
    assert np.isnan(every[1]).all() and np.isfinite(every[0, 0]).all()
    with pytest.raises(wp.IkError, match=r"^T: "):
        r.ik(T[1])
    with pytest.raises(ValueError, match="errors"):
        r.ik(T, errors="ignore")


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda T: T.__setitem__((0, 0), np.nan), r"T: element \[0, 0\] is NaN"),
        (lambda T: T.__setitem__((1, 3), np.inf), r"T: element \[1, 3\] is inf"),
        (lambda T: T.__setitem__((3, 3), 0.0), r"T: element \[3, 3\] is 0"),
        (lambda T: T[:3, :3].__imul__(2.0), "not orthonormal"),
        (lambda T: T[:3, 0].__imul__(-1.0), "reflection"),
        (lambda T: T[:3, :3].__setitem__(slice(None), 0.0), "not orthonormal"),
    ],
)
def test_malformed_poses_are_value_errors_naming_the_element(edit, message):
    r = wp.Robot("comau-smart-six")
    T = r.fk(Q).copy()
    edit(T)
    with pytest.raises(ValueError, match=message):
        r.ik(T, near=Q)
    with pytest.raises(ValueError, match=message):
        r.ik(T)
    batch = np.stack([r.fk(Q), T])
    with pytest.raises(ValueError, match=message.replace("T:", r"T\[1\]:")):
        r.ik(batch, near=Q, errors="nan")  # malformed input raises even with errors="nan"


def test_bad_hints_and_shapes():
    r = wp.Robot("comau-smart-six")
    T = r.fk(Q)
    with pytest.raises(ValueError, match=r"near: joint 5 is 1000000000000000 rad, not a usable hint"):
        r.ik(T, near=[0, 0, 0, 0, 1e15, 0])
    with pytest.raises(ValueError, match=r"near: joint 2 is NaN"):
        r.ik(T, near=[0, np.nan, 0, 0, 0, 0])
    with pytest.raises(ValueError, match=r"near\[1\]: joint 1 is inf"):
        r.ik(np.stack([T, T]), near=[Q, [np.inf, 0, 0, 0, 0, 0]])
    with pytest.raises(ValueError, match=r"T: expected shape \(4, 4\) or \(n, 4, 4\), got \(3, 3\)"):
        r.ik(np.eye(3))
    with pytest.raises(ValueError, match=r"near: expected shape \(6,\) for a single pose"):
        r.ik(T, near=[0.0] * 5)
    with pytest.raises(ValueError, match=r"near: expected shape"):
        r.ik(np.stack([T, T, T]), near=np.zeros((2, 6)))
    with pytest.raises(ValueError, match=r"q: expected shape \(6,\) or \(n, 6\), got \(5,\)"):
        r.fk([0.0] * 5)
    with pytest.raises(ValueError, match=r"q: expected an array of numbers"):
        r.fk(["a"] * 6)
    with pytest.raises(ValueError, match=r"q\[1\]: joint 3 is NaN"):
        r.fk([Q, [0, 0, np.nan, 0, 0, 0]])
    with pytest.raises(ValueError, match=r"T: expected an array of numbers"):
        r.ik("pose")
    # numpy would keep the real part with only a warning.
    with pytest.raises(ValueError, match=r"q: expected real numbers, got a complex array"):
        r.fk(Q + 1e-3j)
    with pytest.raises(ValueError, match=r"T: expected real numbers"):
        r.ik(T.astype(complex))


def test_flags_are_bools_not_truthy_values():
    r = wp.Robot("comau-smart-six")
    T = r.fk(Q)
    with pytest.raises(TypeError, match=r"chain: expected True or False, got 'False'"):
        r.ik(np.stack([T, T]), near=Q, chain="False")
    with pytest.raises(TypeError, match=r"within_limits: expected True or False, got 1"):
        r.ik(T, within_limits=1)
    assert np.array_equal(r.ik(T, within_limits=np.bool_(True)), r.ik(T, within_limits=True))


def test_empty_batches():
    r = wp.Robot("comau-smart-six")
    assert r.fk(np.zeros((0, 6))).shape == (0, 4, 4)
    assert r.ik(np.zeros((0, 4, 4)), near=Q).shape == (0, 6)
    assert r.ik(np.zeros((0, 4, 4)), near=np.zeros((0, 6))).shape == (0, 6)
    assert r.ik(np.zeros((0, 4, 4))).shape == (0, 8, 6)


def test_from_toml_reads_a_regular_file_of_at_most_1_mib(tmp_path):
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * (1 << 20) + "\n")
    with pytest.raises(ValueError, match=r"^source: the TOML file `.*big.toml` is larger than 1048576 bytes"):
        wp.Robot.from_toml(big)
    with pytest.raises(ValueError, match=r"^source: `.*` is not a regular file"):
        wp.Robot.from_toml(tmp_path)
    if os.path.exists("/dev/zero"):
        with pytest.raises(ValueError, match=r"^source: `/dev/zero` is not a regular file"):
            wp.Robot.from_toml(Path("/dev/zero"))


def test_from_toml_text_path_and_trajectory_file(tmp_path):
    custom = wp.Robot.from_toml(CUSTOM)
    assert custom.name == "custom"
    np.testing.assert_array_equal(custom.lengths, [0.2, 0.7, 0.1, 0.75, 0.1])
    f = tmp_path / "robot.toml"
    f.write_text(CUSTOM)
    assert np.array_equal(wp.Robot.from_toml(f).fk(Q), custom.fk(Q))
    assert np.array_equal(wp.Robot.from_toml(str(f)).fk(Q), custom.fk(Q))
    # A whole trajectory file: its robot.
    traj = wp.Robot.from_toml(wp.example("custom_robot"))
    assert np.array_equal(traj.lengths, custom.lengths)
    preset = wp.Robot.from_toml('robot = "abb-irb2400-10"')
    assert np.array_equal(preset.fk(Q), wp.Robot("abb-irb2400-10").fk(Q))
    # The tool moves the TCP 0.12 m along the flange z axis.
    no_tool = wp.Robot.from_toml(CUSTOM.replace("tool = { position = [0.0, 0.0, 0.12] }", ""))
    T, T0 = custom.fk(Q), no_tool.fk(Q)
    np.testing.assert_allclose(T[:3, 3] - T0[:3, 3], 0.12 * T0[:3, 2], atol=1e-12)


@pytest.mark.parametrize(
    "text, message",
    [
        (CUSTOM.replace("l2 = 0.70", "l2 = -0.70"), r"<toml text>:\d+:\d+: `robot.l2`"),
        (CUSTOM.replace("l2 = 0.70", 'l2 = "long"'), r"robot.l2"),
        (CUSTOM.replace("l5 = 0.10", "l6 = 0.10"), r"unknown field `l6`"),
        ('robot = "nope"\n', r"`robot`: unknown robot preset `nope`"),
        ("title = 'no robot'\n", r"missing field `robot`"),
        ("[robot\n", r"<toml text>:1:"),
    ],
)
def test_bad_toml_names_line_and_field(text, message):
    with pytest.raises(ValueError, match=message):
        wp.Robot.from_toml(text)


def test_from_toml_missing_file_and_wrong_type(tmp_path):
    with pytest.raises(ValueError, match="cannot read the TOML file"):
        wp.Robot.from_toml(tmp_path / "missing.toml")
    with pytest.raises(TypeError, match="source"):
        wp.Robot.from_toml(42)


def test_robots_pickle():
    for r in (wp.Robot("fanuc-m20ia"), wp.Robot.from_toml(CUSTOM)):
        back = pickle.loads(pickle.dumps(r))
        assert back.name == r.name
        assert np.array_equal(back.fk(Q), r.fk(Q))


@pytest.mark.parametrize(
    "value, dtype",
    [
        (np.array(["2020-01-01"] * 6, dtype="datetime64[D]"), r"datetime64\[D\]"),
        (np.arange(6).astype("timedelta64[s]"), r"timedelta64\[s\]"),
        (np.array(["0.1"] * 6), r"<U3"),
        (["0.1"] * 6, r"<U3"),
        (np.ones(6, dtype=bool), r"bool"),
        ([True] * 6, r"bool"),
        ([b"1"] * 6, r"\|S1"),
        ([0.1, None, 0.3, 0.4, 0.5, 0.6], r"object"),
    ],
)
def test_only_integer_and_float_arrays_are_numbers(value, dtype):
    """numpy would parse strings, count days or take True as 1: such arrays are refused, naming the dtype."""
    r = wp.Robot("comau-smart-six")
    with pytest.raises(ValueError, match=rf"^q: expected an array of numbers, got dtype {dtype}$"):
        r.fk(value)
    T = r.fk(Q)
    with pytest.raises(ValueError, match=rf"^near: expected an array of numbers, got dtype {dtype}$"):
        r.ik(T, near=value)


def test_integer_float32_and_unmasked_arrays_are_taken():
    r = wp.Robot("comau-smart-six")
    want = r.fk([1, 0, 0, 0, 1, 0])
    for q in (np.array([1, 0, 0, 0, 1, 0]), np.array([1, 0, 0, 0, 1, 0], dtype=np.uint8),
              np.array([1, 0, 0, 0, 1, 0], dtype=np.float32), [np.int64(1), 0.0, 0, 0, np.float32(1), 0],
              np.ma.masked_array([1.0, 0, 0, 0, 1, 0], mask=False)):
        assert np.array_equal(r.fk(q), want)


def test_masked_entries_are_refused():
    r = wp.Robot("comau-smart-six")
    q = np.ma.masked_array(Q, mask=[False, False, True, False, False, False])
    with pytest.raises(ValueError, match=r"^q: the masked array has masked entries"):
        r.fk(q)
    with pytest.raises(ValueError, match=r"^T: the masked array has masked entries"):
        r.ik(np.ma.masked_invalid(np.full((4, 4), np.nan)))


def test_numbers_beyond_float64_name_the_argument():
    r = wp.Robot("comau-smart-six")
    with pytest.raises(ValueError, match=r"^q: a number does not fit in a float64"):
        r.fk([10**400] * 6)
    with pytest.raises(ValueError, match=r"^near: a number does not fit in a float64"):
        r.ik(r.fk(Q), near=[10**400] * 6)
    # An int beyond int64 but within float64 is a number (here far from a usable hint).
    with pytest.raises(ValueError, match=r"^near: joint 1 is .* not a usable hint"):
        r.ik(r.fk(Q), near=[2**70, 0, 0, 0, 0, 0])
