//! The predictive look-ahead simulates each candidate from where its window really opens, s* − lead·d_a
//! (eq. 25 with the window's shape, docs/sas.md). With a lead above 1 it used to start the candidate runs
//! at s* − d_a, after the window had opened, so a plan could pass the look-ahead and fail the real run:
//! `--window 2,1,star --half-length 0.8`, line `d1-v0.4-p12-c3-l224` at 0.4 m/s was predicted manageable
//! and failed at sample 358 (q4 at 3.2× its acceleration bound).

use wristpass::kinematics::presets;
use wristpass::sas::{WindowEnd, WindowShape};
use wristpass_campaign::campaign::CampaignConfig;
use wristpass_campaign::run::{Method, Runner, Trajectory};
use wristpass_campaign::testset::lines_for_offset;

#[test]
fn a_plan_the_lookahead_passes_passes_the_run_with_a_longer_lead() {
    let mut cfg = CampaignConfig::paper(presets::comau_smart_six(), vec![Method::Paper, Method::Predictive]);
    cfg.testset.half_length = 0.8;
    cfg.runner.sas.window = WindowShape { lead: 2.0, trail: 1.0, end: WindowEnd::Star };
    cfg.runner.position_limits = false;
    let (lines, _) = lines_for_offset(&cfg.runner.robot, &cfg.testset, &[12], 1.0);
    let line = *lines.iter().find(|l| l.id() == "d1-p12-c3-l224").expect("the test line is in the test set");
    let runner = Runner::new(cfg.runner.clone()).unwrap();
    let records = runner.run(&Trajectory { line, speed: 0.4 });
    let predictive = records.iter().find(|r| r.method == "predictive").expect("a predictive record");
    assert!(predictive.predicted_manageable.is_some(), "the predictive SAS always predicts");
    assert!(
        predictive.predicted_manageable != Some(true) || predictive.success,
        "predicted manageable, then failed: {:?} at sample {:?}",
        predictive.failure,
        predictive.failure_sample
    );
}
