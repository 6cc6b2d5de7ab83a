//! A segment that ends at rest (docs/sas.md, activation distance, "A segment that ends at rest"): with
//! `RestEnd::CutWindow` (presets v3, v4) the SAS is back at θ̃ = 0 with zero rate by the segment's end, within
//! the joint bounds; with `RestEnd::Ignore` (v1, v2) the same line ends tilted.

use nalgebra::Vector3;
use wristpass::kinematics::{presets, Joints};
use wristpass::sas::{JointBounds, RestEnd, Sas, SasConfig, SasOutput, SasStatus, StrictChecker};
use wristpass::trajectory::{
    rotation_from_quaternion_wxyz, Line, Orientation, Path, Program, Sample, Segment, TimeLaw,
};

/// The first line of the two-segment program of `wristpass-cli/tests/serve_cli.rs`: 0.6 m through a wrist
/// singular point at its middle, trapezoid 0.5 m/s, 1.5 m/s², from rest to rest.
fn line_through_the_middle() -> (Segment, Joints) {
    let rotation = rotation_from_quaternion_wxyz("q", [0.0, 0.9238795325112867, 0.0, 0.3826834323650897]).unwrap();
    let line =
        Line::new(Vector3::new(1.097635, -0.287348, -0.015506), Vector3::new(1.270044, 0.287348, -0.015506)).unwrap();
    let length = line.length();
    let law = TimeLaw::trapezoid(length, 0.5, 1.5).unwrap();
    let segment = Segment::new(Path::Line(line), Orientation::constant(rotation), law).unwrap();
    (segment, Joints::new(0.0, -core::f64::consts::FRAC_PI_4, 0.0, 0.0, 0.0, 0.0))
}

/// Runs the paper SAS of `config` over the line and returns its last output and the look-ahead's cut.
fn run(config: SasConfig) -> (SasOutput, Option<f64>) {
    let robot = presets::comau_smart_six();
    let bounds = JointBounds::symmetric(10.0, 25.0);
    let (segment, near) = line_through_the_middle();
    let (p0, r0) = segment.pose_at_s(0.0);
    let q0 = robot.inverse_near_matrix(&p0, r0.matrix(), &near).unwrap();
    let mut sas = Sas::new(robot, bounds, config).unwrap();
    sas.reset_at_rest(&q0).unwrap();
    let prediction = sas.begin_segment(&segment).unwrap();
    let plan = prediction.plan.expect("a singular point is planned");
    assert!(plan.s_deactivate < segment.path.length());
    let mut program = Program::<1>::new(0.002).unwrap();
    program.push(segment).unwrap();
    let mut checker = StrictChecker::new(&robot, bounds, 0.002).with_history(q0, q0, 2);
    let (mut sample, mut out, mut k) = (Sample::default(), SasOutput::default(), 0);
    let mut active = false;
    while program.sample(k, &mut sample) {
        k += 1;
        let status = sas.step(&sample, &mut out);
        assert!(matches!(status, SasStatus::Nominal | SasStatus::Active), "sample {k}: {status:?}");
        active |= out.active;
        assert!(checker.push(&out.q), "sample {k}: {:?}", checker.first_violation);
    }
    assert!(active, "the SAS never acted");
    (out, prediction.lookahead.rest_cut)
}

#[test]
fn the_sas_is_back_at_rest_when_a_segment_ends_at_rest() {
    let (out, cut) = run(SasConfig::default());
    assert_eq!((out.theta, out.theta_rate), (0.0, 0.0), "θ̃ and its rate at the segment's end");
    let s_d = cut.expect("the look-ahead cut the window's end");
    assert!(s_d > 0.29 && s_d < 0.52, "s_d' = {s_d} m: between the singular point and eq. 25's end");
}

#[test]
fn without_the_cut_the_same_line_ends_tilted() {
    let (out, cut) = run(SasConfig { rest_end: RestEnd::Ignore, ..SasConfig::default() });
    assert!(out.theta != 0.0, "θ̃ at the segment's end: {}", out.theta);
    assert_eq!(cut, None);
}
