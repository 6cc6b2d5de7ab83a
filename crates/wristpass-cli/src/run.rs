//! `wristpass run`: runs a trajectory file through the SAS and writes `joints.csv`, `summary.json`,
//! `joints.png` and `deviation.png` into the output directory, atomically (everything is written into a
//! temporary directory next to it, which is renamed at the end).

use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;
use wristpass::kinematics::IkError;
use wristpass::math::rotation_angle_between;
use wristpass::sas::{
    Manageability, Prediction, SasError, SasMode, SasOutput, SasStatus, StrictChecker, Unmanageable, Violation,
};
use wristpass::tolerances::POSITION_KEPT_M;
use wristpass::{Controller, ControllerConfig, ControllerError, ControllerOutput, InitialState, Mode, Status};

use crate::error::{CliError, EXIT_FAILURE};
use crate::outdir::{self, OutputDir, Outputs};
use crate::plots::{panels_png, Panel, Series, Style, PALETTE};
use crate::spec::{self, Overrides, RunSpec, Source};
use crate::{examples, RunArgs};

/// The files a run writes (an existing output directory holding only these may be replaced).
pub const OUTPUT_FILES: [&str; 4] = ["joints.csv", "summary.json", "joints.png", "deviation.png"];

/// One sample of the run.
#[derive(Clone, Copy, Debug)]
pub struct Record {
    /// Program time (s).
    pub t: f64,
    /// Segment index.
    pub segment: usize,
    /// Arc length along the segment (m).
    pub s: f64,
    /// The SAS output (q, q̇, q̈ by backward differences, θ̃, reference, active flag).
    pub out: SasOutput,
    /// Angle between the nominal and the commanded (FK) orientation (rad).
    pub deviation: f64,
    /// ‖p_FK(q) − p‖ (m).
    pub position_error: f64,
    /// The step's status.
    pub status: SasStatus,
}

/// One segment's planning result.
#[derive(Clone, Debug)]
pub struct Planned {
    /// The controller's prediction for the segment, as it stood at the end of the run.
    pub prediction: Prediction,
    /// Time of the controller call that started the segment (ns): `Controller::new` for the first segment,
    /// else the `update` of its first sample (planning, the look-ahead's shares and that sample's step).
    pub planning_ns: u128,
    /// Spread look-ahead: the longest `update` while the segment's search was under way (ns; the step plus
    /// the slice; 0 when the look-ahead ran at once).
    pub slice_max_ns: u128,
}

/// Everything a run produced, before writing.
#[derive(Debug)]
pub struct RunResult {
    /// One record per sample.
    pub records: Vec<Record>,
    /// One entry per segment.
    pub planned: Vec<Planned>,
    /// The strict checker after the last sample.
    pub checker: StrictChecker,
    /// Mean time of the `Controller::update` calls that started no segment (ns): the step, plus the
    /// look-ahead's slice when it is spread.
    pub step_ns_mean: f64,
    /// Longest of those calls (ns).
    pub step_ns_max: u128,
    /// First sample whose joints are outside the robot's position limits: (k, joint 1..=6, value rad).
    pub first_limit_violation: Option<(usize, usize, f64)>,
}

/// Warnings about the run that do not stop it (printed, and listed in `summary.json`).
pub fn warnings(spec: &RunSpec, result: &RunResult) -> Vec<String> {
    let mut out = Vec::new();
    let program = &spec.program;
    let n = program.sample_count();
    let ts = program.sample_time();
    if n >= 1 {
        let last_t = program.sample_instant(n - 1);
        let end_speed = program.segments().last().map_or(0.0, |s| s.time_law.end_speed());
        let left = program.duration() - last_t;
        if end_speed > 0.0 && left > 1e-9 * ts {
            out.push(format!(
                "the program ends at {end_speed} m/s and its duration {:.6} s is not a whole number of samples: the \
                 last sample is at {last_t:.6} s, so the final {left:.6} s of motion (about {:.6} m) are left to what \
                 follows. End with a trapezoid / double-S, or make the duration a multiple of sample_time_s",
                program.duration(),
                left * end_speed
            ));
        }
    }
    if let Some((k, joint, value)) = result.first_limit_violation {
        out.push(format!(
            "q{joint} = {value:.6} rad would leave its position limits at sample {k}: the joints were held there"
        ));
    }
    for (info, planned) in spec.segments.iter().zip(&result.planned) {
        if info.peak_speed < info.speed * (1.0 - 1e-9) {
            out.push(format!(
                "{}: the segment is too short to reach {} m/s; its peak speed is {:.6} m/s",
                info.path, info.speed, info.peak_speed
            ));
        }
        if planned.prediction.detection.minima_found > planned.prediction.detection.len() {
            out.push(format!(
                "{}: {} singular points found, only the first {} are managed",
                info.path,
                planned.prediction.detection.minima_found,
                planned.prediction.detection.len()
            ));
        }
    }
    out
}

impl RunResult {
    /// Samples with an IK failure.
    pub fn ik_failures(&self) -> usize {
        self.records.iter().filter(|r| matches!(r.status, SasStatus::IkFailed(_))).count()
    }

    /// Strict checker passed and every sample was tracked.
    pub fn feasible(&self) -> bool {
        self.checker.feasible()
            && self.records.iter().all(|r| {
                !matches!(r.status, SasStatus::IkFailed(_) | SasStatus::InvalidSample | SasStatus::OutOfLimits { .. })
            })
    }

    /// Largest FK deviation angle (rad).
    pub fn max_deviation(&self) -> f64 {
        self.records.iter().map(|r| r.deviation).fold(0.0, f64::max)
    }

    /// Largest position error (m).
    pub fn max_position_error(&self) -> f64 {
        self.records.iter().map(|r| r.position_error).fold(0.0, f64::max)
    }

    /// All segments manageable (Some(true)), one not (Some(false)), or not checked (None).
    pub fn predicted_manageable(&self) -> Option<bool> {
        let mut all = Some(true);
        for p in &self.planned {
            match p.prediction.manageable {
                Manageability::Unmanageable(_) => return Some(false),
                Manageability::NotChecked => all = None,
                Manageability::Manageable | Manageability::NoSingularity => {}
            }
        }
        all
    }
}

fn segment_error(spec: &RunSpec, index: usize, e: SasError) -> CliError {
    let Some(info) = spec.segments.get(index) else {
        return CliError::failure(format!("segment {index}: {e}"));
    };
    match e {
        SasError::Detector(d) => spec.source.error(
            &info.to_span,
            &format!("{}.to", info.path),
            format!("the path leaves the workspace at s = {:.4} m of {:.4} m: {}", d.s, info.length, d.error),
        ),
        other => CliError::failure(format!("{}: {}: {other}", spec.source.name, info.path)),
    }
}

/// The controller settings of `spec`: its SAS settings and mode, the look-ahead spread at most `spread`
/// simulated samples per cycle (`None`: all at planning).
pub fn controller_config(spec: &RunSpec, spread: Option<usize>) -> ControllerConfig {
    let mode = if spec.config.mode == SasMode::Bypass {
        Mode::Bypass
    } else if spec.predictive {
        Mode::Predictive
    } else {
        Mode::Paper
    };
    ControllerConfig { samples_per_cycle: spread, sas: spec.config, ..ControllerConfig::new(mode) }
}

/// Runs the SAS over the whole program of `spec` through the [`Controller`], one `update` per sample. With
/// `spread = Some(n)` each segment's look-ahead is spread over the control cycles, at most `n` simulated
/// samples per cycle; a search still running when the next segment starts is dropped (its prediction stays
/// "not checked").
///
/// # Errors
/// An input error naming the segment when a segment's nominal path leaves the workspace; a failure for
/// an invalid SAS configuration (validated earlier, so unexpected).
pub fn simulate(spec: &RunSpec, spread: Option<usize>) -> Result<RunResult, CliError> {
    let start = Instant::now();
    let built = Controller::new(
        spec.robot,
        spec.bounds,
        controller_config(spec, spread),
        (*spec.program).clone(),
        InitialState::Joints(spec.initial),
    );
    let mut controller = Box::new(built.map_err(|e| controller_error(spec, e))?);
    let first_planning_ns = start.elapsed().as_nanos();
    let count = spec.program.sample_count();
    let mut records = Vec::with_capacity(count);
    let mut planning_ns = vec![0u128; spec.program.segments().len()];
    planning_ns[0] = first_planning_ns;
    let mut slice_max_ns = vec![0u128; planning_ns.len()];
    let mut checker = StrictChecker::new(&spec.robot, spec.bounds, spec.program.sample_time());
    let mut out = ControllerOutput::default();
    let (mut cycle_ns_total, mut cycle_ns_max, mut cycles) = (0u128, 0u128, 0usize);
    let mut first_limit_violation = None;
    loop {
        // The segment whose spread look-ahead runs in this cycle, if any.
        let searching = controller.lookahead_segment();
        let start = Instant::now();
        let result = controller.update(&mut out);
        let ns = start.elapsed().as_nanos();
        let status = match result {
            Ok(Status::Finished) => break,
            Ok(Status::Nominal) => SasStatus::Nominal,
            Ok(Status::Active) => SasStatus::Active,
            Ok(Status::BoundsInfeasible) => SasStatus::BoundsInfeasible,
            Err(ControllerError::IkFailed { error, .. }) => SasStatus::IkFailed(error),
            Err(ControllerError::InvalidSample { .. }) => SasStatus::InvalidSample,
            Err(ControllerError::OutOfLimits { joint, value, lower, upper, .. }) => {
                // Held at the limit: the joint value that was not commanded is the violation.
                first_limit_violation.get_or_insert((out.k, joint, value));
                SasStatus::OutOfLimits { joint, value, lower, upper }
            }
            Err(e) => return Err(controller_error(spec, e)),
        };
        if out.started_segment {
            if let Some(p) = planning_ns.get_mut(out.sample.segment_index) {
                *p = ns;
            }
        } else {
            cycle_ns_total += ns;
            cycle_ns_max = cycle_ns_max.max(ns);
            cycles += 1;
            if let Some(slice) = searching.and_then(|i| slice_max_ns.get_mut(i)) {
                *slice = (*slice).max(ns);
            }
        }
        let sample = &out.sample;
        let q = out.command.q;
        checker.push(&q);
        let (p, r) = spec.robot.forward_matrix(&q);
        if first_limit_violation.is_none() {
            if let Err(IkError::OutOfLimits { joint, value, .. }) = spec.robot.limits().check(&q) {
                first_limit_violation = Some((out.k, joint, value));
            }
        }
        records.push(Record {
            t: sample.t,
            segment: sample.segment_index,
            s: sample.s,
            out: out.command,
            deviation: rotation_angle_between(&sample.rotation, &r),
            position_error: (p - sample.position).norm(),
            status,
        });
    }
    let planned = (0..planning_ns.len())
        .filter_map(|i| {
            controller.prediction(i).map(|prediction| Planned {
                prediction: prediction.clone(),
                planning_ns: planning_ns[i],
                slice_max_ns: slice_max_ns[i],
            })
        })
        .collect();
    let step_ns_mean = if cycles == 0 { 0.0 } else { cycle_ns_total as f64 / cycles as f64 };
    Ok(RunResult { records, planned, checker, step_ns_mean, step_ns_max: cycle_ns_max, first_limit_violation })
}

/// A controller error as a CLI error naming the file and the segment.
pub fn controller_error(spec: &RunSpec, e: ControllerError) -> CliError {
    match e {
        ControllerError::Segment { index, error } => segment_error(spec, index, error),
        other => CliError::input(format!("{}: `sas`: {other}", spec.source.name)),
    }
}

// ---------------------------------------------------------------------------------------------------------
// Summary
// ---------------------------------------------------------------------------------------------------------

/// The status name used in `joints.csv` and `summary.json`.
pub fn status_name(status: &SasStatus) -> &'static str {
    match status {
        SasStatus::Nominal => "nominal",
        SasStatus::Active => "active",
        SasStatus::BoundsInfeasible => "bounds-infeasible",
        SasStatus::IkFailed(_) => "ik-failed",
        SasStatus::InvalidSample => "invalid-sample",
        SasStatus::NotReady => "not-ready",
        SasStatus::OutOfLimits { .. } => "out-of-limits",
    }
}

#[derive(Serialize)]
struct ViolationJson {
    /// `"velocity"`, `"acceleration"` or `"position"` (then `bound` is the limit passed, rad).
    kind: &'static str,
    sample: usize,
    t_s: f64,
    joint: usize,
    value: f64,
    bound: f64,
    ratio: f64,
}

fn violation_json(spec: &RunSpec, result: &RunResult, v: &Violation) -> ViolationJson {
    let (kind, k, joint, value) = match *v {
        Violation::Velocity { k, joint, value } => ("velocity", k, joint, value),
        Violation::Acceleration { k, joint, value } => ("acceleration", k, joint, value),
        Violation::Position { k, joint, value } => ("position", k, joint, value),
    };
    let i = joint.saturating_sub(1).min(5);
    let b = &spec.bounds;
    let bound = match (kind, value >= 0.0) {
        ("velocity", true) => b.velocity_max[i],
        ("velocity", false) => -b.velocity_min[i],
        ("position", true) => spec.robot.limits().upper[i],
        ("position", false) => spec.robot.limits().lower[i],
        (_, true) => b.acceleration_max[i],
        (_, false) => -b.acceleration_min[i],
    };
    let t_s = result.records.get(k).map_or(f64::NAN, |r| r.t);
    // A limit and the value past it have the same sign.
    let ratio = if kind == "position" { value / bound } else { value.abs() / bound };
    ViolationJson { kind, sample: k, t_s, joint, value, bound, ratio }
}

#[derive(Serialize)]
struct PlanJson {
    theta_rad: f64,
    activation_distance_m: f64,
    s_activate_m: f64,
    s_deactivate_m: f64,
    s_star_m: f64,
    clipped: bool,
    axis_tool: [f64; 3],
}

#[derive(Serialize)]
struct SingularityJson {
    s_singular_m: f64,
    min_abs_q5_rad: f64,
    s_star_m: f64,
    q5_slope_rad_per_m: f64,
    speed_m_s: f64,
    at_segment_end: bool,
}

#[derive(Serialize)]
struct CandidateJson {
    gamma_rad: f64,
    theta_scale: f64,
    distance_scale: f64,
}

#[derive(Serialize)]
struct LookaheadJson {
    candidates_tried: usize,
    samples_simulated: usize,
    chosen: Option<CandidateJson>,
    budget_exhausted: bool,
    peak_velocity_ratio: f64,
    peak_acceleration_ratio: f64,
    /// Control cycles the look-ahead took (1: at once, in `begin_segment`).
    cycles: usize,
    /// Spread look-ahead: candidates skipped because their window had opened.
    expired: usize,
    /// Spread look-ahead: the longest slice after a step (ns).
    slice_max_ns: u128,
}

#[derive(Serialize)]
struct PredictionJson {
    /// `"manageable"`, `"no-singularity"`, `"unmanageable"` or `"not-checked"`.
    manageability: &'static str,
    /// Why not manageable, in words.
    reason: Option<String>,
    singularities: Vec<SingularityJson>,
    minima_found: usize,
    min_abs_q5_rad: f64,
    plan: Option<PlanJson>,
    lookahead: LookaheadJson,
}

#[derive(Serialize)]
struct SegmentJson {
    index: usize,
    kind: &'static str,
    time_law: &'static str,
    length_m: f64,
    start_time_s: f64,
    duration_s: f64,
    speed_m_s: f64,
    peak_speed_m_s: f64,
    rotation_rad: f64,
    planning_time_ns: u128,
    prediction: PredictionJson,
}

#[derive(Serialize)]
struct StepTimeJson {
    mean: f64,
    max: u128,
}

#[derive(Serialize)]
struct StatusCountsJson {
    nominal: usize,
    active: usize,
    bounds_infeasible: usize,
    ik_failed: usize,
    invalid_sample: usize,
    out_of_limits: usize,
}

#[derive(Serialize)]
struct LimitViolationJson {
    sample: usize,
    t_s: f64,
    joint: usize,
    value_rad: f64,
}

#[derive(Serialize)]
struct SummaryJson {
    input: String,
    title: String,
    robot: String,
    sas_enabled: bool,
    predictive: bool,
    coefficients: String,
    /// Strict checker passed (backward differences, no tolerance) and no sample failed.
    feasible: bool,
    first_violation: Option<ViolationJson>,
    peak_velocity_ratio: f64,
    peak_acceleration_ratio: f64,
    max_deviation_rad: f64,
    max_theta_rad: f64,
    max_deviation_allowed_rad: f64,
    final_deviation_rad: f64,
    max_position_error_m: f64,
    position_kept: bool,
    predicted_manageable: Option<bool>,
    sample_count: usize,
    sample_time_s: f64,
    duration_s: f64,
    status_counts: StatusCountsJson,
    first_ik_failure: Option<String>,
    joint_limits_respected: bool,
    first_joint_limit_violation: Option<LimitViolationJson>,
    /// Time of one `Controller::update` that started no segment (ns), informative only (not a benchmark).
    step_time_ns: StepTimeJson,
    /// Time of all the controller calls that started a segment (ns).
    planning_time_ns: u128,
    joint_velocity_bound: [f64; 6],
    joint_acceleration_bound: [f64; 6],
    segments: Vec<SegmentJson>,
    warnings: Vec<String>,
}

fn manageability(m: &Manageability) -> (&'static str, Option<String>) {
    match m {
        Manageability::NoSingularity => ("no-singularity", None),
        Manageability::Manageable => ("manageable", None),
        Manageability::NotChecked => ("not-checked", None),
        Manageability::Unmanageable(u) => (
            "unmanageable",
            Some(match u {
                Unmanageable::Velocity(v) | Unmanageable::Acceleration(v) => match v {
                    Violation::Velocity { k, joint, value } => {
                        format!("joint {joint} velocity {value:.4} rad/s out of bounds at segment sample {k}")
                    }
                    Violation::Acceleration { k, joint, value } => {
                        format!("joint {joint} acceleration {value:.4} rad/s² out of bounds at segment sample {k}")
                    }
                    Violation::Position { k, joint, value } => {
                        format!("joint {joint} position {value:.4} rad out of its limits at segment sample {k}")
                    }
                },
                Unmanageable::Position(Violation::Position { k, joint, value }) => {
                    format!("joint {joint} position {value:.4} rad out of its limits at segment sample {k}")
                }
                Unmanageable::Position(v) => format!("joint position limit: {v:?}"),
                Unmanageable::Ik(e) => format!("inverse kinematics fails on the modified path: {e}"),
                Unmanageable::TooManySingularities => "too many singular points".into(),
                Unmanageable::InvalidSample => "a sample of the segment contains NaN or infinite values".into(),
            }),
        ),
    }
}

/// The content of `summary.json` for a run of `spec`.
pub fn summary_value(spec: &RunSpec, result: &RunResult) -> serde_json::Value {
    serde_json::to_value(summary(spec, result)).unwrap_or(serde_json::Value::Null)
}

fn summary(spec: &RunSpec, result: &RunResult) -> SummaryJson {
    let count = |name: &str| result.records.iter().filter(|r| status_name(&r.status) == name).count();
    let segments = spec
        .segments
        .iter()
        .zip(&result.planned)
        .enumerate()
        .map(|(index, (info, planned))| {
            let p = &planned.prediction;
            let (manageability, reason) = manageability(&p.manageable);
            let l = &p.lookahead;
            SegmentJson {
                index,
                kind: info.kind.name(),
                time_law: info.time_law.name(),
                length_m: info.length,
                start_time_s: info.start_time,
                duration_s: info.duration,
                speed_m_s: info.speed,
                peak_speed_m_s: info.peak_speed,
                rotation_rad: info.rotation_angle,
                planning_time_ns: planned.planning_ns,
                prediction: PredictionJson {
                    manageability,
                    reason,
                    singularities: p
                        .detection
                        .iter()
                        .map(|s| SingularityJson {
                            s_singular_m: s.s_singular,
                            min_abs_q5_rad: s.min_abs_q5,
                            s_star_m: s.s_star,
                            q5_slope_rad_per_m: s.q5_slope,
                            speed_m_s: s.speed,
                            at_segment_end: s.at_segment_end,
                        })
                        .collect(),
                    minima_found: p.detection.minima_found,
                    min_abs_q5_rad: p.detection.min_abs_q5,
                    plan: p.plan.map(|plan| PlanJson {
                        theta_rad: plan.theta,
                        activation_distance_m: plan.activation_distance,
                        s_activate_m: plan.s_activate,
                        s_deactivate_m: plan.s_deactivate,
                        s_star_m: plan.s_star,
                        clipped: plan.clipped,
                        axis_tool: [plan.axis_tool.x, plan.axis_tool.y, plan.axis_tool.z],
                    }),
                    lookahead: LookaheadJson {
                        candidates_tried: l.candidates_tried,
                        samples_simulated: l.samples_simulated,
                        chosen: l.chosen.map(|c| CandidateJson {
                            gamma_rad: c.gamma,
                            theta_scale: c.theta_scale,
                            distance_scale: c.distance_scale,
                        }),
                        budget_exhausted: l.budget_exhausted,
                        peak_velocity_ratio: l.peak_velocity_ratio,
                        peak_acceleration_ratio: l.peak_acceleration_ratio,
                        cycles: l.cycles,
                        expired: l.expired,
                        slice_max_ns: planned.slice_max_ns,
                    },
                },
            }
        })
        .collect();
    let first_ik_failure = result.records.iter().enumerate().find_map(|(k, r)| match r.status {
        SasStatus::IkFailed(e) => Some(format!("sample {k} (t = {:.6} s): {e}", r.t)),
        _ => None,
    });
    let max_position_error = result.max_position_error();
    SummaryJson {
        input: spec.source.name.clone(),
        title: spec.title.clone(),
        robot: spec.robot_name.clone(),
        sas_enabled: spec.sas_enabled,
        predictive: spec.predictive,
        coefficients: spec.coefficients.clone(),
        feasible: result.feasible(),
        first_violation: result.checker.first_violation.as_ref().map(|v| violation_json(spec, result, v)),
        peak_velocity_ratio: result.checker.peak_velocity_ratio,
        peak_acceleration_ratio: result.checker.peak_acceleration_ratio,
        max_deviation_rad: result.max_deviation(),
        max_theta_rad: result.records.iter().map(|r| r.out.theta.abs()).fold(0.0, f64::max),
        max_deviation_allowed_rad: spec.config.max_deviation,
        final_deviation_rad: result.records.last().map_or(0.0, |r| r.deviation),
        max_position_error_m: max_position_error,
        position_kept: max_position_error <= POSITION_KEPT_M,
        predicted_manageable: result.predicted_manageable(),
        sample_count: result.records.len(),
        sample_time_s: spec.program.sample_time(),
        duration_s: spec.program.duration(),
        status_counts: StatusCountsJson {
            nominal: count("nominal"),
            active: count("active"),
            bounds_infeasible: count("bounds-infeasible"),
            ik_failed: count("ik-failed"),
            invalid_sample: count("invalid-sample"),
            out_of_limits: count("out-of-limits"),
        },
        first_ik_failure,
        joint_limits_respected: result.first_limit_violation.is_none(),
        first_joint_limit_violation: result.first_limit_violation.map(|(sample, joint, value_rad)| {
            LimitViolationJson { sample, t_s: result.records.get(sample).map_or(f64::NAN, |r| r.t), joint, value_rad }
        }),
        step_time_ns: StepTimeJson { mean: result.step_ns_mean, max: result.step_ns_max },
        planning_time_ns: result.planned.iter().map(|p| p.planning_ns).sum(),
        joint_velocity_bound: spec.bounds.velocity_max,
        joint_acceleration_bound: spec.bounds.acceleration_max,
        segments,
        warnings: warnings(spec, result),
    }
}

// ---------------------------------------------------------------------------------------------------------
// Files
// ---------------------------------------------------------------------------------------------------------

/// Shortest representation that parses back to the same `f64` (exponent form for very small or large
/// magnitudes).
pub fn num(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".to_string()
    } else if (1e-5..1e16).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// The CSV header.
pub fn csv_header() -> Vec<String> {
    let mut h = vec!["t".to_string()];
    for prefix in ["q", "qd", "qdd"] {
        h.extend((1..=6).map(|i| format!("{prefix}{i}")));
    }
    h.extend(
        ["theta", "active", "deviation_rad", "position_error_m", "status", "reference_rad", "segment", "s"]
            .map(String::from),
    );
    h
}

fn write_csv(path: &Path, result: &RunResult) -> Result<(), String> {
    let file = fs::File::create(path).map_err(|e| e.to_string())?;
    let mut w = csv::Writer::from_writer(BufWriter::new(file));
    w.write_record(csv_header()).map_err(|e| e.to_string())?;
    let mut row: Vec<String> = Vec::with_capacity(27);
    for r in &result.records {
        row.clear();
        row.push(num(r.t));
        for v in r.out.q.iter().chain(r.out.qd.iter()).chain(r.out.qdd.iter()) {
            row.push(num(*v));
        }
        row.push(num(r.out.theta));
        row.push(if r.out.active { "1" } else { "0" }.to_string());
        row.push(num(r.deviation));
        row.push(num(r.position_error));
        row.push(status_name(&r.status).to_string());
        row.push(num(r.out.reference));
        row.push(r.segment.to_string());
        row.push(num(r.s));
        w.write_record(&row).map_err(|e| e.to_string())?;
    }
    w.into_inner().map_err(|e| e.to_string())?.flush().map_err(|e| e.to_string())
}

fn verdict(spec: &RunSpec, result: &RunResult) -> String {
    if result.feasible() {
        return "feasible".to_string();
    }
    match &result.checker.first_violation {
        Some(v) => {
            let v = violation_json(spec, result, v);
            format!("NOT feasible: q{} {} {:.2}× bound at t = {:.3} s", v.joint, v.kind, v.ratio, v.t_s)
        }
        None => format!("NOT feasible: {} IK failure(s)", result.ik_failures()),
    }
}

fn sas_mode(spec: &RunSpec) -> &'static str {
    match (spec.sas_enabled, spec.predictive) {
        (false, _) => "SAS off",
        (true, false) => "SAS on",
        (true, true) => "SAS on (predictive)",
    }
}

/// Intervals of `t` where `on(record)` holds.
fn intervals(records: &[Record], on: impl Fn(&Record) -> bool) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start: Option<f64> = None;
    let mut last_t = 0.0;
    for r in records {
        match (on(r), start) {
            (true, None) => start = Some(r.t),
            (false, Some(s)) => {
                out.push((s, r.t));
                start = None;
            }
            _ => {}
        }
        last_t = r.t;
    }
    if let Some(s) = start {
        out.push((s, last_t));
    }
    out
}

/// Bound lines: (points, joint whose colour to use — `None` when all joints share the bound —, legend label).
type BoundLines = Vec<(Vec<(f64, f64)>, Option<usize>, Option<String>)>;

/// The y axis of a `joints.png` panel is clipped at this multiple of the largest bound, so that the
/// bounds stay readable when a run without the SAS exceeds them by orders of magnitude.
const CLIP_BOUND_MULTIPLE: f64 = 3.0;

/// What one panel of `joints.png` shows.
struct JointPanel<'a> {
    /// Per joint (t, value), already clamped to ±`top`.
    data: Vec<Vec<(f64, f64)>>,
    bounds: BoundLines,
    top: f64,
    caption: String,
    y_label: &'a str,
    violation: Vec<(f64, f64)>,
}

impl<'a> JointPanel<'a> {
    fn new(
        raw: Vec<Vec<(f64, f64)>>,
        (lo, hi): ([f64; 6], [f64; 6]),
        x_range: (f64, f64),
        peak_ratio: f64,
        violation_t: Option<f64>,
        (name, y_label): (&str, &'a str),
    ) -> Self {
        let (t0, t1) = x_range;
        let uniform = lo.iter().all(|v| *v == lo[0]) && hi.iter().all(|v| *v == hi[0]);
        let bounds: BoundLines = if uniform {
            vec![
                (vec![(t0, hi[0]), (t1, hi[0])], None, Some("bound".to_string())),
                (vec![(t0, lo[0]), (t1, lo[0])], None, None),
            ]
        } else {
            // One pair of lines per distinct bound, coloured as its first joint, labelled with its joints.
            let mut lines = BoundLines::new();
            let mut done = [false; 6];
            for j in 0..6 {
                if done[j] {
                    continue;
                }
                let group: Vec<usize> = (j..6).filter(|&k| lo[k] == lo[j] && hi[k] == hi[j]).collect();
                let names: Vec<String> = group.iter().map(|k| format!("q{}", k + 1)).collect();
                for &k in &group {
                    done[k] = true;
                }
                lines.push((vec![(t0, hi[j]), (t1, hi[j])], Some(j), Some(format!("bound {}", names.join(", ")))));
                lines.push((vec![(t0, lo[j]), (t1, lo[j])], Some(j), None));
            }
            lines
        };
        let peak = raw.iter().flatten().map(|(_, v)| v.abs()).filter(|v| v.is_finite()).fold(0.0, f64::max);
        let bound = lo.iter().chain(&hi).map(|v| v.abs()).fold(0.0, f64::max);
        let clipped = peak > CLIP_BOUND_MULTIPLE * bound;
        let top = if clipped { CLIP_BOUND_MULTIPLE * bound } else { 1.12 * peak.max(bound) };
        let data = raw.into_iter().map(|d| d.into_iter().map(|(t, v)| (t, v.clamp(-top, top))).collect()).collect();
        let mut caption = format!("joint {name} (backward differences): peak {peak_ratio:.3}× bound");
        if clipped {
            caption += &format!(" — y axis clipped at {CLIP_BOUND_MULTIPLE}× bound");
        }
        let violation = violation_t.map_or_else(Vec::new, |t| vec![(t, -top), (t, top)]);
        Self { data, bounds, top, caption, y_label, violation }
    }

    fn panel(&self, active: &[(f64, f64)], x_range: (f64, f64)) -> Panel<'_> {
        let mut series = Vec::with_capacity(16);
        for (j, points) in self.data.iter().enumerate() {
            series.push(Series {
                label: Some(format!("q{}", j + 1)),
                points: points.as_slice(),
                color: PALETTE[j],
                style: Style::Line(2),
            });
        }
        for (points, joint, label) in &self.bounds {
            series.push(Series {
                label: label.clone(),
                points: points.as_slice(),
                color: joint.map_or(RGB_BLACK, |j| PALETTE[j]),
                style: Style::Dashed(2),
            });
        }
        if !self.violation.is_empty() {
            series.push(Series {
                label: Some("first violation".to_string()),
                points: &self.violation,
                color: RGB_RED,
                style: Style::Dashed(1),
            });
        }
        Panel {
            caption: Some(self.caption.clone()),
            x_label: "t [s]".to_string(),
            y_label: self.y_label.to_string(),
            series,
            bands: active.to_vec(),
            band_label: (!active.is_empty()).then(|| "SAS active".to_string()),
            x_range: Some(x_range),
            y_range: Some((-self.top, self.top)),
            legend_width: 170,
            legend_lower_left: false,
        }
    }
}

fn write_joint_plot(path: &Path, spec: &RunSpec, result: &RunResult) -> Result<(), String> {
    let records = &result.records;
    let (t0, t1) = (records.first().map_or(0.0, |r| r.t), records.last().map_or(1.0, |r| r.t));
    let x_range = (t0, t1.max(t0 + 1e-9));
    let velocity = (0..6).map(|j| records.iter().map(|r| (r.t, r.out.qd[j])).collect()).collect();
    let acceleration = (0..6).map(|j| records.iter().map(|r| (r.t, r.out.qdd[j])).collect()).collect();
    let b = &spec.bounds;
    let c = &result.checker;
    let violation_t = |kind: &str| {
        c.first_violation.as_ref().map(|v| violation_json(spec, result, v)).filter(|v| v.kind == kind).map(|v| v.t_s)
    };
    let active = intervals(records, |r| r.out.active);
    let velocity = JointPanel::new(
        velocity,
        (b.velocity_min, b.velocity_max),
        x_range,
        c.peak_velocity_ratio,
        violation_t("velocity"),
        ("velocities", "dq/dt [rad/s]"),
    );
    let acceleration = JointPanel::new(
        acceleration,
        (b.acceleration_min, b.acceleration_max),
        x_range,
        c.peak_acceleration_ratio,
        violation_t("acceleration"),
        ("accelerations", "d²q/dt² [rad/s²]"),
    );
    let panels = [velocity.panel(&active, x_range), acceleration.panel(&active, x_range)];
    let title = format!("{} — {} — {}", spec.title, sas_mode(spec), verdict(spec, result));
    panels_png(path, &title, (1500, 1000), &panels)
}

const RGB_BLACK: plotters::style::RGBColor = plotters::style::RGBColor(40, 40, 40);
const RGB_RED: plotters::style::RGBColor = plotters::style::RGBColor(200, 0, 0);

fn write_deviation_plot(path: &Path, spec: &RunSpec, result: &RunResult) -> Result<(), String> {
    let records = &result.records;
    let (t0, t1) = (records.first().map_or(0.0, |r| r.t), records.last().map_or(1.0, |r| r.t));
    let theta: Vec<(f64, f64)> = records.iter().map(|r| (r.t, r.out.theta)).collect();
    let reference: Vec<(f64, f64)> = records.iter().map(|r| (r.t, r.out.reference)).collect();
    let stride = (records.len() / 120).max(1);
    let measured: Vec<(f64, f64)> = records.iter().step_by(stride).map(|r| (r.t, r.deviation)).collect();
    let cap = spec.config.max_deviation;
    let cap_line = vec![(t0, cap), (t1, cap)];
    let windows = intervals(records, |r| r.out.reference != 0.0);
    let peak = theta.iter().chain(&reference).chain(&measured).map(|(_, v)| v.abs()).fold(0.0, f64::max);
    let top = 1.1 * peak.max(cap);
    let bottom = theta.iter().map(|(_, v)| *v).fold(0.0, f64::min).min(0.0) * 1.1 - 0.02 * top;
    let series = vec![
        Series {
            label: Some("θ~ commanded (filter output)".into()),
            points: &theta,
            color: PALETTE[0],
            style: Style::Line(3),
        },
        Series { label: Some("θ (reference)".into()), points: &reference, color: PALETTE[1], style: Style::Dashed(2) },
        Series {
            label: Some("measured: angle(Rᵀ R_FK(q))".into()),
            points: &measured,
            color: PALETTE[2],
            style: Style::Points(3),
        },
        Series { label: Some("max deviation".into()), points: &cap_line, color: RGB_BLACK, style: Style::Dashed(1) },
    ];
    let caption = if spec.sas_enabled {
        format!("orientation deviation, max {:.4} rad (allowed {cap} rad)", result.max_deviation())
    } else {
        "SAS off: the orientation is never modified".to_string()
    };
    let panel = Panel {
        caption: Some(caption),
        x_label: "t [s]".to_string(),
        y_label: "deviation angle [rad]".to_string(),
        series,
        bands: windows.clone(),
        band_label: (!windows.is_empty()).then(|| "activation window".to_string()),
        x_range: Some((t0, t1.max(t0 + 1e-9))),
        y_range: Some((bottom, top)),
        legend_width: 270,
        legend_lower_left: false,
    };
    let title = format!("{} — {} — {}", spec.title, sas_mode(spec), verdict(spec, result));
    panels_png(path, &title, (1500, 650), &[panel])
}

/// What `run` writes, for the shared all-or-nothing output directory (`outdir.rs`).
const OUTPUTS: Outputs = Outputs { command: "run", files: &OUTPUT_FILES };

fn write_all(out: &OutputDir, spec: &RunSpec, result: &RunResult) -> Result<(), String> {
    let name = |f: &str| out.file(f);
    write_csv(&name("joints.csv"), result).map_err(|e| format!("joints.csv: {e}"))?;
    let json = serde_json::to_string_pretty(&summary(spec, result)).map_err(|e| format!("summary.json: {e}"))?;
    fs::write(name("summary.json"), json + "\n").map_err(|e| format!("summary.json: {e}"))?;
    write_joint_plot(&name("joints.png"), spec, result)?;
    write_deviation_plot(&name("deviation.png"), spec, result)?;
    Ok(())
}

/// Writes every output into a temporary directory next to `dir`, then renames it to `dir` (replacing a
/// previous run's directory). On failure nothing is left behind and the previous run is kept.
fn write_outputs(dir: &Path, spec: &RunSpec, result: &RunResult) -> Result<(), CliError> {
    let out = OutputDir::begin("--out", dir, OUTPUTS)?;
    write_all(&out, spec, result).map_err(|e| out.failure(e))?;
    out.commit()
}

fn print_summary(spec: &RunSpec, result: &RunResult, dir: &Path) {
    println!(
        "{}: {} on {}, {} ({} segment(s), {:.3} s)",
        spec.source.name,
        spec.title,
        spec.robot_name,
        sas_mode(spec),
        spec.segments.len(),
        spec.program.duration()
    );
    for (info, planned) in spec.segments.iter().zip(&result.planned) {
        let p = &planned.prediction;
        let (m, reason) = manageability(&p.manageable);
        let mut line = format!(
            "  {}: {} {:.4} m, {} {} m/s, {:.3} s",
            info.path,
            info.kind.name(),
            info.length,
            info.time_law.name(),
            info.speed,
            info.duration
        );
        line += &format!(" — {} singular point(s), min |q5| {:.4} rad", p.detection.len(), p.detection.min_abs_q5);
        if let Some(plan) = &p.plan {
            line +=
                &format!("; θ = {:.4} rad over s ∈ [{:.4}, {:.4}] m", plan.theta, plan.s_activate, plan.s_deactivate);
        }
        line += &format!("; {m}");
        if let Some(reason) = reason {
            line += &format!(" ({reason})");
        }
        line += &format!(" [planning {:.2} ms", planned.planning_ns as f64 / 1e6);
        let cycles = planned.prediction.lookahead.cycles;
        if cycles > 1 {
            line += &format!(
                "; look-ahead over {cycles} cycles, longest slice {:.2} ms",
                planned.slice_max_ns as f64 / 1e6
            );
        }
        line += "]";
        println!("{line}");
    }
    let c = &result.checker;
    println!(
        "  {} samples at {} s: {} (strict checker: peak |dq|/bound {:.4}, |ddq|/bound {:.4})",
        result.records.len(),
        spec.program.sample_time(),
        verdict(spec, result),
        c.peak_velocity_ratio,
        c.peak_acceleration_ratio
    );
    println!(
        "  max deviation {:.6} rad (allowed {}), max position error {:.3e} m",
        result.max_deviation(),
        spec.config.max_deviation,
        result.max_position_error()
    );
    for w in warnings(spec, result) {
        println!("  warning: {w}");
    }
    println!("  step time: mean {:.0} ns, max {} ns (informative)", result.step_ns_mean, result.step_ns_max);
    println!("  wrote {}/{{{}}}", dir.display(), OUTPUT_FILES.join(", "));
}

/// `wristpass run`.
pub fn run(args: &RunArgs) -> Result<(), CliError> {
    let (source, default_out) = match (&args.file, &args.example) {
        (_, Some(name)) if name == "list" => {
            for (name, text) in examples::EXAMPLES {
                let title = text.lines().find_map(|l| l.strip_prefix("title = ")).unwrap_or("").trim_matches('"');
                println!("{name:<20} {title}");
            }
            return Ok(());
        }
        (_, Some(name)) => {
            let text = examples::get(name).ok_or_else(|| {
                CliError::input(format!("--example: unknown example `{name}` (known: {})", examples::names()))
            })?;
            let stem = name.strip_suffix(".toml").unwrap_or(name);
            let source = Source { name: format!("builtin:{stem}.toml"), text: text.to_string(), dir: None };
            (source, Some(PathBuf::from("out").join(stem)))
        }
        (Some(file), None) => (Source::read(file)?, None),
        (None, None) => return Err(CliError::input("give a trajectory FILE or --example NAME")),
    };
    let out = match (&args.out, default_out) {
        (Some(out), _) => out.clone(),
        (None, Some(out)) => out,
        (None, None) => return Err(CliError::input("--out DIR is required")),
    };
    let spec = spec::load(source, Overrides { no_sas: args.no_sas, predictive: args.predictive })?;
    outdir::check("--out", &out, OUTPUTS)?;
    let spread = match args.samples_per_cycle {
        Some(0) => {
            return Err(CliError::input("--samples-per-cycle: 0 would never finish the look-ahead (expected >= 1)"))
        }
        other => other,
    };
    let result = simulate(&spec, spread)?;
    write_outputs(&out, &spec, &result)?;
    if !args.quiet {
        print_summary(&spec, &result, &out);
    }
    if args.require_feasible && !result.feasible() {
        return Err(CliError { code: EXIT_FAILURE, message: format!("the run is {}", verdict(&spec, &result)) });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip() {
        for v in [0.0, 0.1, -1.0 / 3.0, 1e-20, 2.5e-300, 1e20, std::f64::consts::PI, -7.0e-6, 123456.789] {
            let s = num(v);
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
        }
        assert_eq!(num(0.002), "0.002");
        assert_eq!(csv_header().len(), 1 + 18 + 8);
    }
}
