"""The notebook-style examples of examples/python run and print what they promise (small subsets)."""

import subprocess
import sys

import pytest

from conftest import REPO

EXAMPLES = REPO / "examples" / "python"


def run_example(name, *args, cwd):
    done = subprocess.run([sys.executable, str(EXAMPLES / name), *args], capture_output=True, text=True, cwd=cwd)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_robot_kinematics(tmp_path):
    out = run_example("robot_kinematics.py", cwd=tmp_path)
    assert "presets: comau-smart-six" in out and "Robot('custom')" in out


def test_fig10(tmp_path):
    out = run_example("fig10.py", "--out", str(tmp_path / "fig10.png"), cwd=tmp_path)
    assert "with the SAS: feasible True" in out and "without (plain IK): feasible False" in out
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "matplotlib is not installed" in out
    else:
        assert (tmp_path / "fig10.png").stat().st_size > 0


def test_table2_on_dask(tmp_path):
    pytest.importorskip("distributed")
    out = run_example("table2_dask.py", "--limit-lines", "2", cwd=tmp_path)
    assert "40 records (2-line subsample per offset)" in out
    assert "paper_ntp" in out
