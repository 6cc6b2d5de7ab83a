//! `Activation::WhenNeeded` (docs/sas.md, "After `v4`"): a segment whose nominal path stays well inside the
//! joint bounds gets no plan. On a deterministic subsample (d = 0 and 10 mm, 0.1 and 0.2 m/s, the paper's
//! criterion) the test must skip some near-miss lines, and every line it skips must be one the plain IK
//! (no orientation change) really passes; exact crossings (d = 0) are always planned.

use wristpass::kinematics::presets;
use wristpass::sas::Activation;
use wristpass_campaign::campaign::{run_campaign, CampaignConfig, NoProgress};
use wristpass_campaign::run::Method;

#[test]
fn the_need_test_skips_only_lines_the_nominal_path_passes() {
    let mut cfg = CampaignConfig::paper(presets::comau_smart_six(), vec![Method::Paper, Method::Bypass]);
    cfg.runner.sas.activation = Activation::WhenNeeded { margin: 0.9 };
    cfg.runner.position_limits = false;
    cfg.offsets_mm = vec![0.0, 10.0];
    cfg.speeds = vec![0.1, 0.2];
    cfg.limit_lines = Some(60);
    let records = run_campaign(&cfg, &NoProgress).unwrap().records;
    let (mut skipped, mut planned_crossings) = (0, 0);
    for pair in records.chunks(2) {
        let (paper, bypass) = (&pair[0], &pair[1]);
        assert_eq!((paper.method, bypass.method, &paper.id), ("paper", "bypass", &bypass.id));
        if paper.singularities == 0 || paper.s_star.is_none() {
            continue;
        }
        if paper.theta.is_none() {
            skipped += 1;
            assert!(bypass.success, "{}: no plan, but the nominal path fails ({:?})", paper.id, bypass.failure);
            assert!(paper.success, "{}: no plan, and the run without it fails ({:?})", paper.id, paper.failure);
            assert_ne!(paper.offset_mm, 0.0, "{}: an exact crossing was left without a plan", paper.id);
        } else if paper.offset_mm == 0.0 {
            planned_crossings += 1;
        }
    }
    assert!(skipped > 0, "the need test skipped no line: it tests nothing");
    assert!(planned_crossings > 0);
}
