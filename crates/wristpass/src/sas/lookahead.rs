//! Look-ahead at planning time (beyond the paper): run the real per-sample SAS over the segment on a copy,
//! judge it with the strict checker, and — in predictive mode — try a bounded set of candidate corrections
//! (γ and its sign, θ and d_a scaled) and keep the feasible one with the smallest deviation (ties: the
//! shortest window). `predicted manageable` is only ever said of a run that passed the checker.

use super::checker::{StrictChecker, Violation};
use super::config::ConfigError;
use super::detector::{Detection, MAX_SINGULARITIES};
use super::orientation_modifier::{plan, ActivationPlan};
use super::{Manageability, Sas, SasOutput, SasStatus, Unmanageable};
use crate::trajectory::{Program, Sample, Segment};

/// Most candidates a look-ahead may try.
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
}

impl Default for LookaheadConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            predictive: false,
            gammas: [0.85, -0.85, 0.5, -0.5, 1.2, -1.2],
            theta_scales: [1.0, 0.6, 1.5, 2.2],
            distance_scales: [1.0, 1.5, 0.7],
            max_samples: 40_000,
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
            if !v.is_nan() && !(v.is_finite() && *v > 0.0) {
                return Err(ConfigError::OutOfRange { field: "lookahead.scales", value: *v, expected: "> 0 or NaN (unused)" });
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
    /// γ (rad).
    pub gamma: f64,
    /// Factor on θ.
    pub theta_scale: f64,
    /// Factor on d_a.
    pub distance_scale: f64,
}

/// What the look-ahead did.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LookaheadReport {
    /// Candidates simulated.
    pub candidates_tried: usize,
    /// Samples simulated in all.
    pub samples_simulated: usize,
    /// The candidate committed to (None: the paper's plan, or no singularity).
    pub chosen: Option<Candidate>,
    /// The sample budget ran out before a feasible candidate was found.
    pub budget_exhausted: bool,
    /// Peak |q̇|/bound of the committed plan's run.
    pub peak_velocity_ratio: f64,
    /// Peak |q̈|/bound of the committed plan's run.
    pub peak_acceleration_ratio: f64,
}

struct Run {
    result: Result<(), Unmanageable>,
    checker: StrictChecker,
}

/// Simulates `sas` from sample `k` to the end of `program` (or until `stop_below_s` is reached, when given).
fn simulate(sas: &mut Sas, program: &Program<1>, k: &mut usize, checker: &mut StrictChecker, stop_at_s: Option<f64>, budget: &mut usize) -> Result<(), Unmanageable> {
    let mut sample = Sample::default();
    let mut out = SasOutput::default();
    while program.sample(*k, &mut sample) {
        if stop_at_s.is_some_and(|s| sample.s >= s) {
            return Ok(());
        }
        if *budget == 0 {
            return Err(Unmanageable::TooManySingularities);
        }
        *budget -= 1;
        *k += 1;
        match sas.step(&sample, &mut out) {
            SasStatus::IkFailed(e) => return Err(Unmanageable::Ik(e)),
            SasStatus::InvalidSample | SasStatus::NotReady => return Err(Unmanageable::TooManySingularities),
            _ => {}
        }
        if !checker.push(&out.q) {
            return Err(match checker.first_violation {
                Some(v @ Violation::Velocity { .. }) => Unmanageable::Velocity(v),
                Some(v) => Unmanageable::Acceleration(v),
                None => Unmanageable::TooManySingularities,
            });
        }
    }
    Ok(())
}

/// Runs the look-ahead for `sas` (whose plans are the paper's) and commits to a choice.
pub(crate) fn choose(sas: &mut Sas, segment: &Segment, detection: &Detection) -> (Manageability, LookaheadReport) {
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
    let (q_last, q_before, history) = sas.history();
    let mut checker = StrictChecker::new(sas.bounds, sas.config.sample_time).with_history(q_last, q_before, history.min(2));
    let mut budget = la.max_samples;
    let paper_plans = sas.plans();

    // Candidate list, ordered by (θ, window) so that the first feasible one is the best.
    let mut candidates = [(Candidate::default(), f64::INFINITY, f64::INFINITY); MAX_CANDIDATES];
    let mut n = 0;
    let first = detection.get(0);
    if let (Some(singularity), true) = (first, la.predictive) {
        for &gamma in la.gammas.iter().filter(|g| !g.is_nan()) {
            for &ts in la.theta_scales.iter().filter(|v| !v.is_nan()) {
                for &ds in la.distance_scales.iter().filter(|v| !v.is_nan()) {
                    if n < MAX_CANDIDATES {
                        let p = plan(&sas.robot, singularity, &sas.config, gamma, ts, ds);
                        candidates[n] = (Candidate { gamma, theta_scale: ts, distance_scale: ds }, p.theta, p.activation_distance);
                        n += 1;
                    }
                }
            }
        }
        // Stable insertion sort (n ≤ 48): smallest θ first, then the shortest window; the list order
        // (γ = paper first) breaks exact ties.
        for i in 1..n {
            let mut j = i;
            while j > 0 && (candidates[j].1, candidates[j].2) < (candidates[j - 1].1, candidates[j - 1].2) {
                candidates.swap(j, j - 1);
                j -= 1;
            }
        }
    }

    // Shared nominal prefix up to the earliest window start.
    let earliest = match first {
        Some(s) if la.predictive => {
            let mut e = f64::INFINITY;
            for (_, _, d) in &candidates[..n] {
                e = e.min((s.s_star - d).max(0.0));
            }
            e
        }
        _ => paper_plans[0].map_or(f64::INFINITY, |p| p.s_activate),
    };
    let mut prefix = *sas;
    let mut k = 0;
    if let Err(e) = simulate(&mut prefix, &program, &mut k, &mut checker, Some(earliest), &mut budget) {
        report.samples_simulated = la.max_samples - budget;
        return (Manageability::Unmanageable(e), report);
    }

    let run_with = |plans: [Option<ActivationPlan>; MAX_SINGULARITIES], budget: &mut usize| -> Run {
        let mut sim = prefix;
        sim.set_plans(plans);
        let mut kk = k;
        let mut ch = checker;
        let result = simulate(&mut sim, &program, &mut kk, &mut ch, None, budget);
        Run { result, checker: ch }
    };

    if !la.predictive || first.is_none() {
        let run = run_with(paper_plans, &mut budget);
        report.candidates_tried = usize::from(first.is_some());
        report.samples_simulated = la.max_samples - budget;
        report.peak_velocity_ratio = run.checker.peak_velocity_ratio;
        report.peak_acceleration_ratio = run.checker.peak_acceleration_ratio;
        sas.set_plans(paper_plans);
        return match run.result {
            Ok(()) => (Manageability::Manageable, report),
            Err(e) => (Manageability::Unmanageable(e), report),
        };
    }

    let singularity = first.copied();
    let mut first_failure = None;
    for (cand, _, _) in &candidates[..n] {
        if budget == 0 {
            report.budget_exhausted = true;
            break;
        }
        let mut plans = paper_plans;
        if let Some(s) = &singularity {
            plans[0] = Some(plan(&sas.robot, s, &sas.config, cand.gamma, cand.theta_scale, cand.distance_scale));
        }
        report.candidates_tried += 1;
        let run = run_with(plans, &mut budget);
        match run.result {
            Ok(()) => {
                report.chosen = Some(*cand);
                report.samples_simulated = la.max_samples - budget;
                report.peak_velocity_ratio = run.checker.peak_velocity_ratio;
                report.peak_acceleration_ratio = run.checker.peak_acceleration_ratio;
                sas.set_plans(plans);
                return (Manageability::Manageable, report);
            }
            Err(e) => {
                if first_failure.is_none() {
                    first_failure = Some(e);
                }
            }
        }
    }
    report.samples_simulated = la.max_samples - budget;
    sas.set_plans(paper_plans);
    (Manageability::Unmanageable(first_failure.unwrap_or(Unmanageable::TooManySingularities)), report)
}
