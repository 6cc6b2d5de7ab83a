//! Kinematics invariants: FK closed form vs the DH product, FK∘IK round trips on every branch (also at and
//! near q5 = 0), continuity, analytic Jacobian and J̇q̇ against finite differences, validation errors.

use approx::assert_relative_eq;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};
use proptest::prelude::*;
use wristpass::kinematics::{presets, IkError, IkSolutions, JointLimits, Joints, Robot, RobotError, RobotParameters};
use wristpass::math::{rotation_angle_between, unwrap_near, wrap_to_pi};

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

fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let pe = (a.translation.vector - b.translation.vector).norm();
    let re = rotation_angle_between(&a.rotation.to_rotation_matrix(), &b.rotation.to_rotation_matrix());
    (pe, re)
}

fn joints() -> impl Strategy<Value = Joints> {
    prop::array::uniform6(-3.0f64..3.0).prop_map(|a| Joints::from_row_slice(&a))
}

fn q5_special() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(1e-12), Just(-1e-12), Just(1e-7), Just(-1e-7), -2.5f64..2.5]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn closed_form_fk_matches_dh_product(q in joints(), r in 0usize..64) {
        let robot = robots()[r % robots().len()];
        let frames = robot.link_frames(&q);
        let (pe, re) = pose_error(&robot.forward(&q), &frames.tcp);
        prop_assert!(pe < 1e-12 && re < 1e-12, "pe {pe} re {re}");
        let wc = robot.wrist_center(&q);
        prop_assert!((wc.coords - frames.frames[4].translation.vector).norm() < 1e-12);
    }

    #[test]
    fn every_ik_branch_round_trips(mut q in joints(), q5 in q5_special(), r in 0usize..64) {
        let robot = robots()[r % robots().len()];
        q[4] = q5;
        let pose = robot.forward(&q);
        let mut sols = IkSolutions::new();
        robot.inverse(&pose, &mut sols).unwrap();
        prop_assert!(!sols.is_empty());
        for s in sols.iter() {
            let (pe, re) = pose_error(&robot.forward(s), &pose);
            prop_assert!(pe <= 1e-9 && re <= 1e-9, "branch {s:?}: pe {pe} re {re}");
        }
        // The generating configuration is among the solutions (modulo 2π, and modulo q4/q6 split at q5 = 0).
        let found = sols.iter().any(|s| {
            let d: f64 = (0..6).map(|i| wrap_to_pi(s[i] - q[i]).abs()).fold(0.0, f64::max);
            let singular_same = s[4].abs() < 1e-9 && (0..3).all(|i| wrap_to_pi(s[i] - q[i]).abs() < 1e-7)
                && wrap_to_pi(s[3] + s[5] - q[3] - q[5]).abs() < 1e-7;
            d < 1e-7 || singular_same
        });
        prop_assert!(found || q5.abs() < 1e-6, "source configuration not found");
    }

    #[test]
    fn continuity_returns_nearest_and_keeps_q4_at_singularity(q in joints(), dq in prop::array::uniform6(-0.01f64..0.01), r in 0usize..64) {
        let robot = robots()[r % robots().len()];
        let near = q + Joints::from_row_slice(&dq);
        let pose = robot.forward(&q);
        let got = robot.inverse_near(&pose, &near).unwrap();
        let (pe, re) = pose_error(&robot.forward(&got), &pose);
        prop_assert!(pe <= 1e-9 && re <= 1e-9);
        // The nearest solution: no other branch (unwrapped near `near`) is nearer than `got`.
        let mut sols = IkSolutions::new();
        robot.inverse(&pose, &mut sols).unwrap();
        let unwrap = |s: &Joints| Joints::from_fn(|i, _| near[i] + wrap_to_pi(s[i] - near[i]));
        let best = sols.iter().map(|s| (unwrap(s) - near).norm()).fold(f64::INFINITY, f64::min);
        prop_assert!((got - near).norm() <= best + 1e-9, "got is not the nearest: {} > {best}", (got - near).norm());
        // The source configuration is the answer when it is clearly the nearest branch.
        let clearly_nearest = sols.iter().all(|s| {
            let d = (unwrap(s) - near).norm();
            (unwrap(s) - q).norm() < 1e-6 || d > (q - near).norm() + 1e-3
        });
        if clearly_nearest && q[4].abs() > 1e-3 {
            prop_assert!((got - q).norm() < 1e-7, "got {got:?} q {q:?}");
        } else if clearly_nearest {
            // Near q5 = 0 only q4 + q6 is well defined.
            prop_assert!((0..3).all(|i| (got[i] - q[i]).abs() < 1e-7));
            prop_assert!((got[3] + got[5] - q[3] - q[5]).abs() < 1e-6);
        }
        // Exactly singular wrist: q4 stays at its previous value, q4 + q6 carries the pose.
        let mut qs = q; qs[4] = 0.0;
        let near_s = qs + Joints::from_row_slice(&dq);
        let pose_s = robot.forward(&qs);
        let got_s = robot.inverse_near(&pose_s, &near_s).unwrap();
        prop_assert_eq!(got_s[3], near_s[3]);
        let (pe, re) = pose_error(&robot.forward(&got_s), &pose_s);
        prop_assert!(pe <= 1e-9 && re <= 1e-9);
    }

    #[test]
    fn continuity_is_the_nearest_of_all_solutions_bit_for_bit(mut q in joints(), q5 in prop_oneof![1e-6f64..3.1, -3.1f64..-1e-6], dq in prop::array::uniform6(-0.01f64..0.01), r in 0usize..64) {
        // Off the wrist singularity (where the two solvers keep different q4) and with a hint a control
        // step away, the continuity IK is exactly the solution of `inverse` nearest to the hint, every joint
        // unwrapped to it as `inverse_near` documents, when that unwrapping leaves q2 and q3 unchanged (else
        // the two solvers take sin, cos of q2 + q3 at values 2π apart, equal only to rounding).
        let robot = robots()[r % robots().len()];
        q[4] = q5;
        let near = q + Joints::from_row_slice(&dq);
        let pose = robot.forward(&q);
        let got = robot.inverse_near(&pose, &near).unwrap();
        let mut sols = IkSolutions::new();
        robot.inverse(&pose, &mut sols).unwrap();
        let unwrapped = sols.iter().map(|s| Joints::from_fn(|i, _| unwrap_near(s[i], near[i])));
        let nearest = unwrapped.min_by(|a, b| (a - near).norm_squared().total_cmp(&(b - near).norm_squared())).unwrap();
        let principal = sols.iter().find(|s| (0..6).all(|i| unwrap_near(s[i], near[i]).to_bits() == nearest[i].to_bits())).unwrap();
        prop_assume!(principal[1].to_bits() == nearest[1].to_bits() && principal[2].to_bits() == nearest[2].to_bits());
        prop_assert!(got.iter().zip(nearest.iter()).all(|(a, b)| a.to_bits() == b.to_bits()), "{got} != {nearest}");
    }

    #[test]
    fn a_configuration_within_the_limits_is_found_by_turning_the_principal_solutions(u in prop::array::uniform6(0.0f64..1.0), r in 0usize..64) {
        // Any configuration inside a preset's limits (wrist ranges of ±270° and more included) is one of the
        // solutions of `inverse` turned into the limits: with the plain check, one whose joint lies more
        // than π from 0 was dropped.
        let robots: Vec<Robot> = presets::PRESETS.iter().map(|p| (p.build)()).collect();
        let robot = robots[r % robots.len()];
        let (lo, hi) = (robot.limits().lower, robot.limits().upper);
        let q = Joints::from_fn(|i, _| lo[i] + u[i] * (hi[i] - lo[i]));
        prop_assume!(q[4].abs() > 1e-3 && robot.limits().check(&q).is_ok());
        let mut sols = IkSolutions::new();
        prop_assume!(robot.inverse(&robot.forward(&q), &mut sols).is_ok());
        // The same configuration: equal modulo 2π (`turned_within` takes the smallest turn, not q's).
        let same = |s: &Joints| (0..6).all(|i| wrap_to_pi(s[i] - q[i]).abs() < 1e-7);
        let found = sols.iter().filter_map(|s| robot.limits().turned_within(s)).any(|s| same(&s));
        prop_assert!(found, "{q} not among {:?}", sols.iter().collect::<Vec<_>>());
        for s in sols.iter().filter_map(|s| robot.limits().turned_within(s)) {
            prop_assert!(robot.limits().check(&s).is_ok());
        }
    }

    #[test]
    fn every_solution_of_inverse_is_principal(q in joints(), q5 in q5_special(), r in 0usize..64) {
        // q1, q2, q4, q6 in [−π, π], as documented (the back shoulder's q1 + π and q2 used to reach past π;
        // atan2 gives −π for −0.0 / negative).
        let robot = robots()[r % robots().len()];
        let mut q = q;
        q[4] = q5;
        let mut sols = IkSolutions::new();
        robot.inverse(&robot.forward(&q), &mut sols).unwrap();
        for s in sols.iter() {
            for j in [0, 1, 3, 5] {
                prop_assert!(s[j].abs() <= std::f64::consts::PI, "q{}: {}", j + 1, s[j]);
            }
        }
    }

    #[test]
    fn jacobian_matches_central_differences(q in joints(), r in 0usize..64) {
        let robot = robots()[r % robots().len()];
        let j = robot.jacobian(&q);
        let h = 1e-6;
        for i in 0..6 {
            let mut qp = q; qp[i] += h;
            let mut qm = q; qm[i] -= h;
            let (pp, rp) = robot.forward_matrix(&qp);
            let (pm, rm) = robot.forward_matrix(&qm);
            let dp = (pp - pm) / (2.0 * h);
            // ω from the skew part of Ṙ Rᵀ.
            let (_, r0) = robot.forward_matrix(&q);
            let rdot = (rp.matrix() - rm.matrix()) / (2.0 * h);
            let w = rdot * r0.matrix().transpose();
            let omega = Vector3::new(w[(2, 1)] - w[(1, 2)], w[(0, 2)] - w[(2, 0)], w[(1, 0)] - w[(0, 1)]) * 0.5;
            let fd = Vector6::new(dp.x, dp.y, dp.z, omega.x, omega.y, omega.z);
            let col = j.column(i).into_owned();
            let scale = col.norm().max(1.0);
            prop_assert!((col - fd).norm() / scale <= 1e-6, "column {i}: {col:?} vs {fd:?}");
        }
    }

    #[test]
    fn bias_acceleration_matches_differences(q in joints(), qd in prop::array::uniform6(-2.0f64..2.0), r in 0usize..64) {
        let robot = robots()[r % robots().len()];
        let qd = Joints::from_row_slice(&qd);
        let h = 1e-6;
        // d/dt [J(q(t)) q̇] at constant q̇, along q(t) = q + t q̇.
        let fd = (robot.jacobian(&(q + qd * h)) * qd - robot.jacobian(&(q - qd * h)) * qd) / (2.0 * h);
        let bias = robot.bias_acceleration(&q, &qd);
        let scale = fd.norm().max(1.0);
        prop_assert!((bias - fd).norm() / scale <= 1e-6, "{bias:?} vs {fd:?}");
    }

    #[test]
    fn decoupled_rates_invert_the_jacobian(mut q in joints(), xi in prop::array::uniform6(-1.0f64..1.0), acc in prop::array::uniform6(-1.0f64..1.0), r in 0usize..64) {
        let robot = robots()[r % robots().len()];
        if q[4].abs() < 0.05 { q[4] = 0.05_f64.copysign(q[4] + 1e-300); }
        let xi = Vector6::from_row_slice(&xi);
        let j = robot.jacobian(&q);
        if let Ok(qd) = robot.joint_velocities(&q, &xi) {
            prop_assert!((j * qd - xi).norm() < 1e-8 * (1.0 + qd.norm()));
            let acc = Vector6::from_row_slice(&acc);
            let qdd = robot.joint_accelerations(&q, &qd, &acc).unwrap();
            prop_assert!((j * qdd + robot.bias_acceleration(&q, &qd) - acc).norm() < 1e-7 * (1.0 + qdd.norm()));
        }
    }
}

#[test]
#[allow(clippy::approx_constant)] // 0.7071068: 1/√2 to seven digits, on purpose
fn a_tool_quaternion_given_to_seven_digits_is_normalised() {
    // |q|² − 1 ≈ 1.8e-7: accepted (the rotation is orthonormal within 1e-6), and normalised, so that the IK
    // reproduces the TCP pose, not a pose shifted by the quaternion's scale.
    let q7 = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(0.7071068, 0.0, 0.0, 0.7071068));
    let tool = Isometry3::from_parts(Translation3::new(0.0, 0.5, 0.3), q7);
    let robot = presets::comau_smart_six().with_tool(tool).unwrap();
    assert!((robot.parameters().tool.rotation.into_inner().norm() - 1.0).abs() < 1e-15);
    let q = Joints::new(0.2, -0.6, 0.3, 0.7, 0.5, -1.1);
    let pose = robot.forward(&q);
    let (pe, re) = pose_error(&robot.forward(&robot.inverse_near(&pose, &q).unwrap()), &pose);
    assert!(pe <= 1e-9 && re <= 1e-9, "{pe} m, {re} rad");
    let mut sols = IkSolutions::new();
    robot.inverse(&pose, &mut sols).unwrap();
    assert!(!sols.is_empty());
    // A unit quaternion is kept bit for bit.
    let unit = UnitQuaternion::from_euler_angles(0.1, -0.3, 0.7);
    let robot =
        presets::comau_smart_six().with_tool(Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.1), unit)).unwrap();
    assert_eq!(robot.parameters().tool.rotation, unit);
}

#[test]
fn wrist_axes_in_tool_match_forward_kinematics() {
    let robot = presets::comau_smart_six();
    let q = Joints::new(0.2, -1.0, 0.3, 0.7, 0.5, -1.1);
    let frames = robot.link_frames(&q);
    let r = frames.tcp.rotation;
    let axes = robot.wrist_axes_in_tool(&q);
    for (k, ours) in [(4usize, axes.z4), (5, axes.z5), (6, axes.z6)] {
        let world = frames.frames[k].rotation * Vector3::z();
        assert_relative_eq!(r.inverse() * world, ours, epsilon = 1e-12);
    }
    let e = robot.angular_manipulability(&q);
    assert!(e.semi_axes[0] >= e.semi_axes[1] && e.semi_axes[1] >= e.semi_axes[2]);
    // The smallest semi-axis vanishes with sin q5.
    let mut qs = q;
    qs[4] = 1e-4;
    assert!(robot.angular_manipulability(&qs).semi_axes[2] < 1e-3);
}

#[test]
fn unreachable_and_nonfinite_poses_are_typed_errors() {
    let robot = presets::comau_smart_six();
    let far = Isometry3::translation(5.0, 0.0, 0.0);
    let mut sols = IkSolutions::new();
    assert!(matches!(robot.inverse(&far, &mut sols), Err(IkError::Unreachable { .. })));
    assert!(matches!(robot.inverse_near(&far, &Joints::zeros()), Err(IkError::Unreachable { .. })));
    let nan = Isometry3::translation(f64::NAN, 0.0, 0.0);
    assert_eq!(robot.inverse(&nan, &mut sols), Err(IkError::NonFinitePose));
    let pose = robot.forward(&Joints::new(0.0, -1.0, 0.2, 0.0, 0.5, 0.0));
    assert_eq!(robot.inverse_near(&pose, &Joints::repeat(f64::INFINITY)), Err(IkError::NonFinitePose));
}

#[test]
fn wrist_centre_on_shoulder_axis_has_a_defined_value() {
    // L1 = 0 puts the wrist on the base axis for a suitable q2, q3.
    let p = *presets::comau_smart_six().parameters();
    let robot = Robot::new(RobotParameters { l1: 0.0, ..p }).unwrap();
    // Find q2 giving radial distance 0 with q3 = 0: L2 c2 + L3 c23 − L4 s23 = 0 → solve numerically.
    let f = |q2: f64| p.l2 * q2.cos() + p.l3 * q2.cos() - p.l4 * q2.sin();
    let (mut a, mut b) = (0.0f64, 1.5f64);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if f(a) * f(m) <= 0.0 {
            b = m
        } else {
            a = m
        }
    }
    let q = Joints::new(0.4, 0.5 * (a + b), 0.0, 0.3, 0.8, 0.1);
    let pose = robot.forward(&q);
    let near = Joints::new(0.7, q[1], q[2], q[3], q[4], q[5]);
    let got = robot.inverse_near(&pose, &near).unwrap();
    let (pe, re) = pose_error(&robot.forward(&got), &pose);
    assert!(pe < 1e-9 && re < 1e-9);
    assert!((got[0] - 0.7).abs() < 1e-6, "q1 keeps its previous value on the axis: {got:?}");
}

#[test]
fn validation_names_the_field() {
    let p = *presets::comau_smart_six().parameters();
    assert_eq!(
        Robot::new(RobotParameters { l2: 0.0, ..p }),
        Err(RobotError::NonPositiveLength { field: "l2", value: 0.0 })
    );
    assert!(matches!(
        Robot::new(RobotParameters { l4: f64::NAN, ..p }),
        Err(RobotError::NonFinite { field: "l4", .. })
    ));
    assert_eq!(
        Robot::new(RobotParameters { l3: -0.1, ..p }),
        Err(RobotError::NegativeLength { field: "l3", value: -0.1 })
    );
    // Finite but absurd: squares of 1e155 m overflow, of 1e-160 m underflow.
    assert!(matches!(
        Robot::new(RobotParameters { l4: 1e155, ..p }),
        Err(RobotError::OutOfRange { field: "l4", unit: "m", .. })
    ));
    assert!(matches!(Robot::new(RobotParameters { l2: 1e-160, ..p }), Err(RobotError::OutOfRange { field: "l2", .. })));
    assert!(matches!(
        Robot::new(RobotParameters { tool: Isometry3::translation(0.0, 0.0, 1e200), ..p }),
        Err(RobotError::OutOfRange { field: "tool", .. })
    ));
    let mut far = p.limits;
    far.upper[5] = 1e300;
    assert!(matches!(
        Robot::new(RobotParameters { limits: far, ..p }),
        Err(RobotError::OutOfRange { field: "limits.upper[6]", unit: "rad", .. })
    ));
    assert_eq!(
        Robot::new(RobotParameters { l1: 2e3, ..p }).unwrap_err().to_string(),
        "robot field `l1` must lie in [0, 1000] m, got 2000"
    );
    let mut limits = p.limits;
    limits.lower[2] = 1.0;
    limits.upper[2] = 0.5;
    assert_eq!(
        Robot::new(RobotParameters { limits, ..p }),
        Err(RobotError::InconsistentLimits { joint: 3, lower: 1.0, upper: 0.5 })
    );
    let mut limits = p.limits;
    limits.upper[5] = f64::INFINITY;
    assert!(matches!(
        Robot::new(RobotParameters { limits, ..p }),
        Err(RobotError::NonFinite { field: "limits.upper[6]", .. })
    ));
    let msg = format!("{}", RobotError::NonPositiveLength { field: "l2", value: 0.0 });
    assert!(msg.contains("l2") && msg.contains('0'));
    let q = Joints::new(3.1, 0.0, 0.0, 0.0, 0.0, 0.0);
    assert!(matches!(p.limits.check(&q), Err(IkError::OutOfLimits { joint: 1, .. })));
    assert!(JointLimits::unlimited().check(&q).is_ok());
}

#[test]
fn comau_convention_matches_docs_kinematics() {
    let robot = presets::comau_smart_six();
    let c = robot.parameters().convention;
    // Comau q2 = 0, q3 = −90° is the upper arm vertical and the forearm horizontal: Table-I q2 = −π/2, q3 = 0.
    let q = c.to_table(&Joints::new(0.0, 0.0, -core::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0));
    assert_relative_eq!(q, Joints::new(0.0, -core::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0, 0.0), epsilon = 1e-15);
    assert_relative_eq!(
        c.to_maker(&q),
        Joints::new(0.0, 0.0, -core::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0),
        epsilon = 1e-15
    );
    // Wrist centre at that pose: (L1 + L4, 0, L2 + L3).
    let w = robot.wrist_center(&q);
    assert_relative_eq!(w.coords, Vector3::new(0.150 + 0.64707, 0.0, 0.590 + 0.130), epsilon = 1e-12);
    let floor = presets::comau_smart_six_on_floor();
    assert_relative_eq!(floor.wrist_center(&q).z, 0.590 + 0.130 + 0.450, epsilon = 1e-12);
}

/// Issue #11: a non-orthonormal rotation used to give `Ok` with the TCP 0.095 m off (`Matrix3::zeros()`).
#[test]
fn non_orthonormal_rotation_is_refused_by_every_ik() {
    use nalgebra::Matrix3;
    let robot = presets::comau_smart_six();
    let q = Joints::new(0.1, -0.8, 0.2, 0.3, 0.6, -0.4);
    let (p, r) = robot.forward_matrix(&q);
    let r = *r.matrix();
    let mut sols = IkSolutions::new();
    // Reflections (orthonormal, det = −1; found by tests/adversarial.rs) are no rotations either.
    for bad in [
        Matrix3::zeros(),
        r * 1.001,
        r + Matrix3::from_element(1e-6),
        Matrix3::identity() * 2.0,
        -r,
        -Matrix3::identity(),
    ] {
        assert!(matches!(robot.inverse_near_matrix(&p, &bad, &q), Err(IkError::NotARotation { .. })), "{bad}");
        assert!(matches!(robot.inverse_matrix(&p, &bad, &mut sols), Err(IkError::NotARotation { .. })), "{bad}");
    }
    // Rounding-level errors (a quaternion's matrix) are accepted.
    let q_rot = UnitQuaternion::from_matrix(&r);
    assert!(robot.inverse_near_matrix(&p, q_rot.to_rotation_matrix().matrix(), &q).is_ok());
}

/// Issue #11: `--near 0,-0.785,0,0,1e15,0` used to give a solution 7.4 mm off; huge hints are refused, naming
/// the joint, and hints within the bound still give an exact solution.
#[test]
fn huge_continuity_hints_are_refused_and_bounded_ones_stay_exact() {
    let robot = presets::comau_smart_six();
    let q = Joints::new(0.0, -0.785, 0.0, 0.0, 0.3, 0.0);
    let pose = robot.forward(&q);
    for (joint, value) in [(5usize, 1e15), (1, -1e9), (6, 1e17), (4, wristpass::tolerances::IK_HINT_MAX_RAD * 1.01)] {
        let mut near = q;
        near[joint - 1] = value;
        assert_eq!(robot.inverse_near(&pose, &near), Err(IkError::HintOutOfRange { joint, value }));
    }
    let mut near = q;
    near[4] = wristpass::tolerances::IK_HINT_MAX_RAD;
    let sol = robot.inverse_near(&pose, &near).unwrap();
    let (pe, re) = pose_error(&robot.forward(&sol), &pose);
    assert!(pe < 1e-9 && re < 1e-9, "{pe} {re}");
}

/// Near |q5| = π (a robot whose wrist reaches half a turn, or the campaign without position limits) q6 was
/// taken from two entries of size sin q5: the wrist centre verified, the rotation up to 4e-7 rad off.
#[test]
fn ik_near_q5_at_half_a_turn_reproduces_the_rotation() {
    use std::f64::consts::PI;
    let robot = presets::comau_smart_six();
    for gap in [1e-6, 1e-8, 1e-9, 3e-10, 1.5e-10] {
        for (q5, q4, q6) in [(PI - gap, 0.7, -0.5), (-(PI - gap), -2.1, 1.3)] {
            let q = Joints::new(0.3, -0.4, 0.2, q4, q5, q6);
            let pose = robot.forward(&q);
            let near = robot.inverse_near(&pose, &q).unwrap();
            let (pe, re) = pose_error(&robot.forward(&near), &pose);
            assert!(pe <= 1e-9 && re <= 1e-9, "gap {gap:e}, q5 {q5}: {pe:e} m, {re:e} rad, {near:?}");
            let mut all = IkSolutions::new();
            robot.inverse(&pose, &mut all).unwrap();
            for s in all.iter() {
                let (pe, re) = pose_error(&robot.forward(s), &pose);
                assert!(pe <= 1e-9 && re <= 1e-9, "gap {gap:e}, all: {pe:e} m, {re:e} rad, {s:?}");
            }
        }
    }
}
