//! Look-ahead at planning time (beyond the paper): run the real per-sample SAS over the segment on a copy,
//! judge it with the strict checker, and — in predictive mode — try a bounded list of candidate corrections
//! (no correction, the paper's plan, γ and its sign, θ and d_a scaled; the first two swapped with
//! [`LookaheadConfig::paper_first`]) and commit to the first feasible one in that order (or, with
//! [`LookaheadConfig::least_deviation`], to the feasible one with the smallest deviation, ties: the
//! shortest window); when none of the list is feasible, a short pattern search around
//! the candidate that survived longest. `Manageable` is only ever said of a run that passed the checker.
//! On a segment that ends at rest ([`RestEnd::CutWindow`](super::RestEnd::CutWindow)), a run that passes
//! but does not end exactly at θ̃ = 0 is only a fallback: the search goes on for one that does, and then
//! tries the fallback's last window ended earlier (`docs/sas.md`, "A segment that ends at rest").
//!
//! The search is a resumable object, [`LookaheadSearch`]: [`Sas::begin_segment`](super::Sas::begin_segment) runs it to the end at
//! once, [`Sas::begin_segment_deferred`](super::Sas::begin_segment_deferred) hands it to the caller to be run in slices, one per control cycle.
//!
//! Cost control (all bounded, no allocation):
//! * the nominal prefix up to the earliest window is simulated once and shared by every candidate;
//! * in predictive mode the nominal run (θ = 0) goes to the end once, records its last violation and
//!   leaves a snapshot before each distinct window start, from which the later runs start;
//! * a candidate run stops as soon as its transient is over and it is past the nominal's last violation,
//!   because from there on its joint differences are the nominal ones (the other wrist branch has the same
//!   |differences|) — provided its joints cannot reach a position limit in what is left: each joint moves
//!   at most the nominal run's travel Σ|Δqᵢ| after its last violation, else the run goes on to the end;
//! * by default the search ends at the first feasible plan: a feasible paper's plan ends it, and the
//!   candidates smaller than the paper's are only tried with [`LookaheadConfig::least_deviation`];
//! * a sample budget caps the total, and a per-call share caps each slice.

//!
//! One file per job: [`candidates`] (the list of corrections to try), [`simulation`] (the samples a
//! segment will be fed, a resumable simulated run, the nominal snapshots) and [`search`] (the phases of the
//! search and what it commits).

mod candidates;
mod search;
mod simulation;

pub use search::LookaheadSearch;

use super::config::ConfigError;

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
    /// In predictive mode, try no modification at all (θ = 0), first unless [`Self::paper_first`]: chosen
    /// when the nominal path is already feasible. Default true.
    pub try_nominal: bool,
    /// In predictive mode, when no candidate of the list is feasible: most runs of a local pattern search
    /// around the failed candidate that survived longest (γ ± δ, θ and d_a × or ÷ a factor, the steps
    /// halved when no neighbour survives longer). 0 turns it off. Default 48.
    pub refine_runs: usize,
    /// Step levels of that pattern search (δ = 0.3 rad, f = 1.3 at level 0, halved at each next level).
    /// Default 3.
    pub refine_levels: u8,
    /// In predictive mode, once a plan is proven feasible, go on looking for a feasible candidate with a
    /// smaller deviation (θ, then d_a) and commit the least one. Off: commit the first feasible plan in
    /// the search order (no modification, the paper's plan, the list, the pattern search; the first two
    /// swapped with [`Self::paper_first`]). Both solve the same trajectories: the runs of the
    /// first-feasible search are a prefix of the least-deviation one's, and it stops at the first plan that
    /// one would also have found feasible. Off costs about a quarter of the samples (docs/results.md,
    /// "Planning time"). Default false.
    pub least_deviation: bool,
    /// In predictive mode, judge the paper's plan before the nominal run (θ = 0). Off: the nominal run
    /// comes first and is committed whenever it is feasible, so the predictive SAS modifies the path only
    /// where the nominal one breaks a bound. On: a feasible paper's plan is committed without any nominal
    /// run (unless [`Self::least_deviation`] goes on for smaller deviations). Where the nominal path fails
    /// and the paper's plan passes, that saves the paper's run from its window to where it settles (it
    /// runs on to the segment's end instead, without the nominal's last violation to stop at). The verdict
    /// is the same unless the sample budget runs out; what changes is the plan committed where both the
    /// nominal path and the paper's plan pass, and with it the deviation (docs/results.md, "Planning
    /// time"). Default false.
    pub paper_first: bool,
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
            least_deviation: false,
            paper_first: false,
        }
    }
}

impl LookaheadConfig {
    /// The predictive SAS with the default candidate set (the first feasible plan is committed).
    pub fn predictive() -> Self {
        Self { predictive: true, ..Self::default() }
    }

    /// The predictive SAS that commits the least-deviation feasible candidate: the search of the versions
    /// before the first-feasible default, kept by name so that their records stay reproducible.
    pub fn predictive_least_deviation() -> Self {
        Self { least_deviation: true, ..Self::predictive() }
    }

    /// Checks the candidate values.
    ///
    /// # Errors
    /// [`ConfigError`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let scales = [
            ("lookahead.theta_scales", &self.theta_scales[..]),
            ("lookahead.distance_scales", &self.distance_scales[..]),
        ];
        for (field, values) in scales {
            for v in values {
                let unused = v.is_nan();
                let valid = v.is_finite() && *v > 0.0;
                if !(unused || valid) {
                    return Err(ConfigError::OutOfRange { field, value: *v, expected: "> 0 or NaN (unused)" });
                }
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
    /// Calls of [`LookaheadSearch::advance`] that did work (1 for [`Sas::begin_segment`](super::Sas::begin_segment)).
    pub cycles: usize,
    /// Candidates skipped because the real SAS had already reached their window (deferred search only).
    pub expired: usize,
    /// The segment ends at rest and the chosen plan's run ended with θ̃ ≠ 0 ([`RestEnd::CutWindow`]).
    ///
    /// [`RestEnd::CutWindow`]: super::RestEnd::CutWindow
    pub ended_tilted: bool,
    /// The last window's end s_d (m) committed instead, moved back so that the segment ends at rest, if one
    /// of the cuts was feasible.
    pub rest_cut: Option<f64>,
}
