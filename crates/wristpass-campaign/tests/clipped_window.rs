//! `ClippedWindow::SkipNarrow` (docs/sas.md, "Fifth round"): a |q5| minimum narrower than one sample's
//! travel whose window would open before the line starts gets no plan; the continuity IK steps over it as
//! over a crossing. The line below (d = 10 mm, pose 4, 0.4 m/s, the paper's criterion) has such a minimum
//! 8 cm after its start and a second singular point further on: planned, the first minimum makes the paper
//! SAS fail there; left to the IK, the line passes with the second point's plan alone.

use wristpass::kinematics::{presets, JointLimits};
use wristpass::sas::{ClippedWindow, Sas, SasConfig};
use wristpass::trajectory::Segment;
use wristpass_campaign::campaign::CampaignConfig;
use wristpass_campaign::run::{Method, Record, Runner, Trajectory};
use wristpass_campaign::testset::{lines_for_offset, TestLine};

const SPEED: f64 = 0.4;
const LINE: &str = "d10-p4-c3-l193";

/// The campaign's paper-SAS configuration with `rule`, the test line `id` of `pose` at d = 10 mm, and a SAS
/// reset at its start and the line's segment at `speed`, for planning it on its own (joint position limits
/// not applied, the paper's criterion).
fn setup(rule: ClippedWindow, pose: usize, id: &str, speed: f64) -> (CampaignConfig, TestLine, Sas, Segment) {
    let mut cfg = CampaignConfig::paper(presets::comau_smart_six(), vec![Method::Paper]);
    cfg.runner.sas.clipped_window = rule;
    let (lines, _) = lines_for_offset(&cfg.runner.robot, &cfg.testset, &[pose], 10.0);
    let line = *lines.iter().find(|l| l.id() == id).expect("the test line is in the test set");
    let robot = cfg.runner.robot.with_limits(JointLimits::unlimited()).unwrap();
    let mut sas = Sas::new(robot, cfg.runner.bounds, cfg.runner.sas).unwrap();
    let (segment, _) = line.program(speed, cfg.runner.sas.sample_time).unwrap();
    sas.reset(&line.q_start).unwrap();
    (cfg, line, sas, segment)
}

/// The record of the line's run with `rule`, and the SAS planned on its own for the same line.
fn run(rule: ClippedWindow) -> (Record, Sas, Segment) {
    let (mut cfg, line, sas, segment) = setup(rule, 4, LINE, SPEED);
    cfg.runner.position_limits = false;
    let runner = Runner::new(cfg.runner.clone()).unwrap();
    let record = runner.run(&Trajectory { line, speed: SPEED }).remove(0);
    (record, sas, segment)
}

#[test]
fn a_clipped_minimum_narrower_than_a_sample_is_left_to_the_ik() {
    assert_eq!(SasConfig::default().clipped_window, ClippedWindow::SkipNarrow, "the default skips them");
    let (planned, mut sas_planned, segment) = run(ClippedWindow::Plan);
    let (skipped, mut sas_skipped, _) = run(ClippedWindow::SkipNarrow);
    let prediction = sas_planned.begin_segment(&segment).unwrap();
    let first = *prediction.detection.get(0).expect("the line has singular points");
    assert!(prediction.detection.len() >= 2, "the line should have a second singular point");
    let sample_time = SasConfig::default().sample_time;
    let travel = first.speed * sample_time;
    assert!(first.half_width < travel, "the first minimum is {} m wide, one sample is {travel} m", first.half_width);
    let plan = prediction.plan.expect("planned");
    assert!(plan.clipped && plan.s_activate == 0.0, "the first window is clipped: {plan:?}");
    assert!(!planned.success, "the planned clipped minimum passes now: the test no longer shows the case");
    let failure_s = planned.failure_sample.unwrap() as f64 * sample_time * SPEED;
    assert!(failure_s < first.s_singular + 0.05, "failed at s = {failure_s} m, not near the first minimum");

    // Left to the IK: the first plan is the second point's, and its window opens after the first minimum.
    let prediction = sas_skipped.begin_segment(&segment).unwrap();
    let kept = prediction.plan.expect("the second point is still planned");
    assert!(kept.s_activate >= first.s_singular + travel, "the window opens at {} m", kept.s_activate);
    assert!(kept.s_singular > first.s_singular);
    // The record's s* and |q5′(s*)| are those of the point its θ and d_a are for (docs/campaign.md).
    let point = prediction.detection.iter().find(|s| s.s_star == kept.s_star).expect("the kept plan's point");
    assert_ne!(point.s_star, first.s_star, "the kept plan is another point's");
    assert_eq!((skipped.s_star, skipped.q5_slope), (Some(point.s_star), Some(point.q5_slope)));
    assert_eq!((skipped.theta, skipped.activation_distance), (Some(kept.theta), Some(kept.activation_distance)));
    assert_eq!((planned.s_star, planned.q5_slope), (Some(first.s_star), Some(first.q5_slope)));
    assert!(
        skipped.success,
        "left to the IK, the line fails: {:?} at sample {:?}",
        skipped.failure, skipped.failure_sample
    );
}

/// A clipped narrow minimum over which the window before it is still returning (d = 10 mm, pose 5,
/// 0.3 m/s): there the tilt is under way, so the rule plans it after all, and the plans are `v5`'s.
#[test]
fn a_narrow_minimum_under_the_previous_window_s_return_is_planned_after_all() {
    let planned_with = |rule: ClippedWindow| {
        let (_, _, mut sas, segment) = setup(rule, 5, "d10-p5-c0-l203", 0.3);
        let prediction = sas.begin_segment(&segment).unwrap();
        (prediction.detection, sas.current_plans().clone())
    };
    let (detection, planned) = planned_with(ClippedWindow::Plan);
    let (_, skipping) = planned_with(ClippedWindow::SkipNarrow);
    let sample_time = SasConfig::default().sample_time;
    // Some point after the first is clipped and narrower than a sample, under the window before it.
    let under_return = detection.iter().skip(1).any(|s| {
        s.half_width < s.speed * sample_time
            && planned
                .iter()
                .any(|p| p.s_activate <= s.s_singular && s.s_singular <= p.s_deactivate + p.activation_distance)
    });
    assert!(under_return, "the line no longer has a narrow minimum under a window: {detection:?} {planned:?}");
    assert_eq!(skipping, planned, "the narrow minimum under the previous window's return was left to the IK");
}
