//! Planning refuses settings it cannot honour: a detector δ of 0 (s* on the singular point, where the
//! rotation axis is undefined, docs/sas.md, detector step 4), and a segment longer than
//! `detector::MAX_MARCH_STEPS` detector steps (planning work stays bounded); each error names the field.

use nalgebra::Vector3;
use wristpass::kinematics::{presets, Joints};
use wristpass::sas::detector::MAX_MARCH_STEPS;
use wristpass::sas::{ConfigError, JointBounds, Sas, SasConfig, SasError};
use wristpass::trajectory::{Line, Orientation, Path, Segment, TimeLaw};

#[test]
fn a_zero_delta_is_refused() {
    let mut config = SasConfig::default();
    config.detector.delta = 0.0;
    let e = Sas::new(presets::comau_smart_six(), JointBounds::symmetric(10.0, 25.0), config).unwrap_err();
    assert!(matches!(e, SasError::Config(ConfigError::OutOfRange { field: "detector.delta", .. })), "{e:?}");
    config.detector.delta = 1e-4;
    assert!(Sas::new(presets::comau_smart_six(), JointBounds::symmetric(10.0, 25.0), config).is_ok());
}

#[test]
fn a_segment_of_more_detector_steps_than_the_budget_is_refused() {
    let robot = presets::comau_smart_six();
    let q = Joints::new(0.0, -0.5, 0.3, 0.2, 0.6, 0.0);
    let (p, rotation) = robot.forward_matrix(&q);
    let mut config = SasConfig::default();
    config.detector.step = 1e-6;
    config.detector.slope_step = 5e-7;
    config.detector.refine_tolerance = 5e-7;
    let mut sas = Sas::new(robot, JointBounds::symmetric(10.0, 25.0), config).unwrap();
    let segment = |length: f64| {
        let line = Line::new(p, p + Vector3::new(0.0, length, 0.0)).unwrap();
        Segment::new(Path::Line(line), Orientation::constant(rotation), TimeLaw::constant_speed(length, 0.1).unwrap())
            .unwrap()
    };
    sas.reset(&q).unwrap();
    let too_long = segment(1.5 * MAX_MARCH_STEPS * config.detector.step);
    let e = sas.begin_segment(&too_long).unwrap_err();
    assert!(matches!(e, SasError::Config(ConfigError::OutOfRange { field: "detector.step", .. })), "{e:?}");
    sas.reset(&q).unwrap();
    assert!(sas.begin_segment(&segment(0.01)).is_ok(), "a short segment is planned");
}
