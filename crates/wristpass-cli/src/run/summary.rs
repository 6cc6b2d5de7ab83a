//! `wristpass run`, summary: the verdict, the peaks and warnings, `summary.json` and the text report.

use std::path::Path;

use serde::Serialize;
use wristpass::sas::{Manageability, SasStatus, Unmanageable, Violation};
use wristpass::tolerances::POSITION_KEPT_M;

use super::output::OUTPUT_FILES;
use super::simulation::RunResult;
use crate::spec::RunSpec;
use crate::tolerances::{END_LEFTOVER_RELATIVE, PEAK_SPEED_SHORTFALL_RELATIVE};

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
        if end_speed > 0.0 && left > END_LEFTOVER_RELATIVE * ts {
            out.push(format!(
                "the program ends at non-zero speed ({end_speed} m/s) and its duration {:.6} s is not a whole number \
                 of samples: the last sample is at {last_t:.6} s, so the final {left:.6} s of motion (about {:.6} m) \
                 are left to what follows. End at rest (end_speed = 0 on a last trapezoid, or a double-S), or make \
                 the duration a multiple of sample_time_s",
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
        if info.peak_speed < info.speed * (1.0 - PEAK_SPEED_SHORTFALL_RELATIVE) {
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
        if planned.prediction.lookahead.ended_tilted {
            let hint = if spec.predictive { "" } else { "; --predictive searches more plans" };
            out.push(format!(
                "{}: the segment ends at rest, but no plan the look-ahead tried both stays within the bounds and \
                 is back at the nominal orientation by then (docs/sas.md, \"A segment that ends at rest\"){hint}",
                info.path
            ));
        }
    }
    out
}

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
pub(crate) struct ViolationJson {
    /// `"velocity"`, `"acceleration"` or `"position"` (then `bound` is the limit passed, rad).
    pub(crate) kind: &'static str,
    sample: usize,
    pub(crate) t_s: f64,
    joint: usize,
    value: f64,
    bound: f64,
    ratio: f64,
}

pub(crate) fn violation_json(spec: &RunSpec, result: &RunResult, v: &Violation) -> ViolationJson {
    let (kind, k, joint, value) = match *v {
        Violation::Velocity { k, joint, value } => ("velocity", k, joint, value),
        Violation::Acceleration { k, joint, value } => ("acceleration", k, joint, value),
        Violation::Position { k, joint, value } => ("position", k, joint, value),
    };
    let i = joint.saturating_sub(1).min(5);
    let b = &spec.bounds;
    let limits = spec.robot.limits();
    // For a position, the limit passed (above the upper one, or else below the lower one), whatever the
    // value's sign.
    let above = if kind == "position" { value > limits.upper[i] } else { value >= 0.0 };
    let bound = match (kind, above) {
        ("velocity", true) => b.velocity_max[i],
        ("velocity", false) => -b.velocity_min[i],
        ("position", true) => limits.upper[i],
        ("position", false) => limits.lower[i],
        (_, true) => b.acceleration_max[i],
        (_, false) => -b.acceleration_min[i],
    };
    let t_s = result.records.get(k).map_or(f64::NAN, |r| r.t);
    // A position's ratio: how far past the limit, relative to the limit's distance from the range's middle
    // (1 at the limit, above 1 beyond it), so that it means the same for limits of either sign.
    let ratio = if kind == "position" {
        let middle = 0.5 * (limits.lower[i] + limits.upper[i]);
        (value - middle) / (bound - middle)
    } else {
        value.abs() / bound
    };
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
    /// The segment ends at rest and the committed plan's run ends with θ̃ ≠ 0 (docs/sas.md, "A segment
    /// that ends at rest").
    ended_tilted: bool,
    /// The last window's end (m) moved back so that the segment ends at rest, if one was.
    rest_cut_m: Option<f64>,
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
pub(crate) struct SummaryJson {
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
    /// Most samples the spread look-ahead simulated in one cycle (at most `--samples-per-cycle`).
    lookahead_samples_per_cycle_max: usize,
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

pub(crate) fn summary(spec: &RunSpec, result: &RunResult) -> SummaryJson {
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
                        ended_tilted: l.ended_tilted,
                        rest_cut_m: l.rest_cut,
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
        lookahead_samples_per_cycle_max: result.lookahead_samples_max,
        joint_velocity_bound: spec.bounds.velocity_max,
        joint_acceleration_bound: spec.bounds.acceleration_max,
        segments,
        warnings: warnings(spec, result),
    }
}

/// `feasible`, or why not, in words.
pub(crate) fn verdict(spec: &RunSpec, result: &RunResult) -> String {
    if result.feasible() {
        return "feasible".to_string();
    }
    // The earliest reason, in sample order: a joint held at its position limit, a bound the commanded
    // joints exceed, a sample the SAS could not track (IK failure, invalid sample).
    let time = |k: usize| result.records.get(k).map_or(f64::NAN, |r| r.t);
    let limit_text = |k: usize, joint: usize, value: f64| {
        format!("NOT feasible: q{joint} = {value:.4} rad outside its position limits at t = {:.3} s", time(k))
    };
    let bound = result.checker.first_violation.as_ref().map(|v| {
        let v = violation_json(spec, result, v);
        let text = if v.kind == "position" {
            limit_text(v.sample, v.joint, v.value)
        } else {
            format!("NOT feasible: q{} {} {:.2}× bound at t = {:.3} s", v.joint, v.kind, v.ratio, v.t_s)
        };
        (v.sample, text)
    });
    let held = result.first_limit_violation.map(|(k, joint, value)| (k, limit_text(k, joint, value)));
    let untracked = result.records.iter().enumerate().find_map(|(k, r)| {
        let what = match r.status {
            SasStatus::IkFailed(_) => "the IK failed",
            SasStatus::InvalidSample => "an invalid sample",
            _ => return None,
        };
        Some((k, format!("NOT feasible: {what} at t = {:.3} s ({} IK failure(s) in all)", r.t, result.ik_failures())))
    });
    // `min_by_key` keeps the first of equal samples: a hold (the cause: held joints then exceed the
    // acceleration bounds at that sample) before a bound before an untracked sample.
    [held, bound, untracked]
        .into_iter()
        .flatten()
        .min_by_key(|(k, _)| *k)
        .map_or_else(|| format!("NOT feasible: {} IK failure(s)", result.ik_failures()), |(_, text)| text)
}

/// `SAS off`, `SAS on` or `SAS on (predictive)`.
pub(crate) fn sas_mode(spec: &RunSpec) -> &'static str {
    match (spec.sas_enabled, spec.predictive) {
        (false, _) => "SAS off",
        (true, false) => "SAS on",
        (true, true) => "SAS on (predictive)",
    }
}

/// The text report on stdout.
pub(crate) fn print_summary(spec: &RunSpec, result: &RunResult, dir: &Path) -> Result<(), crate::error::CliError> {
    crate::say!(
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
        crate::say!("{line}");
    }
    let c = &result.checker;
    crate::say!(
        "  {} samples at {} s: {} (strict checker: peak |dq|/bound {:.4}, |ddq|/bound {:.4})",
        result.records.len(),
        spec.program.sample_time(),
        verdict(spec, result),
        c.peak_velocity_ratio,
        c.peak_acceleration_ratio
    );
    crate::say!(
        "  max deviation {:.6} rad (allowed {}), max position error {:.3e} m",
        result.max_deviation(),
        spec.config.max_deviation,
        result.max_position_error()
    );
    for w in warnings(spec, result) {
        crate::say!("  warning: {w}");
    }
    crate::say!("  step time: mean {:.0} ns, max {} ns (informative)", result.step_ns_mean, result.step_ns_max);
    if result.lookahead_samples_max > 0 {
        crate::say!("  spread look-ahead: at most {} simulated samples in one cycle", result.lookahead_samples_max);
    }
    crate::say!("  wrote {}/{{{}}}", dir.display(), OUTPUT_FILES.join(", "));
    Ok(())
}
