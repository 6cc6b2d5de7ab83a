//! `RestEnd::CutWindow` on rest-to-rest test lines (docs/sas.md, "A segment that ends at rest"): the cut
//! never costs a line its feasibility, and it brings lines to rest that end tilted without it.
//! A deterministic subsample (12 lines of d = 10 mm, singular point at 70 % of the line, 0.2 m/s); the full
//! table is `cargo run --release -p wristpass-campaign --example rest_end`.

use wristpass::kinematics::presets;
use wristpass::sas::{JointBounds, RestEnd, SasConfig};
use wristpass_campaign::rest_end::{run, shortened};
use wristpass_campaign::testset::{lines_for_offset, subsample, TestSetConfig};

#[test]
fn cutting_the_window_brings_lines_to_rest_and_never_costs_feasibility() {
    let robot = presets::comau_smart_six();
    let bounds = JointBounds::symmetric(10.0, 25.0);
    let (lines, _) = lines_for_offset(&robot, &TestSetConfig::default(), &[], 10.0);
    let lines = subsample(&lines, Some(12));
    let (mut tilted_before, mut rested_after) = (0, 0);
    for predictive in [false, true] {
        for line in &lines {
            let segment = shortened(line, 0.7, 0.2, 1.5).unwrap();
            let at = |rest_end| {
                run(robot, bounds, SasConfig { rest_end, ..SasConfig::default() }, predictive, line, &segment)
            };
            let (ignore, cut) = (at(RestEnd::Ignore), at(RestEnd::CutWindow));
            assert!(
                cut.within_bounds || !ignore.within_bounds,
                "{} (predictive {predictive}): the cut lost feasibility",
                line.id()
            );
            if ignore.within_bounds && !ignore.at_rest {
                tilted_before += 1;
                rested_after += usize::from(cut.within_bounds && cut.at_rest);
            }
        }
    }
    assert!(tilted_before > 0, "the subsample has no line that ends tilted: it tests nothing");
    assert!(rested_after > 0, "of {tilted_before} feasible runs that ended tilted, the cut brought none to rest");
}
