//! What `Sas::step` reports is true of the sample it commands (docs/sas.md, "The deviation bound comes
//! first" and the equivalent bound evaluator):
//! * |θ̃| never exceeds the transient's cap, exactly (no rounding slack);
//! * with the continuous evaluator alone, `Active` means the filter's acceleration u lies within the
//!   sample's equivalent bounds [θ̈⁻, θ̈⁺] and takes θ̃̇ into [θ̇⁻, θ̇⁺]; any other sample is
//!   `BoundsInfeasible`.
//!
//! The lines are the Fig. 10 line and near misses of it, at speeds and joint bounds where the bounds often
//! cannot be met, with the plan's θ as the cap (`v3`, where the cap stops a filter that cannot brake) and
//! with the maximum deviation (the default).

use nalgebra::Vector3;
use wristpass::kinematics::presets;
use wristpass::sas::{BoundEvaluation, DeviationCap, JointBounds, Sas, SasConfig, SasOutput, SasStatus};
use wristpass::trajectory::{Program, Sample};

#[path = "common/fig10.rs"]
mod fig10;

/// Counts of what the runs reported.
#[derive(Default, Debug)]
struct Seen {
    active: usize,
    infeasible: usize,
    at_cap: usize,
}

fn run(
    config: &SasConfig,
    bounds: JointBounds,
    direction: Vector3<f64>,
    offset: Vector3<f64>,
    speed: f64,
    seen: &mut Seen,
) {
    let robot = presets::comau_smart_six();
    let q_sing = fig10::q_sing();
    let segment = fig10::line_through(direction, offset, speed);
    let mut sas = Sas::new(robot, bounds, *config).unwrap();
    let (p0, r0) = segment.pose_at_s(0.0);
    sas.reset(&robot.inverse_near_matrix(&p0, r0.matrix(), &q_sing).unwrap()).unwrap();
    let _ = sas.begin_segment(&segment).unwrap();
    let cap = match config.deviation_cap {
        DeviationCap::Plan => sas.current_plans().iter().map(|p| p.theta.min(config.max_deviation)).fold(0.0, f64::max),
        DeviationCap::MaxDeviation => config.max_deviation,
    };
    let mut program = Program::<1>::new(config.sample_time).unwrap();
    program.push(segment).unwrap();
    let (mut sample, mut out) = (Sample::default(), SasOutput::default());
    let mut sampler = program.sampler();
    let mut previous_rate = 0.0;
    while sampler.next_sample(&mut sample) {
        let status = sas.step(&sample, &mut out);
        if matches!(status, SasStatus::IkFailed(_) | SasStatus::OutOfLimits { .. }) {
            return;
        }
        assert!(out.theta.abs() <= cap, "θ̃ {:e} above its cap {:e} at s = {}", out.theta, cap, sample.s);
        if out.theta.abs() == cap {
            seen.at_cap += 1;
        }
        if config.bound_evaluation == BoundEvaluation::Continuous && out.active {
            let fb = out.filter_bounds;
            let admitted = fb.admits(previous_rate, out.theta_acceleration, config.sample_time);
            match status {
                SasStatus::Active => {
                    seen.active += 1;
                    assert!(
                        admitted,
                        "Active with u = {:e}, θ̃̇ {:e} → {:e}, bounds {fb:?}",
                        out.theta_acceleration, previous_rate, out.theta_rate
                    );
                }
                SasStatus::BoundsInfeasible => seen.infeasible += 1,
                other => panic!("{other:?} on an active sample"),
            }
        }
        previous_rate = out.theta_rate;
    }
}

fn sweep(config: &SasConfig, bounds: JointBounds) -> Seen {
    let mut seen = Seen::default();
    // Directions around the Fig. 10 line's (y), and offsets of 0 to 10 mm across it.
    for i in 0..12 {
        let a = f64::from(i) * 0.5;
        let direction = Vector3::new(0.4 * a.cos(), 1.0, 0.4 * a.sin());
        for offset_mm in [0.0, 1.0, 5.0, 10.0] {
            let offset = Vector3::new(a.sin(), 0.0, -a.cos()) * (offset_mm * 1e-3);
            for speed in [0.2, 0.4, 0.6] {
                run(config, bounds, direction, offset, speed, &mut seen);
            }
        }
    }
    seen
}

#[test]
fn continuous_evaluator_reports_active_only_within_the_equivalent_bounds() {
    for preset in ["v3", "v6"] {
        let config = SasConfig { bound_evaluation: BoundEvaluation::Continuous, ..SasConfig::preset(preset).unwrap() };
        let seen = sweep(&config, JointBounds::symmetric(4.0, 12.0));
        // The sweep must reach both statuses, or it checks nothing.
        assert!(seen.active > 100 && seen.infeasible > 10, "{preset}: {seen:?}");
    }
}

#[test]
fn the_deviation_stays_within_its_cap_exactly() {
    for preset in ["v3", "v6"] {
        // v6's cap is the maximum deviation: small enough here for the filter to reach it.
        let config = SasConfig { max_deviation: 0.03, ..SasConfig::preset(preset).unwrap() };
        let seen = sweep(&config, JointBounds::symmetric(4.0, 12.0));
        // Without the clamp after the filter's step, this sweep finds 40 (v3) and 26 (v6) samples one ulp
        // above the cap.
        assert!(seen.at_cap > 0, "{preset}: no sample reached the cap, so the bound was not tested: {seen:?}");
    }
}
