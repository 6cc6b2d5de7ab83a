//! Simulation for the look-ahead: the samples the controller will feed a segment, one resumable simulated
//! run of the SAS with its strict checker, and the snapshots of the nominal run.

use super::super::checker::{StrictChecker, Violation};
use super::super::{Manageability, Plans, SasModel, SasOutput, SasState, SasStatus, Unmanageable};
use super::{Candidate, MAX_DISTANCE_SCALES};
use crate::tolerances::{LIMIT_TRAVEL_SLACK_RAD, LIMIT_TRAVEL_SLACK_RELATIVE};
use crate::trajectory::{Program, Sample, SegmentGrid};

/// Where a simulation may stop.
#[derive(Clone, Copy, Debug)]
pub(super) enum Stop {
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
pub(super) enum SimError {
    /// The run is not feasible.
    Fails(Unmanageable),
    /// The sample budget ran out (no verdict).
    Budget,
    /// The simulated SAS was not reset (no verdict; cannot happen for a copy of a running SAS).
    NotReady,
}

/// The verdict of a run whose checker saw `v` (`Ok` when it saw none).
pub(super) fn checked(v: Option<Violation>) -> Result<(), SimError> {
    match v {
        None => Ok(()),
        Some(v @ Violation::Velocity { .. }) => Err(SimError::Fails(Unmanageable::Velocity(v))),
        Some(v @ Violation::Acceleration { .. }) => Err(SimError::Fails(Unmanageable::Acceleration(v))),
        Some(v @ Violation::Position { .. }) => Err(SimError::Fails(Unmanageable::Position(v))),
    }
}

/// The samples the controller will feed for one segment: with the program's [`SegmentGrid`], exactly those
/// of the program (`Controller`); without it, the segment alone: the [`Program`] grid when it starts on
/// the grid (`offset = 0`), else `t = offset + k·T` for `t ≤` the segment's duration.
#[derive(Clone, Debug)]
pub(super) struct Samples {
    pub(super) program: Program<1>,
    pub(super) offset: f64,
    pub(super) grid: Option<SegmentGrid>,
}

impl Samples {
    pub(super) fn sample(&self, k: usize, out: &mut Sample) -> bool {
        if let Some(grid) = &self.grid {
            return self.program.segments().first().is_some_and(|segment| grid.sample(segment, k, out));
        }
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

/// One simulated run of the SAS: a copy of its state (the model is the real SAS's), where it is, and its
/// checker. Resumable.
#[derive(Clone, Debug)]
pub(super) struct Run {
    pub(super) state: SasState,
    pub(super) k: usize,
    pub(super) checker: StrictChecker,
    pub(super) settled_for: usize,
    pub(super) stop: Stop,
    pub(super) plans: Plans,
    pub(super) candidate: Option<Candidate>,
    pub(super) key: (f64, f64),
    /// Σ|Δqᵢ| over the samples stepped so far (rad per joint).
    pub(super) travel: [f64; 6],
}

/// What the run under way knows about the position limits beyond its own state (one per search, not
/// per snapshot, to keep [`LookaheadSearch`](super::LookaheadSearch) small).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct LimitGuard {
    /// For a run that may stop when settled: the most each joint can still move after settling (the
    /// nominal run's travel to the end from this run's start or the nominal's last violation, whichever
    /// is later). `None`: unknown, run to the end.
    pub(super) remaining: Option<[f64; 6]>,
    /// The run's `travel` at its last sample with a violation (all zero before any).
    pub(super) travel_at_violation: [f64; 6],
    /// The run stepped every sample of the segment.
    pub(super) reached_end: bool,
}

/// How far a [`Run`] got in one slice.
pub(super) enum Progress {
    /// The slice is used up; the run goes on at the next call.
    Paused,
    /// The run is over: feasible (`Ok`), infeasible, or out of total budget.
    Finished(Result<(), SimError>),
}

impl Run {
    /// Steps the run, on the SAS model `model`, until it stops, the slice is used up or the total budget
    /// runs out.
    pub(super) fn go(
        &mut self,
        model: &SasModel,
        samples: &Samples,
        slice: &mut usize,
        budget: &mut usize,
        mut checkpoints: Option<&mut Checkpoints>,
        guard: &mut LimitGuard,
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
                    if self.clear_of_limits(model, guard.remaining.as_ref()) {
                        return Progress::Finished(Ok(()));
                    }
                    // The rest could reach a position limit: judge it to the end.
                    self.stop = Stop::End;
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
            let state = &mut self.state;
            let q_before = *state.joints();
            let status = state.step(model, &sample, &mut out);
            match status {
                SasStatus::IkFailed(e) => return Progress::Finished(Err(SimError::Fails(Unmanageable::Ik(e)))),
                SasStatus::OutOfLimits { joint, value, .. } => {
                    let v = Violation::Position { k: self.checker.count(), joint, value };
                    return Progress::Finished(Err(SimError::Fails(Unmanageable::Position(v))));
                }
                SasStatus::InvalidSample => {
                    return Progress::Finished(Err(SimError::Fails(Unmanageable::InvalidSample)))
                }
                // Cannot happen (the simulation copies a SAS that was reset): no verdict.
                SasStatus::NotReady => return Progress::Finished(Err(SimError::NotReady)),
                _ => {}
            }
            let done_with_plans =
                status == SasStatus::Nominal && state.plans_ahead().iter().all(|p| sample.s > p.s_deactivate);
            self.settled_for = if done_with_plans { self.settled_for + 1 } else { 0 };
            for (travel, (q, q0)) in self.travel.iter_mut().zip(out.q.iter().zip(q_before.iter())) {
                *travel += crate::math::abs(q - q0);
            }
            let feasible = self.checker.push(&out.q);
            if self.checker.last_violation_k.is_some_and(|l| l + 1 == self.checker.count()) {
                guard.travel_at_violation = self.travel;
            }
            if !feasible && !matches!(self.stop, Stop::EndRecording) {
                return Progress::Finished(checked(self.checker.first_violation));
            }
        }
        guard.reached_end = true;
        Progress::Finished(checked(self.checker.first_violation))
    }

    /// Can the joints, from here, move by the remaining travel without leaving the position limits?
    fn clear_of_limits(&self, model: &SasModel, remaining: Option<&[f64; 6]>) -> bool {
        let Some(remaining) = remaining else {
            return false;
        };
        let limits = model.robot().limits();
        let q = self.state.joints();
        // A relative slack for the rounding of the travel sums.
        (0..6).all(|i| {
            let reach = remaining[i] * (1.0 + LIMIT_TRAVEL_SLACK_RELATIVE) + LIMIT_TRAVEL_SLACK_RAD;
            q[i] - reach >= limits.lower[i] && q[i] + reach <= limits.upper[i]
        })
    }
}

/// Most nominal snapshots: one per d_a factor, plus the paper's window.
pub(super) const MAX_CHECKPOINTS: usize = MAX_DISTANCE_SCALES + 1;

/// Snapshots of the no-modification run just before each distinct window start. Every plan gives the
/// nominal path up to its window, so a run can start from the latest snapshot before its window instead of
/// re-simulating the nominal stretch from the shared prefix: the same samples, bit for bit, at less cost.
#[derive(Clone, Debug)]
pub(super) struct Checkpoints {
    /// Each window start, ascending, with its snapshot once taken.
    pub(super) saved: heapless::Vec<(f64, Option<Run>), MAX_CHECKPOINTS>,
}

impl Checkpoints {
    pub(super) fn new(starts_in: impl Iterator<Item = f64>) -> Self {
        let mut saved = heapless::Vec::<(f64, Option<Run>), MAX_CHECKPOINTS>::new();
        for s in starts_in {
            if !saved.iter().any(|(start, _)| *start == s) {
                // Full: the later starts get no snapshot of their own.
                let _ = saved.push((s, None));
            }
        }
        saved.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        Self { saved }
    }

    /// Before the nominal run steps the sample at `s`: snapshot it for every window that opens here.
    pub(super) fn offer(&mut self, run: &Run, s: f64) {
        for (start, slot) in self.saved.iter_mut() {
            if slot.is_none() && s >= *start {
                *slot = Some(run.clone());
            }
        }
    }

    /// The latest snapshot at or before a window starting at `start`, if any beats `base`.
    pub(super) fn base_for(&self, start: f64, base: &Run) -> Run {
        let mut best = base;
        for (s, slot) in self.saved.iter() {
            if let Some(run) = slot {
                if *s <= start && run.k > best.k {
                    best = run;
                }
            }
        }
        best.clone()
    }
}

/// The verdict of a finished search: a failure, or "not checked" when the budget ran out first.
pub(super) fn verdict(e: SimError) -> Manageability {
    match e {
        SimError::Fails(u) => Manageability::Unmanageable(u),
        SimError::Budget | SimError::NotReady => Manageability::NotChecked,
    }
}
