//! The `v1` preset (`SasConfig::reconstruction_v1`) keeps the reconstruction's first choices, so that
//! results of that version stay reproducible after the defaults change: its records equal, byte for byte,
//! those written by the binary built from main at 817627e (before the fidelity study), with
//! `wristpass campaign --poses 6,9 --limit-lines 12 --offsets-mm 0,2,10 --speeds 0.1,0.4
//! --methods paper,static --prediction` (`tests/data/records_main_817627e_v1.csv`), except the outcome of a
//! run that now fails by the joint position limits, which that version did not check, and the columns added
//! since, at the end of each row.

use wristpass::kinematics::presets;
use wristpass::sas::SasConfig;
use wristpass_campaign::campaign::{run_campaign, CampaignConfig, NoProgress};
use wristpass_campaign::run::Method;

/// 0-based columns of records.csv: `failure`, and those of the run's outcome: `success` … `max_position_error`
/// (9–19), `lookahead_samples` (27) and `samples` (33).
const FAILURE: usize = 10;
const OUTCOME_COLUMNS: [usize; 13] = [9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 27, 33];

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
        let (ours, theirs): (Vec<&str>, Vec<&str>) = (a.split(',').collect(), b.split(',').collect());
        // Columns added since (`bounds_infeasible_samples`, `first_bounds_infeasible_sample`) come last,
        // after every column of that version: those are compared.
        assert!(ours.len() > theirs.len(), "records.csv line {}: fewer columns than that version's", i + 1);
        let ours = &ours[..theirs.len()];
        if ours.get(FAILURE) == Some(&"limits") {
            // The success criterion has checked the joint position limits since then (docs/sas.md, A21),
            // and a run (and its look-ahead) stops where the SAS holds at a limit: such a run differs in its
            // outcome columns only; the SAS's choices (θ, d_a, the detection, the candidates) are the same.
            let same = |j: &usize| !OUTCOME_COLUMNS.contains(j);
            let keep = |row: &[&str]| -> Vec<String> {
                row.iter().enumerate().filter(|(j, _)| same(j)).map(|(_, c)| c.to_string()).collect()
            };
            assert_eq!(keep(ours), keep(&theirs), "records.csv line {}", i + 1);
        } else {
            assert_eq!(ours, theirs, "records.csv line {}", i + 1);
        }
    }
}
