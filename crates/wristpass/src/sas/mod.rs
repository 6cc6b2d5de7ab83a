//! The Singularity Avoidance System of the paper's Fig. 4, one module per block:
//!
//! | Fig. 4 block | module |
//! |---|---|
//! | Singularity detector | [`detector`] |
//! | Orientation modifier (ᵀk̂, θ, d_a; eqs. 22–26) | [`orientation_modifier`], laws in [`config`] |
//! | Equivalent bound evaluator (eqs. 20–21) | [`bound_evaluator`] |
//! | Nonlinear filter | [`filter`] |
//! | Orientation synthesizer | [`synthesizer`] |
//! | Inverse kinematics | [`crate::kinematics::Robot::inverse_near_matrix`] |
//!
//! The position branch goes straight to the IK: the path and the time law are kept exactly. Only the
//! orientation is turned, by |θ̃| ≤ `max_deviation` about ᵀk̂ (with the default deviation cap the filter may
//! overshoot the plan's θ on its way to it; `DeviationCap::Plan` keeps |θ̃| ≤ θ).
//!
//! Real-time API in the style of Ruckig: a fallible [`Sas::new`], then [`Sas::begin_segment`] once per
//! segment (planning time) and [`Sas::step`] every sample into a caller-owned [`SasOutput`]. Nothing
//! allocates; every failure is a [`SasStatus`].
//!
//! ```
//! use nalgebra::Vector3;
//! use wristpass::kinematics::{presets, Joints};
//! use wristpass::sas::{JointBounds, Sas, SasConfig, SasOutput, SasStatus};
//! use wristpass::trajectory::{Line, Orientation, Path, Program, Sample, Segment, TimeLaw};
//!
//! let robot = presets::comau_smart_six();
//! // A horizontal line through a wrist-singular configuration (q5 = 0), at 0.4 m/s.
//! let q_sing = Joints::new(0.0, -0.7853981633974483, 0.0, 0.0, 0.0, 0.0);
//! let (centre, rotation) = robot.forward_matrix(&q_sing);
//! let dir = Vector3::new(0.0, 1.0, 0.0);
//! let line = Line::new(centre - dir * 0.29, centre + dir * 0.29).unwrap();
//! let segment = Segment::new(Path::Line(line), Orientation::constant(rotation),
//!     TimeLaw::constant_speed(0.58, 0.4).unwrap()).unwrap();
//! let mut program = Program::<1>::new(0.002).unwrap();
//! program.push(segment).unwrap();
//!
//! let mut sas = Sas::new(robot, JointBounds::symmetric(10.0, 25.0), SasConfig::default()).unwrap();
//! let (p0, r0) = segment.pose_at_s(0.0);
//! sas.reset(&robot.inverse_near_matrix(&p0, r0.matrix(), &q_sing).unwrap()).unwrap();
//! let prediction = sas.begin_segment(&segment).unwrap();
//! assert!(prediction.plan.is_some());
//! let (mut sample, mut out) = (Sample::default(), SasOutput::default());
//! let mut sampler = program.sampler();
//! while sampler.next_sample(&mut sample) {
//!     let status = sas.step(&sample, &mut out);
//!     assert!(matches!(status, SasStatus::Nominal | SasStatus::Active | SasStatus::BoundsInfeasible));
//!     assert!(out.theta.abs() <= 0.18);
//! }
//! ```

pub mod bound_evaluator;
pub mod checker;
pub mod config;
pub mod detector;
pub mod filter;
mod joint_history;
mod lookahead;
pub mod orientation_modifier;
pub mod synthesizer;

use core::cell::Cell;
use core::fmt;

use nalgebra::{Matrix3, Unit, Vector3};

pub use bound_evaluator::{SampledJointBounds, DISCRETE_ITERATIONS};
pub use checker::{StrictChecker, Violation};
pub use config::{
    Activation, ActivationLaw, AxisRule, BoundEvaluation, ClippedWindow, ConfigError, DetectorConfig, DeviationCap,
    GammaSign, JointBounds, LeastViolation, RestEnd, SasConfig, SasMode, SlopeMeasure, StarDistance, ThetaLaw,
    WindowEnd, WindowShape, DEFAULT_PRESET, PRESETS,
};
pub use detector::{Detection, DetectorError, SharedDetection, Singularity, MAX_SINGULARITIES};
pub use filter::{FilterBounds, FilterLaw, FilterStatus, SecondOrderFilter};
pub use joint_history::JointHistory;
pub use lookahead::{Candidate, LookaheadConfig, LookaheadReport, LookaheadSearch};
pub use orientation_modifier::ActivationPlan;

use crate::kinematics::{IkError, Joints, Robot};
use crate::tolerances::PLAN_AXIS_UNIT;
use crate::trajectory::{Sample, Segment, SegmentGrid};

/// What one [`Sas::step`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SasStatus {
    /// Far from singularities: θ̃ = 0, the output is the nominal IK exactly.
    Nominal,
    /// The orientation is being modified (θ̃ ≠ 0 or the reference is on).
    Active,
    /// The joint bounds could not be met this sample: the least-violating acceleration was applied and the
    /// joint bounds may be exceeded (the trajectory is not manageable as planned). With the discrete
    /// enforcement: no u meets the sampled bounds. With the continuous evaluator alone (and on a sample with
    /// no joint velocity history yet): the filter could not meet the equivalent bounds, or the deviation cap
    /// moved its u out of them (`docs/sas.md`, equivalent bound evaluator).
    BoundsInfeasible,
    /// The IK failed (pose out of reach): the previous joints are held.
    IkFailed(IkError),
    /// The joints solved for this sample leave the robot's position limits: the previous (in-limit)
    /// joints are held, as a real controller would stop at the limit rather than drive through it.
    OutOfLimits {
        /// Joint, 1..=6.
        joint: usize,
        /// The joint value that was not commanded (rad).
        value: f64,
        /// Its lower limit (rad).
        lower: f64,
        /// Its upper limit (rad).
        upper: f64,
    },
    /// The sample contains NaN or infinite values: the previous joints are held.
    InvalidSample,
    /// [`Sas::reset`] was not called yet.
    NotReady,
}

/// Per-sample output, written by [`Sas::step`] into caller-owned memory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SasOutput {
    /// Commanded joints q_k (rad).
    pub q: Joints,
    /// Commanded joint velocities, backward difference (q_k − q_{k−1})/T (rad/s); 0 on the first sample.
    pub qd: Joints,
    /// Commanded joint accelerations, second backward difference (rad/s²); 0 on the first two samples.
    pub qdd: Joints,
    /// θ̃ (rad): the orientation deviation angle, |angle(Rᵀ R̃)|.
    pub theta: f64,
    /// θ̃̇ (rad/s).
    pub theta_rate: f64,
    /// θ̃̈ (rad/s²).
    pub theta_acceleration: f64,
    /// The filter reference r (rad): θ inside the activation window, 0 outside.
    pub reference: f64,
    /// Rotation axis k₀ in the world frame (unit; meaningful while active).
    pub axis_world: Vector3<f64>,
    /// True while the orientation is being modified.
    pub active: bool,
    /// The commanded TCP orientation R̃ (world frame).
    pub rotation: Matrix3<f64>,
    /// Per joint, 1 − |q̇ᵢ|/bound (negative when violated).
    pub velocity_margin: [f64; 6],
    /// Per joint, 1 − |q̈ᵢ|/bound (negative when violated).
    pub acceleration_margin: [f64; 6],
    /// The filter bounds used this sample (from the equivalent bound evaluator), when active.
    pub filter_bounds: FilterBounds,
}

impl Default for SasOutput {
    fn default() -> Self {
        Self {
            q: Joints::zeros(),
            qd: Joints::zeros(),
            qdd: Joints::zeros(),
            theta: 0.0,
            theta_rate: 0.0,
            theta_acceleration: 0.0,
            reference: 0.0,
            axis_world: Vector3::zeros(),
            active: false,
            rotation: Matrix3::identity(),
            velocity_margin: [1.0; 6],
            acceleration_margin: [1.0; 6],
            filter_bounds: FilterBounds::symmetric(0.0, 0.0),
        }
    }
}

/// Is the segment manageable?
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Manageability {
    /// No wrist singularity ahead: the SAS stays off.
    NoSingularity,
    /// The look-ahead ran the real SAS over the segment and the strict checker passed.
    Manageable,
    /// The look-ahead found no feasible run (the reason of the best candidate).
    Unmanageable(Unmanageable),
    /// Not checked: look-ahead disabled, bypass mode, or the look-ahead's sample budget ran out first.
    NotChecked,
}

/// Why a segment is not manageable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Unmanageable {
    /// A joint velocity bound would be exceeded.
    Velocity(Violation),
    /// A joint acceleration bound would be exceeded.
    Acceleration(Violation),
    /// A joint would leave its position limits.
    Position(Violation),
    /// The IK fails on the modified path.
    Ik(IkError),
    /// More singular points than [`MAX_SINGULARITIES`].
    TooManySingularities,
    /// A sample of the segment contains NaN or infinite values.
    InvalidSample,
}

/// The outcome of [`Sas::begin_segment`].
#[derive(Clone, Debug, PartialEq)]
pub struct Prediction {
    /// What the detector found.
    pub detection: Detection,
    /// The first plan (θ, axis, window), if any: that of the first singular point, unless that point got
    /// no plan ([`ClippedWindow::SkipNarrow`]).
    pub plan: Option<ActivationPlan>,
    /// Manageability, from the look-ahead.
    pub manageable: Manageability,
    /// Look-ahead cost and choice.
    pub lookahead: LookaheadReport,
}

/// Why the SAS cannot be built or a segment cannot be started.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SasError {
    /// Bad configuration or bounds.
    Config(ConfigError),
    /// The nominal path leaves the workspace.
    Detector(DetectorError),
    /// Joints given to [`Sas::reset`] are not finite.
    NonFiniteJoints,
    /// [`Sas::begin_segment`] before [`Sas::reset`].
    NotReady,
}

impl fmt::Display for SasError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Config(e) => write!(f, "{e}"),
            Self::Detector(e) => write!(f, "the nominal path leaves the workspace at s = {:.6} m: {}", e.s, e.error),
            Self::NonFiniteJoints => write!(f, "initial joints must be finite"),
            Self::NotReady => write!(f, "call reset() with the current joints before begin_segment()"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for SasError {}

impl From<ConfigError> for SasError {
    fn from(e: ConfigError) -> Self {
        Self::Config(e)
    }
}

/// The plans of one segment's singular points, in path order (the windows do not overlap).
pub type Plans = heapless::Vec<ActivationPlan, MAX_SINGULARITIES>;

/// The fixed part of a [`Sas`], as Pinocchio keeps a `Model` apart from its `Data`: the robot, the joint
/// bounds and the settings. [`SasState::step`] only reads it.
#[derive(Clone, Copy, Debug)]
pub struct SasModel {
    robot: Robot,
    bounds: JointBounds,
    config: SasConfig,
    lookahead: LookaheadConfig,
}

impl SasModel {
    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }
    /// The configuration.
    pub fn config(&self) -> &SasConfig {
        &self.config
    }
    /// The joint bounds.
    pub fn bounds(&self) -> &JointBounds {
        &self.bounds
    }
    /// The look-ahead settings.
    pub fn lookahead(&self) -> &LookaheadConfig {
        &self.lookahead
    }
}

/// The per-sample state of a [`Sas`] (Pinocchio's `Data` beside [`SasModel`]): the filter, the last two
/// commanded joints, the segment's plans and the transient under way. The look-ahead simulates a candidate
/// on a copy of this alone.
#[derive(Clone, Debug)]
pub struct SasState {
    filter: SecondOrderFilter,
    /// q_{k−1}, q_{k−2}: the last two commanded positions, for the backward differences.
    joints: JointHistory,
    ready: bool,
    plans: Plans,
    current_plan: usize,
    /// Axis of the transient under way (kept until θ̃ is back to exactly 0).
    axis_tool: Unit<Vector3<f64>>,
    /// θ of the transient under way: θ̃ is kept in [−θ, θ] (the deviation bound comes first).
    theta_cap: f64,
    /// s of the last valid sample stepped since `begin_segment` (−∞ before the first one): tells a
    /// deferred look-ahead which windows have been reached.
    last_s: f64,
    /// A segment was begun since the last reset: the next one starts at a junction of the path, not at
    /// its start.
    segment_begun: bool,
}

/// The Singularity Avoidance System: its [`SasModel`] (fixed) and its [`SasState`] (per sample).
#[derive(Clone, Debug)]
pub struct Sas {
    model: SasModel,
    state: SasState,
}

impl Sas {
    /// Builds the SAS for `robot` with joint bounds `bounds` and settings `config`.
    ///
    /// # Errors
    /// [`SasError::Config`] naming the bad field.
    pub fn new(robot: Robot, bounds: JointBounds, config: SasConfig) -> Result<Self, SasError> {
        config.validate()?;
        bounds.validate()?;
        // ṙ ≡ 0 (docs/sas.md, A8): the reference is a step, and a backward difference would make small steps overshoot.
        let filter = SecondOrderFilter::new(config.sample_time, config.filter_law)
            .map_err(|_| ConfigError::OutOfRange {
                field: "sample_time",
                value: config.sample_time,
                expected: "> 0 s",
            })?
            .with_reference_derivative(filter::ReferenceDerivative::Zero);
        Ok(Self {
            model: SasModel { robot, bounds, config, lookahead: LookaheadConfig::default() },
            state: SasState {
                filter,
                joints: JointHistory::at_rest(Joints::zeros()),
                ready: false,
                plans: Plans::new(),
                current_plan: 0,
                axis_tool: Vector3::x_axis(),
                theta_cap: 0.0,
                last_s: f64::NEG_INFINITY,
                segment_begun: false,
            },
        })
    }

    /// Sets the look-ahead (prediction / candidate search) settings.
    ///
    /// # Errors
    /// [`SasError::Config`] naming the bad field.
    pub fn with_lookahead(mut self, lookahead: LookaheadConfig) -> Result<Self, SasError> {
        lookahead.validate()?;
        self.model.lookahead = lookahead;
        Ok(self)
    }

    /// The fixed part: robot, bounds, settings.
    pub fn model(&self) -> &SasModel {
        &self.model
    }
    /// The per-sample state.
    pub fn state(&self) -> &SasState {
        &self.state
    }
    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.model.robot
    }
    /// The configuration.
    pub fn config(&self) -> &SasConfig {
        &self.model.config
    }
    /// The joint bounds.
    pub fn bounds(&self) -> &JointBounds {
        &self.model.bounds
    }

    /// Changes the joint bounds (e.g. per sample, paper: "bounds may also be time-varying").
    ///
    /// # Errors
    /// [`SasError::Config`] for non-finite or inconsistent bounds; the old bounds are kept.
    pub fn set_bounds(&mut self, bounds: JointBounds) -> Result<(), SasError> {
        bounds.validate()?;
        self.model.bounds = bounds;
        Ok(())
    }

    /// Starts from the robot's current joints `q` with no history, clearing any plan and the filter: the
    /// first sample's velocity and the first two samples' accelerations are not known, so neither the
    /// discrete enforcement nor the look-ahead's checker bounds them (a segment entered at speed, as the
    /// campaign's constant-speed lines are). For a robot standing at `q`, use [`Sas::reset_at_rest`].
    ///
    /// # Errors
    /// [`SasError::NonFiniteJoints`].
    pub fn reset(&mut self, q: &Joints) -> Result<(), SasError> {
        self.reset_with(JointHistory::at_rest(*q))
    }

    /// As [`Sas::reset`], for a robot that has been standing at `q`: the history holds `q` twice, so the
    /// first samples' velocities and accelerations are bounded from rest, by the discrete enforcement and
    /// by the look-ahead's checker alike. [`crate::Controller`] uses it when the program starts at rest.
    ///
    /// # Errors
    /// [`SasError::NonFiniteJoints`].
    pub fn reset_at_rest(&mut self, q: &Joints) -> Result<(), SasError> {
        self.reset_with(JointHistory::from_parts(*q, *q, 2))
    }

    fn reset_with(&mut self, joints: JointHistory) -> Result<(), SasError> {
        if !joints.last().iter().all(|v| v.is_finite()) {
            return Err(SasError::NonFiniteJoints);
        }
        let state = &mut self.state;
        state.joints = joints;
        state.ready = true;
        state.segment_begun = false;
        state.plans.clear();
        state.current_plan = 0;
        state.last_s = f64::NEG_INFINITY;
        state.filter.reset(0.0, 0.0);
        Ok(())
    }

    /// The last commanded joints.
    pub fn joints(&self) -> &Joints {
        self.state.joints()
    }

    /// Planning time, once per segment: detects the singular points ahead, plans θ, ᵀk̂ and the window for
    /// each, and runs the look-ahead (the real per-sample SAS over the segment, judged by the strict
    /// checker). Samples are assumed at t = k·T from the segment start.
    ///
    /// # Errors
    /// [`SasError::NotReady`] before [`Sas::reset`]; [`SasError::Detector`] if the nominal path leaves the
    /// workspace.
    pub fn begin_segment(&mut self, segment: &Segment) -> Result<Prediction, SasError> {
        self.begin_segment_at(segment, 0.0)
    }

    /// As [`Sas::begin_segment`], for a segment whose first sample comes `first_sample_offset` seconds
    /// (in [0, T)) after its start, as happens to the later segments of a program sampled on one global
    /// grid ([`crate::trajectory::Program`]). The look-ahead then simulates the samples at
    /// `first_sample_offset + k·T`.
    ///
    /// # Errors
    /// As [`Sas::begin_segment`]; [`SasError::Config`] for an offset outside [0, T).
    pub fn begin_segment_at(&mut self, segment: &Segment, first_sample_offset: f64) -> Result<Prediction, SasError> {
        self.begin_segment_shared(segment, first_sample_offset, None)
    }

    /// As [`Sas::begin_segment_at`], with the detection taken from `shared` when it applies to this
    /// segment and the current joints ([`SharedDetection::for_segment`]; the result is then the same as
    /// detecting again), else detected.
    ///
    /// # Errors
    /// As [`Sas::begin_segment_at`].
    pub fn begin_segment_shared(
        &mut self,
        segment: &Segment,
        first_sample_offset: f64,
        shared: Option<&SharedDetection>,
    ) -> Result<Prediction, SasError> {
        let planned = self.begin_segment_deferred_shared(segment, first_sample_offset, shared)?;
        Ok(self.search_to_the_end(planned))
    }

    /// The whole look-ahead of a segment just planned, at once: the prediction with its verdict. The total
    /// budget (`LookaheadConfig::max_samples`) bounds the search: it ends within this call.
    fn search_to_the_end(&mut self, (mut prediction, mut search): (Prediction, LookaheadSearch)) -> Prediction {
        prediction.manageable = search.advance(self, usize::MAX).unwrap_or(Manageability::NotChecked);
        prediction.lookahead = *search.report();
        prediction.plan = self.state.plans.first().copied();
        prediction
    }

    /// Planning time without the look-ahead's cost: detects and plans as [`Sas::begin_segment_at`] and
    /// installs the paper's plan, but returns the look-ahead as a [`LookaheadSearch`] for the caller to run
    /// in slices, one per control cycle ([`LookaheadSearch::advance`]), so that no cycle exceeds its share.
    /// The returned prediction says [`Manageability::NotChecked`] (or the detector's verdict) until the
    /// search returns its own.
    ///
    /// # Errors
    /// As [`Sas::begin_segment_at`].
    pub fn begin_segment_deferred(
        &mut self,
        segment: &Segment,
        first_sample_offset: f64,
    ) -> Result<(Prediction, LookaheadSearch), SasError> {
        self.begin_segment_deferred_shared(segment, first_sample_offset, None)
    }

    /// As [`Sas::begin_segment_deferred`], with the detection taken from `shared` when it applies (see
    /// [`Sas::begin_segment_shared`]).
    ///
    /// # Errors
    /// As [`Sas::begin_segment_at`].
    pub fn begin_segment_deferred_shared(
        &mut self,
        segment: &Segment,
        first_sample_offset: f64,
        shared: Option<&SharedDetection>,
    ) -> Result<(Prediction, LookaheadSearch), SasError> {
        if !(first_sample_offset >= 0.0 && first_sample_offset < self.model.config.sample_time) {
            return Err(SasError::Config(ConfigError::OutOfRange {
                field: "first_sample_offset",
                value: first_sample_offset,
                expected: "in [0, sample_time) s",
            }));
        }
        self.plan_segment(segment, (first_sample_offset, None), shared)
    }

    /// As [`Sas::begin_segment_shared`], for segment `segment` of a program, `grid` being its
    /// [`Program::segment_grid`](crate::trajectory::Program::segment_grid): the look-ahead then simulates
    /// exactly the samples [`Program::sample`](crate::trajectory::Program::sample) gives the segment, bit
    /// for bit (the controller's way; [`Sas::begin_segment_at`]'s `t = offset + k·T` can differ from them in
    /// the last bits, and gives a segment that is not the program's last an end sample of its own).
    ///
    /// # Errors
    /// As [`Sas::begin_segment_at`]; [`SasError::Config`] (`grid`) for a grid of another sample time.
    pub fn begin_segment_on(
        &mut self,
        segment: &Segment,
        grid: &SegmentGrid,
        shared: Option<&SharedDetection>,
    ) -> Result<Prediction, SasError> {
        let planned = self.begin_segment_deferred_on(segment, grid, shared)?;
        Ok(self.search_to_the_end(planned))
    }

    /// As [`Sas::begin_segment_deferred_shared`], on the program's grid (see [`Sas::begin_segment_on`]).
    ///
    /// # Errors
    /// As [`Sas::begin_segment_on`].
    pub fn begin_segment_deferred_on(
        &mut self,
        segment: &Segment,
        grid: &SegmentGrid,
        shared: Option<&SharedDetection>,
    ) -> Result<(Prediction, LookaheadSearch), SasError> {
        if grid.sample_time() != self.model.config.sample_time {
            return Err(SasError::Config(ConfigError::OutOfRange {
                field: "grid",
                value: grid.sample_time(),
                expected: "the SAS's sample_time",
            }));
        }
        self.plan_segment(segment, (0.0, Some(*grid)), shared)
    }

    /// Detection, the paper's plan and the look-ahead set up, for the samples `sampling` describes.
    fn plan_segment(
        &mut self,
        segment: &Segment,
        sampling: (f64, Option<SegmentGrid>),
        shared: Option<&SharedDetection>,
    ) -> Result<(Prediction, LookaheadSearch), SasError> {
        let model = &self.model;
        if !self.state.ready {
            return Err(SasError::NotReady);
        }
        let (q0, config) = (self.state.joints.last(), &model.config.detector);
        if !(segment.path.length() <= config.step * detector::MAX_MARCH_STEPS) {
            return Err(SasError::Config(ConfigError::OutOfRange {
                field: "detector.step",
                value: config.step,
                expected: "at least the segment's length / 1e6 (detector::MAX_MARCH_STEPS)",
            }));
        }
        let detection = match shared.and_then(|d| d.for_segment(&model.robot, segment, q0, config)) {
            Some(d) => d,
            None => detector::detect(&model.robot, segment, q0, config).map_err(SasError::Detector)?,
        };
        // A window clipped at a junction the robot passes at speed could have opened on the segment
        // before, where a clipped window at the path's start could not: there it is planned
        // (`ClippedWindow::SkipNarrow` is about the path's start, docs/sas.md, A27).
        let at_junction = self.state.segment_begun && segment.time_law.speed_at_s(0.0) > 0.0;
        let plan_config = if at_junction && model.config.clipped_window == ClippedWindow::SkipNarrow {
            SasConfig { clipped_window: ClippedWindow::Plan, ..model.config }
        } else {
            model.config
        };
        let unneeded = match plan_config.activation {
            Activation::Always => false,
            // Points the paper's plan leaves alone need nothing: clipped narrow minima (A27) and a minimum at
            // the end of a segment that ends at rest (A20).
            Activation::WhenNeeded { margin } => !detection.needs_avoidance(segment, &model.bounds, margin, |s| {
                orientation_modifier::left_to_ik(&model.robot, s, &plan_config)
                    || (s.at_segment_end && plan_config.rest_end.applies_to(segment))
            }),
        };
        let bypass = model.config.mode == SasMode::Bypass;
        // The sides of the later singular points, chosen once for the paper's plan and every candidate.
        let later = if !bypass && detection.len() > 1 && (!unneeded || model.lookahead.predictive) {
            orientation_modifier::later_gammas(&model.robot, segment, &detection, &model.config)
        } else {
            orientation_modifier::LaterGammas::new()
        };
        let plans = if bypass || unneeded {
            Plans::new()
        } else {
            orientation_modifier::plan_all(
                &model.robot,
                segment,
                &detection,
                &plan_config,
                model.config.gamma,
                1.0,
                1.0,
                true,
                Some(&later),
            )
        };
        self.state.set_plans(plans);
        self.state.segment_begun = true;
        self.state.last_s = f64::NEG_INFINITY;
        let mut search = LookaheadSearch::new(self, segment, sampling, &detection, later);
        if self.model.config.mode == SasMode::Bypass {
            search.disable();
        }
        let manageable = if detection.minima_found > MAX_SINGULARITIES {
            Manageability::Unmanageable(Unmanageable::TooManySingularities)
        } else {
            Manageability::NotChecked
        };
        let plan = self.state.plans.first().copied();
        let prediction = Prediction { detection, plan, manageable, lookahead: LookaheadReport::default() };
        Ok((prediction, search))
    }

    /// Replaces plan `index` (0-based, in path order: a merged window is one plan, and a point left
    /// unplanned has none) after [`Sas::begin_segment`], or adds one right after the last, e.g. for the tuning procedure (constant θ, shorter d_a) or an
    /// offline search. It may be called at any sample: the new window is read from the next `step` on,
    /// and a transient already under way keeps its axis until θ̃ is back at 0. The prediction of
    /// `begin_segment` no longer applies. Returns false (and changes nothing) if `index` is past the
    /// last plan + 1 or [`MAX_SINGULARITIES`] plans are already there, or if the plan is not one the step
    /// can run ([`plan_is_usable`]: θ and d_a finite and ≥ 0, a finite window, a unit axis). A θ above
    /// `max_deviation` is run as `max_deviation` (the filter's reference and the deviation cap both).
    pub fn override_plan(&mut self, index: usize, plan: ActivationPlan) -> bool {
        if !plan_is_usable(&plan) {
            return false;
        }
        let plans = &mut self.state.plans;
        match plans.get_mut(index) {
            Some(slot) => {
                *slot = plan;
                true
            }
            None => index == plans.len() && plans.push(plan).is_ok(),
        }
    }

    /// Makes `plan`, a plan of the segment's first singular point ([`orientation_modifier::plan`]), that
    /// point's plan after [`Sas::begin_segment`]: it replaces the first plan when that one is the first
    /// point's (the same s*), and is put in front of the others when the first point got no plan (e.g. a
    /// clipped narrow minimum, [`ClippedWindow::SkipNarrow`]). For the offline searches (tuning, ceiling)
    /// that try plans of the first point. Returns false (and changes nothing) when there is no room, or for
    /// a plan that [`Sas::override_plan`] refuses.
    pub fn override_first_point_plan(&mut self, plan: ActivationPlan) -> bool {
        if !plan_is_usable(&plan) {
            return false;
        }
        let plans = &mut self.state.plans;
        match plans.first_mut() {
            Some(first) if first.s_star == plan.s_star => {
                *first = plan;
                true
            }
            _ => plans.insert(0, plan).is_ok(),
        }
    }

    /// Drops every plan: the orientation is not modified for the rest of the segment (a transient under way
    /// still returns to θ̃ = 0). The prediction of `begin_segment` no longer applies.
    pub fn clear_plans(&mut self) {
        self.state.set_plans(Plans::new());
    }

    /// The current plans, in path order.
    pub fn current_plans(&self) -> &Plans {
        &self.state.plans
    }

    pub(crate) fn set_plans(&mut self, plans: Plans) {
        self.state.set_plans(plans);
    }

    /// Starts a segment planned ahead on `planned`, a copy of this SAS simulated to the segment's start and
    /// then given [`Sas::begin_segment_deferred`]: its plans are installed here, as `begin_segment_deferred`
    /// would have installed them. Returns false (and changes nothing) unless this SAS is exactly in the
    /// state the copy predicted (same joints, filter and transient), for only then is the plan the one this
    /// SAS would make.
    pub(crate) fn adopt_planned(&mut self, planned: &Sas) -> bool {
        let (a, b) = (&self.state, &planned.state);
        let same = a.ready
            && b.ready
            && a.joints == b.joints
            && a.filter == b.filter
            && a.axis_tool == b.axis_tool
            && a.theta_cap == b.theta_cap
            && a.segment_begun == b.segment_begun;
        if same {
            self.state.set_plans(planned.state.plans.clone());
            self.state.last_s = f64::NEG_INFINITY;
        }
        same
    }

    /// One control sample: from the nominal sample `{p, v, a, R, ω, α}` to the commanded joints.
    /// Bounded work, no allocation, no panic.
    pub fn step(&mut self, sample: &Sample, out: &mut SasOutput) -> SasStatus {
        self.state.step(&self.model, sample, out)
    }

    pub(crate) fn hold(&mut self, out: &mut SasOutput) {
        self.state.hold(&self.model, out);
    }
}

/// A plan the step can run: θ and d_a finite and ≥ 0, the window's ends and s* finite, the axis a finite
/// unit vector (within [`PLAN_AXIS_UNIT`]). A NaN θ made the deviation cap (NaN, NaN), which the bound evaluator's
/// `max`/`min` then dropped.
pub fn plan_is_usable(plan: &ActivationPlan) -> bool {
    let axis = plan.axis_tool.as_ref();
    plan.theta.is_finite()
        && plan.theta >= 0.0
        && plan.activation_distance.is_finite()
        && plan.activation_distance >= 0.0
        && plan.s_activate.is_finite()
        && plan.s_deactivate.is_finite()
        && plan.s_star.is_finite()
        && plan.s_singular.is_finite()
        && axis.iter().all(|v| v.is_finite())
        && crate::math::abs(axis.norm() - 1.0) <= PLAN_AXIS_UNIT
}

impl SasState {
    /// The last commanded joints.
    pub fn joints(&self) -> &Joints {
        self.joints.last()
    }

    /// The current plans, in path order.
    pub fn plans(&self) -> &Plans {
        &self.plans
    }

    pub(crate) fn set_plans(&mut self, plans: Plans) {
        self.plans = plans;
        self.current_plan = 0;
    }

    pub(crate) fn history(&self) -> JointHistory {
        self.joints
    }

    /// s of the last valid sample stepped since the segment began (−∞ before the first one).
    pub(crate) fn last_s(&self) -> f64 {
        self.last_s
    }

    /// The plans from the one under way on (those not passed yet).
    pub(crate) fn plans_ahead(&self) -> &[ActivationPlan] {
        self.plans.get(self.current_plan..).unwrap_or(&[])
    }

    fn filter_at_rest(&self) -> bool {
        let s = self.filter.state();
        s.position == 0.0 && s.velocity == 0.0
    }

    /// [`Sas::step`] on this state with the fixed part `model`: what the look-ahead runs on its copies.
    pub fn step(&mut self, model: &SasModel, sample: &Sample, out: &mut SasOutput) -> SasStatus {
        if !self.ready {
            return SasStatus::NotReady;
        }
        if !sample_is_finite(sample) {
            self.hold(model, out);
            return SasStatus::InvalidSample;
        }
        self.last_s = sample.s;
        let rotation = *sample.rotation.matrix();
        let mut reference = 0.0;
        if model.config.mode != SasMode::Bypass {
            while self.current_plan + 1 < self.plans.len()
                && self.plans.get(self.current_plan).is_some_and(|p| sample.s > p.s_deactivate)
                && self.filter_at_rest()
            {
                self.current_plan += 1;
            }
            if let Some(plan) = self.plans.get(self.current_plan) {
                if plan.contains(sample.s) {
                    // Capped as the deviation is: an overridden θ above max_deviation would drive the filter
                    // at a bound it may not reach (bit for bit the same for `plan`'s θ, capped already).
                    reference = plan.theta.min(model.config.max_deviation);
                    if self.filter_at_rest() {
                        self.axis_tool = plan.axis_tool;
                        // Never above max_deviation, whatever plan was given (`override_plan`).
                        self.theta_cap = match model.config.deviation_cap {
                            DeviationCap::Plan => plan.theta.min(model.config.max_deviation),
                            DeviationCap::MaxDeviation => model.config.max_deviation,
                        };
                    }
                }
            }
        }
        if reference == 0.0 && self.filter_at_rest() {
            return match model.robot.inverse_near_matrix(&sample.position, &rotation, self.joints.last()) {
                Ok(q) => {
                    if let Err(status) = within_limits(model, &q) {
                        self.hold(model, out);
                        return status;
                    }
                    self.commit(model, q, out);
                    out.theta = 0.0;
                    out.theta_rate = 0.0;
                    out.theta_acceleration = 0.0;
                    out.reference = 0.0;
                    out.active = false;
                    out.rotation = rotation;
                    out.axis_world = rotation * self.axis_tool.as_ref();
                    SasStatus::Nominal
                }
                Err(e) => {
                    self.hold(model, out);
                    SasStatus::IkFailed(e)
                }
            };
        }
        self.active_step(model, sample, &rotation, reference, out)
    }

    fn active_step(
        &mut self,
        model: &SasModel,
        sample: &Sample,
        rotation: &Matrix3<f64>,
        reference: f64,
        out: &mut SasOutput,
    ) -> SasStatus {
        let axis_world = rotation * self.axis_tool.as_ref();
        let state = self.filter.state();
        let rate_model = bound_evaluator::joint_rate_model(
            &model.robot,
            self.joints.last(),
            &sample.velocity,
            &sample.angular_velocity,
            &sample.acceleration,
            &sample.angular_acceleration,
            &axis_world,
            state.velocity,
        );
        let fb = bound_evaluator::equivalent_bounds(&rate_model, &model.bounds, model.config.margin);
        let (u_filter, fstatus) = self.filter.peek_acceleration(reference, &fb);
        // The deviation bound comes first: θ̃_{k+1} = θ̃ + Tθ̃̇ + (T²/2)u must stay in [−θ, θ]
        // (the deviation angle is |θ̃|).
        let t = model.config.sample_time;
        let c = 0.5 * t * t;
        let predicted = state.position + t * state.velocity;
        let cap = ((-self.theta_cap - predicted) / c, (self.theta_cap - predicted) / c);
        // The last θ̃ the IK was given and its R̃: the output's R̃ when the filter lands on that θ̃.
        let solved = Cell::new((f64::NAN, *rotation));
        let discrete =
            model.config.bound_evaluation == BoundEvaluation::ContinuousThenDiscrete && self.joints.has_velocity();
        let step = if discrete {
            let sampled = SampledJointBounds {
                bounds: &model.bounds,
                history: &self.joints,
                sample_time: t,
                margin: model.config.discrete_margin,
                least_violation: model.config.least_violation,
            };
            sampled.enforce(&rate_model.g, predicted, u_filter, cap, |theta| {
                self.ik_at(model, sample, rotation, theta, &solved)
            })
        } else {
            let u = bound_evaluator::clamp_to(u_filter, cap);
            // Not `Active` unless the filter met both equivalent bounds and the cap left its u alone (or
            // moved it within [a⁻, a⁺] and kept ẋ within [v⁻, v⁺]).
            let infeasible = match fstatus {
                FilterStatus::Tracking => u != u_filter && !fb.admits(state.velocity, u, t),
                _ => true,
            };
            self.ik_at(model, sample, rotation, predicted + c * u, &solved).map(|q| (u, q, infeasible))
        };
        let (u, q, infeasible) = match step {
            Ok(x) => x,
            Err(e) => {
                self.hold(model, out);
                return SasStatus::IkFailed(e);
            }
        };
        let filter_before = self.filter;
        self.filter.apply(reference, u);
        // u keeps x̂ + (T²/2)u within ±θ_cap, but the sum can round one ulp beyond it; |θ̃| ≤ θ_cap is exact.
        let new_state = self.filter.limit_position(self.theta_cap);
        let r_mod = match solved.get() {
            (theta, r) if theta == new_state.position => r,
            _ => self.modified_rotation(rotation, new_state.position),
        };
        // `q` was solved for θ̃ = x̂ + (T²/2)u; the filter's own sum may differ in the last bit.
        let q = if new_state.position == predicted + c * u {
            q
        } else {
            match model.robot.inverse_near_matrix(&sample.position, &r_mod, self.joints.last()) {
                Ok(q) => q,
                Err(e) => {
                    self.hold(model, out);
                    return SasStatus::IkFailed(e);
                }
            }
        };
        if let Err(status) = within_limits(model, &q) {
            // Not commanded: the filter stays where the held joints are.
            self.filter = filter_before;
            self.hold(model, out);
            return status;
        }
        self.commit(model, q, out);
        out.theta = new_state.position;
        out.theta_rate = new_state.velocity;
        out.theta_acceleration = new_state.acceleration;
        out.reference = reference;
        out.active = true;
        out.rotation = r_mod;
        out.axis_world = axis_world;
        out.filter_bounds = fb;
        if infeasible {
            SasStatus::BoundsInfeasible
        } else {
            SasStatus::Active
        }
    }

    fn modified_rotation(&self, rotation: &Matrix3<f64>, theta: f64) -> Matrix3<f64> {
        synthesizer::modified_rotation(rotation, &self.axis_tool, theta)
    }

    /// q for the deviation θ̃ = `theta`: the IK of R̃ = R·Rot(ᵀk̂, θ̃); (θ̃, R̃) is kept in `solved`.
    fn ik_at(
        &self,
        model: &SasModel,
        sample: &Sample,
        rotation: &Matrix3<f64>,
        theta: f64,
        solved: &Cell<(f64, Matrix3<f64>)>,
    ) -> Result<Joints, IkError> {
        let r = self.modified_rotation(rotation, theta);
        solved.set((theta, r));
        model.robot.inverse_near_matrix(&sample.position, &r, self.joints.last())
    }

    fn commit(&mut self, model: &SasModel, q: Joints, out: &mut SasOutput) {
        let t = model.config.sample_time;
        let bounds = &model.bounds;
        out.q = q;
        let h = &self.joints;
        out.qd = if h.has_velocity() { h.velocity(&q, t) } else { Joints::zeros() };
        out.qdd = if h.has_acceleration() { h.acceleration(&q, t) } else { Joints::zeros() };
        for i in 0..6 {
            let (v, a) = (out.qd[i], out.qdd[i]);
            let vb = if v >= 0.0 { bounds.velocity_max[i] } else { -bounds.velocity_min[i] };
            let ab = if a >= 0.0 { bounds.acceleration_max[i] } else { -bounds.acceleration_min[i] };
            out.velocity_margin[i] = 1.0 - crate::math::abs(v) / vb;
            out.acceleration_margin[i] = 1.0 - crate::math::abs(a) / ab;
        }
        self.joints.push(q);
    }

    fn hold(&mut self, model: &SasModel, out: &mut SasOutput) {
        let q = *self.joints.last();
        self.commit(model, q, out);
    }
}

/// [`SasStatus::OutOfLimits`] for the first joint of `q` outside the robot's position limits.
fn within_limits(model: &SasModel, q: &Joints) -> Result<(), SasStatus> {
    match model.robot.limits().check(q) {
        Ok(()) => Ok(()),
        Err(IkError::OutOfLimits { joint, value, lower, upper }) => {
            Err(SasStatus::OutOfLimits { joint, value, lower, upper })
        }
        Err(e) => Err(SasStatus::IkFailed(e)),
    }
}

fn sample_is_finite(s: &Sample) -> bool {
    s.s.is_finite()
        && s.position.iter().all(|v| v.is_finite())
        && s.velocity.iter().all(|v| v.is_finite())
        && s.acceleration.iter().all(|v| v.is_finite())
        && s.rotation.matrix().iter().all(|v| v.is_finite())
        && s.angular_velocity.iter().all(|v| v.is_finite())
        && s.angular_acceleration.iter().all(|v| v.is_finite())
}
