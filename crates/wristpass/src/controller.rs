//! The controller: one call per control cycle drives the whole SAS (in the style of Ruckig's
//! `update(input, output)`).
//!
//! [`Controller::new`] takes the robot, the joint bounds, a [`ControllerConfig`], the [`Program`] to run and
//! the [`InitialState`]; it validates all of them and plans the first segment. Then
//! [`Controller::update`] is called once per cycle: it takes the next sample of the program, starts each
//! segment when its first sample comes (detector, orientation modifier and look-ahead, with the sample
//! offset of the segment on the program's grid), steps the SAS, runs the look-ahead's share of the cycle
//! when it is spread over the cycles, and keeps every segment's [`Prediction`] up to date
//! ([`Controller::prediction`]). Nothing allocates and every call does bounded work.
//!
//! The low-level blocks ([`Sas`], [`LookaheadSearch`], the detector, …) stay
//! public for research use; the controller is the one sequence of them that every front end shares.
//!
//! ```
//! use nalgebra::Vector3;
//! use wristpass::kinematics::{presets, Joints};
//! use wristpass::sas::JointBounds;
//! use wristpass::trajectory::{Line, Orientation, Path, Program, Segment, TimeLaw};
//! use wristpass::{Controller, ControllerConfig, ControllerOutput, InitialState, Mode, Status};
//!
//! # fn main() -> Result<(), wristpass::ControllerError> {
//! let robot = presets::comau_smart_six();
//! // A horizontal line through a wrist-singular configuration (q5 = 0), at 0.2 m/s.
//! let q_sing = Joints::new(0.0, -0.7853981633974483, 0.0, 0.0, 0.0, 0.0);
//! let (centre, rotation) = robot.forward_matrix(&q_sing);
//! let dir = Vector3::new(0.0, 1.0, 0.0);
//! let line = Line::new(centre - dir * 0.29, centre + dir * 0.29).unwrap();
//! let segment = Segment::new(Path::Line(line), Orientation::constant(rotation),
//!     TimeLaw::constant_speed(0.58, 0.2).unwrap()).unwrap();
//! let mut program = Program::<1>::new(0.002).unwrap();
//! program.push(segment).unwrap();
//!
//! // The predictive SAS, its look-ahead spread over the cycles: at most 500 simulated samples per cycle.
//! let config = ControllerConfig { samples_per_cycle: Some(500), ..ControllerConfig::new(Mode::Predictive) };
//! let bounds = JointBounds::symmetric(10.0, 25.0);
//! let mut controller = Controller::new(robot, bounds, config, program, InitialState::AtStartNear(q_sing))?;
//! let mut out = ControllerOutput::default();
//! loop {
//!     match controller.update(&mut out)? {
//!         Status::Finished => break,
//!         Status::Nominal | Status::Active => {}
//!         // Degraded: the joint bounds may be exceeded this cycle.
//!         Status::BoundsInfeasible => {}
//!     }
//!     assert!(out.command.theta.abs() <= 0.18);
//! }
//! assert!(controller.prediction(0).is_some_and(|p| p.lookahead.cycles >= 1));
//! # Ok(())
//! # }
//! ```

use core::fmt;

use crate::kinematics::{IkError, Joints, Robot};
use crate::math::rotation_angle_between;
use crate::sas::{
    ConfigError, JointBounds, LookaheadConfig, LookaheadSearch, Manageability, Prediction, Sas, SasConfig, SasError,
    SasMode, SasOutput, SasStatus, SharedDetection,
};
use crate::tolerances::{INITIAL_POSE_ORIENTATION_RAD, INITIAL_POSE_POSITION_M};
use crate::trajectory::{Program, Sample, Segment, SegmentGrid};

/// Which SAS the controller runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    /// The paper's SAS; the look-ahead (if enabled) only predicts.
    #[default]
    Paper,
    /// The predictive SAS: the look-ahead tries the candidate corrections and commits to the best feasible
    /// one (beyond the paper).
    Predictive,
    /// No orientation change: plain IK with continuity (the baseline).
    Bypass,
}

/// Everything the controller is configured with, besides the robot, the bounds and the program.
///
/// The [`mode`](Self::mode) decides: it overrides [`SasConfig::mode`] and [`LookaheadConfig::predictive`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig {
    /// Paper, predictive or bypass.
    pub mode: Mode,
    /// Most look-ahead samples simulated per cycle. `None`: the whole look-ahead runs when the segment is
    /// planned (in the cycle of its first sample). `Some(n)`: at most `n` simulated samples per cycle
    /// ([`ControllerOutput::lookahead_samples`]). The cycle that starts a segment planned ahead gives its
    /// search a slice before its step, and what is left of `n` after it; every other cycle one slice after
    /// its step, until the verdict; the cycles after it plan the next segment ahead within the same budget
    /// (from the predicted junction state; see `docs/ARCHITECTURE.md`). A cycle that runs the detector and
    /// the paper's plan of a segment (planning ahead at the junction, or a segment that could not be planned
    /// ahead, at its first sample) simulates nothing ([`ControllerOutput::planned_segment`]); the constructor
    /// plans the first segment and runs its first slice outside any cycle.
    pub samples_per_cycle: Option<usize>,
    /// The SAS settings (sample time, laws, margins, …).
    pub sas: SasConfig,
    /// The look-ahead settings (candidate set, budgets); `predictive` is set from the mode.
    pub lookahead: LookaheadConfig,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self::new(Mode::Paper)
    }
}

impl ControllerConfig {
    /// The default settings of `mode`: the paper's SAS settings, the default look-ahead, all at planning.
    pub fn new(mode: Mode) -> Self {
        Self { mode, samples_per_cycle: None, sas: SasConfig::default(), lookahead: LookaheadConfig::default() }
    }

    /// The SAS settings with the mode applied.
    pub fn effective_sas(&self) -> SasConfig {
        let mode = if self.mode == Mode::Bypass { SasMode::Bypass } else { SasMode::Paper };
        SasConfig { mode, ..self.sas }
    }

    /// The look-ahead settings with the mode applied.
    pub fn effective_lookahead(&self) -> LookaheadConfig {
        LookaheadConfig { predictive: self.mode == Mode::Predictive, ..self.lookahead }
    }

    /// Checks every setting.
    ///
    /// # Errors
    /// [`ControllerError::Config`] naming the bad field.
    pub fn validate(&self) -> Result<(), ControllerError> {
        self.effective_sas().validate().map_err(ControllerError::Config)?;
        self.effective_lookahead().validate().map_err(ControllerError::Config)?;
        if self.samples_per_cycle == Some(0) {
            return Err(ControllerError::Config(ConfigError::OutOfRange {
                field: "samples_per_cycle",
                value: 0.0,
                expected: ">= 1, or None for the whole look-ahead at planning",
            }));
        }
        Ok(())
    }
}

/// Where the robot is when the program starts (at rest).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InitialState {
    /// These joints (rad); their forward kinematics must be the program's start pose.
    Joints(Joints),
    /// At the program's start pose, in the configuration the inverse kinematics finds nearest to these
    /// joints (the configuration hint: shoulder, elbow and wrist branch).
    AtStartNear(Joints),
}

/// Why the controller cannot be built or a cycle failed. Every variant names what is wrong.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ControllerError {
    /// A setting or bound is invalid (the field is named).
    Config(ConfigError),
    /// The program has no segment.
    EmptyProgram,
    /// The program's sample time differs from the SAS's `sample_time`.
    SampleTimeMismatch {
        /// [`Program::sample_time`] (s).
        program: f64,
        /// [`SasConfig::sample_time`] (s).
        sas: f64,
    },
    /// The initial joints contain NaN or infinite values.
    NonFiniteInitialJoints,
    /// The initial joints do not put the tool on the program's start pose.
    InitialPoseMismatch {
        /// Distance between the forward kinematics and the start position (m).
        position_gap: f64,
        /// Angle between the forward kinematics and the start orientation (rad).
        orientation_gap: f64,
    },
    /// No inverse kinematics for the program's start pose near the configuration hint.
    InitialIk(IkError),
    /// The initial joints are outside the robot's position limits ([`IkError::OutOfLimits`]).
    InitialOutOfLimits(IkError),
    /// Segment `index` cannot be started (e.g. its nominal path leaves the workspace). The controller
    /// stops: every later call returns this error and holds the joints.
    Segment {
        /// Segment index in the program.
        index: usize,
        /// What went wrong.
        error: SasError,
    },
    /// The inverse kinematics failed at sample `k` (pose out of reach): the previous joints are held,
    /// and the next call goes on with the next sample.
    IkFailed {
        /// Program sample index.
        k: usize,
        /// Why.
        error: IkError,
    },
    /// At sample `k` a joint would leave its position limits: the previous (in-limit) joints are held,
    /// as a real controller stops at a limit rather than drive through it. The next call goes on with
    /// the next sample; the run as planned is not feasible.
    OutOfLimits {
        /// Program sample index.
        k: usize,
        /// Joint, 1..=6.
        joint: usize,
        /// The joint value that was not commanded (rad).
        value: f64,
        /// Its lower limit (rad).
        lower: f64,
        /// Its upper limit (rad).
        upper: f64,
    },
    /// Sample `k` contains NaN or infinite values: the previous joints are held.
    InvalidSample {
        /// Program sample index.
        k: usize,
    },
    /// The SAS could not be built or reset for another reason than its settings (not expected: the
    /// settings and the initial joints are validated first).
    Sas(SasError),
}

impl fmt::Display for ControllerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Config(e) => write!(f, "{e}"),
            Self::EmptyProgram => write!(f, "the program has no segment"),
            Self::SampleTimeMismatch { program, sas } => {
                write!(f, "the program is sampled every {program} s but the SAS's sample_time is {sas} s")
            }
            Self::NonFiniteInitialJoints => write!(f, "the initial joints must be finite"),
            Self::InitialPoseMismatch { position_gap, orientation_gap } => write!(
                f,
                "the initial joints are not at the program's start pose: {position_gap:.3e} m and \
                 {orientation_gap:.3e} rad away (at most {INITIAL_POSE_POSITION_M:e} m and \
                 {INITIAL_POSE_ORIENTATION_RAD:e} rad)"
            ),
            Self::InitialIk(e) => write!(f, "no inverse kinematics for the program's start pose: {e}"),
            Self::InitialOutOfLimits(e) => write!(f, "the initial joints are outside the limits: {e}"),
            Self::Segment { index, error } => write!(f, "segment {index}: {error}"),
            Self::IkFailed { k, error } => write!(f, "sample {k}: inverse kinematics failed: {error}"),
            Self::OutOfLimits { k, joint, value, lower, upper } => write!(
                f,
                "sample {k}: joint {joint} would reach {:.4}°, outside its limits [{:.4}°, {:.4}°]; held",
                value.to_degrees(),
                lower.to_degrees(),
                upper.to_degrees()
            ),
            Self::InvalidSample { k } => write!(f, "sample {k} contains NaN or infinite values"),
            Self::Sas(e) => write!(f, "the SAS could not be set up: {e}"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ControllerError {}

/// What one [`Controller::update`] did, when it succeeded.
#[must_use = "a degraded cycle (BoundsInfeasible) or the end of the program must be handled"]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Far from singularities: the nominal IK, exactly.
    Nominal,
    /// The orientation is being modified.
    Active,
    /// Degraded: the equivalent bounds were empty this cycle; the least-violating acceleration was applied
    /// and the joint bounds may be exceeded.
    BoundsInfeasible,
    /// The program is over: the output holds the final joints (velocity 0), call after call.
    Finished,
}

/// Per-cycle output, written by [`Controller::update`] into caller-owned memory.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ControllerOutput {
    /// The nominal sample of this cycle (time, arc length, pose, …; the last one once finished).
    pub sample: Sample,
    /// The commanded joints and the SAS's state (q, q̇, q̈ by backward differences, θ̃, …).
    pub command: SasOutput,
    /// Program sample index of this cycle.
    pub k: usize,
    /// This cycle started a segment (its first sample). Its planning ran in this cycle too unless it was
    /// planned ahead ([`ControllerOutput::planned_segment`]).
    pub started_segment: bool,
    /// The current segment's spread look-ahead is still under way after this cycle (the planning of the
    /// next segment ahead is not counted here; its samples are in `lookahead_samples`).
    pub lookahead_running: bool,
    /// Samples the spread look-ahead simulated in this cycle: its searches' runs and the steps that plan the
    /// next segment ahead. At most [`ControllerConfig::samples_per_cycle`]; 0 without a spread look-ahead,
    /// and 0 in a cycle that plans a segment ([`ControllerOutput::planned_segment`]).
    pub lookahead_samples: usize,
    /// This cycle ran the singularity detector and the paper's plan of a segment: the one it started (unless
    /// that one was planned ahead) or, with a spread look-ahead, the next one, planned ahead from the
    /// predicted junction state. With a spread look-ahead such a cycle simulates no look-ahead sample: the
    /// detector's march is its planning work, so the cycle costs the larger of the two, not their sum.
    pub planned_segment: bool,
}

/// The SAS driven by one call per control cycle. See the [module documentation](self).
///
/// The immutable model (robot, bounds, settings, program) is kept in fields apart from the small mutable
/// state (the [`Sas`] state, the sample cursor, the look-ahead under way, the predictions).
#[derive(Clone, Debug)]
pub struct Controller<const N: usize> {
    config: ControllerConfig,
    program: Program<N>,
    sas: Sas,
    /// Program sample index of the next cycle.
    k: usize,
    /// Segments started so far.
    started: usize,
    /// The spread look-ahead under way: (segment index, search).
    search: Option<(usize, LookaheadSearch)>,
    /// The next segment, planned ahead while the current one runs (spread look-ahead only).
    ahead: Option<Ahead>,
    /// The segment whose planning ahead gave up (no samples of its own, a step or the detection failed
    /// on the way): it is planned at its first sample, not tried ahead again.
    not_ahead: Option<usize>,
    /// One per segment started so far.
    predictions: heapless::Vec<Prediction, N>,
    /// Simulated samples of the spread look-ahead in this cycle (reset by each `update`).
    spent: usize,
    /// This cycle planned a segment (detector and paper plan), so it simulates nothing more (reset by each
    /// `update`).
    planned: bool,
    /// The error that stopped the controller (a segment that cannot be started).
    stopped: Option<ControllerError>,
    last_sample: Sample,
    /// A detection to reuse for the segments it applies to ([`Controller::with_detection`]).
    shared: Option<SharedDetection>,
}

impl<const N: usize> Controller<N> {
    /// Validates everything and plans the first segment (with a spread look-ahead, the first share runs
    /// here).
    ///
    /// # Errors
    /// [`ControllerError::Config`] for a bad setting or bound, [`ControllerError::EmptyProgram`],
    /// [`ControllerError::SampleTimeMismatch`], an initial-state error, or [`ControllerError::Segment`]
    /// when the first segment cannot be started.
    pub fn new(
        robot: Robot,
        bounds: JointBounds,
        config: ControllerConfig,
        program: Program<N>,
        initial: InitialState,
    ) -> Result<Self, ControllerError> {
        Self::with_detection(robot, bounds, config, program, initial, None)
    }

    /// As [`Controller::new`], reusing `shared` as the detection of every segment it applies to
    /// ([`SharedDetection::for_segment`]: same robot, path, orientation, start joints and detector settings;
    /// the run is then the same as with [`Controller::new`], without marching the detector again). A
    /// segment it does not apply to is detected as usual. For running one path at several speeds.
    ///
    /// # Errors
    /// As [`Controller::new`].
    pub fn with_detection(
        robot: Robot,
        bounds: JointBounds,
        config: ControllerConfig,
        program: Program<N>,
        initial: InitialState,
        shared: Option<SharedDetection>,
    ) -> Result<Self, ControllerError> {
        config.validate()?;
        bounds.validate().map_err(ControllerError::Config)?;
        let mut first = Sample::default();
        if !program.sample(0, &mut first) || program.segments().is_empty() {
            return Err(ControllerError::EmptyProgram);
        }
        if program.sample_time() != config.sas.sample_time {
            return Err(ControllerError::SampleTimeMismatch {
                program: program.sample_time(),
                sas: config.sas.sample_time,
            });
        }
        let q0 = match initial {
            InitialState::Joints(q) => {
                if !q.iter().all(|v| v.is_finite()) {
                    return Err(ControllerError::NonFiniteInitialJoints);
                }
                let (p, r) = robot.forward_matrix(&q);
                let position_gap = (p - first.position).norm();
                let orientation_gap = rotation_angle_between(&r, &first.rotation);
                if !(position_gap <= INITIAL_POSE_POSITION_M && orientation_gap <= INITIAL_POSE_ORIENTATION_RAD) {
                    return Err(ControllerError::InitialPoseMismatch { position_gap, orientation_gap });
                }
                q
            }
            InitialState::AtStartNear(hint) => {
                if !hint.iter().all(|v| v.is_finite()) {
                    return Err(ControllerError::NonFiniteInitialJoints);
                }
                robot
                    .inverse_near_matrix(&first.position, first.rotation.matrix(), &hint)
                    .map_err(ControllerError::InitialIk)?
            }
        };
        robot.limits().check(&q0).map_err(ControllerError::InitialOutOfLimits)?;
        let mut sas = Sas::new(robot, bounds, config.effective_sas())
            .and_then(|s| s.with_lookahead(config.effective_lookahead()))
            .map_err(sas_config_error)?;
        // A program that starts at rest starts from a robot standing at q0: its first samples are bounded too.
        if program.starts_at_rest() { sas.reset_at_rest(&q0) } else { sas.reset(&q0) }.map_err(ControllerError::Sas)?;
        let mut controller = Self {
            config,
            program,
            sas,
            k: 0,
            started: 0,
            search: None,
            ahead: None,
            not_ahead: None,
            predictions: heapless::Vec::new(),
            spent: 0,
            planned: false,
            stopped: None,
            last_sample: first,
            shared,
        };
        controller.start_segments_up_to(0)?;
        Ok(controller)
    }

    /// One control cycle: the next sample of the program through the SAS into `out`. Bounded work, no
    /// allocation, no panic: one SAS step, the look-ahead's share(s) of the cycle, and the planning of the
    /// segment(s) whose first sample this is.
    ///
    /// # Errors
    /// [`ControllerError::IkFailed`] / [`ControllerError::OutOfLimits`] / [`ControllerError::InvalidSample`]:
    /// the joints are held and the
    /// next call goes on; a spread look-ahead under way is dropped (the real run left the simulated one),
    /// its prediction keeps what it had. [`ControllerError::Segment`]: the controller stops.
    pub fn update(&mut self, out: &mut ControllerOutput) -> Result<Status, ControllerError> {
        out.started_segment = false;
        self.spent = 0;
        self.planned = false;
        out.lookahead_samples = 0;
        out.planned_segment = false;
        if let Some(e) = self.stopped {
            self.hold(out);
            return Err(e);
        }
        // Sampled straight into the output (no copy); past the end `hold` puts the last sample back.
        if !self.program.sample(self.k, &mut out.sample) {
            self.hold(out);
            return Ok(Status::Finished);
        }
        if self.started <= out.sample.segment_index {
            if let Err(e) = self.start_segments_up_to(out.sample.segment_index) {
                // Stopped: the joints are held from this cycle on, as in every later call.
                self.hold(out);
                out.lookahead_samples = self.spent;
                out.planned_segment = self.planned;
                return Err(e);
            }
            out.started_segment = true;
        }
        let k = self.k;
        self.k += 1;
        let status = self.sas.step(&out.sample, &mut out.command);
        out.k = k;
        self.last_sample = out.sample;
        let result = match status {
            SasStatus::Nominal => Ok(Status::Nominal),
            SasStatus::Active => Ok(Status::Active),
            SasStatus::BoundsInfeasible => Ok(Status::BoundsInfeasible),
            SasStatus::IkFailed(error) => Err(ControllerError::IkFailed { k, error }),
            SasStatus::OutOfLimits { joint, value, lower, upper } => {
                Err(ControllerError::OutOfLimits { k, joint, value, lower, upper })
            }
            // `NotReady` cannot happen (reset at construction); reported as what it would mean.
            SasStatus::InvalidSample | SasStatus::NotReady => Err(ControllerError::InvalidSample { k }),
        };
        if result.is_ok() {
            self.advance_search();
        } else {
            self.search = None;
            self.ahead = None;
        }
        out.lookahead_running = self.search.is_some();
        out.lookahead_samples = self.spent;
        out.planned_segment = self.planned;
        result
    }

    /// The prediction of segment `index`, once it has been started: detection, plan, manageability and
    /// the look-ahead's report, kept up to date while a spread look-ahead runs.
    pub fn prediction(&self, index: usize) -> Option<&Prediction> {
        self.predictions.get(index)
    }

    /// The settings.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// The program.
    pub fn program(&self) -> &Program<N> {
        &self.program
    }

    /// The SAS (read only: its robot, bounds, settings and state).
    pub fn sas(&self) -> &Sas {
        &self.sas
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        self.sas.robot()
    }

    /// The joint bounds.
    pub fn bounds(&self) -> &JointBounds {
        self.sas.bounds()
    }

    /// The last commanded joints.
    pub fn joints(&self) -> &Joints {
        self.sas.joints()
    }

    /// Program sample index of the next cycle.
    pub fn sample_index(&self) -> usize {
        self.k
    }

    /// True once every sample of the program has been commanded.
    pub fn is_finished(&self) -> bool {
        self.k >= self.program.sample_count()
    }

    /// A spread look-ahead is under way (for segment `Some(index)`).
    pub fn lookahead_segment(&self) -> Option<usize> {
        self.search.as_ref().map(|(index, _)| *index)
    }

    /// Starts every segment up to `last` (a segment shorter than a sample period is started and skipped:
    /// the next one replaces its plans).
    fn start_segments_up_to(&mut self, last: usize) -> Result<(), ControllerError> {
        while self.started <= last {
            let index = self.started;
            if let Err(error) = self.start_segment(index) {
                let e = ControllerError::Segment { index, error };
                self.stopped = Some(e);
                return Err(e);
            }
            self.started += 1;
        }
        Ok(())
    }

    fn start_segment(&mut self, index: usize) -> Result<(), SasError> {
        let (Some(segment), Some(grid)) =
            (self.program.segments().get(index).copied(), self.program.segment_grid(index))
        else {
            return Ok(());
        };
        // A search still under way for an earlier segment is dropped: its segment is over.
        self.search = None;
        let ahead = self.ahead.take().filter(|a| a.index == index);
        let prediction = match (self.config.samples_per_cycle, ahead) {
            (Some(share), Some(Ahead { sas: planned, planned: Some((mut prediction, mut search)), .. }))
                if self.sas.adopt_planned(&planned) =>
            {
                // Planned from the predicted junction state, which is the real one: the search goes on, before
                // the step (a window may open at the segment's first sample) and within this cycle's share.
                let budget = share.saturating_sub(self.spent);
                let verdict = Self::slice(&mut self.spent, &mut search, &mut self.sas, budget);
                Self::refresh(&mut prediction, &self.sas, &search, verdict);
                if verdict.is_none() {
                    self.search = Some((index, search));
                }
                prediction
            }
            (share, _) => self.plan_segment(index, &segment, &grid, share)?,
        };
        // Segments start in order, each once: `index` is the next slot, and there are at most N.
        if let Some(slot) = self.predictions.get_mut(index) {
            *slot = prediction;
        } else {
            let _ = self.predictions.push(prediction);
        }
        Ok(())
    }

    /// Plans segment `index` at its first sample (the paper's protocol): detection, plan and the search
    /// (all of it; spread over the cycles, its first share at construction, and from the next cycle on when
    /// the planning is done in a cycle).
    fn plan_segment(
        &mut self,
        index: usize,
        segment: &Segment,
        grid: &SegmentGrid,
        samples_per_cycle: Option<usize>,
    ) -> Result<Prediction, SasError> {
        // The constructor plans segment 0 outside any cycle (and gives a spread search its first share); a
        // cycle that plans spends its time on the detection, so a spread search starts in the next one.
        let in_cycle = self.started > 0;
        self.planned |= in_cycle;
        Ok(match samples_per_cycle {
            None => self.sas.begin_segment_on(segment, grid, self.shared.as_ref())?,
            Some(share) => {
                let (mut prediction, mut search) =
                    self.sas.begin_segment_deferred_on(segment, grid, self.shared.as_ref())?;
                let budget = if in_cycle { 0 } else { share.saturating_sub(self.spent) };
                let verdict = Self::slice(&mut self.spent, &mut search, &mut self.sas, budget);
                Self::refresh(&mut prediction, &self.sas, &search, verdict);
                if verdict.is_none() {
                    self.search = Some((index, search));
                }
                prediction
            }
        })
    }

    /// The spread look-ahead's share of this cycle, after the step: the current segment's search while it
    /// runs, else the planning of the next segment ahead.
    fn advance_search(&mut self) {
        let Some(share) = self.config.samples_per_cycle else {
            return;
        };
        let share = share.saturating_sub(self.spent);
        if share == 0 || self.planned {
            return;
        }
        let Some((index, search)) = self.search.as_mut() else {
            self.plan_ahead(share);
            return;
        };
        let verdict = Self::slice(&mut self.spent, search, &mut self.sas, share);
        if let Some(prediction) = self.predictions.get_mut(*index) {
            Self::refresh(prediction, &self.sas, search, verdict);
        }
        if verdict.is_some() {
            self.search = None;
        }
    }

    /// One share of planning the next segment ahead: the SAS is simulated (on a copy, with the plans it
    /// follows, which no search changes any more) to the next segment's first sample; from that predicted
    /// junction state the segment is planned and its search run, share by share. At the junction the real
    /// SAS adopts the plan if it is in the predicted state ([`Controller::update`]), so the windows that
    /// open right at the segment's start are searched in time. Bounded: at most `share` simulated samples
    /// (steps to the junction and search) per cycle; the detection and plan at the junction get a cycle of
    /// their own, in which nothing is simulated.
    fn plan_ahead(&mut self, share: usize) {
        if self.ahead.is_none() {
            if self.started >= self.program.segments().len() || self.not_ahead == Some(self.started) {
                return;
            }
            self.ahead = Some(Ahead { index: self.started, sas: self.sas.clone(), k: self.k, planned: None });
        }
        let Some(ahead) = self.ahead.as_mut() else {
            return;
        };
        let mut left = share;
        let (mut sample, mut out) = (Sample::default(), SasOutput::default());
        while ahead.planned.is_none() {
            let (true, Some(segment), Some(grid)) = (
                self.program.sample(ahead.k, &mut sample),
                self.program.segments().get(ahead.index).copied(),
                self.program.segment_grid(ahead.index),
            ) else {
                self.give_up_ahead();
                return;
            };
            if sample.segment_index >= ahead.index {
                // The junction, reached with this cycle's budget partly spent: plan in the next cycle.
                if self.spent > 0 {
                    return;
                }
                // A segment without samples of its own is left to the ordinary planning.
                if sample.segment_index != ahead.index {
                    self.give_up_ahead();
                    return;
                }
                // The detection and plan are this cycle's work; the search starts in the next one.
                self.planned = true;
                ahead.planned = ahead.sas.begin_segment_deferred_on(&segment, &grid, self.shared.as_ref()).ok();
                if ahead.planned.is_none() {
                    self.give_up_ahead();
                }
                return;
            }
            if left == 0 {
                return;
            }
            left -= 1;
            self.spent += 1;
            if !matches!(
                ahead.sas.step(&sample, &mut out),
                SasStatus::Nominal | SasStatus::Active | SasStatus::BoundsInfeasible
            ) {
                // The real run will fail there too: its error is reported then.
                self.give_up_ahead();
                return;
            }
            ahead.k += 1;
        }
        if let Some((prediction, search)) = ahead.planned.as_mut() {
            if left > 0 && search.outcome().is_none() {
                let verdict = Self::slice(&mut self.spent, search, &mut ahead.sas, left);
                Self::refresh(prediction, &ahead.sas, search, verdict);
            }
        }
    }

    /// Planning ahead failed for the segment under way (`Ahead::index`): drop it, and leave that segment to
    /// the planning at its first sample.
    fn give_up_ahead(&mut self) {
        self.not_ahead = self.ahead.take().map(|a| a.index);
    }

    /// One slice of at most `budget` simulated samples of `search`, counted in `spent` (none when the cycle's
    /// share is used up). One cycle can start two segments when the first has no sample of its own; its
    /// search then simulates nothing, but the budget is shared all the same.
    fn slice(spent: &mut usize, search: &mut LookaheadSearch, sas: &mut Sas, budget: usize) -> Option<Manageability> {
        if budget == 0 {
            return search.outcome();
        }
        let before = search.report().samples_simulated;
        let verdict = search.advance(sas, budget);
        *spent += search.report().samples_simulated - before;
        verdict
    }

    /// The prediction as the search left it: its report, the plan the SAS follows, and the verdict.
    fn refresh(prediction: &mut Prediction, sas: &Sas, search: &LookaheadSearch, verdict: Option<Manageability>) {
        prediction.lookahead = *search.report();
        prediction.plan = sas.current_plans().first().copied();
        if let Some(m) = verdict {
            prediction.manageable = m;
        }
    }

    /// Holds the last joints (program over or controller stopped): q̇, q̈ are the backward differences of
    /// holding them.
    fn hold(&mut self, out: &mut ControllerOutput) {
        self.sas.hold(&mut out.command);
        out.command.active = false;
        out.sample = self.last_sample;
        out.k = self.k.saturating_sub(1);
        out.lookahead_running = false;
    }
}

/// The next segment planned ahead (see `Controller::plan_ahead`).
#[derive(Clone, Debug)]
struct Ahead {
    /// The segment planned ahead.
    index: usize,
    /// A copy of the SAS, simulated to the segment's first sample, then with the segment's plans.
    sas: Sas,
    /// Program sample index of the next sample to simulate on the way to the junction.
    k: usize,
    /// Once at the junction: the segment's prediction and its search (which may still be under way).
    planned: Option<(Prediction, LookaheadSearch)>,
}

fn sas_config_error(e: SasError) -> ControllerError {
    match e {
        SasError::Config(c) => ControllerError::Config(c),
        other => ControllerError::Sas(other),
    }
}
