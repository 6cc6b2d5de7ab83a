//! Cost of the look-ahead against the 2 ms control period, over the paper's test set (issue #7).
//!
//! The cost of `begin_segment` varies with the line. Over a deterministic subsample of the test set (every
//! offset, 0.1 and 0.4 m/s), each line's simulated sample count is recorded first (a deterministic measure).
//! Criterion then times the line with the **median** count and the line with the **largest** count (the
//! worst case within the sample budget), for the predictive SAS, and the paper SAS's single-plan look-ahead
//! on the same lines. The detector alone (`LookaheadConfig { enabled: false }`) is the in-process baseline.
//! Compare the medians with the 2 ms period.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use wristpass::kinematics::presets;
use wristpass::sas::{JointBounds, LookaheadConfig, Sas, SasConfig};
use wristpass::trajectory::Segment;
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
    let mut s = *sas0;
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
                    let mut s = *sas0;
                    s.reset(&line.q_start).expect("finite joints");
                    black_box(s.begin_segment(black_box(segment)).map(|p| p.manageable))
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
