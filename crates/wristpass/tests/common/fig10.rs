//! The paper's Fig. 10 geometry for the SAS tests: the Comau Smart SiX at the wrist-singular pose
//! q = [0, −π/4, 0, 0, 0, 0], and a 0.58 m line through (or near) it at constant speed.

use nalgebra::Vector3;
use wristpass::kinematics::{presets, Joints};
use wristpass::trajectory::{Line, Orientation, Path, Segment, TimeLaw};

/// The wrist-singular pose of Fig. 10.
pub fn q_sing() -> Joints {
    Joints::new(0.0, -std::f64::consts::FRAC_PI_4, 0.0, 0.0, 0.0, 0.0)
}

/// A 0.58 m line along `direction`, centred `offset` (m) from the pose's flange, with its constant
/// orientation, at `speed` (m/s).
pub fn line_through(direction: Vector3<f64>, offset: Vector3<f64>, speed: f64) -> Segment {
    let (centre, rotation) = presets::comau_smart_six().forward_matrix(&q_sing());
    let centre = centre + offset;
    let d = direction.normalize();
    let line = Line::new(centre - d * 0.29, centre + d * 0.29).unwrap();
    Segment::new(Path::Line(line), Orientation::constant(rotation), TimeLaw::constant_speed(0.58, speed).unwrap())
        .unwrap()
}
