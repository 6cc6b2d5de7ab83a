//! Look-ahead at planning time (beyond the paper): run the real per-sample SAS over the segment on a copy,
//! judge it with the strict checker, and — in predictive mode — try a bounded set of candidate corrections
//! (no correction, the paper's plan, γ and its sign, θ and d_a scaled) and commit to the feasible one with
//! the smallest deviation (ties: the shortest window). `Manageable` is only ever said of a run that passed
//! the checker.
//!
//! Cost control (all bounded, no allocation):
//! * the nominal prefix up to the earliest window is simulated once and shared by every candidate;
//! * in predictive mode the nominal run (θ = 0) goes to the end once and records its last violation; a
//!   candidate run stops as soon as its transient is over and it is past that sample, because from there on
//!   its joint differences are the nominal ones (the other wrist branch has the same |differences|);
//! * a sample budget caps the total.

use super::checker::{StrictChecker, Violation};
use super::config::ConfigError;
use super::detector::{Detection, MAX_SINGULARITIES};
use super::orientation_modifier::ActivationPlan;
use super::{Manageability, Sas, SasOutput, SasStatus, Unmanageable};
use crate::trajectory::{Program, Sample, Segment};

/// Most candidates a look-ahead may try (besides the nominal run and the paper's plan).
pub const MAX_CANDIDATES: usize = 48;

/// Look-ahead settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LookaheadConfig {
    /// Run the look-ahead at all (prediction). Default true.
    pub enabled: bool,
    /// Try the candidate set below instead of the paper's single plan. Default false (the paper's SAS).
    pub predictive: bool,
    /// Values of γ (rad) to try; the sign selects the tilt side. Unused entries: NaN.
    pub gammas: [f64; 6],
    /// Factors on θ of eq. 24 (θ is capped at the maximum deviation). Unused entries: NaN.
    pub theta_scales: [f64; 4],
    /// Factors on d_a of eq. 25. Unused entries: NaN.
    pub distance_scales: [f64; 3],
    /// Budget: most samples simulated in one look-ahead (bounds the planning time).
    pub max_samples: usize,
    /// In predictive mode, first try no modification at all (θ = 0): chosen when the nominal path is
    /// already feasible. Default true.
    pub try_nominal: bool,
}

impl Default for LookaheadConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            predictive: false,
            gammas: [0.85, -0.85, 0.5, -0.5, 1.3, -1.3],
            theta_scales: [0.6, 1.0, 1.6, 2.5],
            distance_scales: [0.7, 1.0, 1.8],
            max_samples: 16_000,
            try_nominal: true,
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
    /// Factor on θ (0: no modification).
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
}

/// Where a simulation may stop.
#[derive(Clone, Copy)]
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
}

fn to_unmanageable(v: Option<Violation>) -> Unmanageable {
    match v {
        Some(v @ Violation::Velocity { .. }) => Unmanageable::Velocity(v),
        Some(v) => Unmanageable::Acceleration(v),
        None => Unmanageable::TooManySingularities,
    }
}

/// The samples the controller will feed for one segment: the [`Program`] grid when the segment starts on
/// the grid (`offset = 0`), else `t = offset + k·T` for `t ≤` the segment's duration.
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

/// Simulates `sas` from sample `k` of `program`.
fn simulate(
    sas: &mut Sas,
    program: &Samples,
    k: &mut usize,
    checker: &mut StrictChecker,
    stop: Stop,
    budget: &mut usize,
) -> Result<(), SimError> {
    let mut sample = Sample::default();
    let mut out = SasOutput::default();
    let mut settled_for = 0usize;
    while program.sample(*k, &mut sample) {
        match stop {
            Stop::AtS(s) if sample.s >= s => return Ok(()),
            Stop::SettledAfter(last) if settled_for >= 2 && last.is_none_or(|l| checker.count() > l) => return Ok(()),
            _ => {}
        }
        if *budget == 0 {
            return Err(SimError::Budget);
        }
        *budget -= 1;
        *k += 1;
        let status = sas.step(&sample, &mut out);
        match status {
            SasStatus::IkFailed(e) => return Err(SimError::Fails(Unmanageable::Ik(e))),
            SasStatus::InvalidSample | SasStatus::NotReady => return Err(SimError::Budget),
            _ => {}
        }
        let done_with_plans = status == SasStatus::Nominal
            && sas.plans[sas.current_plan..].iter().flatten().all(|p| sample.s > p.s_deactivate);
        settled_for = if done_with_plans { settled_for + 1 } else { 0 };
        if !checker.push(&out.q) && !matches!(stop, Stop::EndRecording) {
            return Err(SimError::Fails(to_unmanageable(checker.first_violation)));
        }
    }
    if checker.feasible() {
        Ok(())
    } else {
        Err(SimError::Fails(to_unmanageable(checker.first_violation)))
    }
}

/// The verdict of a finished search: a failure, or "not checked" when the budget ran out first.
fn verdict(e: SimError) -> Manageability {
    match e {
        SimError::Fails(u) => Manageability::Unmanageable(u),
        SimError::Budget => Manageability::NotChecked,
    }
}

/// Runs the look-ahead for `sas` (whose plans are the paper's) and commits to a choice.
pub(crate) fn choose(
    sas: &mut Sas,
    segment: &Segment,
    first_sample_offset: f64,
    detection: &Detection,
) -> (Manageability, LookaheadReport) {
    let la = sas.lookahead;
    let mut report = LookaheadReport::default();
    if !la.enabled {
        return (Manageability::NotChecked, report);
    }
    let mut program = match Program::<1>::new(sas.config.sample_time) {
        Ok(p) => p,
        Err(_) => return (Manageability::NotChecked, report),
    };
    if program.push(*segment).is_err() {
        return (Manageability::NotChecked, report);
    }
    let program = Samples { program, offset: first_sample_offset };
    let (q_last, q_before, history) = sas.history();
    let checker0 =
        StrictChecker::new(sas.bounds, sas.config.sample_time).with_history(q_last, q_before, history.min(2));
    let mut budget = la.max_samples;
    let paper_plans = sas.plans();
    let first = detection.get(0);
    let predictive = la.predictive && first.is_some();

    // Candidate list, ordered by (θ, window) so that the first feasible one is the best.
    let mut candidates = [(Candidate::default(), f64::INFINITY, f64::INFINITY); MAX_CANDIDATES];
    let mut n = 0;
    if let (Some(singularity), true) = (first, predictive) {
        for &gamma in la.gammas.iter().filter(|g| !g.is_nan()) {
            for &ts in la.theta_scales.iter().filter(|v| !v.is_nan()) {
                for &ds in la.distance_scales.iter().filter(|v| !v.is_nan()) {
                    if n < MAX_CANDIDATES {
                        let p = super::orientation_modifier::plan(&sas.robot, singularity, &sas.config, gamma, ts, ds);
                        candidates[n] =
                            (Candidate { gamma, theta_scale: ts, distance_scale: ds }, p.theta, p.activation_distance);
                        n += 1;
                    }
                }
            }
        }
        // Stable insertion sort (n ≤ 48): smallest θ first, then the shortest window.
        for i in 1..n {
            let mut j = i;
            while j > 0 && (candidates[j].1, candidates[j].2) < (candidates[j - 1].1, candidates[j - 1].2) {
                candidates.swap(j, j - 1);
                j -= 1;
            }
        }
    }

    // Shared nominal prefix up to the earliest window start.
    let mut earliest = paper_plans[0].map_or(f64::INFINITY, |p| p.s_activate);
    if let (Some(s), true) = (first, predictive) {
        for (_, _, d) in &candidates[..n] {
            earliest = earliest.min((s.s_star - d).max(0.0));
        }
    }
    let mut prefix = *sas;
    prefix.set_plans([None; MAX_SINGULARITIES]);
    let mut k0 = 0;
    let mut checker = checker0;
    if let Err(e) = simulate(&mut prefix, &program, &mut k0, &mut checker, Stop::AtS(earliest), &mut budget) {
        report.samples_simulated = la.max_samples - budget;
        report.budget_exhausted = e == SimError::Budget;
        sas.set_plans(paper_plans);
        return (verdict(e), report);
    }
    let prefix_checker = checker;

    let run = |plans: [Option<ActivationPlan>; MAX_SINGULARITIES], stop: Stop, budget: &mut usize| {
        let mut sim = prefix;
        sim.set_plans(plans);
        let mut k = k0;
        let mut ch = prefix_checker;
        let result = simulate(&mut sim, &program, &mut k, &mut ch, stop, budget);
        (result, ch)
    };
    let commit = |sas: &mut Sas, plans, cand: Option<Candidate>, ch: &StrictChecker, report: &mut LookaheadReport| {
        report.chosen = cand;
        report.peak_velocity_ratio = ch.peak_velocity_ratio;
        report.peak_acceleration_ratio = ch.peak_acceleration_ratio;
        sas.set_plans(plans);
    };

    if !predictive {
        let (result, ch) = run(paper_plans, Stop::End, &mut budget);
        report.candidates_tried = usize::from(first.is_some());
        report.samples_simulated = la.max_samples - budget;
        commit(sas, paper_plans, None, &ch, &mut report);
        report.budget_exhausted = result == Err(SimError::Budget);
        return match result {
            Ok(()) => (Manageability::Manageable, report),
            Err(e) => (verdict(e), report),
        };
    }

    // 1. No modification (θ = 0): the smallest deviation of all. Runs to the end and records the last
    //    nominal violation, which lets every later candidate stop early.
    let mut nominal_last_violation = None;
    let mut first_failure = None;
    if la.try_nominal {
        report.candidates_tried += 1;
        let (result, ch) = run([None; MAX_SINGULARITIES], Stop::EndRecording, &mut budget);
        if result.is_ok() {
            report.samples_simulated = la.max_samples - budget;
            commit(sas, [None; MAX_SINGULARITIES], Some(Candidate::default()), &ch, &mut report);
            return (Manageability::Manageable, report);
        }
        if budget == 0 {
            report.budget_exhausted = true;
        }
        nominal_last_violation = ch.last_violation_k;
        first_failure = result.err();
    }
    let stop = if la.try_nominal { Stop::SettledAfter(nominal_last_violation) } else { Stop::End };

    // 2. The paper's plan (with the γ-sign rule): if feasible, only smaller-θ candidates can beat it.
    report.candidates_tried += 1;
    let (result, ch) = run(paper_plans, stop, &mut budget);
    let mut best: Option<(f64, f64)> = None;
    if result.is_ok() {
        let p = paper_plans[0];
        best = p.map(|p| (p.theta, p.activation_distance));
        commit(sas, paper_plans, None, &ch, &mut report);
    } else if first_failure.is_none() {
        first_failure = result.err();
    }

    // 3. Candidates in (θ, d_a) order. When the paper's plan failed, a larger θ is the likely rescue: the
    //    candidates with θ at least the paper's go first (their first feasible one is the best of them), then
    //    the smaller ones, any feasible one of which is better still. When the paper's plan passed, only
    //    smaller-θ candidates can improve on it.
    let paper_key = paper_plans[0].map_or((0.0, 0.0), |p| (p.theta, p.activation_distance));
    let paper_failed = best.is_none();
    for phase in 0..2 {
        for (cand, theta, distance) in &candidates[..n] {
            let small = (*theta, *distance) < paper_key;
            if paper_failed && small == (phase == 0) {
                continue;
            }
            if !paper_failed && phase == 1 {
                break;
            }
            if let Some(b) = best {
                if (*theta, *distance) >= b {
                    break;
                }
            }
            if budget == 0 {
                report.budget_exhausted = true;
                break;
            }
            let plans = super::plan_all(
                &sas.robot,
                segment,
                detection,
                &sas.config,
                cand.gamma,
                cand.theta_scale,
                cand.distance_scale,
                false,
            );
            report.candidates_tried += 1;
            let (result, ch) = run(plans, stop, &mut budget);
            if result.is_ok() {
                commit(sas, plans, Some(*cand), &ch, &mut report);
                best = Some((*theta, *distance));
                break;
            }
        }
    }
    report.samples_simulated = la.max_samples - budget;
    if best.is_some() {
        return (Manageability::Manageable, report);
    }
    sas.set_plans(paper_plans);
    if report.budget_exhausted || budget == 0 {
        report.budget_exhausted = true;
        return (Manageability::NotChecked, report);
    }
    (first_failure.map_or(Manageability::NotChecked, verdict), report)
}
