//! The Table II campaign (`wristpass campaign`), whole or split for an executor.
//!
//! * [`campaign`] runs it in this process on a rayon pool, as the CLI does ([`run_campaign`]).
//! * [`campaign_plan`] builds the test set once and returns every trajectory as a row of plain numbers
//!   ([`ROW_WIDTH`] float64: the test line and the speed, exactly, so a worker rebuilds the same
//!   trajectory bit for bit); [`campaign_chunk`] runs any slice of those rows (on any machine) and returns
//!   its records as columns; [`campaign_table`] turns the gathered columns into Table II.
//!
//! The records of a trajectory depend only on the trajectory and the options, so any split gives the
//! CLI's records, in the CLI's order once the chunks are concatenated in plan order.
//!
//! The options are the CLI's `campaign` flags as a dict (keys with `_` for `-`), built into the CLI's own
//! [`CampaignArgs`] and validated by [`campaign_config`], so every check and message is the CLI's.

use std::path::PathBuf;

use nalgebra::{Matrix3, Rotation3, Vector3};
use numpy::{IntoPyArray, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;
use wristpass::kinematics::Joints;
use wristpass_campaign::campaign::{
    build_lines_cancellable, pool, run_campaign, trajectories, CampaignConfig, CampaignResult, Progress, Timing,
    INTERRUPTED, MAX_SPEED, MIN_SPEED,
};
use wristpass_campaign::run::{Record, Runner, Trajectory};
use wristpass_campaign::tables;
use wristpass_campaign::testset::{Direction, TestLine, WorkspaceCount};
use wristpass_cli::campaign_cmd::{campaign_config, table2_value, CampaignArgs};
use wristpass_cli::run::num;

use crate::errors::value_error;
use crate::interrupt::{interruptible, Cancel};
use crate::records::{from_columns, to_columns};

/// Numbers per trajectory row of [`campaign_plan`].
pub const ROW_WIDTH: usize = 38;

/// The options, each once: the Python key, which is the [`CampaignArgs`] field it sets (the CLI's `campaign`
/// flag with `_` for `-`), the top-level ones, then those of the SAS flags
/// ([`wristpass_cli::sas_flags::SasFlags`]). Generates [`OPTIONS`], the dict → arguments conversion and the
/// defaults dict.
macro_rules! campaign_options {
    (args: [$($arg:ident),* $(,)?], sas: [$($sas:ident),* $(,)?]) => {
        /// The option keys, as the CLI's `campaign` flags (without `--out` and `--quiet`).
        pub const OPTIONS: &[&str] = &[$(stringify!($arg),)* $(stringify!($sas),)*];

        /// Sets every option of `args` from `options`; each key must be present.
        fn set_options(args: &mut CampaignArgs, options: &Bound<'_, PyDict>) -> PyResult<()> {
            $(args.$arg = get(options, stringify!($arg))?;)*
            $(args.sas.$sas = get(options, stringify!($sas))?;)*
            Ok(())
        }

        /// Every field of [`CampaignArgs`] is an option or set by [`args`]: a new field is a compile error
        /// here until it is added to the list or to [`args`].
        #[allow(dead_code)]
        fn every_field_is_handled(a: CampaignArgs) {
            let CampaignArgs {
                out: _,
                quiet: _,
                wrist_start_deg: _,
                sas: wristpass_cli::sas_flags::SasFlags { rest_end: _, $($sas: _,)* },
                $($arg: _,)*
            } = a;
        }

        /// Every option of `args`, into `dict`.
        fn put_options(args: CampaignArgs, dict: &Bound<'_, PyDict>) -> PyResult<()> {
            $(dict.set_item(stringify!($arg), args.$arg)?;)*
            $(dict.set_item(stringify!($sas), args.sas.$sas)?;)*
            Ok(())
        }
    };
}

campaign_options!(
    args: [
        robot, speeds, offsets_mm, poses, threads, methods, lookahead_samples, samples_per_cycle, least_deviation,
        search_order, ceiling, limit_lines, prediction, half_length, arc_radius, gamma, ignore_position_limits,
    ],
    sas: [
        preset, delta_mm, star_distance, star_distance_max_mm, slope, axis, gamma_sign, margin, theta_law,
        activation_law, least_violation, window, deviation_cap, activation, clipped_window,
    ]
);

/// The value of `key` in `options`, converted to the field's type.
fn get<'py, T: FromPyObjectOwned<'py>>(options: &Bound<'py, PyDict>, key: &str) -> PyResult<T> {
    let value = options.get_item(key)?.ok_or_else(|| value_error(format!("options: `{key}` is missing")))?;
    value.extract().map_err(|e| value_error(format!("{key}: {}", Into::<PyErr>::into(e))))
}

/// The CLI's campaign arguments with its defaults, as `wristpass campaign --out unused` parses them.
fn cli_defaults() -> PyResult<CampaignArgs> {
    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        args: CampaignArgs,
    }
    <Cli as clap::Parser>::try_parse_from(["campaign", "--out", "unused"])
        .map(|cli| cli.args)
        .map_err(|e| value_error(e.to_string()))
}

/// The CLI's campaign arguments from the options dict.
fn args(options: &Bound<'_, PyDict>) -> PyResult<CampaignArgs> {
    for key in options.keys() {
        let key: String = key.extract()?;
        if !OPTIONS.contains(&key.as_str()) {
            return Err(value_error(format!("options: unknown option `{key}` (known: {})", OPTIONS.join(", "))));
        }
    }
    let mut a = cli_defaults()?;
    set_options(&mut a, options)?;
    a.out = PathBuf::new();
    a.quiet = true;
    // The wrist-start variant is a CLI flag only (docs/campaign.md); Python runs the protocol's poses.
    a.wrist_start_deg = None;
    // The test set's lines run at constant speed and never end at rest: the rule has nothing to act on.
    a.sas.rest_end = None;
    Ok(a)
}

/// The CLI's default for every option, as the CLI parses them (`wristpass campaign --help`).
#[pyfunction]
pub fn campaign_defaults<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    put_options(cli_defaults()?, &d)?;
    Ok(d)
}

fn config(args: &CampaignArgs) -> PyResult<CampaignConfig> {
    campaign_config(args).map(|(c, _)| c).map_err(value_error)
}

/// Table II of `records`: `(table2.json text, Table II as text, baselines markdown)`.
fn tables_of(args: &CampaignArgs, result: &CampaignResult) -> PyResult<(String, String, String)> {
    let (config, methods) = campaign_config(args).map_err(value_error)?;
    let cells = tables::cells(&result.records);
    let json = table2_value(args, &config, &methods, &cells, result).to_string();
    // As the CLI prints them: a subsample says so first.
    let (text, md) = match tables::subsample_note(args.limit_lines) {
        Some(note) => (
            format!("{note}\n{}", tables::table2_text(&cells)),
            format!("{note}\n\n{}", tables::baselines_markdown(&cells)),
        ),
        None => (tables::table2_text(&cells), tables::baselines_markdown(&cells)),
    };
    Ok((json, text, md))
}

/// The workspace counts as plain tuples `(offset_mm, candidates, inside, per_pose, unreachable, limits)`.
type WorkspaceTuple = (f64, usize, usize, Vec<usize>, usize, usize);

fn workspace_tuples(w: &[WorkspaceCount]) -> Vec<WorkspaceTuple> {
    w.iter().map(|w| (w.offset_mm, w.candidates, w.inside, w.per_pose.clone(), w.unreachable, w.limits)).collect()
}

/// The whole campaign in this process: `(records as columns, table2.json text, Table II text, baselines
/// markdown, timing.json text)`.
#[pyfunction]
pub fn campaign<'py>(
    py: Python<'py>,
    options: &Bound<'py, PyDict>,
) -> PyResult<(Bound<'py, PyDict>, String, String, String, String)> {
    let args = args(options)?;
    let config = config(&args)?;
    let result = interruptible(py, |cancel| run_campaign(&config, &Cancelling(cancel)))?.map_err(value_error)?;
    let (json, text, md) = py.detach(|| tables_of(&args, &result))?;
    let timing = serde_json_text(&result.timing);
    Ok((to_columns(py, &result.records)?, json, text, md, timing))
}

/// No progress reporting; cancelled with the [`interruptible`] call (Ctrl-C).
struct Cancelling<'a>(&'a Cancel);

impl Progress for Cancelling<'_> {
    fn start(&self, _phase: &str, _total: u64) {}
    fn inc(&self, _n: u64) {}
    fn finish(&self) {}
    fn cancelled(&self) -> bool {
        self.0.is_set()
    }
}

fn serde_json_text(t: &Timing) -> String {
    serde_json::json!({
        "testset_s": t.testset_s, "runs_s": t.runs_s, "threads": t.threads,
        "trajectories": t.trajectories, "per_trajectory_ms": t.per_trajectory_ms,
    })
    .to_string()
}

/// The plan: every trajectory as a row `(n, ROW_WIDTH)` in record order, the workspace counts and the
/// lines run per offset.
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn campaign_plan<'py>(
    py: Python<'py>,
    options: &Bound<'py, PyDict>,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Vec<WorkspaceTuple>, Vec<(f64, usize)>)> {
    let config = config(&args(options)?)?;
    let (rows, workspace, lines_run) = interruptible(py, |cancel| -> Result<_, String> {
        let (lines, workspace) = pool(config.threads)?
            .install(|| build_lines_cancellable(&config, &|| cancel.is_set()))
            .ok_or_else(|| INTERRUPTED.to_string())?;
        let (trajectories, lines_run) = trajectories(&config, &lines);
        Ok((trajectories.iter().flat_map(encode).collect::<Vec<f64>>(), workspace, lines_run))
    })?
    .map_err(value_error)?;
    let n = rows.len() / ROW_WIDTH;
    Ok((rows.into_pyarray(py).reshape([n, ROW_WIDTH])?, workspace_tuples(&workspace), lines_run))
}

/// Runs the trajectory rows `rows` (a slice of [`campaign_plan`]'s) and returns their records as columns.
#[pyfunction]
pub fn campaign_chunk<'py>(
    py: Python<'py>,
    options: &Bound<'py, PyDict>,
    rows: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let config = config(&args(options)?)?;
    if rows.shape()[1] != ROW_WIDTH {
        return Err(value_error(format!("rows: expected {ROW_WIDTH} columns, got {}", rows.shape()[1])));
    }
    let rows = rows.as_slice().map_err(|e| value_error(format!("rows: {e}")))?;
    let records = interruptible(py, |cancel| -> Result<Vec<Record>, String> {
        let trajectories =
            rows.chunks_exact(ROW_WIDTH).enumerate().map(|(i, r)| decode(r, i)).collect::<Result<Vec<_>, _>>()?;
        let runner = Runner::new(config.runner.clone())?;
        // Interrupted: the trajectories not yet started are skipped (and the records dropped).
        let per: Vec<Vec<Record>> = pool(config.threads)?.install(|| {
            trajectories
                .par_iter()
                .with_max_len(16)
                .map(|t| if cancel.is_set() { Err(INTERRUPTED.to_string()) } else { Ok(runner.run(t)) })
                .collect::<Result<_, _>>()
        })?;
        Ok(per.into_iter().flatten().collect())
    })?
    .map_err(value_error)?;
    to_columns(py, &records)
}

/// Table II of gathered records (`columns`, in plan order) with the plan's workspace counts and lines run:
/// `(table2.json text, Table II text, baselines markdown)`.
#[pyfunction]
pub fn campaign_table(
    options: &Bound<'_, PyDict>,
    columns: &Bound<'_, PyDict>,
    workspace: Vec<WorkspaceTuple>,
    lines_run: Vec<(f64, usize)>,
    trajectories: usize,
) -> PyResult<(String, String, String)> {
    let py = options.py();
    let args = args(options)?;
    let records = from_columns(columns)?;
    let workspace = workspace
        .into_iter()
        .map(|(offset_mm, candidates, inside, per_pose, unreachable, limits)| WorkspaceCount {
            offset_mm,
            candidates,
            inside,
            per_pose,
            unreachable,
            limits,
        })
        .collect();
    let result = CampaignResult { records, workspace, lines_run, timing: Timing { trajectories, ..Timing::default() } };
    py.detach(|| tables_of(&args, &result))
}

/// One trajectory as a row: pose, direction index, azimuth (deg), elevation (deg), offset (mm), centre,
/// start (3), end (3), has-via flag, via (3), rotation (9, row-major), q_start (6), q_pose (6), speed.
fn encode(t: &Trajectory) -> Vec<f64> {
    let l = &t.line;
    let mut row = Vec::with_capacity(ROW_WIDTH);
    row.extend([
        l.pose as f64,
        l.direction.index as f64,
        l.direction.azimuth_deg,
        l.direction.elevation_deg,
        l.offset_mm,
        l.centre as f64,
    ]);
    row.extend(l.start.iter().chain(l.end.iter()));
    row.push(f64::from(u8::from(l.via.is_some())));
    row.extend(l.via.unwrap_or_else(Vector3::zeros).iter());
    let m = l.rotation.matrix();
    for a in 0..3 {
        row.extend([m[(a, 0)], m[(a, 1)], m[(a, 2)]]);
    }
    row.extend(l.q_start.iter().chain(l.q_pose.iter()));
    row.push(t.speed);
    row
}

/// The inverse of [`encode`] (row `i`, named in messages).
fn decode(r: &[f64], i: usize) -> Result<Trajectory, String> {
    if let Some(j) = r.iter().position(|v| !v.is_finite()) {
        return Err(format!("rows[{i}, {j}]: {} is not finite", r[j]));
    }
    let index = |j: usize| -> Result<usize, String> {
        let v = r[j];
        if v >= 0.0 && v.fract() == 0.0 && v < 1e9 {
            Ok(v as usize)
        } else {
            Err(format!("rows[{i}, {j}]: {v} is not an index"))
        }
    };
    let v3 = |j: usize| Vector3::new(r[j], r[j + 1], r[j + 2]);
    // Bounds of the CLI's options (speeds, half-length ≤ 5 m), so that a hand-made row cannot ask for
    // billions of samples.
    if !(MIN_SPEED..=MAX_SPEED).contains(&r[37]) {
        return Err(format!("rows[{i}, 37]: speed {} m/s must lie in [{MIN_SPEED}, {MAX_SPEED}] m/s", num(r[37])));
    }
    if (v3(9) - v3(6)).norm() > 10.0 || (r[12] != 0.0 && (v3(13) - v3(6)).norm() > 10.0) {
        return Err(format!("rows[{i}]: the line is longer than 10 m (twice the largest half-length)"));
    }
    let rotation = Rotation3::from_matrix_unchecked(Matrix3::from_row_slice(&r[16..25]));
    let line = TestLine {
        pose: index(0)?,
        direction: Direction { index: index(1)?, azimuth_deg: r[2], elevation_deg: r[3] },
        offset_mm: r[4],
        centre: index(5)?,
        start: v3(6),
        end: v3(9),
        via: (r[12] != 0.0).then(|| v3(13)),
        rotation,
        q_start: Joints::from_row_slice(&r[25..31]),
        q_pose: Joints::from_row_slice(&r[31..37]),
    };
    Ok(Trajectory { line, speed: r[37] })
}
