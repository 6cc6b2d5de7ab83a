"""Trajectory files through the SAS (``wristpass run``), results as numpy arrays."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Dict, List, Optional

import numpy as np

from . import _native
from ._arrays import TomlSource, run_arguments


def examples() -> List[str]:
    """The names of the example trajectory files shipped with wristpass (``wristpass run --example``)."""
    return [name for name, _ in _native.examples()]


def example(name: str) -> str:
    """The TOML text of the example trajectory file ``name`` (e.g. ``"fig10"``), to pass to :func:`run`."""
    for n, text in _native.examples():
        if n == name or f"{n}.toml" == name:
            return text
    raise ValueError(f"name: unknown example `{name}` (known: {', '.join(examples())})")


@dataclass(frozen=True)
class RunResult:
    """One run, sample by sample (n samples, every ``sample_time_s`` of the file), as in ``joints.csv``.

    Attributes:
        t: time (s), ``(n,)``.
        s: arc length on the current segment (m), ``(n,)``.
        segment: segment index, ``(n,)``.
        joints: commanded joints q (rad, Table-I convention), ``(n, 6)``.
        qd: joint velocities, backward differences (rad/s), ``(n, 6)``.
        qdd: joint accelerations, second backward differences (rad/s²), ``(n, 6)``.
        theta: orientation deviation θ̃ applied by the SAS (rad), ``(n,)``.
        reference: the SAS's reference r for θ̃ (rad), ``(n,)``.
        active: the SAS was modifying the orientation, ``(n,)`` bool.
        deviation: angle between the commanded and the nominal orientation, by FK (rad), ``(n,)``.
        position_error: distance of the FK position from the path (m), ``(n,)``.
        status: per-sample status (``nominal``, ``active``, ``bounds-infeasible``, ``ik-failed``, ...).
        feasible: every joint bound respected and every sample tracked (the strict checker).
        summary: the same dict as ``summary.json`` of ``wristpass run``.
    """

    t: np.ndarray
    s: np.ndarray
    segment: np.ndarray
    joints: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    theta: np.ndarray
    reference: np.ndarray
    active: np.ndarray
    deviation: np.ndarray
    position_error: np.ndarray
    status: np.ndarray
    feasible: bool
    summary: Dict[str, Any]


def run(
    source: TomlSource,
    predictive: bool = False,
    *,
    sas: bool = True,
    samples_per_cycle: Optional[int] = None,
) -> RunResult:
    """Runs a trajectory file through the SAS (``wristpass run``, ``docs/trajectory-format.md``).

    ``source`` is TOML text (a ``str`` holding a newline or ``=``; :func:`example` gives the shipped ones)
    or a path to a trajectory file (relative paths inside it, e.g. a coefficients file, resolve against
    its directory; for text, against the working directory).

    ``predictive=True`` forces the predictive look-ahead on (``--predictive``); ``False`` keeps the file's
    ``[sas] predictive``. ``sas=False`` is ``--no-sas`` (plain IK with continuity).
    ``samples_per_cycle=N`` spreads each segment's look-ahead over the control cycles, at most N simulated
    samples per cycle (``--samples-per-cycle``).

    Errors in the file are ``ValueError`` naming file, line, column and field; ``samples_per_cycle`` is an
    int in [1, 10**9]. The GIL is released while the trajectory runs; Ctrl-C stops it before the next
    control cycle with ``KeyboardInterrupt``.
    """
    d = _native.run(*run_arguments(source, predictive, sas, samples_per_cycle))
    summary = json.loads(d.pop("summary_json"))
    d["status"] = np.array(d["status"], dtype=str)
    return RunResult(summary=summary, **d)
