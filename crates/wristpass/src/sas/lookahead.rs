//! Look-ahead at planning time (beyond the paper): run the real per-sample SAS over the segment on a copy,
//! judge it with the strict checker, and — in predictive mode — try a bounded list of candidate corrections
//! (no correction, the paper's plan, γ and its sign, θ and d_a scaled) and commit to the feasible one with
//! the smallest deviation (ties: the shortest window); when none of the list is feasible, a short pattern
//! search around the candidate that survived longest. `Manageable` is only ever said of a run that passed
//! the checker.
//!
//! The search is a resumable object, [`LookaheadSearch`]: [`Sas::begin_segment`] runs it to the end at
//! once, [`Sas::begin_segment_deferred`] hands it to the caller to be run in slices, one per control cycle.
//!
//! Cost control (all bounded, no allocation):
//! * the nominal prefix up to the earliest window is simulated once and shared by every candidate;
//! * in predictive mode the nominal run (θ = 0) goes to the end once, records its last violation and
//!   leaves a snapshot before each distinct window start, from which the later runs start;
//! * a candidate run stops as soon as its transient is over and it is past the nominal's last violation,
//!   because from there on its joint differences are the nominal ones (the other wrist branch has the same
//!   |differences|);
//! * a sample budget caps the total, and a per-call share caps each slice.

use super::checker::{StrictChecker, Violation};
use super::config::ConfigError;
use super::detector::{Detection, MAX_SINGULARITIES};
use super::orientation_modifier::ActivationPlan;
use super::{Manageability, Sas, SasOutput, SasStatus, Unmanageable};
use crate::trajectory::{Program, Sample, Segment};

/// Most values of γ in [`LookaheadConfig::gammas`].
pub const MAX_GAMMAS: usize = 10;
/// Most θ factors in [`LookaheadConfig::theta_scales`].
pub const MAX_THETA_SCALES: usize = 5;
/// Most d_a factors in [`LookaheadConfig::distance_scales`].
pub const MAX_DISTANCE_SCALES: usize = 5;
/// Most candidates a look-ahead may try (besides the nominal run and the paper's plan): every combination.
pub const MAX_CANDIDATES: usize = MAX_GAMMAS * MAX_THETA_SCALES * MAX_DISTANCE_SCALES;

/// Look-ahead settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LookaheadConfig {
    /// Run the look-ahead at all (prediction). Default true.
    pub enabled: bool,
    /// Try the candidate set below instead of the paper's single plan. Default false (the paper's SAS).
    pub predictive: bool,
    /// Values of γ (rad) to try; the sign selects the tilt side. Unused entries: NaN.
    pub gammas: [f64; MAX_GAMMAS],
    /// Factors on the paper's θ, i.e. θ of eq. 24 *after* the cap at the maximum deviation (the result
    /// is capped again). Scaling the capped value keeps the factors below 1 meaningful at high speed,
    /// where eq. 24 exceeds the cap and every factor ≥ 1 gives the same θ. Unused entries: NaN.
    pub theta_scales: [f64; MAX_THETA_SCALES],
    /// Factors on d_a of eq. 25. Unused entries: NaN.
    pub distance_scales: [f64; MAX_DISTANCE_SCALES],
    /// Budget: most samples simulated in one look-ahead (bounds the planning time).
    pub max_samples: usize,
    /// In predictive mode, first try no modification at all (θ = 0): chosen when the nominal path is
    /// already feasible. Default true.
    pub try_nominal: bool,
    /// In predictive mode, when no candidate of the list is feasible: most runs of a local pattern search
    /// around the failed candidate that survived longest (γ ± δ, θ and d_a × or ÷ a factor, the steps
    /// halved when no neighbour survives longer). 0 turns it off. Default 48.
    pub refine_runs: usize,
    /// Step levels of that pattern search (δ = 0.3 rad, f = 1.3 at level 0, halved at each next level).
    /// Default 3.
    pub refine_levels: u8,
}

impl Default for LookaheadConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            predictive: false,
            gammas: [0.85, -0.85, 0.5, -0.5, 1.3, -1.3, 0.0, core::f64::consts::PI, 1.9, -1.9],
            theta_scales: [0.4, 0.6, 1.0, 1.6, 2.5],
            distance_scales: [0.5, 0.7, 1.0, 1.8, 2.5],
            max_samples: 96_000,
            try_nominal: true,
            refine_runs: 48,
            refine_levels: 3,
        }
    }
}

impl LookaheadConfig {
    /// The predictive SAS with the default candidate set.
    pub fn predictive() -> Self {
        Self { predictive: true, ..Self::default() }
    }

    /// Checks the candidate values.
    ///
    /// # Errors
    /// [`ConfigError`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for v in self.theta_scales.iter().chain(self.distance_scales.iter()) {
            let unused = v.is_nan();
            let valid = v.is_finite() && *v > 0.0;
            if !(unused || valid) {
                return Err(ConfigError::OutOfRange {
                    field: "lookahead.scales",
                    value: *v,
                    expected: "> 0 or NaN (unused)",
                });
            }
        }
        for v in &self.gammas {
            if v.is_infinite() {
                return Err(ConfigError::NonFinite { field: "lookahead.gammas", value: *v });
            }
        }
        if self.max_samples == 0 {
            return Err(ConfigError::OutOfRange { field: "lookahead.max_samples", value: 0.0, expected: ">= 1" });
        }
        Ok(())
    }
}

/// One candidate correction.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Candidate {
    /// γ (rad); for the paper's plan, the γ actually used (after the sign rule).
    pub gamma: f64,
    /// Factor on θ of eq. 24 before the cap, as [`orientation_modifier::plan`](super::orientation_modifier::plan)
    /// takes it (0: no modification).
    pub theta_scale: f64,
    /// Factor on d_a.
    pub distance_scale: f64,
}

/// What the look-ahead did.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LookaheadReport {
    /// Runs simulated (nominal, paper plan and candidates).
    pub candidates_tried: usize,
    /// Samples simulated in all.
    pub samples_simulated: usize,
    /// The candidate committed to (None: the paper's plan, or no singularity; θ scale 0: no modification).
    pub chosen: Option<Candidate>,
    /// The sample budget ran out before the search was complete.
    pub budget_exhausted: bool,
    /// Peak |q̇|/bound of the committed plan's run (up to where it was simulated).
    pub peak_velocity_ratio: f64,
    /// Peak |q̈|/bound of the committed plan's run (up to where it was simulated).
    pub peak_acceleration_ratio: f64,
    /// Calls of [`LookaheadSearch::advance`] that did work (1 for [`Sas::begin_segment`]).
    pub cycles: usize,
    /// Candidates skipped because the real SAS had already reached their window (deferred search only).
    pub expired: usize,
}

/// Where a simulation may stop.
#[derive(Clone, Copy, Debug)]
enum Stop {
    /// At the first sample with s ≥ this (shared prefix).
    AtS(f64),
    /// At the end, going on after violations (the nominal run: to learn its last violation).
    EndRecording,
    /// At the first violation, or once the transient is over and the sample index is past this.
    SettledAfter(Option<usize>),
    /// At the first violation, or the end.
    End,
}

/// Why a simulation stopped short of a verdict, or its verdict.
#[derive(Clone, Copy, Debug, PartialEq)]
enum SimError {
    /// The run is not feasible.
    Fails(Unmanageable),
    /// The sample budget ran out (no verdict).
    Budget,
    /// The simulated SAS was not reset (no verdict; cannot happen for a copy of a running SAS).
    NotReady,
}

/// The verdict of a run whose checker saw `v` (`Ok` when it saw none).
fn checked(v: Option<Violation>) -> Result<(), SimError> {
    match v {
        None => Ok(()),
        Some(v @ Violation::Velocity { .. }) => Err(SimError::Fails(Unmanageable::Velocity(v))),
        Some(v @ Violation::Acceleration { .. }) => Err(SimError::Fails(Unmanageable::Acceleration(v))),
    }
}

/// The samples the controller will feed for one segment: the [`Program`] grid when the segment starts on
/// the grid (`offset = 0`), else `t = offset + k·T` for `t ≤` the segment's duration.
#[derive(Clone, Debug)]
struct Samples {
    program: Program<1>,
    offset: f64,
}

impl Samples {
    fn sample(&self, k: usize, out: &mut Sample) -> bool {
        if self.offset == 0.0 {
            return self.program.sample(k, out);
        }
        let t = self.offset + k as f64 * self.program.sample_time();
        match self.program.segments().first() {
            Some(segment) if t <= segment.duration() => {
                segment.sample_at(t, out);
                true
            }
            _ => false,
        }
    }
}

/// One simulated run of the SAS: a copy of it, where it is, and its checker. Resumable.
#[derive(Clone, Copy, Debug)]
struct Run {
    sas: Sas,
    k: usize,
    checker: StrictChecker,
    settled_for: usize,
    stop: Stop,
    plans: Plans,
    candidate: Option<Candidate>,
    key: (f64, f64),
}

type Plans = [Option<ActivationPlan>; MAX_SINGULARITIES];

/// How far a [`Run`] got in one slice.
enum Progress {
    /// The slice is used up; the run goes on at the next call.
    Paused,
    /// The run is over: feasible (`Ok`), infeasible, or out of total budget.
    Finished(Result<(), SimError>),
}

impl Run {
    /// Steps the run until it stops, the slice is used up or the total budget runs out.
    fn go(
        &mut self,
        samples: &Samples,
        slice: &mut usize,
        budget: &mut usize,
        mut checkpoints: Option<&mut Checkpoints>,
    ) -> Progress {
        let mut sample = Sample::default();
        let mut out = SasOutput::default();
        while samples.sample(self.k, &mut sample) {
            if let Some(cp) = checkpoints.as_deref_mut() {
                cp.offer(self, sample.s);
            }
            match self.stop {
                Stop::AtS(s) if sample.s >= s => return Progress::Finished(Ok(())),
                Stop::SettledAfter(last) if self.settled_for >= 2 && last.is_none_or(|l| self.checker.count() > l) => {
                    return Progress::Finished(Ok(()))
                }
                _ => {}
            }
            if *budget == 0 {
                return Progress::Finished(Err(SimError::Budget));
            }
            if *slice == 0 {
                return Progress::Paused;
            }
            *budget -= 1;
            *slice -= 1;
            self.k += 1;
            let sas = &mut self.sas;
            let status = sas.step(&sample, &mut out);
            match status {
                SasStatus::IkFailed(e) => return Progress::Finished(Err(SimError::Fails(Unmanageable::Ik(e)))),
                SasStatus::InvalidSample => {
                    return Progress::Finished(Err(SimError::Fails(Unmanageable::InvalidSample)))
                }
                // Cannot happen (the simulation copies a SAS that was reset): no verdict.
                SasStatus::NotReady => return Progress::Finished(Err(SimError::NotReady)),
                _ => {}
            }
            let done_with_plans = status == SasStatus::Nominal
                && sas.plans[sas.current_plan..].iter().flatten().all(|p| sample.s > p.s_deactivate);
            self.settled_for = if done_with_plans { self.settled_for + 1 } else { 0 };
            if !self.checker.push(&out.q) && !matches!(self.stop, Stop::EndRecording) {
                return Progress::Finished(checked(self.checker.first_violation));
            }
        }
        Progress::Finished(checked(self.checker.first_violation))
    }
}

/// Most nominal snapshots: one per d_a factor, plus the paper's window.
const MAX_CHECKPOINTS: usize = MAX_DISTANCE_SCALES + 1;

/// Snapshots of the no-modification run just before each distinct window start. Every plan gives the
/// nominal path up to its window, so a run can start from the latest snapshot before its window instead of
/// re-simulating the nominal stretch from the shared prefix: the same samples, bit for bit, at less cost.
#[derive(Clone, Copy, Debug)]
struct Checkpoints {
    /// Window starts, ascending; unused: +∞.
    starts: [f64; MAX_CHECKPOINTS],
    saved: [Option<Run>; MAX_CHECKPOINTS],
}

impl Checkpoints {
    fn new(starts_in: impl Iterator<Item = f64>) -> Self {
        let mut starts = [f64::INFINITY; MAX_CHECKPOINTS];
        let mut n = 0;
        for s in starts_in {
            if n < MAX_CHECKPOINTS && !starts[..n].contains(&s) {
                starts[n] = s;
                n += 1;
            }
        }
        starts.sort_unstable_by(f64::total_cmp);
        Self { starts, saved: [None; MAX_CHECKPOINTS] }
    }

    /// Before the nominal run steps the sample at `s`: snapshot it for every window that opens here.
    fn offer(&mut self, run: &Run, s: f64) {
        for (start, slot) in self.starts.iter().zip(self.saved.iter_mut()) {
            if slot.is_none() && s >= *start {
                *slot = Some(*run);
            }
        }
    }

    /// The latest snapshot at or before a window starting at `start`, if any beats `base`.
    fn base_for(&self, start: f64, base: &Run) -> Run {
        let mut best = *base;
        for (s, slot) in self.starts.iter().zip(self.saved.iter()) {
            if let Some(run) = slot {
                if *s <= start && run.k > best.k {
                    best = *run;
                }
            }
        }
        best
    }
}

/// The verdict of a finished search: a failure, or "not checked" when the budget ran out first.
fn verdict(e: SimError) -> Manageability {
    match e {
        SimError::Fails(u) => Manageability::Unmanageable(u),
        SimError::Budget | SimError::NotReady => Manageability::NotChecked,
    }
}

/// Where the search is.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    /// Simulating the shared nominal prefix, up to the earliest window.
    Prefix,
    /// The run with no modification (predictive mode).
    Nominal,
    /// The paper's plan.
    Paper,
    /// The candidate list: pass 0, then pass 1 (see [`LookaheadSearch::start_candidate`]).
    Candidates { pass: u8, index: usize },
    /// The pattern search (see [`LookaheadSearch::start_refine`]): step level and neighbour.
    Refine { level: u8, neighbour: u8 },
    /// Finished.
    Done,
}

/// The look-ahead of one segment as a resumable, allocation-free object (beyond the paper).
///
/// [`Sas::begin_segment`] runs it to the end at once. A controller whose cycle is too short for that uses
/// [`Sas::begin_segment_deferred`], which returns this object, and calls [`LookaheadSearch::advance`] once
/// per cycle with a sample budget: the search then costs at most that many simulated samples per cycle.
/// While it runs, the SAS follows the paper's plan (which is the nominal path up to its window). A choice
/// is committed only while the real SAS has reached neither its window nor the window of the plan it
/// follows: up to there every plan gives the nominal path, so the simulation still holds. Candidates
/// whose window has opened are skipped; once the followed plan's window has opened, nothing else can be
/// committed. The prediction stays truthful: `Manageable` only for a committed plan that passed the strict
/// checker.
///
/// The SAS must be fed the very samples the look-ahead simulates: the segment's grid from its start (or
/// from `first_sample_offset`), one [`Sas::step`] per sample.
///
/// ```
/// use nalgebra::Vector3;
/// use wristpass::kinematics::{presets, Joints};
/// use wristpass::sas::{JointBounds, LookaheadConfig, Sas, SasConfig, SasOutput};
/// use wristpass::trajectory::{Line, Orientation, Path, Program, Sample, Segment, TimeLaw};
///
/// let robot = presets::comau_smart_six();
/// let q_sing = Joints::new(0.0, -0.7853981633974483, 0.0, 0.0, 0.0, 0.0);
/// let (centre, rotation) = robot.forward_matrix(&q_sing);
/// let dir = Vector3::new(0.0, 1.0, 0.0);
/// let line = Line::new(centre - dir * 0.29, centre + dir * 0.29).unwrap();
/// let segment = Segment::new(Path::Line(line), Orientation::constant(rotation),
///     TimeLaw::constant_speed(0.58, 0.2).unwrap()).unwrap();
/// let mut program = Program::<1>::new(0.002).unwrap();
/// program.push(segment).unwrap();
///
/// let mut sas = Sas::new(robot, JointBounds::symmetric(10.0, 25.0), SasConfig::default())
///     .unwrap()
///     .with_lookahead(LookaheadConfig::predictive())
///     .unwrap();
/// let (p0, r0) = segment.pose_at_s(0.0);
/// sas.reset(&robot.inverse_near_matrix(&p0, r0.matrix(), &q_sing).unwrap()).unwrap();
/// let (_, mut search) = sas.begin_segment_deferred(&segment, 0.0).unwrap();
/// let (mut sample, mut out) = (Sample::default(), SasOutput::default());
/// let mut sampler = program.sampler();
/// let mut verdict = None;
/// while sampler.next_sample(&mut sample) {
///     sas.step(&sample, &mut out);
///     // At most 500 simulated samples per 2 ms cycle.
///     verdict = search.advance(&mut sas, 500);
/// }
/// assert!(verdict.is_some());
/// assert!(search.report().cycles >= 1);
/// ```
#[derive(Clone, Debug)]
pub struct LookaheadSearch {
    config: LookaheadConfig,
    samples: Option<Samples>,
    detection: Detection,
    paper_plans: Plans,
    candidates: [(Candidate, f64, f64); MAX_CANDIDATES],
    candidate_count: usize,
    segment: Segment,
    predictive: bool,
    phase: Phase,
    /// `run` is under way (else the next one of `phase` is to be started).
    running: bool,
    run: Run,
    prefix: Run,
    checkpoints: Checkpoints,
    budget: usize,
    report: LookaheadReport,
    /// The plans the real SAS follows (the paper's until a choice is committed).
    installed: Plans,
    /// (θ, d_a) of the committed feasible plan, if any.
    best: Option<(f64, f64)>,
    /// The paper's plan failed (set once its run is over).
    paper_failed: bool,
    /// The paper's plan has been judged.
    paper_done: bool,
    /// The no-modification run went to the end: its last violation bounds the later runs.
    nominal_done: bool,
    nominal_last_violation: Option<usize>,
    first_failure: Option<SimError>,
    /// The failed candidate that survived longest (most samples before its violation), if any.
    furthest: Option<(Candidate, usize)>,
    /// Runs of the pattern search so far.
    refine_runs: usize,
    /// The real SAS has entered the window it follows: nothing else can be committed.
    locked: bool,
    outcome: Option<Manageability>,
}

fn start_of(plans: &Plans) -> f64 {
    plans[0].map_or(f64::INFINITY, |p| p.s_activate)
}

impl LookaheadSearch {
    /// Sets up the search for `sas`, whose plans are the paper's, at the start of `segment`.
    pub(crate) fn new(sas: &Sas, segment: &Segment, first_sample_offset: f64, detection: &Detection) -> Self {
        let la = sas.lookahead;
        let paper_plans = sas.plans();
        let first = detection.get(0);
        let predictive = la.predictive && first.is_some();
        let samples = Program::<1>::new(sas.config.sample_time)
            .ok()
            .and_then(|mut program| program.push(*segment).ok().map(|()| program))
            .map(|program| Samples { program, offset: first_sample_offset });
        let (q_last, q_before, history) = sas.history();
        let checker =
            StrictChecker::new(sas.bounds, sas.config.sample_time).with_history(q_last, q_before, history.min(2));

        // Candidate list, ordered by (θ, window) so that the first feasible one is the best.
        let mut candidates = [(Candidate::default(), f64::INFINITY, f64::INFINITY); MAX_CANDIDATES];
        let mut n = 0;
        if let (Some(singularity), true) = (first, predictive) {
            // The factors apply to the capped θ: as a factor on eq. 24 that is ts · θ_paper / θ_law.
            let theta_law = sas.config.theta_law.theta(singularity.q5_slope, singularity.speed);
            let theta_paper = theta_law.min(sas.config.max_deviation);
            let to_law = if theta_law > 0.0 { theta_paper / theta_law } else { 1.0 };
            for &gamma in la.gammas.iter().filter(|g| !g.is_nan()) {
                for &ts in la.theta_scales.iter().filter(|v| !v.is_nan()) {
                    for &ds in la.distance_scales.iter().filter(|v| !v.is_nan()) {
                        let candidate = Candidate { gamma, theta_scale: ts * to_law, distance_scale: ds };
                        let p = super::orientation_modifier::plan(
                            &sas.robot,
                            singularity,
                            &sas.config,
                            gamma,
                            candidate.theta_scale,
                            ds,
                        );
                        // Factors that meet at the cap give the same plan: try it once.
                        let same = |(c, t, d): &(Candidate, f64, f64)| {
                            c.gamma == gamma && *t == p.theta && *d == p.activation_distance
                        };
                        if candidates[..n].iter().any(same) {
                            continue;
                        }
                        // Always a free slot: at most MAX_CANDIDATES combinations.
                        if let Some(slot) = candidates.get_mut(n) {
                            *slot = (candidate, p.theta, p.activation_distance);
                            n += 1;
                        }
                    }
                }
            }
            // Stable insertion sort (no allocation; n ≤ MAX_CANDIDATES, at planning time): smallest θ first,
            // then the shortest window, ties in generation order.
            for i in 1..n {
                let mut j = i;
                while j > 0 && (candidates[j].1, candidates[j].2) < (candidates[j - 1].1, candidates[j - 1].2) {
                    candidates.swap(j, j - 1);
                    j -= 1;
                }
            }
        }

        // Shared nominal prefix up to the earliest window start.
        let mut earliest = start_of(&paper_plans);
        if let (Some(s), true) = (first, predictive) {
            for (_, _, d) in &candidates[..n] {
                earliest = earliest.min((s.s_star - d).max(0.0));
            }
        }
        let mut prefix_sas = *sas;
        prefix_sas.set_plans([None; MAX_SINGULARITIES]);
        let prefix = Run {
            sas: prefix_sas,
            k: 0,
            checker,
            settled_for: 0,
            stop: Stop::AtS(earliest),
            plans: [None; MAX_SINGULARITIES],
            candidate: None,
            key: (0.0, 0.0),
        };
        let enabled = la.enabled && samples.is_some();
        Self {
            config: la,
            samples,
            detection: *detection,
            paper_plans,
            candidates,
            candidate_count: n,
            segment: *segment,
            predictive,
            phase: if enabled { Phase::Prefix } else { Phase::Done },
            running: enabled,
            run: prefix,
            prefix,
            checkpoints: Checkpoints::new(
                candidates[..n]
                    .iter()
                    .filter_map(|(_, _, d)| first.map(|s| (s.s_star - d).max(0.0)))
                    .chain(paper_plans[0].map(|p| p.s_activate)),
            ),
            budget: la.max_samples,
            report: LookaheadReport::default(),
            installed: paper_plans,
            best: None,
            paper_failed: false,
            paper_done: false,
            nominal_done: false,
            nominal_last_violation: None,
            first_failure: None,
            furthest: None,
            refine_runs: 0,
            locked: false,
            outcome: if enabled { None } else { Some(Manageability::NotChecked) },
        }
    }

    /// Runs the search on for at most `max_samples` simulated samples (one control cycle's share), and
    /// commits its choice to `sas` as soon as it is known. Call it after [`Sas::step`] in every cycle until
    /// it returns the verdict; afterwards it keeps returning the same verdict and does nothing.
    ///
    /// Bounded work: `max_samples` SAS steps at most, no allocation, no panic.
    pub fn advance(&mut self, sas: &mut Sas, max_samples: usize) -> Option<Manageability> {
        if self.outcome.is_some() {
            return self.outcome;
        }
        // Taken out for the call (the loop below borrows `self` mutably), put back at its end.
        let Some(samples) = self.samples.take() else {
            return self.finish();
        };
        let mut slice = max_samples;
        let budget_before = self.budget;
        self.report.cycles += 1;
        loop {
            if !self.locked && sas.last_s >= start_of(&self.installed) {
                self.lock();
            }
            if !self.running {
                // Starts a run, or moves to a later phase (which is then tried on the next turn).
                self.start_next(sas);
                if !self.running && self.phase != Phase::Done {
                    continue;
                }
            }
            if !self.running {
                break;
            }
            let checkpoints = (self.phase == Phase::Nominal).then_some(&mut self.checkpoints);
            match self.run.go(&samples, &mut slice, &mut self.budget, checkpoints) {
                Progress::Paused => break,
                Progress::Finished(Err(SimError::Budget)) => {
                    self.report.budget_exhausted = true;
                    self.running = false;
                    self.phase = Phase::Done;
                }
                Progress::Finished(result) => {
                    self.running = false;
                    self.finished_run(sas, result);
                }
            }
        }
        self.samples = Some(samples);
        self.report.samples_simulated += budget_before - self.budget;
        if self.phase == Phase::Done && !self.running {
            return self.finish();
        }
        None
    }

    /// No search at all (bypass mode): the verdict is "not checked".
    pub(crate) fn disable(&mut self) {
        self.phase = Phase::Done;
        self.running = false;
        self.outcome = Some(Manageability::NotChecked);
    }

    /// What the search did so far.
    pub fn report(&self) -> &LookaheadReport {
        &self.report
    }

    /// The verdict, once the search is over.
    pub fn outcome(&self) -> Option<Manageability> {
        self.outcome
    }

    /// The real SAS is inside the window it follows: only that plan's verdict is still wanted.
    fn lock(&mut self) {
        self.locked = true;
        if self.best.is_some() {
            // The followed plan is a committed, checked choice.
            self.running = false;
            self.phase = Phase::Done;
            return;
        }
        match self.phase {
            Phase::Prefix | Phase::Paper | Phase::Done => {}
            Phase::Nominal | Phase::Candidates { .. } | Phase::Refine { .. } => {
                self.running = false;
                self.phase = if self.paper_done { Phase::Done } else { Phase::Paper };
            }
        }
    }

    fn start_run(&mut self, plans: Plans, candidate: Option<Candidate>, stop: Stop) {
        let mut run = self.checkpoints.base_for(start_of(&plans), &self.prefix);
        run.sas.set_plans(plans);
        run.stop = stop;
        run.plans = plans;
        run.candidate = candidate;
        run.key = plans[0].map_or((0.0, 0.0), |p| (p.theta, p.activation_distance));
        run.settled_for = 0;
        self.run = run;
        self.running = true;
        if plans[0].is_some() || candidate.is_some() {
            self.report.candidates_tried += 1;
        }
    }

    fn candidate_stop(&self) -> Stop {
        if self.nominal_done {
            Stop::SettledAfter(self.nominal_last_violation)
        } else {
            Stop::End
        }
    }

    /// Can the real SAS still be switched to `plans`? Only while it has reached neither their window nor
    /// the window of the plans it follows (up to there all of them give the nominal path).
    fn committable(&self, sas: &Sas, plans: &Plans) -> bool {
        *plans == self.installed || sas.last_s < start_of(plans).min(start_of(&self.installed))
    }

    fn commit(&mut self, sas: &mut Sas) {
        let run = &self.run;
        self.report.chosen = run.candidate;
        self.report.peak_velocity_ratio = run.checker.peak_velocity_ratio;
        self.report.peak_acceleration_ratio = run.checker.peak_acceleration_ratio;
        // The plans the SAS already follows may be under way: leave them (and their index) alone.
        if run.plans != self.installed {
            sas.set_plans(run.plans);
            self.installed = run.plans;
        }
        self.best = Some(run.key);
    }

    /// Starts the next run of the current phase, or moves the phase on (to `Done` at the end).
    fn start_next(&mut self, sas: &Sas) {
        match self.phase {
            Phase::Prefix => {
                // Only at construction; the prefix run is set up there.
                self.running = true;
            }
            Phase::Nominal => {
                self.start_run([None; MAX_SINGULARITIES], Some(Candidate::default()), Stop::EndRecording);
            }
            Phase::Paper => {
                let stop = if self.predictive { self.candidate_stop() } else { Stop::End };
                self.start_run(self.paper_plans, None, stop);
            }
            Phase::Candidates { .. } => self.start_candidate(sas),
            Phase::Refine { .. } => self.start_refine(sas),
            Phase::Done => {}
        }
    }

    /// Notes a failed candidate run: the one that got furthest is the pattern search's centre.
    fn note_failure(&mut self) {
        if let Some(c) = self.run.candidate {
            if self.furthest.is_none_or(|(_, k)| self.run.k > k) {
                self.furthest = Some((c, self.run.k));
            }
        }
    }

    fn finished_run(&mut self, sas: &mut Sas, result: Result<(), SimError>) {
        match self.phase {
            Phase::Prefix => {
                if let Err(e) = result {
                    self.first_failure = Some(e);
                    self.phase = Phase::Done;
                    return;
                }
                self.prefix = self.run;
                let nominal_first = self.predictive && self.config.try_nominal && !self.locked;
                self.phase = if nominal_first { Phase::Nominal } else { Phase::Paper };
            }
            Phase::Nominal => {
                if result.is_ok() && self.committable(sas, &self.run.plans) {
                    self.commit(sas);
                    self.phase = Phase::Done;
                    return;
                }
                self.nominal_done = true;
                self.nominal_last_violation = self.run.checker.last_violation_k;
                self.first_failure = result.err();
                self.phase = Phase::Paper;
            }
            Phase::Paper => {
                self.paper_done = true;
                self.paper_failed = result.is_err();
                if result.is_ok() {
                    self.commit(sas);
                } else if self.first_failure.is_none() {
                    self.first_failure = result.err();
                }
                self.phase =
                    if self.predictive && !self.locked { Phase::Candidates { pass: 0, index: 0 } } else { Phase::Done };
            }
            Phase::Candidates { pass, index } => {
                self.phase = if result.is_ok() && self.committable(sas, &self.run.plans) {
                    self.commit(sas);
                    Phase::Candidates { pass: pass + 1, index: 0 }
                } else {
                    if result.is_err() {
                        self.note_failure();
                    }
                    Phase::Candidates { pass, index: index + 1 }
                };
            }
            Phase::Refine { level, neighbour } => {
                if result.is_ok() && self.committable(sas, &self.run.plans) {
                    self.commit(sas);
                    self.phase = Phase::Done;
                    return;
                }
                let centre_k = self.furthest.map_or(0, |(_, k)| k);
                if result.is_err() && self.run.k > centre_k {
                    // Moved: explore around the new centre at the same step.
                    self.note_failure();
                    self.phase = Phase::Refine { level, neighbour: 0 };
                } else {
                    self.phase = Phase::Refine { level, neighbour: neighbour + 1 };
                }
            }
            Phase::Done => {}
        }
    }

    /// Every singular point planned with `candidate` for the first one.
    fn plans_for(&self, candidate: &Candidate) -> Plans {
        // The prefix is a copy of the SAS: its robot and settings.
        let sas = &self.prefix.sas;
        super::plan_all(
            &sas.robot,
            &self.segment,
            &self.detection,
            &sas.config,
            candidate.gamma,
            candidate.theta_scale,
            candidate.distance_scale,
            false,
        )
    }

    /// Starts the next candidate worth a run, or ends the search.
    ///
    /// When the paper's plan failed, a larger θ is the likely rescue: pass 0 takes the candidates with
    /// (θ, d_a) at least the paper's (its first feasible one is the best of them), pass 1 the smaller ones,
    /// any feasible one of which is better still. When the paper's plan passed, only smaller candidates can
    /// improve on it (one pass). Candidates whose window the real SAS has already reached are skipped.
    fn start_candidate(&mut self, sas: &Sas) {
        let paper_key = self.paper_plans[0].map_or((0.0, 0.0), |p| (p.theta, p.activation_distance));
        let passes = if self.paper_failed { 2 } else { 1 };
        while let Phase::Candidates { pass, index } = self.phase {
            if usize::from(pass) >= passes {
                let refine = self.best.is_none() && self.furthest.is_some() && self.config.refine_runs > 0;
                self.phase = if refine { Phase::Refine { level: 0, neighbour: 0 } } else { Phase::Done };
                return;
            }
            if index >= self.candidate_count {
                self.phase = Phase::Candidates { pass: pass + 1, index: 0 };
                continue;
            }
            let (cand, theta, distance) = self.candidates[index];
            let key = (theta, distance);
            let small = key < paper_key;
            let wanted = if self.paper_failed { small == (pass == 1) } else { small };
            if !wanted {
                self.phase = Phase::Candidates { pass, index: index + 1 };
                continue;
            }
            if self.best.is_some_and(|b| key >= b) {
                // Sorted: no later candidate of this pass can beat the choice.
                self.phase = Phase::Candidates { pass: pass + 1, index: 0 };
                continue;
            }
            let plans = self.plans_for(&cand);
            if !self.committable(sas, &plans) {
                self.report.expired += 1;
                self.phase = Phase::Candidates { pass, index: index + 1 };
                continue;
            }
            let stop = self.candidate_stop();
            self.start_run(plans, Some(cand), stop);
            return;
        }
    }

    /// Starts the next run of the pattern search, or ends the search. Neighbours of the centre
    /// (γ, θ factor, d_a factor): γ ± δ, θ × f and ÷ f, d_a × f and ÷ f, with δ = 0.3 rad and f = 1.3 at
    /// level 0, both steps halved (f → √f) at each further level; [`LookaheadConfig::refine_levels`] levels.
    fn start_refine(&mut self, sas: &Sas) {
        while let Phase::Refine { level, neighbour } = self.phase {
            let Some((centre, _)) = self.furthest else {
                self.phase = Phase::Done;
                return;
            };
            if self.refine_runs >= self.config.refine_runs || level >= self.config.refine_levels.min(30) {
                self.phase = Phase::Done;
                return;
            }
            if neighbour >= 6 {
                self.phase = Phase::Refine { level: level + 1, neighbour: 0 };
                continue;
            }
            let delta = 0.3 / f64::from(1u32 << level);
            let mut factor = 1.3;
            for _ in 0..level {
                factor = crate::math::sqrt(factor);
            }
            let mut c = centre;
            match neighbour {
                0 => c.gamma += delta,
                1 => c.gamma -= delta,
                2 => c.theta_scale *= factor,
                3 => c.theta_scale /= factor,
                4 => c.distance_scale *= factor,
                _ => c.distance_scale /= factor,
            }
            let plans = self.plans_for(&c);
            let same_as_centre = self.run.candidate == Some(centre) && plans == self.run.plans;
            if same_as_centre || !self.committable(sas, &plans) {
                self.phase = Phase::Refine { level, neighbour: neighbour + 1 };
                continue;
            }
            self.refine_runs += 1;
            let stop = self.candidate_stop();
            self.start_run(plans, Some(c), stop);
            return;
        }
    }

    /// Ends the search: the verdict (committed plans are already in the SAS).
    fn finish(&mut self) -> Option<Manageability> {
        self.phase = Phase::Done;
        self.running = false;
        let mut verdict = if self.best.is_some() {
            Manageability::Manageable
        } else if self.report.budget_exhausted {
            Manageability::NotChecked
        } else {
            self.first_failure.map_or(Manageability::NotChecked, verdict)
        };
        if self.detection.minima_found > MAX_SINGULARITIES {
            verdict = Manageability::Unmanageable(Unmanageable::TooManySingularities);
        } else if self.detection.is_empty() && verdict == Manageability::Manageable {
            verdict = Manageability::NoSingularity;
        }
        self.outcome = Some(verdict);
        self.outcome
    }
}
