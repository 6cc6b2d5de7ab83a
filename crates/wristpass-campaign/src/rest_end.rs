//! Segments that end at rest (docs/sas.md, activation distance, "A segment that ends at rest"): the test
//! set's lines, shortened so that the singular point (the line's centre) lies at a fraction of the length,
//! run from rest to rest with a trapezoidal time law. The campaign's own lines run at constant speed and
//! never stop; this is the instrument for [`RestEnd`](wristpass::sas::RestEnd).

use wristpass::kinematics::Robot;
use wristpass::sas::{JointBounds, LookaheadConfig, Sas, SasConfig, SasOutput, SasStatus, StrictChecker};
use wristpass::trajectory::{Line, Orientation, Path, Program, Sample, Segment, TimeLaw, TrajectoryError};

use crate::testset::TestLine;

/// How one rest-to-rest run ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RestEndOutcome {
    /// Every sample within the joint bounds (strict checker) and limits, every IK solved.
    pub within_bounds: bool,
    /// θ̃ = 0 and θ̃̇ = 0 exactly at the last sample.
    pub at_rest: bool,
    /// Samples the look-ahead simulated at planning time (its cost).
    pub samples_simulated: usize,
}

/// `line` from its start, shortened so that its centre lies at `fraction` (in [0.5, 1)) of the length, from
/// rest to rest: trapezoid with peak `speed` (m/s) and `acceleration` (m/s²).
///
/// # Errors
/// A degenerate line or time law ([`TrajectoryError`] names the field).
pub fn shortened(line: &TestLine, fraction: f64, speed: f64, acceleration: f64) -> Result<Segment, TrajectoryError> {
    let end = line.start + (line.end - line.start) * (0.5 / fraction);
    let path = Line::new(line.start, end)?;
    let law = TimeLaw::trapezoid(path.length(), speed, acceleration)?;
    Segment::new(Path::Line(path), Orientation::constant(line.rotation), law)
}

/// Runs `segment` from `line`'s start joints with the SAS of `config` (predictive look-ahead or the
/// paper's) and judges it. A SAS that cannot be built, reset or planned counts as neither.
pub fn run(
    robot: Robot,
    bounds: JointBounds,
    config: SasConfig,
    predictive: bool,
    line: &TestLine,
    segment: &Segment,
) -> RestEndOutcome {
    let lookahead = if predictive { LookaheadConfig::predictive() } else { LookaheadConfig::default() };
    let Ok(mut sas) = Sas::new(robot, bounds, config).and_then(|s| s.with_lookahead(lookahead)) else {
        return RestEndOutcome::default();
    };
    let Ok(mut program) = Program::<1>::new(config.sample_time) else { return RestEndOutcome::default() };
    if sas.reset_at_rest(&line.q_start).is_err() || program.push(*segment).is_err() {
        return RestEndOutcome::default();
    }
    let Ok(prediction) = sas.begin_segment(segment) else { return RestEndOutcome::default() };
    let samples_simulated = prediction.lookahead.samples_simulated;
    let mut checker =
        StrictChecker::new(&robot, bounds, config.sample_time).with_history(line.q_start, line.q_start, 2);
    let (mut sample, mut out, mut k, mut within_bounds) = (Sample::default(), SasOutput::default(), 0, true);
    while program.sample(k, &mut sample) {
        k += 1;
        let status = sas.step(&sample, &mut out);
        if !matches!(status, SasStatus::Nominal | SasStatus::Active | SasStatus::BoundsInfeasible) {
            return RestEndOutcome { samples_simulated, ..RestEndOutcome::default() };
        }
        within_bounds &= checker.push(&out.q);
    }
    RestEndOutcome { within_bounds, at_rest: out.theta == 0.0 && out.theta_rate == 0.0, samples_simulated }
}
