//! `wristpass run`, simulation: drives the [`Controller`] over the whole program, one `update` per sample,
//! and records every sample with its FK check, the planning results and the call times.

use std::time::Instant;

use wristpass::kinematics::IkError;
use wristpass::math::rotation_angle_between;
use wristpass::sas::{Manageability, Prediction, SasError, SasMode, SasOutput, SasStatus, StrictChecker};
use wristpass::{Controller, ControllerConfig, ControllerError, ControllerOutput, InitialState, Mode, Status};

use crate::error::CliError;
use crate::spec::RunSpec;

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
    /// Most samples the spread look-ahead simulated in one `update` (`ControllerOutput::lookahead_samples`;
    /// 0 without a spread look-ahead).
    pub lookahead_samples_max: usize,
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
    simulate_cancellable(spec, spread, &|| false)
}

/// [`simulate`], stopped when `cancelled()` (asked before every control cycle) returns true: the Python
/// package's Ctrl-C.
///
/// # Errors
/// Those of [`simulate`]; the failure `interrupted` once cancelled.
pub fn simulate_cancellable(
    spec: &RunSpec,
    spread: Option<usize>,
    cancelled: &dyn Fn() -> bool,
) -> Result<RunResult, CliError> {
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
    // A program that starts at rest is judged from rest, as the controller plans it (`Sas::reset_at_rest`).
    if spec.program.starts_at_rest() {
        checker = checker.with_history(spec.initial, spec.initial, 2);
    }
    let mut out = ControllerOutput::default();
    let (mut cycle_ns_total, mut cycle_ns_max, mut cycles) = (0u128, 0u128, 0usize);
    let mut first_limit_violation = None;
    let mut lookahead_samples_max = 0;
    loop {
        if cancelled() {
            return Err(CliError::failure("interrupted"));
        }
        // The segment whose spread look-ahead runs in this cycle, if any.
        let searching = controller.lookahead_segment();
        let start = Instant::now();
        let result = controller.update(&mut out);
        let ns = start.elapsed().as_nanos();
        lookahead_samples_max = lookahead_samples_max.max(out.lookahead_samples);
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
    Ok(RunResult {
        records,
        planned,
        checker,
        step_ns_mean,
        step_ns_max: cycle_ns_max,
        first_limit_violation,
        lookahead_samples_max,
    })
}

/// A controller error as a CLI error naming the file and the segment.
pub fn controller_error(spec: &RunSpec, e: ControllerError) -> CliError {
    match e {
        ControllerError::Segment { index, error } => segment_error(spec, index, error),
        other => CliError::input(format!("{}: `sas`: {other}", spec.source.name)),
    }
}
