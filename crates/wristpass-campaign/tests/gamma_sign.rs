//! `GammaSign::Clearance` (docs/sas.md, rotation axis, item 5, and "Fourth round"): on a wide near miss the
//! sign that lifts |q5| most at the singular point can still bring the tilted path to q5 = 0 further on,
//! where the window's return then turns the wrist through the singularity. The line below (d = 10 mm,
//! pose 11, 0.3 m/s, the paper's criterion) is one: the `away` sign fails during the return, after the
//! window's end, and the clearance sign passes.

use wristpass::kinematics::presets;
use wristpass::sas::{GammaSign, Sas};
use wristpass_campaign::campaign::CampaignConfig;
use wristpass_campaign::run::{Method, Record, Runner, Trajectory};
use wristpass_campaign::testset::lines_for_offset;

const SPEED: f64 = 0.3;

/// The record of the line's run with `sign`, and the end s_d of its activation window (m).
fn run(sign: GammaSign) -> (Record, f64) {
    let mut cfg = CampaignConfig::paper(presets::comau_smart_six(), vec![Method::Paper]);
    cfg.runner.position_limits = false;
    cfg.runner.sas.gamma_sign = sign;
    let (lines, _) = lines_for_offset(&cfg.runner.robot, &cfg.testset, &[11], 10.0);
    let line = *lines.iter().find(|l| l.id() == "d10-p11-c3-l307").expect("the test line is in the test set");
    let runner = Runner::new(cfg.runner.clone()).unwrap();
    let record = runner.run(&Trajectory { line, speed: SPEED }).remove(0);
    // The same SAS, planned on its own, for the window's end (records.csv does not hold s_d).
    let robot = cfg.runner.robot.with_limits(wristpass::kinematics::JointLimits::unlimited()).unwrap();
    let mut sas = Sas::new(robot, cfg.runner.bounds, cfg.runner.sas).unwrap();
    let (segment, _) = line.program(SPEED, cfg.runner.sas.sample_time).unwrap();
    sas.reset(&line.q_start).unwrap();
    let plan = sas.begin_segment(&segment).unwrap().plan.expect("the line is planned");
    (record, plan.s_deactivate)
}

#[test]
fn the_clearance_sign_passes_a_wide_near_miss_that_the_away_sign_fails_late() {
    let (away, window_end) = run(GammaSign::AwayFromSingularity);
    let (clearance, _) = run(GammaSign::Clearance);
    // The same singular point and plan size: only the side of the tilt differs.
    assert_eq!((away.s_star, away.theta), (clearance.s_star, clearance.theta));
    assert!(!away.success, "the away sign passes this line now: the test no longer shows the case");
    let failure_s = away.failure_sample.unwrap() as f64 * 0.002 * SPEED;
    assert!(failure_s > window_end, "failed at s = {failure_s} m, before the window's end {window_end} m");
    assert!(
        clearance.success,
        "the clearance sign fails: {:?} at sample {:?}",
        clearance.failure, clearance.failure_sample
    );
}
