//! A segment that ends at rest (docs/sas.md, activation distance, "A segment that ends at rest"): the SAS
//! should be back at θ̃ = 0 with zero rate by the segment's end, within the joint bounds. Not met yet
//! (issue #13): the window's end s_d is not clipped for the return, so the test is ignored until it is;
//! `cargo test -p wristpass --test sas_segment_end -- --ignored` shows the gap.

use nalgebra::Vector3;
use wristpass::kinematics::{presets, Joints};
use wristpass::sas::{JointBounds, Sas, SasConfig, SasOutput, SasStatus, StrictChecker};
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

#[test]
#[ignore = "issue #13: s_d is not clipped on a segment that ends at rest (docs/sas.md)"]
fn the_sas_is_back_at_rest_when_a_segment_ends_at_rest() {
    let robot = presets::comau_smart_six();
    let bounds = JointBounds::symmetric(10.0, 25.0);
    let (segment, near) = line_through_the_middle();
    let (p0, r0) = segment.pose_at_s(0.0);
    let q0 = robot.inverse_near_matrix(&p0, r0.matrix(), &near).unwrap();
    let mut sas = Sas::new(robot, bounds, SasConfig::default()).unwrap();
    sas.reset(&q0).unwrap();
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
    assert_eq!((out.theta, out.theta_rate), (0.0, 0.0), "θ̃ and its rate at the segment's end");
}
