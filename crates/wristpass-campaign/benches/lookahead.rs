//! Cost of the look-ahead against the 2 ms control period, over the paper's test set (issue #7).
//!
//! The cost of `begin_segment` varies with the line. Over a deterministic subsample of the test set (every
//! offset, 0.1 and 0.4 m/s), each line's simulated sample count is recorded first (a deterministic measure).
//! Criterion then times the line with the **median** count and the line with the **largest** count (the
//! worst case within the sample budget), for the predictive SAS, and the paper SAS's single-plan look-ahead
//! on the same lines. The detector alone (`LookaheadConfig { enabled: false }`) is the in-process baseline.
//! Compare the medians with the 2 ms period.
//!
//! The spread look-ahead (`Sas::begin_segment_deferred`, at most
//! [`DEFAULT_SPREAD_SAMPLES_PER_CYCLE`] simulated samples per cycle) is measured per cycle: every slice of
//! every subsampled trajectory is timed with a wall clock (fastest of three replays, only to *select*
//! slices), and criterion then
//! times the slice of median cost and the most expensive slice, each replayed from its saved state. A
//! cycle costs one `Sas::step` (the `sas` bench) plus one slice.

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use wristpass::kinematics::presets;
use wristpass::sas::{JointBounds, LookaheadConfig, LookaheadSearch, Sas, SasConfig, SasOutput};
use wristpass::trajectory::{Program, Sample, Segment};
use wristpass_campaign::run::DEFAULT_SPREAD_SAMPLES_PER_CYCLE;
use wristpass_campaign::testset::{lines_for_offset, subsample, TestLine, TestSetConfig};

const SAMPLE_TIME: f64 = 0.002;

fn cases() -> Vec<(TestLine, Segment)> {
    let robot = presets::comau_smart_six();
    let config = TestSetConfig::default();
    let mut out = Vec::new();
    for offset in [0.0, 1.0, 2.0, 5.0, 10.0] {
        let (lines, _) = lines_for_offset(&robot, &config, &[], offset);
        for line in subsample(&lines, Some(40)) {
            for speed in [0.1, 0.4] {
                if let Ok(segment) = line.segment(speed, SAMPLE_TIME) {
                    out.push((line, segment));
                }
            }
        }
    }
    out
}

fn sas(lookahead: LookaheadConfig) -> Sas {
    Sas::new(presets::comau_smart_six(), JointBounds::symmetric(10.0, 25.0), SasConfig::default())
        .and_then(|s| s.with_lookahead(lookahead))
        .expect("valid configuration")
}

fn plan(sas0: &Sas, line: &TestLine, segment: &Segment) -> usize {
    let mut s = sas0.clone();
    s.reset(&line.q_start).expect("finite joints");
    s.begin_segment(segment).map_or(0, |p| p.lookahead.samples_simulated)
}

fn bench(c: &mut Criterion) {
    let cases = cases();
    let predictive = sas(LookaheadConfig::predictive());
    let paper = sas(LookaheadConfig::default());
    let detector_only = sas(LookaheadConfig { enabled: false, ..LookaheadConfig::default() });

    let mut costs: Vec<(usize, usize)> =
        cases.iter().enumerate().map(|(i, (line, seg))| (plan(&predictive, line, seg), i)).collect();
    costs.sort_unstable();
    let median = costs[costs.len() / 2];
    let worst = costs[costs.len() - 1];
    eprintln!(
        "look-ahead over {} test-set trajectories: simulated samples median {}, max {} (budget {})",
        costs.len(),
        median.0,
        worst.0,
        LookaheadConfig::predictive().max_samples
    );

    let mut group = c.benchmark_group("lookahead");
    group.sample_size(20);
    for (name, (_, index)) in [("median_line", median), ("worst_line", worst)] {
        let (line, segment) = &cases[index];
        for (mode, sas0) in [("detector_only", &detector_only), ("paper", &paper), ("predictive", &predictive)] {
            group.bench_function(format!("{name}/{mode}"), |b| {
                b.iter(|| {
                    let mut s = sas0.clone();
                    s.reset(&line.q_start).expect("finite joints");
                    black_box(s.begin_segment(black_box(segment)).map(|p| p.manageable))
                })
            });
        }
    }
    group.finish();
    bench_slices(c, &cases, &predictive);
}

/// The state before one slice of a spread look-ahead: the SAS (already stepped through this cycle's
/// sample) and the search.
#[derive(Clone)]
struct SliceState {
    sas: Sas,
    search: LookaheadSearch,
}

/// Replays every spread look-ahead as the campaign's `predictive-spread` method runs it (one slice in the
/// planning cycle, then one after each step), timing each slice once; returns (seconds, state before it).
fn slices(cases: &[(TestLine, Segment)], predictive: &Sas) -> Vec<(f64, SliceState)> {
    let per_cycle = DEFAULT_SPREAD_SAMPLES_PER_CYCLE;
    let mut out = Vec::new();
    for (line, segment) in cases {
        let mut sas = predictive.clone();
        sas.reset(&line.q_start).expect("finite joints");
        let Ok((_, mut search)) = sas.begin_segment_deferred(segment, 0.0) else { continue };
        let mut program = Program::<1>::new(SAMPLE_TIME).expect("valid sample time");
        program.push(*segment).expect("one segment");
        let (mut sample, mut output) = (Sample::default(), SasOutput::default());
        let mut k = 0;
        while search.outcome().is_none() {
            let state = SliceState { sas: sas.clone(), search: search.clone() };
            // The fastest of three replays: a selection less sensitive to a busy machine.
            let mut best = f64::INFINITY;
            for _ in 0..3 {
                let mut replay = state.clone();
                let t0 = Instant::now();
                black_box(replay.search.advance(&mut replay.sas, per_cycle));
                best = best.min(t0.elapsed().as_secs_f64());
            }
            search.advance(&mut sas, per_cycle);
            out.push((best, state));
            if !program.sample(k, &mut sample) {
                break;
            }
            k += 1;
            sas.step(&sample, &mut output);
        }
    }
    out
}

fn bench_slices(c: &mut Criterion, cases: &[(TestLine, Segment)], predictive: &Sas) {
    let mut timed = slices(cases, predictive);
    timed.sort_by(|a, b| a.0.total_cmp(&b.0));
    let Some(worst) = timed.last().cloned() else { return };
    let median = timed[timed.len() / 2].clone();
    eprintln!(
        "spread look-ahead: {} slices of at most {} samples over {} trajectories; wall-clock pre-scan (fastest of 3) median {:.0} µs, max {:.0} µs",
        timed.len(),
        DEFAULT_SPREAD_SAMPLES_PER_CYCLE,
        cases.len(),
        median.0 * 1e6,
        worst.0 * 1e6
    );
    let mut group = c.benchmark_group("lookahead_spread");
    group.sample_size(30);
    for (name, (_, state)) in [("median_slice", median), ("worst_slice", worst)] {
        group.bench_function(format!("{name}/advance"), |b| {
            b.iter_batched(
                || state.clone(),
                |mut st| black_box(st.search.advance(&mut st.sas, DEFAULT_SPREAD_SAMPLES_PER_CYCLE)),
                BatchSize::SmallInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
