//! Runs one trajectory through each method and judges it with the protocol's criterion ([`Judge`]).
//!
//! Methods:
//! * `paper`: the paper's SAS, [`SasConfig::default`] (its look-ahead gives the prediction);
//! * `predictive`: the SAS with [`LookaheadConfig::predictive`], look-ahead run to the end at
//!   `begin_segment`;
//! * `predictive-spread`: the same search spread over the control cycles
//!   ([`ControllerConfig::samples_per_cycle`]), at most [`RunnerConfig::spread_samples_per_cycle`] simulated samples
//!   per cycle: what a controller gets when its cycle cannot hold the whole search;
//! * `bypass`: [`Mode::Bypass`], plain IK with continuity;
//! * `dls`: damped least squares ([`crate::dls`]);
//! * `static`: the paper's static constant-θ run, R̃ = R·Rot(ᵀk̂, θ) on the whole segment, θ from eq. 24,
//!   ᵀk̂ from [`rotation_axis_with`] at the detector's singularity, no filter;
//! * `ceiling` (not a method of its own, an option): an offline grid search over γ, θ and d_a for each
//!   trajectory the paper's SAS fails.

use nalgebra::{Matrix3, Rotation3, Unit, Vector3, Vector6};
use serde::Serialize;
use wristpass::kinematics::{Joints, Robot};
use wristpass::math::axis_angle;
use wristpass::sas::detector::{self, SharedDetection, Singularity};
use wristpass::sas::orientation_modifier::{plan, rotation_axis_with};
use wristpass::sas::{
    ActivationPlan, JointBounds, LookaheadConfig, Manageability, Plans, Prediction, Sas, SasConfig, SasOutput,
    SasStatus,
};
use wristpass::trajectory::{Program, Sample, Segment};
use wristpass::{Controller, ControllerConfig, ControllerError, ControllerOutput, InitialState, Mode, Status};

use crate::dls::{self, DlsConfig};
use crate::judge::{Failure, Judge};
use crate::testset::TestLine;

/// A method of the comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// The paper's SAS.
    Paper,
    /// The predictive SAS (look-ahead over a candidate set).
    Predictive,
    /// The predictive SAS with its look-ahead spread over the control cycles.
    PredictiveSpread,
    /// Plain IK with continuity.
    Bypass,
    /// Damped least squares CLIK.
    Dls,
    /// The paper's static constant-θ run.
    Static,
}

impl Method {
    /// Every method, in record order.
    pub const ALL: [Method; 6] =
        [Method::Paper, Method::Predictive, Method::PredictiveSpread, Method::Bypass, Method::Dls, Method::Static];

    /// Name used on the command line and in the records.
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Predictive => "predictive",
            Self::PredictiveSpread => "predictive-spread",
            Self::Bypass => "bypass",
            Self::Dls => "dls",
            Self::Static => "static",
        }
    }

    /// Parses a name.
    ///
    /// # Errors
    /// A message listing the valid names.
    pub fn parse(name: &str) -> Result<Self, String> {
        Self::ALL.iter().copied().find(|m| m.name() == name.trim()).ok_or_else(|| {
            format!(
                "unknown method `{name}` (expected one of paper, predictive, predictive-spread, bypass, dls, static)"
            )
        })
    }
}

/// The grid of the `--ceiling` search (issue #7).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CeilingConfig {
    /// γ values (rad). Default: 24 values over (−π, π].
    pub gammas: Vec<f64>,
    /// Factors on θ of eq. 24 (θ is capped at the maximum deviation). Default 0.3, 0.6, …, 3.0.
    pub theta_scales: Vec<f64>,
    /// Factors on d_a of eq. 25. Default 0.5, 0.9, …, 2.5.
    pub distance_scales: Vec<f64>,
    /// When no grid point passes: the predictive look-ahead run offline with this much more effort
    /// (sample budget, pattern-search runs and levels). Its runs include the real-time search's, in
    /// either order of the first two ([`LookaheadConfig::paper_first`]), so the ceiling is never below the
    /// predictive SAS on the same trajectory.
    #[serde(skip)]
    pub search: LookaheadConfig,
}

impl Default for CeilingConfig {
    fn default() -> Self {
        let pi = std::f64::consts::PI;
        Self {
            gammas: (0..24).map(|i| -pi + f64::from(i + 1) * 2.0 * pi / 24.0).collect(),
            theta_scales: (0..10).map(|i| 0.3 * f64::from(i + 1)).collect(),
            distance_scales: (0..6).map(|i| 0.5 + 0.4 * f64::from(i)).collect(),
            search: LookaheadConfig {
                max_samples: 4_000_000,
                refine_runs: 1000,
                refine_levels: 6,
                least_deviation: true,
                ..LookaheadConfig::predictive()
            },
        }
    }
}

/// Default share of the look-ahead per 2 ms cycle for `predictive-spread` (simulated samples): about
/// 0.5 ms of the cycle on the development machine (`cargo bench -p wristpass-campaign`).
pub const DEFAULT_SPREAD_SAMPLES_PER_CYCLE: usize = 500;

/// Everything the runner needs.
#[derive(Clone, Debug)]
pub struct RunnerConfig {
    /// The robot.
    pub robot: Robot,
    /// Joint bounds of the criterion and of the SAS. Paper: ±10 rad/s, ±25 rad/s².
    pub bounds: JointBounds,
    /// The paper SAS settings (the other SAS methods start from them).
    pub sas: SasConfig,
    /// Look-ahead of the `paper` method (default: enabled, not predictive — it only predicts).
    pub paper_lookahead: LookaheadConfig,
    /// Look-ahead of the `predictive` and `predictive-spread` methods.
    pub predictive_lookahead: LookaheadConfig,
    /// `predictive-spread`: most simulated samples per control cycle. Default 500.
    pub spread_samples_per_cycle: usize,
    /// DLS baseline settings.
    pub dls: DlsConfig,
    /// Methods to run, in record order.
    pub methods: Vec<Method>,
    /// The ceiling grid, when requested.
    pub ceiling: Option<CeilingConfig>,
    /// Enforce the robot's joint position limits (the default; docs/sas.md, "Joint position limits"). Off:
    /// the SAS, the look-ahead and the judge run on the robot with its limits removed, which is the paper's
    /// success criterion (velocity and acceleration bounds only), for comparisons with its Table II. The
    /// test set is built with the limits either way.
    pub position_limits: bool,
}

impl RunnerConfig {
    /// The paper's settings for `robot` with the given methods.
    pub fn paper(robot: Robot, methods: Vec<Method>) -> Self {
        Self {
            robot,
            bounds: JointBounds::symmetric(10.0, 25.0),
            sas: SasConfig::default(),
            paper_lookahead: LookaheadConfig::default(),
            predictive_lookahead: LookaheadConfig::predictive(),
            spread_samples_per_cycle: DEFAULT_SPREAD_SAMPLES_PER_CYCLE,
            dls: DlsConfig::default(),
            methods,
            ceiling: None,
            position_limits: true,
        }
    }
}

/// One record per trajectory and method (a row of `records.csv`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Record {
    /// Stable trajectory id `d{mm}-v{speed}-p{pose}-c{centre}-l{direction}`.
    pub id: String,
    /// Method name (`paper`, `predictive`, `bypass`, `dls`, `static`, `ceiling`).
    pub method: &'static str,
    /// Pose index (1-based).
    pub pose: usize,
    /// Direction index (0-based).
    pub direction: usize,
    /// Azimuth (deg).
    pub azimuth_deg: f64,
    /// Elevation (deg).
    pub elevation_deg: f64,
    /// Offset d (mm).
    pub offset_mm: f64,
    /// Centre index.
    pub centre: usize,
    /// Tool speed (m/s).
    pub speed: f64,
    /// The protocol's success: bounds, IK, position kept and deviation within the maximum.
    pub success: bool,
    /// First failure.
    pub failure: Option<Failure>,
    /// Sample of the first failure.
    pub failure_sample: Option<usize>,
    /// Joint bounds respected at every sample (strict checker only).
    pub bounds_respected: bool,
    /// Position kept and deviation within the maximum at every sample.
    pub path_kept: bool,
    /// Position within 1 mm and deviation within the maximum at every sample (the loose path check reported
    /// for DLS).
    pub path_within_1mm: bool,
    /// The prediction of `begin_segment` said manageable (None: not predicted).
    pub predicted_manageable: Option<bool>,
    /// Peak max|q̇ᵢ|/q̇⁺ over the run.
    pub peak_velocity_ratio: f64,
    /// Peak max|q̈ᵢ|/q̈⁺ over the run.
    pub peak_acceleration_ratio: f64,
    /// Largest orientation deviation (rad).
    pub max_deviation: f64,
    /// Largest position error (m).
    pub max_position_error: f64,
    /// θ of the (first) plan (rad).
    pub theta: Option<f64>,
    /// d_a of the (first) plan (m).
    pub activation_distance: Option<f64>,
    /// |q5′(s*)| (rad/m) of the singular point the first plan is for (the first point when there is no plan).
    pub q5_slope: Option<f64>,
    /// s* (m) of the same point.
    pub s_star: Option<f64>,
    /// Smallest nominal |q5| on the segment (rad), from the detector.
    pub min_abs_q5: Option<f64>,
    /// Singular points detected.
    pub singularities: usize,
    /// Look-ahead: candidates simulated (ceiling: grid points tried).
    pub lookahead_candidates: usize,
    /// Look-ahead: samples simulated.
    pub lookahead_samples: usize,
    /// Look-ahead: control cycles it took (1: all at `begin_segment`; 0: it did not run).
    pub lookahead_cycles: usize,
    /// Look-ahead: candidates skipped because their window had opened before the search reached them.
    pub lookahead_expired: usize,
    /// Chosen candidate γ (predictive, ceiling).
    pub chosen_gamma: Option<f64>,
    /// Chosen candidate θ factor.
    pub chosen_theta_scale: Option<f64>,
    /// Chosen candidate d_a factor.
    pub chosen_distance_scale: Option<f64>,
    /// Samples run.
    pub samples: usize,
    /// Samples whose step reported [`SasStatus::BoundsInfeasible`] (`Status::BoundsInfeasible` through the
    /// controller): the equivalent bound evaluator found no filter acceleration meeting every joint bound
    /// and took the least-violating one (`docs/sas.md`). SAS methods (`paper`, `predictive`,
    /// `predictive-spread`, `bypass`); 0 for `dls` and `static`; `ceiling` copies it from the record whose
    /// outcome it copies, or from its own run for a grid point (of a failed ceiling search: 0).
    pub bounds_infeasible_samples: usize,
    /// The first such sample (0-based, as `failure_sample`), if any.
    pub first_bounds_infeasible_sample: Option<usize>,
}

/// One trajectory: a test line at a speed.
#[derive(Clone, Copy, Debug)]
pub struct Trajectory {
    /// The line.
    pub line: TestLine,
    /// Speed (m/s).
    pub speed: f64,
}

impl Trajectory {
    /// Stable id.
    pub fn id(&self) -> String {
        format!(
            "d{}-v{}-p{}-c{}-l{}",
            self.line.offset_mm, self.speed, self.line.pose, self.line.centre, self.line.direction.index
        )
    }
}

pub(crate) fn empty_record(t: &Trajectory, method: &'static str) -> Record {
    Record {
        id: t.id(),
        method,
        pose: t.line.pose,
        direction: t.line.direction.index,
        azimuth_deg: t.line.direction.azimuth_deg,
        elevation_deg: t.line.direction.elevation_deg,
        offset_mm: t.line.offset_mm,
        centre: t.line.centre,
        speed: t.speed,
        success: false,
        failure: None,
        failure_sample: None,
        bounds_respected: false,
        path_kept: false,
        path_within_1mm: false,
        predicted_manageable: None,
        peak_velocity_ratio: 0.0,
        peak_acceleration_ratio: 0.0,
        max_deviation: 0.0,
        max_position_error: 0.0,
        theta: None,
        activation_distance: None,
        q5_slope: None,
        s_star: None,
        min_abs_q5: None,
        singularities: 0,
        lookahead_candidates: 0,
        lookahead_samples: 0,
        lookahead_cycles: 0,
        lookahead_expired: 0,
        chosen_gamma: None,
        chosen_theta_scale: None,
        chosen_distance_scale: None,
        samples: 0,
        bounds_infeasible_samples: 0,
        first_bounds_infeasible_sample: None,
    }
}

/// The judged outcome of another record of the same trajectory.
fn copy_outcome(r: &mut Record, from: &Record) {
    r.success = from.success;
    r.failure = from.failure;
    r.failure_sample = from.failure_sample;
    r.bounds_respected = from.bounds_respected;
    r.path_kept = from.path_kept;
    r.path_within_1mm = from.path_within_1mm;
    r.peak_velocity_ratio = from.peak_velocity_ratio;
    r.peak_acceleration_ratio = from.peak_acceleration_ratio;
    r.max_deviation = from.max_deviation;
    r.max_position_error = from.max_position_error;
    r.samples = from.samples;
    r.bounds_infeasible_samples = from.bounds_infeasible_samples;
    r.first_bounds_infeasible_sample = from.first_bounds_infeasible_sample;
}

pub(crate) fn fill_judge(r: &mut Record, judge: &Judge) {
    r.success = judge.success();
    r.failure = judge.first_failure.map(|(_, f)| f);
    r.failure_sample = judge.first_failure.map(|(k, _)| k);
    // A run stopped early (by the IK or at a position limit) is judged on a prefix: neither its bounds nor
    // its path count as kept, whatever failed before the stop.
    r.bounds_respected = judge.first_bound_violation.is_none() && !judge.stopped;
    r.path_kept = judge.first_path_failure.is_none() && !judge.stopped;
    r.path_within_1mm = judge.path_within_loose() && !judge.stopped;
    r.peak_velocity_ratio = judge.checker.peak_velocity_ratio;
    r.peak_acceleration_ratio = judge.checker.peak_acceleration_ratio;
    r.max_deviation = judge.max_deviation_seen;
    r.max_position_error = judge.max_position_error;
    r.samples = judge.samples();
}

pub(crate) fn fill_prediction(r: &mut Record, p: &Prediction) {
    // s* and |q5′(s*)| of the point the first plan is for, so that they go with its θ and d_a: with
    // `ClippedWindow::SkipNarrow` the first point may get no plan. With no plan, the first point's.
    let planned = p.plan.and_then(|plan| p.detection.iter().find(|s| s.s_star == plan.s_star));
    // Every plan copies its s* from a detected point (`orientation_modifier::plan`).
    debug_assert!(p.plan.is_none() || planned.is_some(), "a plan whose s* is no detected point's");
    let point = planned.or(p.detection.get(0));
    r.singularities = p.detection.minima_found;
    r.min_abs_q5 = Some(p.detection.min_abs_q5);
    r.q5_slope = point.map(|s| s.q5_slope);
    r.s_star = point.map(|s| s.s_star);
    r.theta = p.plan.map(|pl| pl.theta);
    r.activation_distance = p.plan.map(|pl| pl.activation_distance);
    r.predicted_manageable = match p.manageable {
        Manageability::Manageable | Manageability::NoSingularity => Some(true),
        Manageability::Unmanageable(_) => Some(false),
        Manageability::NotChecked => None,
    };
    r.lookahead_candidates = p.lookahead.candidates_tried;
    r.lookahead_samples = p.lookahead.samples_simulated;
    r.lookahead_cycles = p.lookahead.cycles;
    r.lookahead_expired = p.lookahead.expired;
    if let Some(c) = p.lookahead.chosen {
        r.chosen_gamma = Some(c.gamma);
        r.chosen_theta_scale = Some(c.theta_scale);
        r.chosen_distance_scale = Some(c.distance_scale);
    }
}

/// The samples of a run whose step reported [`SasStatus::BoundsInfeasible`] (the records'
/// `bounds_infeasible_samples` and `first_bounds_infeasible_sample`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InfeasibleSamples {
    /// How many.
    pub count: usize,
    /// The first one (0-based sample index of the program).
    pub first: Option<usize>,
}

impl InfeasibleSamples {
    /// Counts sample `k`.
    pub fn note(&mut self, k: usize) {
        self.count += 1;
        self.first.get_or_insert(k);
    }

    /// These samples followed by those of `later` (a run continued from where this one stopped).
    pub fn then(self, later: Self) -> Self {
        Self { count: self.count + later.count, first: self.first.or(later.first) }
    }

    /// Writes them into the record's columns.
    pub fn fill(self, r: &mut Record) {
        r.bounds_infeasible_samples = self.count;
        r.first_bounds_infeasible_sample = self.first;
    }
}

/// Steps `sas` over `program` from sample `k` (stopping before the first sample with `s ≥ stop_at_s` when
/// given), judging every output; with `early_exit` it stops at the first failure. Returns the samples
/// whose step was [`SasStatus::BoundsInfeasible`].
pub fn simulate(
    sas: &mut Sas,
    program: &Program<1>,
    k: &mut usize,
    judge: &mut Judge,
    stop_at_s: Option<f64>,
    early_exit: bool,
) -> InfeasibleSamples {
    simulate_with(sas, program, k, judge, stop_at_s, early_exit, |_| {})
}

/// As [`simulate`], calling `after_step` after every step (the rest of the control cycle).
pub fn simulate_with(
    sas: &mut Sas,
    program: &Program<1>,
    k: &mut usize,
    judge: &mut Judge,
    stop_at_s: Option<f64>,
    early_exit: bool,
    mut after_step: impl FnMut(&mut Sas),
) -> InfeasibleSamples {
    let (mut sample, mut out) = (Sample::default(), SasOutput::default());
    let mut infeasible = InfeasibleSamples::default();
    while program.sample(*k, &mut sample) {
        if stop_at_s.is_some_and(|s| sample.s >= s) {
            return infeasible;
        }
        *k += 1;
        match sas.step(&sample, &mut out) {
            SasStatus::IkFailed(_) | SasStatus::InvalidSample | SasStatus::NotReady => {
                judge.ik_failed();
                return infeasible;
            }
            SasStatus::OutOfLimits { .. } => {
                judge.out_of_limits();
                return infeasible;
            }
            SasStatus::BoundsInfeasible => infeasible.note(*k - 1),
            SasStatus::Nominal | SasStatus::Active => {}
        }
        if !judge.push(&sample, &out.q) && early_exit {
            return infeasible;
        }
        after_step(sas);
    }
    infeasible
}

/// A finished SAS run of one trajectory ([`Runner::run_sas_reusing`]): its record, the SAS settings it ran
/// with, and the plans installed when its segment started (`None` when a spread look-ahead could change
/// them during the run, or the controller could not start).
struct FinishedRun {
    sas: SasConfig,
    plans: Option<Plans>,
    record: Record,
}

/// The runner: the controller settings of each SAS method, validated once.
#[derive(Clone, Debug)]
pub struct Runner {
    config: RunnerConfig,
    paper: ControllerConfig,
    predictive: ControllerConfig,
    predictive_spread: ControllerConfig,
    bypass: ControllerConfig,
    /// The paper SAS without look-ahead (the ceiling search and tuning start from it).
    plain: Sas,
    /// The ceiling's offline look-ahead (when a ceiling is configured).
    ceiling_search: Option<ControllerConfig>,
}

impl Runner {
    /// Validates the settings of every method.
    ///
    /// # Errors
    /// A message naming the bad setting.
    pub fn new(mut config: RunnerConfig) -> Result<Self, String> {
        config.dls.validate()?;
        if !config.position_limits {
            config.robot = config
                .robot
                .with_limits(wristpass::kinematics::JointLimits::unlimited())
                .map_err(|e| format!("robot without limits: {e}"))?;
        }
        let build = |mode: Mode, lookahead: LookaheadConfig, samples_per_cycle: Option<usize>| {
            let c = ControllerConfig { mode, samples_per_cycle, sas: config.sas, lookahead };
            c.validate().map(|()| c).map_err(|e| format!("SAS settings: {e}"))
        };
        config.bounds.validate().map_err(|e| format!("SAS settings: {e}"))?;
        let paper = build(Mode::Paper, config.paper_lookahead, None)?;
        let predictive = build(Mode::Predictive, config.predictive_lookahead, None)?;
        let predictive_spread =
            build(Mode::Predictive, config.predictive_lookahead, Some(config.spread_samples_per_cycle))?;
        let bypass = build(Mode::Bypass, LookaheadConfig::default(), None)?;
        let plain = Sas::new(config.robot, config.bounds, config.sas)
            .and_then(|s| s.with_lookahead(LookaheadConfig { enabled: false, ..LookaheadConfig::default() }))
            .map_err(|e| format!("SAS settings: {e}"))?;
        let ceiling_search = match &config.ceiling {
            Some(grid) => Some(build(Mode::Predictive, grid.search, None)?),
            None => None,
        };
        Ok(Self { config, paper, predictive, predictive_spread, bypass, plain, ceiling_search })
    }

    /// The settings.
    pub fn config(&self) -> &RunnerConfig {
        &self.config
    }

    /// The paper SAS without look-ahead.
    pub fn plain_sas(&self) -> &Sas {
        &self.plain
    }

    pub(crate) fn new_judge(&self) -> Judge {
        Judge::new(self.config.robot, self.config.bounds, self.config.sas.sample_time, self.config.sas.max_deviation)
    }

    /// Runs `trajectory` through every configured method (and the ceiling search if configured); records
    /// in method order, the ceiling last.
    pub fn run(&self, trajectory: &Trajectory) -> Vec<Record> {
        self.run_shared(trajectory, &mut Vec::new())
    }

    /// `line` at each of `speeds`: `[run(line at speeds[0]), run(line at speeds[1]), …]`, with the same
    /// records, but the detector marched once per distinct geometry instead of once per method and speed
    /// ([`SharedDetection`]: the speeds whose sample grid keeps the same path share one detection).
    pub fn run_line(&self, line: &TestLine, speeds: &[f64]) -> Vec<Vec<Record>> {
        let mut shared = Vec::new();
        speeds.iter().map(|&speed| self.run_shared(&Trajectory { line: *line, speed }, &mut shared)).collect()
    }

    /// The detection of `segment` from the line's start joints: one of `cache` when it applies, else
    /// detected and added to it. None when it cannot be shared or the detector fails (each method then
    /// detects, and reports a failure, as without sharing).
    fn shared_detection(
        &self,
        t: &Trajectory,
        segment: &Segment,
        cache: &mut Vec<SharedDetection>,
    ) -> Option<SharedDetection> {
        let (robot, q0, config) = (&self.config.robot, &t.line.q_start, &self.config.sas.detector);
        if !SharedDetection::shareable(config) {
            return None;
        }
        if let Some(d) = cache.iter().find(|d| d.applies_to(robot, segment, q0, config)) {
            return Some(d.clone());
        }
        let d = SharedDetection::detect(robot, segment, q0, config).ok()?;
        cache.push(d.clone());
        Some(d)
    }

    /// [`Runner::run`] with the detections of `cache` reused where they apply (new ones are added).
    fn run_shared(&self, trajectory: &Trajectory, cache: &mut Vec<SharedDetection>) -> Vec<Record> {
        let mut records = Vec::with_capacity(self.config.methods.len() + 1);
        let built = trajectory.line.program(trajectory.speed, self.config.sas.sample_time);
        let Ok((segment, program)) = built else {
            for m in &self.config.methods {
                let mut r = empty_record(trajectory, m.name());
                r.failure = Some(Failure::Ik);
                records.push(r);
            }
            return records;
        };
        let shared = self.shared_detection(trajectory, &segment, cache);
        let shared = shared.as_ref();
        // The paper SAS's run, for the predictive SAS to take when its search commits the paper's own plan,
        // and for the ceiling.
        let mut paper_run = None;
        for &m in &self.config.methods {
            let r = match m {
                Method::Paper => {
                    let run = self.run_sas_reusing(&self.paper, trajectory, &program, m, shared, None);
                    let record = run.record.clone();
                    paper_run = Some(run);
                    record
                }
                Method::Predictive => {
                    self.run_sas_reusing(&self.predictive, trajectory, &program, m, shared, paper_run.as_ref()).record
                }
                Method::PredictiveSpread => self.run_sas(&self.predictive_spread, trajectory, &program, m, shared),
                Method::Bypass => self.run_sas(&self.bypass, trajectory, &program, m, shared),
                Method::Dls => self.run_dls(trajectory, &program),
                Method::Static => self.run_static(trajectory, &segment, &program, shared),
            };
            records.push(r);
        }
        if let Some(grid) = &self.config.ceiling {
            let paper = match paper_run {
                Some(run) => run.record,
                None => self.run_sas(&self.paper, trajectory, &program, Method::Paper, shared),
            };
            records.push(self.ceiling(trajectory, &segment, &program, grid, &paper, shared));
        }
        records
    }

    /// Runs one SAS method through the [`Controller`] (full run, no early exit, so that the peaks cover
    /// the whole trajectory); `controller` gives the mode, the look-ahead and its share per cycle. The
    /// prediction is the controller's at the end of the run (a spread search not over by then: not
    /// checked). `shared`: a detection to reuse where it applies ([`Controller::with_detection`]; the
    /// record is the same as with `None`).
    pub fn run_sas(
        &self,
        controller: &ControllerConfig,
        t: &Trajectory,
        program: &Program<1>,
        method: Method,
        shared: Option<&SharedDetection>,
    ) -> Record {
        self.run_sas_reusing(controller, t, program, method, shared, None).record
    }

    /// [`Runner::run_sas`], taking the outcome of `earlier` (a run of the same trajectory) instead of
    /// running again when that run is bound to be the same: same SAS settings, the whole look-ahead done
    /// at planning time, and the same plans installed when the segment starts. From there the controller
    /// only steps the SAS, deterministically, so every sample, and the judge's verdict, is the same. This
    /// is what the predictive SAS does whenever its search commits the paper's own plan (most lines);
    /// its prediction (look-ahead report, chosen candidate) is its own.
    fn run_sas_reusing(
        &self,
        controller: &ControllerConfig,
        t: &Trajectory,
        program: &Program<1>,
        method: Method,
        shared: Option<&SharedDetection>,
        earlier: Option<&FinishedRun>,
    ) -> FinishedRun {
        let mut r = empty_record(t, method.name());
        let sas = controller.effective_sas();
        let built = Controller::with_detection(
            self.config.robot,
            self.config.bounds,
            *controller,
            program.clone(),
            InitialState::Joints(t.line.q_start),
            shared.cloned(),
        );
        let mut controller = match built {
            Ok(c) => c,
            Err(e) => {
                r.failure = Some(if matches!(e, ControllerError::InitialOutOfLimits(_)) {
                    Failure::Limits
                } else {
                    Failure::Ik
                });
                // A segment that cannot be started fails at its first sample; bad initial joints before.
                r.failure_sample = matches!(e, ControllerError::Segment { .. }).then_some(0);
                return FinishedRun { sas, plans: None, record: r };
            }
        };
        let plans = controller.config().samples_per_cycle.is_none().then(|| controller.sas().current_plans().clone());
        if let Some(done) = earlier.filter(|e| e.sas == sas && e.plans.is_some() && e.plans == plans) {
            if let Some(prediction) = controller.prediction(0) {
                fill_prediction(&mut r, prediction);
            }
            copy_outcome(&mut r, &done.record);
            return FinishedRun { sas, plans, record: r };
        }
        let mut judge = self.new_judge();
        let mut out = ControllerOutput::default();
        let (mut k, mut infeasible) = (0, InfeasibleSamples::default());
        loop {
            match controller.update(&mut out) {
                Ok(Status::Finished) => break,
                Ok(status @ (Status::Nominal | Status::Active | Status::BoundsInfeasible)) => {
                    if status == Status::BoundsInfeasible {
                        infeasible.note(k);
                    }
                    judge.push(&out.sample, &out.command.q);
                    k += 1;
                }
                Err(ControllerError::OutOfLimits { .. }) => {
                    judge.out_of_limits();
                    break;
                }
                Err(_) => {
                    judge.ik_failed();
                    break;
                }
            }
        }
        if let Some(prediction) = controller.prediction(0) {
            fill_prediction(&mut r, prediction);
        }
        fill_judge(&mut r, &judge);
        infeasible.fill(&mut r);
        FinishedRun { sas, plans, record: r }
    }

    /// The DLS baseline.
    pub fn run_dls(&self, t: &Trajectory, program: &Program<1>) -> Record {
        let mut r = empty_record(t, Method::Dls.name());
        let robot = &self.config.robot;
        let ts = self.config.sas.sample_time;
        let mut judge = self.new_judge();
        let mut sample = Sample::default();
        let mut q = t.line.q_start;
        let (mut p_prev, mut r_prev) = (Vector3::zeros(), Rotation3::identity());
        let mut k = 0;
        while program.sample(k, &mut sample) {
            if k > 0 {
                let v = sample.velocity;
                let w = sample.angular_velocity;
                let xi = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
                q = dls::step(robot, &self.config.dls, &q, &p_prev, &r_prev, &xi, ts);
                if !q.iter().all(|x| x.is_finite()) {
                    judge.ik_failed();
                    break;
                }
            }
            judge.push(&sample, &q);
            p_prev = sample.position;
            r_prev = sample.rotation;
            k += 1;
        }
        fill_judge(&mut r, &judge);
        r
    }

    /// Detects the singular points of the nominal segment from the line's initial joints.
    pub fn detect(&self, t: &Trajectory, segment: &Segment) -> Option<detector::Detection> {
        detector::detect(&self.config.robot, segment, &t.line.q_start, &self.config.sas.detector).ok()
    }

    /// The paper's static run with θ from eq. 24 (capped at the maximum deviation) and γ of the config;
    /// `shared` as in [`Runner::run_sas`].
    pub fn run_static(
        &self,
        t: &Trajectory,
        segment: &Segment,
        program: &Program<1>,
        shared: Option<&SharedDetection>,
    ) -> Record {
        let mut r = empty_record(t, Method::Static.name());
        let (robot, q0, config) = (&self.config.robot, &t.line.q_start, &self.config.sas.detector);
        let reused = shared.and_then(|d| d.for_segment(robot, segment, q0, config));
        let Some(detection) = reused.or_else(|| self.detect(t, segment)) else {
            r.failure = Some(Failure::Ik);
            return r;
        };
        r.singularities = detection.minima_found;
        r.min_abs_q5 = Some(detection.min_abs_q5);
        let cfg = &self.config.sas;
        let (axis, theta) = match detection.get(0) {
            Some(s) => {
                r.q5_slope = Some(s.q5_slope);
                r.s_star = Some(s.s_star);
                let theta = cfg.theta_law.theta(s.q5_slope, s.speed).min(cfg.max_deviation);
                (rotation_axis_with(&self.config.robot, s, cfg.gamma, cfg.axis), theta)
            }
            None => (Vector3::x_axis(), 0.0),
        };
        r.theta = Some(theta);
        let judge = static_run(&self.config.robot, self.new_judge(), &t.line.q_start, program, &axis, theta, false);
        fill_judge(&mut r, &judge);
        r
    }

    /// The ceiling search (issue #7): success if the paper SAS succeeds, or no modification (θ = 0) does, or
    /// any grid point (γ, θ factor, d_a factor) does, via [`Sas::override_first_point_plan`] on the first singular point. The nominal prefix up to
    /// the earliest window start is simulated once and shared; each candidate stops at its first failure.
    /// `shared` as in [`Runner::run_sas`].
    pub fn ceiling(
        &self,
        t: &Trajectory,
        segment: &Segment,
        program: &Program<1>,
        grid: &CeilingConfig,
        paper: &Record,
        shared: Option<&SharedDetection>,
    ) -> Record {
        let mut r = empty_record(t, "ceiling");
        r.theta = paper.theta;
        r.activation_distance = paper.activation_distance;
        r.q5_slope = paper.q5_slope;
        r.s_star = paper.s_star;
        r.min_abs_q5 = paper.min_abs_q5;
        r.singularities = paper.singularities;
        // Until a plan of the grid passes, the ceiling is the paper SAS's outcome (all of it: its peaks and
        // flags, not only the failure, so that the tables' near misses and bounds count it truly).
        copy_outcome(&mut r, paper);
        if paper.success {
            return r;
        }
        let mut sas = self.plain.clone();
        if sas.reset(&t.line.q_start).is_err() {
            return r;
        }
        let Ok(prediction) = sas.begin_segment_shared(segment, 0.0, shared) else {
            return r;
        };
        let Some(singularity) = prediction.detection.get(0).copied() else {
            return r;
        };
        let plans = candidate_plans(&self.config.robot, &singularity, &self.config.sas, grid);
        let mut earliest = prediction.plan.map_or(f64::INFINITY, |p| p.s_activate);
        for (_, p) in &plans {
            earliest = earliest.min(p.s_activate);
        }
        let mut judge = self.new_judge();
        let mut k = 0;
        let prefix = simulate(&mut sas, program, &mut k, &mut judge, Some(earliest), true);
        // The nominal prefix failing before the grid's earliest window rules out the grid, not the offline
        // search below, whose windows may open earlier (so the ceiling is never below the predictive SAS).
        if judge.success() {
            // No modification at all (θ = 0) belongs to the family too: it is where the predictive SAS starts.
            r.lookahead_candidates += 1;
            let mut sim = sas.clone();
            sim.clear_plans();
            let (mut jj, mut kk) = (judge, k);
            let rest = simulate(&mut sim, program, &mut kk, &mut jj, None, true);
            r.lookahead_samples += kk - k;
            if jj.success() {
                fill_judge(&mut r, &jj);
                prefix.then(rest).fill(&mut r);
                r.chosen_gamma = Some(0.0);
                r.chosen_theta_scale = Some(0.0);
                r.chosen_distance_scale = Some(0.0);
                return r;
            }
            for (cand, p) in &plans {
                r.lookahead_candidates += 1;
                let mut sim = sas.clone();
                sim.override_first_point_plan(*p);
                let mut jj = judge;
                let mut kk = k;
                let rest = simulate(&mut sim, program, &mut kk, &mut jj, None, true);
                r.lookahead_samples += kk - k;
                if jj.success() {
                    fill_judge(&mut r, &jj);
                    prefix.then(rest).fill(&mut r);
                    r.chosen_gamma = Some(cand.0);
                    r.chosen_theta_scale = Some(cand.1);
                    r.chosen_distance_scale = Some(cand.2);
                    // The grid plans the first point: its s* and slope go with this θ and d_a.
                    r.theta = Some(p.theta);
                    r.activation_distance = Some(p.activation_distance);
                    r.s_star = Some(singularity.s_star);
                    r.q5_slope = Some(singularity.q5_slope);
                    return r;
                }
            }
        }
        // Last, the long offline search (list and pattern search) over the same family.
        if let Some(template) = &self.ceiling_search {
            let searched = self.run_sas(template, t, program, Method::Predictive, shared);
            r.lookahead_candidates += searched.lookahead_candidates;
            r.lookahead_samples += searched.lookahead_samples;
            if searched.success {
                copy_outcome(&mut r, &searched);
                r.chosen_gamma = searched.chosen_gamma;
                r.chosen_theta_scale = searched.chosen_theta_scale;
                r.chosen_distance_scale = searched.chosen_distance_scale;
                r.theta = searched.theta;
                r.activation_distance = searched.activation_distance;
                r.s_star = searched.s_star;
                r.q5_slope = searched.q5_slope;
            }
        }
        r
    }
}

/// The grid's plans for `singularity`, duplicates (θ capped to the same value) removed, ordered by θ then
/// window length so that gentler corrections come first.
pub fn candidate_plans(
    robot: &Robot,
    singularity: &Singularity,
    config: &SasConfig,
    grid: &CeilingConfig,
) -> Vec<((f64, f64, f64), ActivationPlan)> {
    let mut out: Vec<((f64, f64, f64), ActivationPlan)> = Vec::new();
    for &g in &grid.gammas {
        for &ts in &grid.theta_scales {
            for &ds in &grid.distance_scales {
                let p = plan(robot, singularity, config, g, ts, ds);
                let dup = out.iter().any(|(c, q)| c.0 == g && c.2 == ds && q.theta == p.theta);
                if !dup {
                    out.push(((g, ts, ds), p));
                }
            }
        }
    }
    out.sort_by(|a, b| {
        (a.1.theta, a.1.activation_distance)
            .partial_cmp(&(b.1.theta, b.1.activation_distance))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    out
}

/// The static constant-θ run: q_k = IK(p_k, R_k·Rot(ᵀk̂, θ)) continuous from the IK of the rotated start
/// pose near `q_start`, judged by `judge` (which is returned). With `early_exit` it stops at the first
/// failure (for the tuning searches).
pub fn static_run(
    robot: &Robot,
    mut judge: Judge,
    q_start: &Joints,
    program: &Program<1>,
    axis_tool: &Unit<Vector3<f64>>,
    theta: f64,
    early_exit: bool,
) -> Judge {
    let turn: Matrix3<f64> = *axis_angle(axis_tool, theta).matrix();
    let mut sample = Sample::default();
    let mut q = *q_start;
    let mut k = 0;
    while program.sample(k, &mut sample) {
        let rot = sample.rotation.matrix() * turn;
        match robot.inverse_near_matrix(&sample.position, &rot, &q) {
            Ok(next) => q = next,
            Err(_) => {
                judge.ik_failed();
                return judge;
            }
        }
        if !judge.push(&sample, &q) && early_exit {
            return judge;
        }
        k += 1;
    }
    judge
}

#[cfg(test)]
mod tests {
    use super::*;
    use wristpass::kinematics::{presets, Joints};
    use wristpass::sas::JointBounds;
    use wristpass::trajectory::Sample;

    /// A run stopped by the IK after an earlier failure was reported as keeping its path (92 records of
    /// the full table): only the first failure was looked at.
    #[test]
    fn a_run_stopped_early_keeps_neither_its_path_nor_its_bounds() {
        let robot = presets::comau_smart_six();
        let bounds = JointBounds::per_joint([10.0; 6], [25.0; 6]);
        let q = Joints::new(0.1, -0.5, 0.3, 0.4, 0.5, 0.6);
        let (position, rotation) = robot.forward_matrix(&q);
        let sample = Sample { position, rotation, ..Sample::default() };
        let judged = |stop: &dyn Fn(&mut Judge), jump: f64| {
            let mut judge = Judge::new(robot, bounds, 0.002, 0.18);
            for _ in 0..3 {
                let _ = judge.push(&sample, &q);
            }
            // q1 jumps by `jump` in one sample, on the path (the sample is the jumped pose): 0.1 rad is a
            // velocity failure of 50 rad/s, with the path kept; then the stop.
            let mut jumped = q;
            jumped[0] += jump;
            let (position, rotation) = robot.forward_matrix(&jumped);
            let _ = judge.push(&Sample { position, rotation, ..sample }, &jumped);
            stop(&mut judge);
            let (lines, _) =
                crate::testset::lines_for_offset(&robot, &crate::testset::TestSetConfig::default(), &[1], 0.0);
            let mut r = empty_record(&Trajectory { line: lines[0], speed: 0.4 }, "paper");
            fill_judge(&mut r, &judge);
            r
        };
        let kept = judged(&|_| {}, 0.0);
        assert!(kept.success && kept.path_kept && kept.path_within_1mm && kept.bounds_respected);
        let unstopped = judged(&|_| {}, 0.1);
        assert!(unstopped.failure == Some(Failure::Velocity) && unstopped.path_kept && unstopped.path_within_1mm);
        for stop in [&Judge::ik_failed as &dyn Fn(&mut Judge), &Judge::out_of_limits] {
            let r = judged(stop, 0.1);
            assert_eq!(r.failure, Some(Failure::Velocity), "the first failure stays the first");
            assert!(!r.path_kept && !r.path_within_1mm && !r.bounds_respected, "{r:?}");
        }
    }
}
