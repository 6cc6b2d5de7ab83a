//! Adversarial property tests (issue #11): whatever the input — a non-orthonormal rotation, NaN, ±inf or
//! 1e300 in any field, a 1 m jump between samples, an absurd continuity hint — what the real-time path
//! reports as success is true:
//!
//! * every `Ok` of the IK (`inverse_near_matrix`, each solution of `inverse_matrix`) is a pose that FK
//!   reproduces within 1e-9 m and 1e-9 rad;
//! * every OK status of `Sas::step` (`Nominal`, `Active`, `BoundsInfeasible`) commands joints whose FK
//!   position is the sample's within 1e-9 m and whose orientation is within the deviation bound θ_max of
//!   the sample's; and the sample's rotation was a rotation.

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use proptest::prelude::*;
use wristpass::kinematics::{presets, IkSolutions, Joints, Robot};
use wristpass::math::rotation_angle_between;
use wristpass::sas::{JointBounds, Sas, SasConfig, SasOutput, SasStatus};
use wristpass::tolerances::ORTHONORMAL;
use wristpass::trajectory::{Line, Orientation, Path, Sample, Segment, TimeLaw};

/// What FK must reproduce of an `Ok` (m).
const FK_POSITION_M: f64 = 1e-9;
/// Slack on angles recovered from FK (rad).
const FK_ANGLE_RAD: f64 = 1e-9;

/// A value to plant into a field: the nasty ones, and ordinary ones.
fn nasty() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e300),
        Just(-1e300),
        Just(f64::MAX),
        Just(f64::MIN_POSITIVE),
        Just(1e15),
        Just(0.0),
        -10.0f64..10.0,
    ]
}

/// Any 3×3 matrix an attacker or a bug could produce.
fn any_rotation_matrix() -> impl Strategy<Value = Matrix3<f64>> {
    let rotation = (prop::array::uniform3(-1.0f64..1.0), -3.2f64..3.2).prop_map(|(axis, angle)| {
        let axis = Vector3::from(axis);
        if axis.norm() < 1e-6 {
            Matrix3::identity()
        } else {
            Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle).into_inner()
        }
    });
    prop_oneof![
        // Genuine rotations.
        3 => rotation.clone(),
        // Nearly orthonormal: perturbed by 1e-12 .. 1e-2.
        2 => (rotation.clone(), prop::array::uniform9(-1.0f64..1.0), -12.0f64..-2.0)
            .prop_map(|(r, e, exp)| r + Matrix3::from_row_slice(&e) * 10f64.powf(exp)),
        // Scaled, zero, arbitrary, reflected, with a nasty entry.
        1 => (rotation.clone(), 0.0f64..3.0).prop_map(|(r, k)| r * k),
        1 => Just(Matrix3::zeros()),
        1 => prop::array::uniform9(-2.0f64..2.0).prop_map(|e| Matrix3::from_row_slice(&e)),
        1 => rotation.clone().prop_map(|r| -r),
        1 => (rotation, 0usize..9, nasty()).prop_map(|(mut r, i, v)| {
            r[i] = v;
            r
        }),
    ]
}

fn is_rotation(r: &Matrix3<f64>) -> bool {
    r.iter().all(|x| x.is_finite())
        && (r.transpose() * r - Matrix3::identity()).abs().max() <= ORTHONORMAL
        && (r.determinant() - 1.0).abs() <= ORTHONORMAL
}

/// Checks an IK `Ok`: finite joints whose FK reproduces the pose.
fn check_ik_ok(robot: &Robot, q: &Joints, p: &Vector3<f64>, r: &Matrix3<f64>) -> Result<(), TestCaseError> {
    prop_assert!(q.iter().all(|x| x.is_finite()), "non-finite joints {q:?}");
    prop_assert!(is_rotation(r), "Ok for a non-rotation {r}");
    let (pf, rf) = robot.forward_matrix(q);
    let pe = (pf - p).norm();
    prop_assert!(pe <= FK_POSITION_M, "FK position error {pe:e} m for q = {q:?}");
    let re = rotation_angle_between(&Rotation3::from_matrix_unchecked(*r), &rf);
    prop_assert!(re <= FK_ANGLE_RAD, "FK orientation error {re:e} rad for q = {q:?}");
    Ok(())
}

/// A pose: reachable ones (FK of random joints), near the workspace, and absurd ones.
fn pose() -> impl Strategy<Value = (Vector3<f64>, Matrix3<f64>)> {
    let joints = prop::array::uniform6(-3.0f64..3.0);
    prop_oneof![
        // Reachable: FK of random joints, the rotation possibly spoiled.
        4 => (joints, any_rotation_matrix(), prop::bool::ANY).prop_map(|(q, spoiled, spoil)| {
            let (p, r) = presets::comau_smart_six().forward_matrix(&Joints::from(q));
            (p, if spoil { spoiled } else { r.into_inner() })
        }),
        // Anywhere in a 3 m box.
        1 => (prop::array::uniform3(-3.0f64..3.0), any_rotation_matrix()).prop_map(|(p, r)| (Vector3::from(p), r)),
        // A nasty coordinate.
        1 => (prop::array::uniform3(-3.0f64..3.0), 0usize..3, nasty(), any_rotation_matrix()).prop_map(
            |(p, i, v, r)| {
                let mut p = Vector3::from(p);
                p[i] = v;
                (p, r)
            }
        ),
    ]
}

/// A continuity hint: ordinary, large, or absurd.
fn hint() -> impl Strategy<Value = Joints> {
    prop_oneof![
        4 => prop::array::uniform6(-3.5f64..3.5).prop_map(Joints::from),
        1 => prop::array::uniform6(-1e3f64..1e3).prop_map(Joints::from),
        1 => (prop::array::uniform6(-3.5f64..3.5), 0usize..6, nasty()).prop_map(|(q, i, v)| {
            let mut q = Joints::from(q);
            q[i] = v;
            q
        }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    #[test]
    fn every_ik_ok_is_a_pose_fk_reproduces((p, r) in pose(), near in hint()) {
        let robot = presets::comau_smart_six();
        if let Ok(q) = robot.inverse_near_matrix(&p, &r, &near) {
            check_ik_ok(&robot, &q, &p, &r)?;
        }
        let mut all = IkSolutions::new();
        if robot.inverse_matrix(&p, &r, &mut all).is_ok() {
            for q in all.iter() {
                check_ik_ok(&robot, q, &p, &r)?;
            }
        }
    }
}

/// How one sample is spoiled.
#[derive(Clone, Debug)]
enum Spoil {
    None,
    /// The rotation replaced.
    Rotation(Matrix3<f64>),
    /// Field `field` (0..=18 over t, s, speed, path acceleration and the five vectors) set to `value`.
    Field(usize, f64),
    /// The position moved by 1 m in this direction (a jump).
    Jump([f64; 3]),
}

fn spoil() -> impl Strategy<Value = Spoil> {
    prop_oneof![
        6 => Just(Spoil::None),
        2 => any_rotation_matrix().prop_map(Spoil::Rotation),
        2 => (0usize..19, nasty()).prop_map(|(i, v)| Spoil::Field(i, v)),
        1 => prop::array::uniform3(-1.0f64..1.0).prop_map(Spoil::Jump),
    ]
}

fn apply(spoil: &Spoil, s: &mut Sample) {
    match spoil {
        Spoil::None => {}
        Spoil::Rotation(r) => s.rotation = Rotation3::from_matrix_unchecked(*r),
        Spoil::Field(i, v) => match i {
            0 => s.t = *v,
            1 => s.s = *v,
            2 => s.speed = *v,
            3 => s.path_acceleration = *v,
            _ => {
                let k = (i - 4) % 3;
                match (i - 4) / 3 {
                    0 => s.position[k] = *v,
                    1 => s.velocity[k] = *v,
                    2 => s.acceleration[k] = *v,
                    3 => s.angular_velocity[k] = *v,
                    _ => s.angular_acceleration[k] = *v,
                }
            }
        },
        Spoil::Jump(d) => {
            let d = Vector3::from(*d);
            if d.norm() > 1e-6 {
                s.position += d.normalize();
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// The Fig. 10-like line through the wrist singularity of q = (0, q2, q3, 0, 0, 0), sampled with spoiled
    /// samples mixed in after a valid `begin_segment`.
    #[test]
    fn every_ok_status_of_step_is_a_pose_fk_reproduces(
        q2 in -1.2f64..0.2,
        q3 in -0.4f64..0.4,
        spoils in prop::collection::vec((0usize..400, spoil()), 0..40),
    ) {
        let robot = presets::comau_smart_six();
        let (centre, rotation) = robot.forward_matrix(&Joints::new(0.0, q2, q3, 0.0, 0.0, 0.0));
        let (a, b) = (centre - Vector3::new(0.0, 0.29, -1e-4), centre + Vector3::new(0.0, 0.29, 1e-4));
        let Ok(line) = Line::new(a, b) else { return Ok(()) };
        let Ok(law) = TimeLaw::constant_speed(line.length(), 0.4) else { return Ok(()) };
        let segment = Segment::new(Path::Line(line), Orientation::constant(rotation), law).unwrap();
        let config = SasConfig::default();
        let mut sas = Sas::new(robot, JointBounds::symmetric(10.0, 25.0), config).unwrap();
        let (p0, r0) = segment.pose_at_s(0.0);
        let Ok(q0) = robot.inverse_near_matrix(&p0, r0.matrix(), &Joints::new(0.0, q2, q3, 0.0, 0.0, 0.0)) else {
            return Ok(());
        };
        sas.reset(&q0).unwrap();
        if sas.begin_segment(&segment).is_err() {
            return Ok(());
        }
        let mut sample = Sample::default();
        let mut out = SasOutput::default();
        let n = (segment.duration() / config.sample_time).ceil() as usize;
        for k in 0..=n {
            segment.sample_at((k as f64 * config.sample_time).min(segment.duration()), &mut sample);
            for (_, s) in spoils.iter().filter(|(at, _)| *at == k) {
                apply(s, &mut sample);
            }
            let status = sas.step(&sample, &mut out);
            if matches!(status, SasStatus::Nominal | SasStatus::Active | SasStatus::BoundsInfeasible) {
                let r = sample.rotation.matrix();
                prop_assert!(is_rotation(r), "sample {k}: {status:?} for a non-rotation {r}");
                prop_assert!(out.q.iter().all(|x| x.is_finite()), "sample {k}: {status:?} with joints {:?}", out.q);
                let (pf, rf) = robot.forward_matrix(&out.q);
                let pe = (pf - sample.position).norm();
                prop_assert!(pe <= FK_POSITION_M, "sample {k}: {status:?} with an FK position error of {pe:e} m");
                let dev = rotation_angle_between(&sample.rotation, &rf);
                prop_assert!(
                    dev <= config.max_deviation + FK_ANGLE_RAD,
                    "sample {k}: {status:?} with a deviation of {dev} rad > {}", config.max_deviation
                );
            }
        }
    }
}
