//! The continuity IK's branch-tracking fast path (`inverse_near_matrix`) returns exactly what the full
//! enumeration (`inverse_near_matrix_enumerated`) returns, bit for bit and error for error: on random poses
//! and hints, and on adversarial ones (q5 at and near 0, hints halfway between two branches, the elbow
//! stretched, the wrist centre near the shoulder axis, hints far away and unwrapped by many turns).

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use proptest::prelude::*;
use wristpass::kinematics::{presets, IkSolutions, Joints, Robot};

fn robots() -> Vec<Robot> {
    let comau = presets::comau_smart_six();
    let tool =
        Isometry3::from_parts(Translation3::new(0.02, -0.01, 0.15), UnitQuaternion::from_euler_angles(0.1, -0.3, 0.7));
    let base =
        Isometry3::from_parts(Translation3::new(0.3, -0.2, 0.45), UnitQuaternion::from_euler_angles(0.0, 0.0, 0.4));
    let mut v: Vec<Robot> = presets::PRESETS.iter().map(|p| (p.build)()).collect();
    v.push(comau.with_tool(tool).unwrap().with_base(base).unwrap());
    v
}

fn joints() -> impl Strategy<Value = Joints> {
    prop::array::uniform6(-3.0f64..3.0).prop_map(|a| Joints::from_row_slice(&a))
}

/// q5 exactly at, within the IK's singular threshold of, just outside it, and away from 0.
fn q5_special() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(1e-12), Just(-1e-12), Just(1e-9), Just(-1e-9), Just(1e-7), -1e-3f64..1e-3, -2.5f64..2.5]
}

/// The hint: a small step (the SAS's case), a large one, or a point between the source and another branch
/// (`t` = 0.5 is the switch itself).
#[derive(Clone, Debug)]
enum Hint {
    Step([f64; 6]),
    Between { branch: usize, t: f64, noise: [f64; 6] },
    Turns { step: [f64; 6], turns: [i8; 6] },
}

fn hint() -> impl Strategy<Value = Hint> {
    prop_oneof![
        prop::array::uniform6(-0.01f64..0.01).prop_map(Hint::Step),
        prop::array::uniform6(-3.2f64..3.2).prop_map(Hint::Step),
        (0usize..8, prop_oneof![Just(0.5), 0.3f64..0.7], prop::array::uniform6(-1e-6f64..1e-6))
            .prop_map(|(branch, t, noise)| Hint::Between { branch, t, noise }),
        (prop::array::uniform6(-0.01f64..0.01), prop::array::uniform6(-100i8..100))
            .prop_map(|(step, turns)| Hint::Turns { step, turns }),
    ]
}

fn hint_joints(robot: &Robot, q: &Joints, pose: &Isometry3<f64>, h: &Hint) -> Joints {
    match h {
        Hint::Step(d) => q + Joints::from_row_slice(d),
        Hint::Between { branch, t, noise } => {
            let mut sols = IkSolutions::new();
            let other = match robot.inverse(pose, &mut sols) {
                Ok(()) => sols.as_slice()[branch % sols.len()].0,
                Err(_) => *q,
            };
            q + (other - q) * *t + Joints::from_row_slice(noise)
        }
        Hint::Turns { step, turns } => {
            q + Joints::from_row_slice(step) + Joints::from_fn(|i, _| f64::from(turns[i]) * core::f64::consts::TAU)
        }
    }
}

fn assert_same(robot: &Robot, pose: &Isometry3<f64>, near: &Joints) -> Result<(), TestCaseError> {
    let r = pose.rotation.to_rotation_matrix();
    let p = pose.translation.vector;
    let fast = robot.inverse_near_matrix(&p, r.matrix(), near);
    let full = robot.inverse_near_matrix_enumerated(&p, r.matrix(), near);
    match (&fast, &full) {
        // Bit for bit (also −0.0 against 0.0).
        (Ok(a), Ok(b)) => prop_assert!(a.iter().zip(b.iter()).all(|(x, y)| x.to_bits() == y.to_bits()), "{a} != {b}"),
        _ => prop_assert_eq!(fast, full),
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn fast_path_equals_enumeration(mut q in joints(), q5 in q5_special(), h in hint(), r in 0usize..64) {
        let robots = robots();
        let robot = &robots[r % robots.len()];
        q[4] = q5;
        let pose = robot.forward(&q);
        let near = hint_joints(robot, &q, &pose, &h);
        assert_same(robot, &pose, &near)?;
    }

    #[test]
    fn fast_path_equals_enumeration_at_stretched_elbow(mut q in joints(), de in prop_oneof![Just(0.0), -1e-6f64..1e-6, -1e-2f64..1e-2], h in hint(), r in 0usize..64) {
        let robots = robots();
        let robot = &robots[r % robots.len()];
        // β = q3 + φ = 0: both elbows coincide; φ = atan2(l4, l3).
        let p = robot.parameters();
        q[2] = -p.l4.atan2(p.l3) + de;
        let pose = robot.forward(&q);
        let near = hint_joints(robot, &q, &pose, &h);
        assert_same(robot, &pose, &near)?;
    }

    #[test]
    fn fast_path_equals_enumeration_near_the_shoulder_axis(q in joints(), offset in prop_oneof![Just(0.0), -1e-9f64..1e-9, -1e-3f64..1e-3], h in hint(), r in 0usize..64) {
        let robots = robots();
        let robot = &robots[r % robots.len()];
        // Move the pose so that the wrist centre sits (almost) on the base z axis.
        let wrist = robot.wrist_center(&q);
        let base = robot.parameters().base.translation.vector;
        let shift = nalgebra::Vector3::new(base.x - wrist.x + offset, base.y - wrist.y, 0.0);
        let mut pose = robot.forward(&q);
        pose.translation.vector += shift;
        let near = hint_joints(robot, &q, &pose, &h);
        assert_same(robot, &pose, &near)?;
    }
}

#[test]
fn unreachable_and_invalid_inputs_give_the_same_errors() {
    let robot = presets::abb_irb2400_10();
    let q = Joints::new(0.1, 0.2, 0.3, 0.4, 0.5, 0.6);
    let mut far = robot.forward(&q);
    far.translation.vector *= 100.0;
    assert_same(&robot, &far, &q).unwrap();
    assert_same(&robot, &robot.forward(&q), &Joints::repeat(f64::NAN)).unwrap();
    assert_same(&robot, &robot.forward(&q), &Joints::repeat(1e4)).unwrap();
}
