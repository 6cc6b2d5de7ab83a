//! `GammaSign::Clearance` (docs/sas.md, rotation axis, "The sign of γ"): on a wide near miss the sign that
//! lifts |q5| most at the singular point can still bring the tilted path to q5 = 0 further on, where the
//! window's return then turns the wrist through the singularity. The line below (d = 10 mm, pose 11,
//! 0.3 m/s, the paper's criterion) is one: the `away` sign fails late in the line, the clearance sign
//! passes.

use wristpass::kinematics::presets;
use wristpass::sas::GammaSign;
use wristpass_campaign::campaign::CampaignConfig;
use wristpass_campaign::run::{Method, Runner, Trajectory};
use wristpass_campaign::testset::lines_for_offset;

fn run(sign: GammaSign) -> wristpass_campaign::run::Record {
    let mut cfg = CampaignConfig::paper(presets::comau_smart_six(), vec![Method::Paper]);
    cfg.runner.position_limits = false;
    cfg.runner.sas.gamma_sign = sign;
    let (lines, _) = lines_for_offset(&cfg.runner.robot, &cfg.testset, &[11], 10.0);
    let line = *lines.iter().find(|l| l.id() == "d10-p11-c3-l307").expect("the test line is in the test set");
    let runner = Runner::new(cfg.runner).unwrap();
    runner.run(&Trajectory { line, speed: 0.3 }).remove(0)
}

#[test]
fn the_clearance_sign_passes_a_wide_near_miss_that_the_away_sign_fails_late() {
    let away = run(GammaSign::AwayFromSingularity);
    let clearance = run(GammaSign::Clearance);
    // The same singular point and plan size: only the side of the tilt differs.
    assert_eq!((away.s_star, away.theta), (clearance.s_star, clearance.theta));
    assert!(!away.success, "the away sign passes this line now: the test no longer shows the case");
    // It fails after the singular point and past the window's end (s* + d_a plus the fixed-δ anchor).
    let failure_s = away.failure_sample.unwrap() as f64 * 0.002 * 0.3;
    let window_end = away.s_star.unwrap() + away.activation_distance.unwrap();
    assert!(failure_s > window_end, "failed at s = {failure_s} m, before the window's end {window_end} m");
    assert!(
        clearance.success,
        "the clearance sign fails: {:?} at sample {:?}",
        clearance.failure, clearance.failure_sample
    );
}
