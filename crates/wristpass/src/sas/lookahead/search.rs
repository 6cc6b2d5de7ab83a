//! The look-ahead search: its phases (shared prefix, nominal run, paper's plan, candidate list, pattern
//! search, window-end cuts at a stop), the choice it commits to the SAS and its verdict.

use super::super::checker::StrictChecker;
use super::super::detector::{Detection, MAX_SINGULARITIES};
use super::super::orientation_modifier::{self, LaterGammas};
use super::super::{Manageability, Plans, Sas, SasModel, Unmanageable};
use super::candidates;
use super::simulation::{verdict, Checkpoints, LimitGuard, Progress, Run, Samples, SimError, Stop};
use super::{Candidate, LookaheadConfig, LookaheadReport, MAX_CANDIDATES};
use crate::trajectory::{Program, Segment, SegmentGrid};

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
    /// The committed plan ends tilted on a segment that ends at rest: its last window's end moved back,
    /// [`REST_CUTS`]`[index]` (see [`LookaheadSearch::start_rest_cut`]).
    RestCut { index: usize },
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
/// The SAS must be fed the very samples the look-ahead simulates, one [`Sas::step`] per sample: the
/// program's samples of the segment when it was planned on the program's grid ([`Sas::begin_segment_on`],
/// the controller's way), else the segment's own grid from its start (or from `first_sample_offset`).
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
    /// The signed γ of the singular points after the first, chosen once for every candidate.
    later_gammas: LaterGammas,
    paper_plans: Plans,
    candidates: candidates::List,
    segment: Segment,
    predictive: bool,
    phase: Phase,
    /// `run` is under way (else the next one of `phase` is to be started).
    running: bool,
    run: Run,
    prefix: Run,
    /// The prefix before its first sample: the base of a run whose window opens before `prefix_stop`
    /// (a pattern-search neighbour with a longer window, or merged windows that open earlier).
    origin: Run,
    /// Where the prefix stops: the earliest window start of the paper's plan and the candidates.
    prefix_stop: f64,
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
    /// The no-modification run's travel Σ|Δqᵢ| to the end and at its last violation, if it got to the end
    /// (it stops where a joint would leave its limits).
    nominal_travel: Option<([f64; 6], [f64; 6])>,
    /// The position-limit state of the run under way.
    guard: LimitGuard,
    first_failure: Option<SimError>,
    /// The failed candidate that survived longest (most samples before its violation), if any.
    furthest: Option<(Candidate, usize)>,
    /// Runs of the pattern search so far.
    refine_runs: usize,
    /// The real SAS has entered the window it follows: nothing else can be committed.
    locked: bool,
    /// The segment ends at rest and [`RestEnd::CutWindow`](super::super::RestEnd::CutWindow) is on.
    rest_end: bool,
    /// The fallback: the first feasible plans (and candidate) that ended tilted at the stop, which the
    /// window-end cuts start from.
    cut_base: Option<(Plans, Option<Candidate>)>,
    /// The window-end cuts have been started.
    cuts_started: bool,
    outcome: Option<Manageability>,
}

/// λ of the window-end cuts tried when a segment ends at rest
/// ([`RestEnd::CutWindow`](super::super::RestEnd::CutWindow)): s_d' = s_sing + λ·(s_d − s_sing) for the last window, the
/// mildest cut first.
pub const REST_CUTS: [f64; 4] = [0.75, 0.5, 0.25, 0.0];

/// (θ, d_a) of the first singular point's plan, the key the candidates are ordered by; (0, 0) when that
/// point has no plan (the nominal run, or a point the paper's plan leaves to the IK).
fn first_point_key(plans: &Plans, detection: &Detection) -> (f64, f64) {
    match (plans.first(), detection.get(0)) {
        (Some(p), Some(s)) if p.s_star == s.s_star => (p.theta, p.activation_distance),
        _ => (0.0, 0.0),
    }
}

/// The plans of a look-ahead candidate on `segment`: every singular point planned, the first with the
/// candidate's γ and scales, the later ones with their known signed γ (`orientation_modifier::plan_all`).
fn candidate_plans(
    model: &SasModel,
    segment: &Segment,
    detection: &Detection,
    later_gammas: &LaterGammas,
    candidate: &Candidate,
) -> Plans {
    orientation_modifier::plan_all(
        &model.robot,
        segment,
        detection,
        &model.config,
        candidate.gamma,
        candidate.theta_scale,
        candidate.distance_scale,
        false,
        Some(later_gammas),
    )
}

fn start_of(plans: &Plans) -> f64 {
    plans.first().map_or(f64::INFINITY, |p| p.s_activate)
}

impl LookaheadSearch {
    /// Sets up the search for `sas`, whose plans are the paper's, at the start of `segment`.
    /// `later_gammas`: the signed γ of the singular points after the first ([`LaterGammas`]; empty: chosen
    /// per candidate).
    pub(crate) fn new(
        sas: &Sas,
        segment: &Segment,
        (first_sample_offset, grid): (f64, Option<SegmentGrid>),
        detection: &Detection,
        later_gammas: LaterGammas,
    ) -> Self {
        let (model, state) = (sas.model(), sas.state());
        let la = model.lookahead;
        let paper_plans = state.plans().clone();
        let first = detection.get(0);
        let predictive = la.predictive && first.is_some();
        let samples = Program::<1>::new(model.config.sample_time)
            .ok()
            .and_then(|mut program| program.push(*segment).ok().map(|()| program))
            .map(|program| Samples { program, offset: first_sample_offset, grid });
        let history = state.history();
        let checker = StrictChecker::new(&model.robot, model.bounds, model.config.sample_time).with_history(
            *history.last(),
            *history.before(),
            history.count().min(2),
        );

        // Candidate list, ordered by (θ, window) so that the first feasible one is the best.
        let candidates = match (first, predictive) {
            (Some(singularity), true) => {
                candidates::list(&model.robot, singularity, &model.config, &la, detection.len() == 1)
            }
            _ => candidates::List::new(),
        };

        // Where each candidate's plans open: s* − lead·d_a of its first window (eq. 25 with the window's
        // shape), or earlier when a later point's window merged into it reaches further back.
        let mut starts = heapless::Vec::<f64, MAX_CANDIDATES>::new();
        for (c, _, _) in &candidates {
            // As many starts as candidates: there is room.
            let _ = starts.push(start_of(&candidate_plans(model, segment, detection, &later_gammas, c)));
        }
        // Shared nominal prefix up to the earliest window start.
        let earliest = starts.iter().fold(start_of(&paper_plans), |e, s| e.min(*s));
        let mut prefix_state = state.clone();
        prefix_state.set_plans(Plans::new());
        let prefix = Run {
            state: prefix_state,
            k: 0,
            checker,
            settled_for: 0,
            stop: Stop::AtS(earliest),
            plans: Plans::new(),
            candidate: None,
            key: (0.0, 0.0),
            travel: [0.0; 6],
        };
        let enabled = la.enabled && samples.is_some();
        let checkpoints = Checkpoints::new(starts.iter().copied().chain(paper_plans.first().map(|p| p.s_activate)));
        Self {
            config: la,
            samples,
            detection: detection.clone(),
            later_gammas,
            installed: paper_plans.clone(),
            paper_plans,
            candidates,
            segment: *segment,
            predictive,
            phase: if enabled { Phase::Prefix } else { Phase::Done },
            running: enabled,
            run: prefix.clone(),
            origin: prefix.clone(),
            prefix_stop: earliest,
            prefix,
            checkpoints,
            budget: la.max_samples,
            report: LookaheadReport::default(),
            best: None,
            paper_failed: false,
            paper_done: false,
            nominal_done: false,
            nominal_last_violation: None,
            nominal_travel: None,
            guard: LimitGuard::default(),
            first_failure: None,
            furthest: None,
            refine_runs: 0,
            locked: false,
            rest_end: model.config.rest_end.applies_to(segment),
            cut_base: None,
            cuts_started: false,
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
            if !self.locked && sas.state().last_s() >= start_of(&self.installed) {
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
            match self.run.go(sas.model(), &samples, &mut slice, &mut self.budget, checkpoints, &mut self.guard) {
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
            Phase::Nominal | Phase::Candidates { .. } | Phase::Refine { .. } | Phase::RestCut { .. } => {
                self.running = false;
                self.phase = if self.paper_done { Phase::Done } else { Phase::Paper };
            }
        }
    }

    fn start_run(&mut self, plans: Plans, candidate: Option<Candidate>, stop: Stop) {
        let start = start_of(&plans);
        // The prefix ran nominal up to `prefix_stop`: a window opening before that starts from the origin.
        let base = if start < self.prefix_stop { &self.origin } else { &self.prefix };
        let mut run = self.checkpoints.base_for(start, base);
        run.state.set_plans(plans.clone());
        run.stop = stop;
        run.key = first_point_key(&plans, &self.detection);
        let planned = !plans.is_empty();
        run.plans = plans;
        run.candidate = candidate;
        run.settled_for = 0;
        // The base is a stretch of the nominal run, and a run stops settled only past the nominal's last
        // violation: what is left of the nominal travel after the later of the two.
        let remaining = self
            .nominal_travel
            .map(|(end, at_violation)| core::array::from_fn(|i| end[i] - run.travel[i].max(at_violation[i])));
        self.guard = LimitGuard { remaining, ..LimitGuard::default() };
        self.run = run;
        self.running = true;
        if planned || candidate.is_some() {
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
        *plans == self.installed || sas.state().last_s() < start_of(plans).min(start_of(&self.installed))
    }

    fn commit(&mut self, sas: &mut Sas) {
        self.install(sas);
        self.best = Some(self.run.key);
    }

    /// Makes the run just over the SAS's plan and the reported choice.
    fn install(&mut self, sas: &mut Sas) {
        let run = &self.run;
        self.report.chosen = run.candidate;
        self.report.peak_velocity_ratio = run.checker.peak_velocity_ratio;
        self.report.peak_acceleration_ratio = run.checker.peak_acceleration_ratio;
        // The plans the SAS already follows may be under way: leave them (and their index) alone.
        if run.plans != self.installed {
            sas.set_plans(run.plans.clone());
            self.installed = run.plans.clone();
        }
    }

    /// Starts the next run of the current phase, or moves the phase on (to `Done` at the end).
    fn start_next(&mut self, sas: &Sas) {
        match self.phase {
            Phase::Prefix => {
                // Only at construction; the prefix run is set up there.
                self.running = true;
            }
            Phase::Nominal => {
                self.start_run(Plans::new(), Some(Candidate::default()), Stop::EndRecording);
            }
            Phase::Paper => {
                let stop = if self.predictive { self.candidate_stop() } else { Stop::End };
                self.start_run(self.paper_plans.clone(), None, stop);
            }
            Phase::Candidates { .. } => self.start_candidate(sas),
            Phase::Refine { .. } => self.start_refine(sas),
            Phase::RestCut { .. } => self.start_rest_cut(sas),
            Phase::Done => {
                // Only a fallback that ends tilted at a stop: try it with its last window cut, once.
                let cut = self.best.is_none() && self.cut_base.is_some() && !self.cuts_started && !self.locked;
                if cut && !self.report.budget_exhausted {
                    self.cuts_started = true;
                    self.phase = Phase::RestCut { index: 0 };
                }
            }
        }
    }

    /// The run just over went to the end of a segment that ends at rest
    /// ([`RestEnd::CutWindow`](super::super::RestEnd::CutWindow)) without getting back to θ̃ = 0 exactly (a run that
    /// stopped settled is at rest).
    fn ends_tilted(&self) -> bool {
        self.rest_end && !self.run.state.filter_at_rest()
    }

    /// The run just over stayed within the bounds but ends tilted at a stop: the first such run (the one
    /// preferred by the search order) is installed in the SAS, so that the SAS follows a feasible plan,
    /// and the search goes on for one that ends at rest.
    fn keep_fallback(&mut self, sas: &mut Sas) {
        if self.cut_base.is_none() {
            self.install(sas);
            self.cut_base = Some((self.run.plans.clone(), self.run.candidate));
        }
    }

    /// Starts the next window-end cut worth a run, or ends the search: the last plan of the committed
    /// plans with s_d' = s_sing + λ·(s_d − s_sing), λ from [`REST_CUTS`]. A cut that changes nothing (s_d
    /// already at or before s_sing) or whose window the real SAS has reached is skipped.
    fn start_rest_cut(&mut self, sas: &Sas) {
        while let Phase::RestCut { index } = self.phase {
            let (Some(&lambda), Some((base, candidate))) = (REST_CUTS.get(index), self.cut_base.as_ref()) else {
                self.phase = Phase::Done;
                return;
            };
            let mut plans = base.clone();
            let cut = plans.last_mut().and_then(|p| {
                let s_d = p.s_singular + lambda * (p.s_deactivate - p.s_singular);
                (s_d < p.s_deactivate).then(|| p.s_deactivate = s_d.max(p.s_activate))
            });
            if cut.is_none() || !self.committable(sas, &plans) {
                self.phase = Phase::RestCut { index: index + 1 };
                continue;
            }
            let (candidate, stop) = (*candidate, self.candidate_stop());
            self.start_run(plans, candidate, stop);
            return;
        }
    }

    /// The nominal run is part of this search (predictive mode, [`LookaheadConfig::try_nominal`]) and the
    /// real SAS has not reached a window yet.
    fn wants_nominal(&self) -> bool {
        self.predictive && self.config.try_nominal && !self.locked
    }

    /// After the paper's plan was judged, the search goes on: predictive mode, and the plan failed, or
    /// ended tilted at a stop, or the least-deviation search wants the smaller candidates. Without the
    /// least-deviation search, a feasible paper's plan ends it. Asked before the candidate list only: until
    /// then only the paper's plan can have been kept as the tilted fallback (the nominal run never tilts),
    /// so a fallback means the paper's plan ended tilted.
    fn go_on(&self) -> bool {
        let paper_tilted = self.cut_base.is_some();
        self.predictive && !self.locked && (self.paper_failed || paper_tilted || self.config.least_deviation)
    }

    /// The phase after the paper's plan and (if any) the nominal run: the candidate list, or the end.
    fn after_paper(&self) -> Phase {
        if self.go_on() {
            Phase::Candidates { pass: 0, index: 0 }
        } else {
            Phase::Done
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
                self.prefix = self.run.clone();
                let nominal_first = self.wants_nominal() && !self.config.paper_first;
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
                self.nominal_travel =
                    self.guard.reached_end.then_some((self.run.travel, self.guard.travel_at_violation));
                // The nominal path's failure is the reason reported when nothing passes, in either order (with
                // `paper_first` it replaces the paper's plan's), so that the verdict does not depend on it.
                self.first_failure = result.err();
                self.phase = if self.paper_done { self.after_paper() } else { Phase::Paper };
            }
            Phase::Paper => {
                self.paper_done = true;
                // A plan that ends tilted at a stop is kept as the fallback, and the search goes on through
                // the smaller candidates only (as after a feasible paper's plan: a larger θ returns later).
                let tilted = result.is_ok() && self.ends_tilted();
                self.paper_failed = result.is_err();
                if tilted {
                    self.keep_fallback(sas);
                } else if result.is_ok() {
                    self.commit(sas);
                } else if self.first_failure.is_none() {
                    self.first_failure = result.err();
                }
                // With `paper_first`, the nominal run comes next; else the paper's plan is judged after it.
                self.phase = if self.wants_nominal() && !self.nominal_done && self.go_on() {
                    Phase::Nominal
                } else {
                    self.after_paper()
                };
            }
            Phase::Candidates { pass, index } => {
                let feasible = result.is_ok() && self.committable(sas, &self.run.plans);
                self.phase = if feasible && !self.ends_tilted() {
                    self.commit(sas);
                    if self.config.least_deviation {
                        Phase::Candidates { pass: pass + 1, index: 0 }
                    } else {
                        Phase::Done
                    }
                } else {
                    if feasible {
                        self.keep_fallback(sas);
                    } else if result.is_err() {
                        self.note_failure();
                    }
                    Phase::Candidates { pass, index: index + 1 }
                };
            }
            Phase::Refine { level, neighbour } => {
                let feasible = result.is_ok() && self.committable(sas, &self.run.plans);
                if feasible && !self.ends_tilted() {
                    self.commit(sas);
                    self.phase = Phase::Done;
                    return;
                }
                if feasible {
                    self.keep_fallback(sas);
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
            Phase::RestCut { index } => {
                if result.is_ok() && !self.ends_tilted() && self.committable(sas, &self.run.plans) {
                    self.commit(sas);
                    self.report.rest_cut = self.run.plans.last().map(|p| p.s_deactivate);
                    self.phase = Phase::Done;
                } else {
                    self.phase = Phase::RestCut { index: index + 1 };
                }
            }
            Phase::Done => {}
        }
    }

    /// Every singular point planned with `candidate` for the first one.
    fn plans_for(&self, model: &SasModel, candidate: &Candidate) -> Plans {
        candidate_plans(model, &self.segment, &self.detection, &self.later_gammas, candidate)
    }

    /// Starts the next candidate worth a run, or ends the search.
    ///
    /// When the paper's plan failed, a larger θ is the likely rescue: pass 0 takes the candidates with
    /// (θ, d_a) at least the paper's (its first feasible one is the best of them), pass 1 the smaller ones,
    /// any feasible one of which is better still. When the paper's plan passed, only smaller candidates can
    /// improve on it (one pass). Without [`LookaheadConfig::least_deviation`] the search ends at its first
    /// commit, so pass 1 runs only when pass 0 found nothing, and the list not at all when the paper's plan
    /// passed. Candidates whose window the real SAS has already reached are skipped.
    fn start_candidate(&mut self, sas: &Sas) {
        let paper_key = first_point_key(&self.paper_plans, &self.detection);
        let passes = if self.paper_failed { 2 } else { 1 };
        while let Phase::Candidates { pass, index } = self.phase {
            if usize::from(pass) >= passes {
                let refine = self.best.is_none() && self.furthest.is_some() && self.config.refine_runs > 0;
                self.phase = if refine { Phase::Refine { level: 0, neighbour: 0 } } else { Phase::Done };
                return;
            }
            let Some(&(cand, theta, distance)) = self.candidates.get(index) else {
                self.phase = Phase::Candidates { pass: pass + 1, index: 0 };
                continue;
            };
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
            let plans = self.plans_for(sas.model(), &cand);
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
            let plans = self.plans_for(sas.model(), &c);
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
        // A fallback that ends tilted stayed within the bounds: still manageable, reported as tilted.
        self.report.ended_tilted = self.best.is_none() && self.cut_base.is_some();
        let mut verdict = if self.best.is_some() || self.cut_base.is_some() {
            Manageability::Manageable
        } else if self.report.budget_exhausted {
            Manageability::NotChecked
        } else {
            self.first_failure.map_or(Manageability::NotChecked, verdict)
        };
        // More minima than planned: unmanageable as planned, unless a run passed the whole segment anyway.
        if self.detection.minima_found > MAX_SINGULARITIES && verdict != Manageability::Manageable {
            verdict = Manageability::Unmanageable(Unmanageable::TooManySingularities);
        } else if self.detection.is_empty() && verdict == Manageability::Manageable {
            verdict = Manageability::NoSingularity;
        }
        self.outcome = Some(verdict);
        self.outcome
    }
}
