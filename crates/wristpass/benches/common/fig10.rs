//! The Fig. 10 line (Comau Smart Six, 0.1 mm above a wrist-singular point, 0.4 m/s), shared by the SAS
//! benchmarks.

use nalgebra::Vector3;
use wristpass::kinematics::{presets, Joints};
use wristpass::sas::{JointBounds, Sas, SasConfig};
use wristpass::trajectory::{Line, Orientation, Path, Program, Segment, TimeLaw};

/// The paper SAS, the segment, its start joints and the one-segment program.
pub fn setup() -> (Sas, Segment, Joints, Program<1>) {
    let robot = presets::comau_smart_six();
    let q_sing = Joints::new(0.0, -std::f64::consts::FRAC_PI_4, 0.0, 0.0, 0.0, 0.0);
    let (centre, rotation) = robot.forward_matrix(&q_sing);
    let centre = centre + Vector3::new(0.0, 0.0, 1e-4);
    let d = Vector3::new(0.0, 1.0, 0.0);
    let line = Line::new(centre - d * 0.29, centre + d * 0.29).unwrap();
    let segment =
        Segment::new(Path::Line(line), Orientation::constant(rotation), TimeLaw::constant_speed(0.58, 0.4).unwrap())
            .unwrap();
    let (p0, r0) = segment.pose_at_s(0.0);
    let q0 = robot.inverse_near_matrix(&p0, r0.matrix(), &q_sing).unwrap();
    let sas = Sas::new(robot, JointBounds::symmetric(10.0, 25.0), SasConfig::default()).unwrap();
    let mut program = Program::<1>::new(0.002).unwrap();
    program.push(segment).unwrap();
    (sas, segment, q0, program)
}
