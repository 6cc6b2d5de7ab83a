//! Campaign invariants on random small subsets of the test set (issue #11):
//!
//! * the records do not depend on the thread count;
//! * every record's verdict (success, first failure and its sample, samples judged, peaks) is re-checkable
//!   from the joints: the trajectory is replayed through the same SAS and the joints are judged again here
//!   by an independent, plain re-statement of the success criterion of `docs/campaign.md` (backward differences within
//!   bound · (1 + 1e-9), FK position within 1e-9 m, orientation deviation within the maximum, joints
//!   within their position limits).

// `!(x <= bound)` on purpose: a NaN is a failure.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::collections::HashMap;

use proptest::prelude::*;
use wristpass::kinematics::{presets, Joints};
use wristpass::math::rotation_angle_between;
use wristpass::sas::{LookaheadConfig, Sas, SasConfig, SasMode, SasOutput, SasStatus};
use wristpass::tolerances::{POSITION_KEPT_M, STRICT_BOUND_RATIO};
use wristpass::trajectory::Sample;
use wristpass_campaign::campaign::{build_lines, run_campaign, CampaignConfig, NoProgress};
use wristpass_campaign::judge::{Failure, DEVIATION_SLACK_RAD};
use wristpass_campaign::run::{Method, Record, Trajectory};
use wristpass_campaign::testset::TestLine;

fn config(poses: Vec<usize>, offset_mm: f64, speed: f64, lines: usize) -> CampaignConfig {
    let mut cfg = CampaignConfig::paper(presets::comau_smart_six(), vec![Method::Paper, Method::Bypass]);
    cfg.poses = poses;
    cfg.offsets_mm = vec![offset_mm];
    cfg.speeds = vec![speed];
    cfg.limit_lines = Some(lines);
    cfg
}

fn subset() -> impl Strategy<Value = CampaignConfig> {
    (
        prop::collection::vec(1usize..=12, 1..3),
        prop::sample::select(vec![0.0, 1.0, 5.0, 10.0]),
        prop::sample::select(vec![0.1, 0.2, 0.3, 0.4]),
        2usize..5,
    )
        .prop_map(|(poses, d, v, n)| config(poses, d, v, n))
}

/// The verdict of the success criterion (`docs/campaign.md`, section 2), re-stated plainly.
#[derive(Debug, PartialEq)]
struct Verdict {
    failure: Option<(usize, Failure)>,
    samples: usize,
    peak_velocity_ratio: f64,
    peak_acceleration_ratio: f64,
}

/// Replays `line` at `speed` through `sas` and judges the joints.
fn recheck(cfg: &CampaignConfig, mut sas: Sas, line: &TestLine, speed: f64) -> Verdict {
    let mut v = Verdict { failure: None, samples: 0, peak_velocity_ratio: 0.0, peak_acceleration_ratio: 0.0 };
    let t = cfg.runner.sas.sample_time;
    let Ok((segment, program)) = line.program(speed, t) else {
        v.failure = Some((0, Failure::Ik));
        return v;
    };
    if sas.reset(&line.q_start).is_err() || sas.begin_segment(&segment).is_err() {
        v.failure = Some((0, Failure::Ik));
        return v;
    }
    let bounds = cfg.runner.bounds;
    let robot = cfg.runner.robot;
    let (mut sample, mut out) = (Sample::default(), SasOutput::default());
    let mut history: Vec<Joints> = Vec::new();
    let mut k = 0;
    while program.sample(k, &mut sample) {
        k += 1;
        match sas.step(&sample, &mut out) {
            SasStatus::IkFailed(_) | SasStatus::InvalidSample | SasStatus::NotReady => {
                v.failure.get_or_insert((history.len(), Failure::Ik));
                break;
            }
            // Held at a position limit: the run stops there.
            SasStatus::OutOfLimits { .. } => {
                v.failure.get_or_insert((history.len(), Failure::Limits));
                break;
            }
            SasStatus::Nominal | SasStatus::Active | SasStatus::BoundsInfeasible => {}
        }
        let q = out.q;
        let n = history.len();
        let mut failures = Vec::new();
        let (p, r) = robot.forward_matrix(&q);
        if !((p - sample.position).norm() <= POSITION_KEPT_M) {
            failures.push(Failure::Position);
        }
        if !(rotation_angle_between(&sample.rotation, &r) <= cfg.runner.sas.max_deviation + DEVIATION_SLACK_RAD) {
            failures.push(Failure::Deviation);
        }
        if robot.limits().check(&q).is_err() {
            failures.push(Failure::Limits);
        }
        let ratio = |x: f64, lo: f64, hi: f64| if x >= 0.0 { x / hi } else { x / lo };
        // Per joint, velocity then acceleration: the strict checker's order within a sample.
        for i in 0..6 {
            if n >= 1 {
                let rv = ratio((q[i] - history[n - 1][i]) / t, bounds.velocity_min[i], bounds.velocity_max[i]);
                v.peak_velocity_ratio = v.peak_velocity_ratio.max(rv);
                if !(rv <= 1.0 + STRICT_BOUND_RATIO) {
                    failures.push(Failure::Velocity);
                }
            }
            if n >= 2 {
                let a = (q[i] - 2.0 * history[n - 1][i] + history[n - 2][i]) / (t * t);
                let ra = ratio(a, bounds.acceleration_min[i], bounds.acceleration_max[i]);
                v.peak_acceleration_ratio = v.peak_acceleration_ratio.max(ra);
                if !(ra <= 1.0 + STRICT_BOUND_RATIO) {
                    failures.push(Failure::Acceleration);
                }
            }
        }
        if let Some(f) = failures.first() {
            v.failure.get_or_insert((n, *f));
        }
        history.push(q);
    }
    v.samples = history.len();
    v
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    #[test]
    fn records_do_not_depend_on_the_thread_count(mut cfg in subset()) {
        cfg.threads = 1;
        let one = run_campaign(&cfg, &NoProgress).unwrap();
        cfg.threads = 3;
        let three = run_campaign(&cfg, &NoProgress).unwrap();
        prop_assert!(!one.records.is_empty());
        prop_assert_eq!(one.records, three.records);
        prop_assert_eq!(one.workspace, three.workspace);
    }

    #[test]
    fn every_verdict_is_recheckable_from_the_joints(cfg in subset()) {
        let result = run_campaign(&cfg, &NoProgress).unwrap();
        let (lines, _) = build_lines(&cfg);
        let by_id: HashMap<String, TestLine> = lines
            .iter()
            .flatten()
            .flat_map(|l| cfg.speeds.iter().map(move |&speed| (Trajectory { line: *l, speed }.id(), *l)))
            .collect();
        let runner = &cfg.runner;
        let paper = Sas::new(runner.robot, runner.bounds, runner.sas).unwrap().with_lookahead(runner.paper_lookahead).unwrap();
        let bypass = Sas::new(runner.robot, runner.bounds, SasConfig { mode: SasMode::Bypass, ..runner.sas })
            .unwrap()
            .with_lookahead(LookaheadConfig::default())
            .unwrap();
        for r in &result.records {
            let r: &Record = r;
            let line = by_id.get(&r.id).unwrap_or_else(|| panic!("no line for {}", r.id));
            let sas = if r.method == "paper" { paper.clone() } else { bypass.clone() };
            let v = recheck(&cfg, sas, line, r.speed);
            let recorded = Verdict {
                failure: r.failure.zip(r.failure_sample).map(|(f, k)| (k, f)),
                samples: r.samples,
                peak_velocity_ratio: r.peak_velocity_ratio,
                peak_acceleration_ratio: r.peak_acceleration_ratio,
            };
            prop_assert_eq!(&recorded, &v, "{} {}", r.id, r.method);
            prop_assert_eq!(r.success, v.failure.is_none(), "{} {}", r.id, r.method);
        }
    }
}
