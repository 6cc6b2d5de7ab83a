//! The options of the fidelity study (docs/sas.md, "Fidelity study"): where s* lies and how |q5′(s*)| is
//! measured on a near miss, and the arm-Jacobian rotation axis.

use nalgebra::Vector3;
use wristpass::kinematics::{presets, Joints, Robot};
use wristpass::sas::detector::{detect, Singularity};
use wristpass::sas::orientation_modifier::{plan, rotation_axis, rotation_axis_with};
use wristpass::sas::{
    Activation, AxisRule, ClippedWindow, ConfigError, DetectorConfig, DeviationCap, GammaSign, RestEnd, SasConfig,
    SlopeMeasure, StarDistance, WindowEnd, WindowShape,
};
use wristpass::trajectory::{Line, Orientation, Path, Segment, TimeLaw};

/// A line through the point `offset` (m, base frame) away from the singular pose q2 = −45°, with the
/// singular orientation, at 0.4 m/s; and its start joints.
fn line(offset: Vector3<f64>) -> (Robot, Segment, Joints) {
    let robot = presets::comau_smart_six();
    let q_sing = Joints::new(0.0, -std::f64::consts::FRAC_PI_4, 0.0, 0.0, 0.0, 0.0);
    let (centre, rotation) = robot.forward_matrix(&q_sing);
    let centre = centre + offset;
    let d = Vector3::new(0.3, 1.0, 0.2).normalize();
    let line = Line::new(centre - d * 0.29, centre + d * 0.29).unwrap();
    let segment = Segment::new(
        Path::Line(line),
        Orientation::constant(rotation),
        TimeLaw::constant_speed(line.length(), 0.4).unwrap(),
    )
    .unwrap();
    let (p0, r0) = segment.pose_at_s(0.0);
    let q0 = robot.inverse_near_matrix(&p0, r0.matrix(), &q_sing).unwrap();
    (robot, segment, q0)
}

fn first(offset: Vector3<f64>, config: &DetectorConfig) -> Singularity {
    let (robot, segment, q0) = line(offset);
    *detect(&robot, &segment, &q0, config).unwrap().get(0).expect("one singular point")
}

/// Offset perpendicular to the line direction, 10 mm.
fn miss() -> Vector3<f64> {
    Vector3::new(0.3, 1.0, 0.2).normalize().cross(&Vector3::x()).normalize() * 0.010
}

#[test]
fn on_a_near_miss_the_v1_slope_collapses_and_the_study_rules_recover_the_crossing_slope() {
    let v1 = DetectorConfig::reconstruction_v1();
    let crossing = first(Vector3::zeros(), &v1);
    assert!(crossing.min_abs_q5 < 1e-6, "the centre line crosses: {}", crossing.min_abs_q5);
    let near = first(miss(), &v1);
    assert!(near.min_abs_q5 > 1e-3, "10 mm away the line misses: {}", near.min_abs_q5);
    // v1: s* = s_sing − 10 mm lies on the rounded minimum, the local slope is far below the crossing's.
    assert!(near.q5_slope < 0.8 * crossing.q5_slope, "v1 {} vs crossing {}", near.q5_slope, crossing.q5_slope);

    let width = DetectorConfig { star_distance: StarDistance::WidthScaled { factor: 2.0 }, ..v1 };
    let w = first(miss(), &width);
    assert!(w.s_singular - w.s_star > v1.delta + 1e-6, "s* moves back from the minimum");
    let asymptote = DetectorConfig { slope: SlopeMeasure::Asymptote, ..v1 };
    let a = first(miss(), &asymptote);
    assert_eq!(a.s_star, near.s_star, "the slope rule alone does not move s*");
    for (name, s) in [("width", w.q5_slope), ("asymptote", a.q5_slope)] {
        let ratio = s / crossing.q5_slope;
        assert!(ratio > near.q5_slope / crossing.q5_slope && (0.8..1.25).contains(&ratio), "{name}: {ratio}");
    }
    // On the crossing itself the width rule changes nothing (w = 0) and the asymptote is the secant.
    let wc = first(Vector3::zeros(), &width);
    assert!((wc.s_star - crossing.s_star).abs() < 1e-6 && (wc.q5_slope - crossing.q5_slope).abs() < 1e-3);
    let ac = first(Vector3::zeros(), &asymptote);
    assert!((ac.q5_slope / crossing.q5_slope - 1.0).abs() < 0.1, "{} vs {}", ac.q5_slope, crossing.q5_slope);
}

#[test]
fn speed_scaled_star_distance_scales_delta() {
    let v1 = DetectorConfig::reconstruction_v1();
    let scaled = DetectorConfig { star_distance: StarDistance::SpeedScaled { reference_speed: 0.2 }, ..v1 };
    let s = first(Vector3::zeros(), &scaled);
    // 0.4 m/s against a reference of 0.2 m/s: twice δ.
    assert!((s.s_singular - s.s_star - 2.0 * v1.delta).abs() < 1e-9);
}

#[test]
fn the_arm_jacobian_axis_lies_in_the_tool_plane_and_tilts_away_from_the_singularity() {
    let v1 = DetectorConfig::reconstruction_v1();
    for offset in [Vector3::zeros(), miss()] {
        let (robot, _, _) = line(offset);
        let s = first(offset, &v1);
        let wrist = rotation_axis(&robot, &s, 0.0);
        let arm = rotation_axis_with(&robot, &s, 0.0, AxisRule::ArmJacobian);
        assert!((arm.norm() - 1.0).abs() < 1e-12 && arm.z.abs() < 1e-12, "{arm:?}");
        // γ = 0: on the side of sgn(q5)·ẑ5 (the wrist axis), so a positive rotation increases |q5|.
        assert!(arm.dot(&wrist) > 0.0, "arm {arm:?} wrist {wrist:?}");
        // γ turns it about the tool z axis by γ.
        let turned = rotation_axis_with(&robot, &s, 0.5, AxisRule::ArmJacobian);
        assert!((turned.dot(&arm) - 0.5f64.cos()).abs() < 1e-9);
        // The wrist rule is the v1 axis.
        assert_eq!(rotation_axis_with(&robot, &s, 0.3, AxisRule::WristEllipsoid), rotation_axis(&robot, &s, 0.3));
    }
}

#[test]
fn presets_and_new_fields_are_validated() {
    assert_eq!(SasConfig::preset("v1"), Some(SasConfig::reconstruction_v1()));
    assert_eq!(SasConfig::preset("v2"), Some(SasConfig::fidelity_v2()));
    assert_eq!(SasConfig::preset("v3"), Some(SasConfig::fidelity_v3()));
    assert_eq!(SasConfig::preset("v4"), Some(SasConfig::fidelity_v4()));
    assert_eq!(SasConfig::preset("v5"), Some(SasConfig::near_miss_v5()));
    assert_eq!(SasConfig::preset("v6"), Some(SasConfig::default()));
    assert_eq!(SasConfig::preset(wristpass::sas::DEFAULT_PRESET), Some(SasConfig::default()));
    assert_eq!(SasConfig::preset("v7"), None);
    // v6 is v5 with clipped narrow minima left to the IK only.
    let v6 = SasConfig::clipped_v6();
    assert_eq!(v6.clipped_window, ClippedWindow::SkipNarrow);
    assert_eq!(SasConfig { clipped_window: ClippedWindow::Plan, ..v6 }, SasConfig::near_miss_v5());
    assert!(v6.validate().is_ok());
    // v5 is v4 with the two near-miss choices only.
    let v5 = SasConfig::near_miss_v5();
    assert_eq!((v5.gamma_sign, v5.activation), (GammaSign::Clearance, Activation::WhenNeeded { margin: 0.9 }));
    assert_eq!(
        SasConfig { gamma_sign: GammaSign::AwayFromSingularity, activation: Activation::Always, ..v5 },
        SasConfig::fidelity_v4()
    );
    assert!(v5.validate().is_ok());
    // v4 is v3 with the deviation bounded by the maximum deviation only.
    let v4 = SasConfig::fidelity_v4();
    assert_eq!(
        (SasConfig::fidelity_v3().deviation_cap, v4.deviation_cap),
        (DeviationCap::Plan, DeviationCap::MaxDeviation)
    );
    assert_eq!(SasConfig { deviation_cap: DeviationCap::Plan, ..v4 }, SasConfig::fidelity_v3());
    // v3 is v2 with the two near-miss choices and the rest-end rule only.
    let (v2, v3) = (SasConfig::fidelity_v2(), SasConfig::fidelity_v3());
    assert_eq!(v3.detector.star_distance, StarDistance::WidthScaled { factor: 4.0 });
    assert_eq!(v3.window, WindowShape { end: WindowEnd::Singular, ..v2.window });
    assert_eq!((v2.rest_end, v3.rest_end), (RestEnd::Ignore, RestEnd::CutWindow));
    assert_eq!(SasConfig { detector: v2.detector, window: v2.window, rest_end: v2.rest_end, ..v3 }, v2);
    assert_eq!(SasConfig::reconstruction_v1().rest_end, RestEnd::Ignore);
    let v1 = SasConfig::reconstruction_v1();
    assert_eq!(v1.gamma, 0.85);
    assert_eq!(v1.detector.delta, 0.010);
    assert_eq!(v1.detector.star_distance, StarDistance::Fixed);
    let mut c = SasConfig::default();
    c.detector.star_distance = StarDistance::WidthScaled { factor: -1.0 };
    assert!(matches!(c.validate(), Err(ConfigError::OutOfRange { field: "detector.star_distance.factor", .. })));
    c.detector.star_distance = StarDistance::SpeedScaled { reference_speed: 0.0 };
    assert!(matches!(
        c.validate(),
        Err(ConfigError::OutOfRange { field: "detector.star_distance.reference_speed", .. })
    ));
    c.detector.star_distance = StarDistance::Fixed;
    c.detector.delta = 1e9;
    assert!(matches!(c.validate(), Err(ConfigError::OutOfRange { field: "detector.delta", .. })));
    // A march step below 1 µm would make the detector's march unbounded in practice (1e-20 m: more steps
    // than a usize holds).
    let mut c = SasConfig::default();
    for step in [1e-20, 9e-7, 0.0] {
        c.detector.step = step;
        assert!(matches!(c.validate(), Err(ConfigError::OutOfRange { field: "detector.step", .. })), "{step}");
    }
    c.detector.step = 1e-6;
    (c.detector.slope_step, c.detector.refine_tolerance) = (1e-7, 1e-8);
    assert_eq!(c.validate(), Ok(()));
    // A sample time whose square is subnormal is refused here, by name, not later by the filter.
    for t in [1e-160, 1e-7, 0.0, 1.5] {
        let c = SasConfig { sample_time: t, ..SasConfig::default() };
        assert!(matches!(c.validate(), Err(ConfigError::OutOfRange { field: "sample_time", .. })), "{t}");
    }
}

#[test]
fn the_window_shape_moves_the_ends_and_the_singular_anchor_only_acts_on_near_misses() {
    let v2 = SasConfig::fidelity_v2();
    let singular = SasConfig { window: WindowShape { end: WindowEnd::Singular, ..v2.window }, ..v2 };
    let robot = presets::comau_smart_six();
    // A crossing: w = 0, s* = s_sing − δ, both anchors give the same window.
    let c = first(Vector3::zeros(), &v2.detector);
    let (a, b) = (plan(&robot, &c, &v2, v2.gamma, 1.0, 1.0), plan(&robot, &c, &singular, v2.gamma, 1.0, 1.0));
    assert_eq!(a.s_activate, b.s_activate);
    assert!((a.s_deactivate - b.s_deactivate).abs() < 1e-6, "{} vs {}", a.s_deactivate, b.s_deactivate);
    // A near miss: s* moved back by 2w; the singular anchor keeps the start and moves the end by the shift.
    let n = first(miss(), &v2.detector);
    let shift = n.s_singular - v2.detector.delta - n.s_star;
    assert!(shift > 1e-3, "the width rule moved s* back: {shift}");
    let (a, b) = (plan(&robot, &n, &v2, v2.gamma, 1.0, 1.0), plan(&robot, &n, &singular, v2.gamma, 1.0, 1.0));
    assert_eq!(a.s_activate, b.s_activate);
    assert!((a.s_deactivate - n.s_star - a.activation_distance).abs() < 1e-12);
    assert!((b.s_deactivate - a.s_deactivate - shift).abs() < 1e-9, "{} {} {shift}", b.s_deactivate, a.s_deactivate);
    assert_eq!((a.theta, a.activation_distance), (b.theta, b.activation_distance));
    // Lead and trail scale d_a on each side of s*.
    let scaled = SasConfig { window: WindowShape { lead: 0.5, trail: 2.0, end: WindowEnd::Star }, ..v2 };
    let p = plan(&robot, &c, &scaled, v2.gamma, 1.0, 1.0);
    assert!((c.s_star - p.s_activate - 0.5 * p.activation_distance).abs() < 1e-12);
    assert!((p.s_deactivate - c.s_star - 2.0 * p.activation_distance).abs() < 1e-12);
    let mut bad = v2;
    bad.window.lead = 0.0;
    assert!(matches!(bad.validate(), Err(ConfigError::OutOfRange { field: "window.lead", .. })));
    bad.window.lead = 1.0;
    bad.window.trail = f64::NAN;
    assert!(matches!(bad.validate(), Err(ConfigError::NonFinite { field: "window.trail", .. })));
}
