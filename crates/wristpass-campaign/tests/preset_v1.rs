//! The `v1` preset (`SasConfig::reconstruction_v1`) keeps the reconstruction's first choices, so that
//! results of that version stay reproducible after the defaults change: its records equal, byte for byte,
//! those written by the binary built from main at 817627e (before the fidelity study), with
//! `wristpass campaign --poses 6,9 --limit-lines 12 --offsets-mm 0,2,10 --speeds 0.1,0.4
//! --methods paper,static --prediction` (`tests/data/records_main_817627e_v1.csv`).

use wristpass::kinematics::presets;
use wristpass::sas::SasConfig;
use wristpass_campaign::campaign::{run_campaign, CampaignConfig, NoProgress};
use wristpass_campaign::run::Method;

#[test]
fn preset_v1_reproduces_the_records_of_main_before_the_study() {
    let mut cfg = CampaignConfig::paper(presets::comau_smart_six(), vec![Method::Paper, Method::Static]);
    cfg.runner.sas = SasConfig::reconstruction_v1();
    cfg.runner.paper_lookahead.enabled = true;
    cfg.poses = vec![6, 9];
    cfg.offsets_mm = vec![0.0, 2.0, 10.0];
    cfg.speeds = vec![0.1, 0.4];
    cfg.limit_lines = Some(12);
    let result = run_campaign(&cfg, &NoProgress).unwrap();
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in &result.records {
        w.serialize(r).unwrap();
    }
    let ours = String::from_utf8(w.into_inner().unwrap()).unwrap();
    let expected = include_str!("data/records_main_817627e_v1.csv");
    assert_eq!(ours.lines().count(), expected.lines().count());
    for (i, (a, b)) in ours.lines().zip(expected.lines()).enumerate() {
        assert_eq!(a, b, "records.csv line {}", i + 1);
    }
}
