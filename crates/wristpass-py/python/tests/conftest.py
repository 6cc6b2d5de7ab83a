"""Shared fixtures: the `wristpass` command-line tool (the reference the package is compared with) and a
small CLI campaign."""

from __future__ import annotations

import csv
import json
import os
import subprocess
from pathlib import Path
from typing import Dict, List

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[4]

#: The campaign subset of the comparisons: 2 offsets x 6 lines at one speed, two methods, with prediction.
SUBSET = dict(poses=[9], offsets_mm=[0, 5], speeds=[0.4], limit_lines=6, methods=["paper", "bypass"], prediction=True)
SUBSET_FLAGS = ["--poses", "9", "--offsets-mm", "0,5", "--speeds", "0.4", "--limit-lines", "6",
                "--methods", "paper,bypass", "--prediction"]


def _cli_path() -> Path:
    given = os.environ.get("WRISTPASS_CLI")
    if given:
        return Path(given)
    for profile in ("debug", "release"):
        p = REPO / "target" / profile / "wristpass"
        if p.exists():
            return p
    subprocess.run(["cargo", "build", "-p", "wristpass-cli", "--locked"], cwd=REPO, check=True)
    return REPO / "target" / "debug" / "wristpass"


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI with the given arguments and returns its stdout (it must succeed)."""
    path = _cli_path()

    def run(*args: str) -> str:
        done = subprocess.run([str(path), *args], capture_output=True, text=True, cwd=REPO)
        assert done.returncode == 0, done.stderr
        return done.stdout

    return run


@pytest.fixture(scope="session")
def cli_campaign(cli, tmp_path_factory):
    """`wristpass campaign` on SUBSET: (records.csv rows, table2.json)."""
    out = tmp_path_factory.mktemp("cli") / "campaign"
    cli("campaign", "--out", str(out), "-q", *SUBSET_FLAGS)
    with open(out / "records.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return rows, json.loads((out / "table2.json").read_text())


def csv_columns(rows: List[Dict[str, str]]) -> Dict[str, np.ndarray]:
    """records.csv rows as the package's columns (its documented types and missing values)."""
    def col(name: str) -> List[str]:
        return [r[name] for r in rows]

    text = {"id", "method", "failure"}
    flags = {"success", "bounds_respected", "path_kept", "path_within_1mm"}
    ints = {"pose", "direction", "centre", "singularities", "lookahead_candidates", "lookahead_samples",
            "lookahead_cycles", "lookahead_expired", "samples", "bounds_infeasible_samples"}
    out: Dict[str, np.ndarray] = {}
    for name in rows[0].keys():
        v = col(name)
        if name in text:
            out[name] = np.array(v, dtype=str)
        elif name in flags:
            out[name] = np.array([x == "true" for x in v])
        elif name in ints:
            out[name] = np.array([int(x) for x in v], dtype=np.int64)
        elif name in ("failure_sample", "first_bounds_infeasible_sample"):
            out[name] = np.array([int(x) if x else -1 for x in v], dtype=np.int64)
        elif name == "predicted_manageable":
            out[name] = np.array([{"true": 1, "false": 0, "": -1}[x] for x in v], dtype=np.int8)
        else:
            out[name] = np.array([float(x) if x else np.nan for x in v])
    return out


def assert_same_records(got: Dict[str, np.ndarray], want: Dict[str, np.ndarray]) -> None:
    """Every column identical (names, order, dtype kind, values bit for bit; NaN equal to NaN)."""
    assert list(got) == list(want)
    for name in want:
        g, w = got[name], want[name]
        assert g.dtype.kind == w.dtype.kind, name
        assert g.shape == w.shape, name
        if w.dtype.kind == "f":
            assert np.array_equal(g, w, equal_nan=True), name
        else:
            assert (g == w).all(), name
