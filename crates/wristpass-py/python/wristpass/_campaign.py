"""The paper's Table II campaign (``wristpass campaign``), in this process or on a
``concurrent.futures.Executor``: a ``dask.distributed.Client``, a ``ProcessPoolExecutor``, ...

With an executor, the test set is built here once; its trajectories, as rows of plain numbers, are split
into chunks of ``chunk_size`` and each chunk runs in :func:`run_chunk` (a module-level function of plain
data, so it pickles by reference). The chunks come back in submission order, so the records are the CLI's
records in the CLI's order whatever the executor and the chunking.
"""

from __future__ import annotations

import json
import numbers
import re
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np

from . import _native
from ._arrays import MAX_SAMPLES_PER_CYCLE, as_count, as_f64

# Counts beyond this would not fit the native usize.
_MAX_COUNT = 2**63 - 1

Numbers = Union[str, float, Sequence[float]]

#: Trajectories per executor task by default: a few seconds of work for the paper SAS.
DEFAULT_CHUNK_SIZE = 64


@dataclass(frozen=True)
class CampaignResult:
    """A campaign's output.

    Attributes:
        records: one numpy array per ``records.csv`` column, in its order (``RECORD_COLUMNS``); one row per
            trajectory and method. Text columns (``id``, ``method``, ``failure``) are str arrays (``""``: no
            failure); ``failure_sample`` and ``first_bounds_infeasible_sample`` are int64 with -1 for none;
            ``predicted_manageable`` int8: 1 yes, 0 no, -1 not predicted; missing numbers are NaN.
        table2: the same dict as ``table2.json`` (rates in [0, 1]; ``paper_*_percent`` are the paper's).
        table2_text: Table II as ``wristpass campaign`` prints it.
        baselines_markdown: the per-method statistics as ``baselines.md``.
        timing: the same dict as ``timing.json`` in-process; None with an executor.
    """

    records: Dict[str, np.ndarray]
    table2: Dict[str, Any]
    table2_text: str
    baselines_markdown: str
    timing: Optional[Dict[str, Any]]

    def rates(self) -> Dict[str, np.ndarray]:
        """Success rates (%) per cell, as columns: ``offset_mm``, ``speed`` (m/s), one column per method,
        and the paper's published ``paper_ntp`` and ``paper_otp`` (NaN where the paper has no cell). Ready
        for ``pandas.DataFrame(result.rates())`` or ``polars.DataFrame(...)``."""
        cells = self.table2["cells"]
        methods: List[str] = []
        for m in self.records["method"]:
            if m not in methods:
                methods.append(str(m))
        out: Dict[str, np.ndarray] = {
            "offset_mm": np.array([c["offset_mm"] for c in cells], dtype=float),
            "speed": np.array([c["speed"] for c in cells], dtype=float),
        }
        for m in methods:
            out[m] = np.array([100.0 * (c["rate"] if m == "paper" else c[m]["rate"]) for c in cells])
        for key, col in (("paper_ntp_percent", "paper_ntp"), ("paper_otp_percent", "paper_otp")):
            out[col] = np.array([np.nan if c[key] is None else c[key] for c in cells], dtype=float)
        return out


def _numbers(key: str, value: Numbers) -> str:
    if isinstance(value, str):
        return value
    values = np.atleast_1d(np.asarray(value, dtype=object))
    if values.ndim == 1:
        # A list of 0-d arrays (np.array(0.4)) holds numbers too.
        values = [v.item() if isinstance(v, np.ndarray) and v.ndim == 0 else v for v in values]
    if np.ndim(values) != 1 or any(isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real) for v in values):
        raise ValueError(f"{key}: expected a number or a list of numbers, got {_shown(value)}")
    try:
        return ",".join(repr(float(v)) for v in values)
    except OverflowError:
        raise ValueError(f"{key}: a number does not fit in a float64: {_shown(value)}") from None
    except (TypeError, ValueError):
        raise ValueError(f"{key}: expected a number or a list of numbers, got {_shown(value)}") from None


def _shown(value: Any) -> str:
    """``repr(value)``, cut to 80 characters (``10**400`` has 401 digits)."""
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _options(**given: Any) -> Dict[str, Any]:
    """The options dict of the native functions: the CLI's defaults, overridden by ``given`` (not None)."""
    options = dict(_native.campaign_defaults())
    for key, value in given.items():
        if value is None:
            continue
        if key in ("speeds", "offsets_mm"):
            value = _numbers(key, value)
        elif key == "poses" and not isinstance(value, str):
            poses = np.atleast_1d(np.asarray(value, dtype=object))
            integral = poses.ndim == 1 and all(
                isinstance(p, (int, np.integer)) and not isinstance(p, (bool, np.bool_)) for p in poses
            )
            if not integral:
                raise ValueError(f"poses: expected pose indices (ints), got {value!r}")
            value = ",".join(str(int(p)) for p in poses)
        elif key == "methods" and not isinstance(value, str):
            try:
                names = list(value)
            except TypeError:
                names = None
            if names is None or not all(isinstance(m, str) for m in names):
                raise ValueError(f"methods: expected method names (str), got {_shown(value)}")
            value = ",".join(names)
        elif key in ("threads", "lookahead_samples", "samples_per_cycle", "limit_lines"):
            # Zero reaches the CLI's own check (and message); the bound keeps the value within a usize.
            high = MAX_SAMPLES_PER_CYCLE if key == "samples_per_cycle" else _MAX_COUNT
            value = as_count(value, key, 0, high)
        elif key in ("half_length", "arc_radius", "gamma", "delta_mm", "margin"):
            if isinstance(value, (bool, np.bool_)):
                raise ValueError(f"{key}: expected a number, got {value!r}")
            try:
                value = float(value)
            except OverflowError:
                raise ValueError(f"{key}: a number does not fit in a float64: {_shown(value)}") from None
            except (TypeError, ValueError):
                raise ValueError(f"{key}: expected a number, got {_shown(value)}") from None
        options[key] = value
    return options


_FLAG = re.compile(r"--([a-z][a-z0-9-]*)")
# The CLI's `--jobs` is `campaign`'s `threads` keyword; every other option's flag is its keyword with `-`.
_KEYWORD = {"jobs": "threads", **{k.replace("_", "-"): k for k in _native.CAMPAIGN_OPTIONS}}
# A value quoted in a message (`magic`): the user's text, never rewritten.
_QUOTED = re.compile(r"(`[^`]*`)")


def _renamed(e: ValueError) -> ValueError:
    """The CLI's message with its flags (``--offsets-mm``) named as the keywords (``offsets_mm``): only the
    flags of the options, and never inside a quoted value (``methods=["--magic"]`` stays `--magic`)."""
    parts = _QUOTED.split(str(e))
    for i in range(0, len(parts), 2):
        parts[i] = _FLAG.sub(lambda m: _KEYWORD.get(m.group(1), m.group(0)), parts[i])
    return ValueError("".join(parts))


def _native_call(f: Any, *args: Any) -> Any:
    try:
        return f(*args)
    except ValueError as e:
        raise _renamed(e) from None


def _as_arrays(columns: Dict[str, Any]) -> Dict[str, np.ndarray]:
    return {k: (np.array(v, dtype=str) if isinstance(v, list) else v) for k, v in columns.items()}


def run_chunk(options: Dict[str, Any], rows: np.ndarray) -> Dict[str, Any]:
    """Runs trajectory rows of a campaign plan (plain data in, plain data out); what executors run.

    ``options`` is the options dict of :func:`campaign`; ``rows`` a slice of the plan's rows. Returns the
    records of those trajectories as columns (text columns as lists of str). ``rows`` must hold integers or
    floats (complex, bool, string or object arrays are a ``ValueError``). Ctrl-C raises
    ``KeyboardInterrupt`` (the trajectories not yet started are skipped).
    """
    return _native_call(_native.campaign_chunk, options, as_f64(rows, "rows"))


def campaign(
    robot: Optional[str] = None,
    poses: Optional[Union[str, Sequence[int]]] = None,
    offsets_mm: Optional[Numbers] = None,
    speeds: Optional[Numbers] = None,
    methods: Optional[Union[str, Sequence[str]]] = None,
    limit_lines: Optional[int] = None,
    executor: Any = None,
    *,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    threads: Optional[int] = None,
    lookahead_samples: Optional[int] = None,
    samples_per_cycle: Optional[int] = None,
    least_deviation: Optional[bool] = None,
    search_order: Optional[str] = None,
    ceiling: Optional[bool] = None,
    prediction: Optional[bool] = None,
    half_length: Optional[float] = None,
    arc_radius: Optional[float] = None,
    gamma: Optional[float] = None,
    preset: Optional[str] = None,
    delta_mm: Optional[float] = None,
    star_distance: Optional[str] = None,
    star_distance_max_mm: Optional[float] = None,
    slope: Optional[str] = None,
    axis: Optional[str] = None,
    gamma_sign: Optional[str] = None,
    margin: Optional[float] = None,
    theta_law: Optional[str] = None,
    activation_law: Optional[str] = None,
    least_violation: Optional[str] = None,
    window: Optional[str] = None,
    deviation_cap: Optional[str] = None,
    activation: Optional[str] = None,
    clipped_window: Optional[str] = None,
    ignore_position_limits: Optional[bool] = None,
) -> CampaignResult:
    """The paper's Sec. IV evaluation campaign (Table II), with every option of ``wristpass campaign`` but
    ``--wrist-start-deg`` and ``--rest-end``
    (``docs/campaign.md``); None takes the CLI's default.

    Args:
        robot: robot preset (default ``comau-smart-six``).
        poses: singular poses, 1-based (default all 12).
        offsets_mm: offsets d of the star centres (mm), a list or ``"0,1,2,5,10"`` (the default).
        speeds: tool speeds (m/s), default 0.1, 0.2, 0.3, 0.4.
        methods: ``paper`` (always run), ``predictive``, ``predictive-spread``, ``bypass``, ``dls``,
            ``static``.
        limit_lines: at most this many lines per offset (deterministic stride subsample).
        executor: None runs here on a thread pool (``threads``). Any ``concurrent.futures.Executor``
            (``dask.distributed.Client``, ``ProcessPoolExecutor``) runs chunks of ``chunk_size``
            trajectories there (each chunk on ``threads`` threads, default 1); the workers need
            ``wristpass`` installed.
        chunk_size: trajectories per executor task.
        threads: worker threads (here: default one per core; per chunk: default 1). Results do not depend on
            it.
        lookahead_samples: look-ahead budget of ``predictive``/``predictive-spread`` (samples).
        samples_per_cycle: ``predictive-spread``: most look-ahead samples per 2 ms cycle (default 500).
        least_deviation: ``predictive``, ``predictive-spread``: once a plan is feasible, go on for the
            least-deviation one (default False: the first feasible plan is committed).
        search_order: ``predictive``, ``predictive-spread``: which run the search judges first,
            ``nominal`` (no modification; the default) or ``paper`` (the paper's plan: less planning time,
            a larger deviation; ``docs/sas.md``, "The order of the first two runs").
        ceiling: also run the offline ceiling search on every trajectory the paper SAS fails (slow).
        prediction: also run the paper SAS's look-ahead (``predicted_manageable``).
        half_length: half-length h of every line (m, default 0.29).
        arc_radius: the arc test set, arcs of this radius (m) instead of lines.
        gamma: γ of the SAS (rad, default the preset's: 1.15 for ``v2``–``v6``, 0.85 for ``v1``).
        preset: named SAS choices, ``v1`` (before the fidelity study), ``v2``, ``v3``, ``v4``, ``v5`` or ``v6`` (the default).
        delta_mm: δ of the detector (mm).
        star_distance: how δ is scaled: ``fixed``, ``speed:V_REF`` or ``width:F``.
        star_distance_max_mm: cap (mm, at least δ) on the distance of s* before the singular point.
        slope: how |q5'(s*)| is measured: ``central`` or ``asymptote``.
        axis: rotation axis rule: ``wrist`` or ``arm-jacobian``.
        gamma_sign: ``away`` (presets ``v1``–``v4``), ``clearance`` (``v5``, ``v6``), ``turn`` or ``fixed``.
        margin: margin μ in (0, 1] on the joint bounds (continuous bound evaluator).
        theta_law: eqs. 23–24 coefficients ``"a,b,c,theta0"`` (rad, rad per rad/m, rad/m, rad).
        activation_law: eqs. 25–26 coefficients ``"k,d0,d1,q_bar"``.
        least_violation: ``exact`` (presets ``v2``–``v6``) or ``golden`` (``v1``): how the least-violating filter
            acceleration is found when no acceleration meets every joint bound.
        window: shape of the activation window ``"lead,trail,end"`` (end ``star`` or ``singular``;
            eq. 25: ``"1,1,star"``).
        deviation_cap: what bounds the deviation during a transient: ``plan`` (the plan's θ; presets
            ``v1``–``v3``) or ``max`` (the maximum deviation; ``v4``–``v6``).
        activation: which segments with a singular point get a plan: ``always`` (presets ``v1``–``v4``)
            or ``needed:MARGIN`` (only where the nominal path may use more than MARGIN of a joint bound; ``v5``, ``v6``:
            ``needed:0.9``).
        clipped_window: a singular point whose window would open before the line starts: ``plan``
            (presets ``v1``–``v5``) or ``skip-narrow`` (``v6``; no plan when its |q5| minimum is narrower than one
            sample's travel; the paper's plan only, the predictive search's candidates still plan it).
        ignore_position_limits: judge as the paper does (velocity and acceleration bounds only; the joint
            position limits not enforced), for comparisons with its Table II.

    Returns:
        A :class:`CampaignResult`: the records as numpy columns, and Table II.

    Bad options raise ``ValueError`` naming the keyword and value (``executor`` without ``submit()``: a
    ``TypeError``). Ctrl-C raises ``KeyboardInterrupt``: in process, the workers stop before their next
    line; with an executor, the chunks not yet started are cancelled.
    """
    chunk_size = as_count(chunk_size, "chunk_size", 1)
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise TypeError(
            f"executor: expected None or a concurrent.futures.Executor (an object with submit()), got {_shown(executor)}"
        )
    options = _options(
        robot=robot,
        poses=poses,
        offsets_mm=offsets_mm,
        speeds=speeds,
        methods=methods,
        limit_lines=limit_lines,
        threads=threads,
        lookahead_samples=lookahead_samples,
        samples_per_cycle=samples_per_cycle,
        least_deviation=least_deviation,
        search_order=search_order,
        ceiling=ceiling,
        prediction=prediction,
        half_length=half_length,
        arc_radius=arc_radius,
        gamma=gamma,
        preset=preset,
        delta_mm=delta_mm,
        star_distance=star_distance,
        star_distance_max_mm=star_distance_max_mm,
        slope=slope,
        axis=axis,
        gamma_sign=gamma_sign,
        margin=margin,
        theta_law=theta_law,
        activation_law=activation_law,
        least_violation=least_violation,
        window=window,
        deviation_cap=deviation_cap,
        activation=activation,
        clipped_window=clipped_window,
        ignore_position_limits=ignore_position_limits,
    )
    if executor is None:
        columns, table, text, md, timing = _native_call(_native.campaign, options)
        return CampaignResult(_as_arrays(columns), json.loads(table), text, md, json.loads(timing))

    rows, workspace, lines_run = _native_call(_native.campaign_plan, options)
    chunk_options = dict(options, threads=1 if threads is None else threads)
    futures = [
        executor.submit(run_chunk, chunk_options, rows[a : a + chunk_size]) for a in range(0, len(rows), chunk_size)
    ]
    try:
        # No trajectory: one empty chunk here, for columns of the right types.
        parts = [f.result() for f in futures] or [run_chunk(chunk_options, rows)]
    except BaseException:
        # A failed chunk (or a KeyboardInterrupt) fails the campaign: the chunks not yet started are dropped.
        for f in futures:
            f.cancel()
        raise
    columns: Dict[str, Any] = {}
    for name in _native.RECORD_COLUMNS:
        pieces = [p[name] for p in parts]
        columns[name] = [v for piece in pieces for v in piece] if isinstance(pieces[0], list) else np.concatenate(pieces)
    table, text, md = _native_call(_native.campaign_table, options, columns, workspace, lines_run, len(rows))
    return CampaignResult(_as_arrays(columns), json.loads(table), text, md, None)

