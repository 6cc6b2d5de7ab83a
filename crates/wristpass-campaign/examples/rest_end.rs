//! Segments that end at rest (docs/sas.md, activation distance, "A segment that ends at rest"): the
//! campaign's test lines, shortened so that the singular point (the line's centre) lies at a fraction `f`
//! of the length, and run from rest to rest with a trapezoidal time law
//! ([`wristpass_campaign::rest_end`]). For each rule of [`RestEnd`], with the paper's SAS and with the
//! predictive SAS, it counts the runs that stay within the joint bounds and limits at every sample, those
//! that end at rest (θ̃ = 0 and θ̃̇ = 0 exactly at the last sample), and those that do both; then the
//! look-ahead's cost per rule (samples simulated at planning time over all runs: median, p99, max).
//!
//! ```sh
//! cargo run --release -p wristpass-campaign --example rest_end -- [LINES_PER_OFFSET] [ACCELERATION]
//! ```
//!
//! Defaults: 100 lines per offset (a deterministic subsample, as `campaign --limit-lines`), offsets 0 and
//! 10 mm, 1.5 m/s² (the serve fixture's), preset `v4` with each rule (the default when the table of
//! docs/sas.md was measured; it stays pinned so that the table reproduces).

use rayon::prelude::*;
use wristpass::kinematics::presets;
use wristpass::sas::{JointBounds, RestEnd, SasConfig};
use wristpass_campaign::rest_end::{run, shortened};
use wristpass_campaign::testset::{lines_for_offset, subsample, TestSetConfig};

const SPEEDS: [f64; 4] = [0.1, 0.2, 0.3, 0.4];
const FRACTIONS: [f64; 3] = [0.5, 0.7, 0.85];
const OFFSETS_MM: [f64; 2] = [0.0, 10.0];
/// (column, rule, predictive SAS).
const RULES: [(&str, RestEnd, bool); 4] = [
    ("paper, ignore", RestEnd::Ignore, false),
    ("paper, cut", RestEnd::CutWindow, false),
    ("predictive, ignore", RestEnd::Ignore, true),
    ("predictive, cut", RestEnd::CutWindow, true),
];

/// Per rule: (within bounds, at rest, both).
type Counts = [[usize; 3]; RULES.len()];

fn main() {
    let mut args = std::env::args().skip(1);
    let limit: usize = args.next().map_or(100, |a| a.parse().expect("LINES_PER_OFFSET: a whole number"));
    let acceleration: f64 = args.next().map_or(1.5, |a| a.parse().expect("ACCELERATION: a number (m/s²)"));
    let robot = presets::comau_smart_six();
    let bounds = JointBounds::symmetric(10.0, 25.0);
    let testset = TestSetConfig::default();
    println!("# Rest-to-rest test lines: {limit} lines per offset (subsample), trapezoid {acceleration} m/s²");
    println!("# cells: within bounds / ends at rest / both, % of runs, for each rest-end rule");
    print!("| d (mm) | f | v (m/s) | runs |");
    for (name, _, _) in RULES {
        print!(" {name} |");
    }
    println!();
    println!("|---|---|---|---|{}", "---|".repeat(RULES.len()));
    let mut costs: Vec<Vec<usize>> = vec![Vec::new(); RULES.len()];
    for offset in OFFSETS_MM {
        let (lines, _) = lines_for_offset(&robot, &testset, &[], offset);
        let lines = subsample(&lines, Some(limit));
        for fraction in FRACTIONS {
            for speed in SPEEDS {
                // In line order (rayon's collect keeps it): the same output for any thread count.
                let per_line: Vec<Option<(Counts, [usize; RULES.len()])>> = lines
                    .par_iter()
                    .map(|line| {
                        let segment = shortened(line, fraction, speed, acceleration).ok()?;
                        let mut counts: Counts = [[0; 3]; RULES.len()];
                        let mut samples = [0; RULES.len()];
                        for ((c, n), (_, rule, predictive)) in counts.iter_mut().zip(&mut samples).zip(RULES) {
                            let config = SasConfig { rest_end: rule, ..SasConfig::fidelity_v4() };
                            let o = run(robot, bounds, config, predictive, line, &segment);
                            *c = [o.within_bounds, o.at_rest, o.within_bounds && o.at_rest].map(usize::from);
                            *n = o.samples_simulated;
                        }
                        Some((counts, samples))
                    })
                    .collect();
                let (mut runs, mut counts): (usize, Counts) = (0, [[0; 3]; RULES.len()]);
                for (c, samples) in per_line.into_iter().flatten() {
                    runs += 1;
                    for ((x, y), (cost, n)) in counts.iter_mut().zip(c).zip(costs.iter_mut().zip(samples)) {
                        for (xi, yi) in x.iter_mut().zip(y) {
                            *xi += yi;
                        }
                        cost.push(n);
                    }
                }
                let pct = |n: usize| 100.0 * n as f64 / runs.max(1) as f64;
                print!("| {offset} | {fraction} | {speed} | {runs} |");
                for c in counts {
                    print!(" {:.1} / {:.1} / {:.1} |", pct(c[0]), pct(c[1]), pct(c[2]));
                }
                println!();
            }
        }
    }
    println!();
    println!("| look-ahead samples simulated per run | median | p99 | max |");
    println!("|---|---|---|---|");
    for ((name, _, _), mut cost) in RULES.into_iter().zip(costs) {
        cost.sort_unstable();
        let at = |q: f64| cost.get(((cost.len() as f64 - 1.0) * q).round() as usize).copied().unwrap_or(0);
        println!("| {name} | {} | {} | {} |", at(0.5), at(0.99), at(1.0));
    }
}
