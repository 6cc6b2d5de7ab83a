//! `wristpass campaign --wrist-start-deg Q4,Q6`: the wrist-start variant of the test set (docs/campaign.md).

mod common;

use std::fs;

use common::{assert_input_error, stderr, wristpass};

#[test]
fn bad_wrist_start_values_are_refused_naming_the_flag() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("c");
    for bad in ["200", "1,2,3", "nan,0", "800,0", "a,b"] {
        let o = wristpass(["campaign", "--out", out.to_str().unwrap(), "--wrist-start-deg", bad]);
        assert_input_error(&o, &["--wrist-start-deg"]);
        assert!(!out.exists(), "{bad}: nothing may be written");
    }
}

#[test]
fn the_wrist_start_variant_runs_and_is_recorded() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("c");
    let args = ["--poses", "9", "--offsets-mm", "0", "--speeds", "0.4", "--limit-lines", "4", "-q"];
    let o = wristpass(
        ["campaign", "--out", out.to_str().unwrap(), "--wrist-start-deg", "200,0", "--methods", "paper,predictive"]
            .iter()
            .chain(&args),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_str(&fs::read_to_string(out.join("table2.json")).unwrap()).unwrap();
    assert_eq!(json["wrist_start_deg"], serde_json::json!([200.0, 0.0]));
    // Far fewer lines start inside the limits than with the protocol's q4 = 0 (370 at d = 0 for pose 9).
    let inside = json["workspace"][0]["inside"].as_u64().unwrap();
    assert!(inside < 370, "{inside}");
    let records = fs::read_to_string(out.join("records.csv")).unwrap();
    assert_eq!(records.lines().count(), 1 + 2 * 4, "4 lines × 2 methods");
    // A subsample says so in every table it prints and writes.
    let note = "A subsample: at most 4 lines per offset (--limit-lines 4).";
    assert!(fs::read_to_string(out.join("baselines.md")).unwrap().contains(note));
    assert!(String::from_utf8_lossy(&o.stdout).contains(note) || o.stdout.is_empty());
}

/// `--ignore-position-limits` judges as the paper does: the paper SAS's runs that fail only by the q4 limit
/// in the wrist-start variant succeed or fail on the bounds instead, and table2.json says which criterion.
/// Run with preset `v4`, whose sign rule turns the wrist past the limit on these lines; the default (`v5`,
/// `v6`) checks the limits when it chooses the side of the tilt and hits the limit less often.
#[test]
fn ignore_position_limits_removes_the_limit_failures_and_is_recorded() {
    let tmp = tempfile::tempdir().unwrap();
    let args = [
        "--poses",
        "9",
        "--offsets-mm",
        "0",
        "--speeds",
        "0.1",
        "--limit-lines",
        "12",
        "-q",
        "--wrist-start-deg",
        "200,0",
    ];
    let run = |name: &str, extra: &[&str]| -> (String, serde_json::Value) {
        let out = tmp.path().join(name);
        let o = wristpass(["campaign", "--out", out.to_str().unwrap()].iter().chain(&args).chain(extra));
        assert!(o.status.success(), "{}", stderr(&o));
        let json = serde_json::from_str(&fs::read_to_string(out.join("table2.json")).unwrap()).unwrap();
        (fs::read_to_string(out.join("records.csv")).unwrap(), json)
    };
    let (enforced, json_enforced) = run("enforced", &["--preset", "v4"]);
    let (ignored, json_ignored) = run("ignored", &["--preset", "v4", "--ignore-position-limits"]);
    let (default, _) = run("default", &[]);
    assert_eq!(json_enforced["position_limits_enforced"], serde_json::json!(true));
    assert_eq!(json_ignored["position_limits_enforced"], serde_json::json!(false));
    let limit_failures = |records: &str| records.lines().filter(|l| l.split(',').nth(10) == Some("limits")).count();
    assert!(limit_failures(&enforced) > 0, "the variant should hit the q4 limit: {enforced}");
    assert_eq!(limit_failures(&ignored), 0);
    assert!(limit_failures(&default) < limit_failures(&enforced), "{default}");
    assert_eq!(enforced.lines().count(), ignored.lines().count(), "the same test set either way");
}
