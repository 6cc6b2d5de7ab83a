//! SAS invariants on random lines through and near wrist-singular configurations: the position path is
//! kept at every sample, the orientation deviation never exceeds θ ≤ the configured maximum, and far from
//! singularities the output is the nominal IK exactly.

use nalgebra::Vector3;
use proptest::prelude::*;
use wristpass::kinematics::{presets, Joints};
use wristpass::math::rotation_angle_between;
use wristpass::sas::{
    JointBounds, LookaheadConfig, Manageability, Sas, SasConfig, SasOutput, SasStatus, StrictChecker,
};
use wristpass::tolerances::POSITION_KEPT_M;
use wristpass::trajectory::{Line, Orientation, Path, Program, Sample, Segment, TimeLaw};

/// Floating-point slack on the deviation angle recovered from FK (rad).
const DEVIATION_SLACK_RAD: f64 = 1e-9;

#[derive(Debug)]
struct Case {
    q_pose: Joints,
    direction: Vector3<f64>,
    offset: Vector3<f64>,
    speed: f64,
}

fn case() -> impl Strategy<Value = Case> {
    (
        -1.4f64..0.5,
        -0.5f64..0.5,
        -1.0f64..1.0,
        -1.0f64..1.0,
        (-1.5f64..1.5, 0.0f64..std::f64::consts::TAU),
        (0.0f64..0.01, 0.0f64..std::f64::consts::TAU),
        0.1f64..0.4,
    )
        .prop_map(|(q2, q3, q1, q6, (el, az), (off, off_az), speed)| Case {
            q_pose: Joints::new(q1, q2, q3, 0.0, 0.0, q6),
            direction: Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin()),
            offset: Vector3::new(off * off_az.cos(), off * off_az.sin(), 0.0),
            speed,
        })
}

fn run_case(c: &Case, predictive: bool) -> Option<(bool, Manageability)> {
    let robot = presets::comau_smart_six();
    let (centre, rotation) = robot.forward_matrix(&c.q_pose);
    let centre = centre + c.offset;
    let line = Line::new(centre - c.direction * 0.2, centre + c.direction * 0.2).ok()?;
    let segment =
        Segment::new(Path::Line(line), Orientation::constant(rotation), TimeLaw::constant_speed(0.4, c.speed).ok()?)
            .ok()?;
    let bounds = JointBounds::symmetric(10.0, 25.0);
    let mut sas = Sas::new(robot, bounds, SasConfig::default()).unwrap();
    if predictive {
        sas = sas.with_lookahead(LookaheadConfig::predictive()).unwrap();
    }
    let (p0, r0) = segment.pose_at_s(0.0);
    let q0 = robot.inverse_near_matrix(&p0, r0.matrix(), &c.q_pose).ok()?;
    sas.reset(&q0).unwrap();
    let prediction = sas.begin_segment(&segment).ok()?;
    let max_theta = sas.current_plans().iter().flatten().map(|p| p.theta).fold(0.0, f64::max);
    assert!(max_theta <= 0.18);
    let mut program = Program::<1>::new(0.002).unwrap();
    program.push(segment).unwrap();
    let (mut sample, mut out) = (Sample::default(), SasOutput::default());
    let mut checker = StrictChecker::new(bounds, 0.002);
    let mut nominal = q0;
    let mut k = 0;
    while program.sample(k, &mut sample) {
        k += 1;
        let status = sas.step(&sample, &mut out);
        if matches!(status, SasStatus::IkFailed(_)) {
            return None; // the path left the workspace: nothing to check
        }
        checker.push(&out.q);
        let (p, r) = robot.forward_matrix(&out.q);
        assert!((p - sample.position).norm() <= POSITION_KEPT_M, "position not kept at k = {k}");
        let dev = rotation_angle_between(&sample.rotation, &r);
        assert!(dev <= out.theta.abs() + DEVIATION_SLACK_RAD, "deviation {dev} above θ̃ {}", out.theta);
        assert!(out.theta.abs() <= max_theta + 1e-15, "θ̃ {} above θ {}", out.theta, max_theta);
        // While θ̃ = 0 the output is the nominal branch-continuous IK, bit for bit.
        if status == SasStatus::Nominal {
            nominal = robot.inverse_near_matrix(&sample.position, sample.rotation.matrix(), &nominal).unwrap();
            assert_eq!(out.q, nominal);
        } else {
            nominal = out.q;
        }
    }
    Some((checker.feasible(), prediction.manageable))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn path_kept_deviation_bounded_nominal_when_idle(c in case()) {
        let _ = run_case(&c, false);
    }

    #[test]
    fn predictive_prediction_never_lies(c in case()) {
        if let Some((feasible, manageable)) = run_case(&c, true) {
            if matches!(manageable, Manageability::Manageable | Manageability::NoSingularity) {
                prop_assert!(feasible, "predicted manageable, then infeasible");
            }
        }
    }
}

#[test]
fn far_from_singularities_the_sas_stays_off() {
    let robot = presets::comau_smart_six();
    let q = Joints::new(0.3, -1.0, 0.2, 0.4, 1.0, -0.3);
    let (centre, rotation) = robot.forward_matrix(&q);
    let line = Line::new(centre, centre + Vector3::new(0.1, 0.05, -0.05)).unwrap();
    let len = line.length();
    let segment =
        Segment::new(Path::Line(line), Orientation::constant(rotation), TimeLaw::trapezoid(len, 0.3, 1.0).unwrap())
            .unwrap();
    let mut sas = Sas::new(robot, JointBounds::symmetric(10.0, 25.0), SasConfig::default()).unwrap();
    sas.reset(&q).unwrap();
    let prediction = sas.begin_segment(&segment).unwrap();
    assert!(prediction.plan.is_none());
    assert_eq!(prediction.manageable, Manageability::NoSingularity);
    let mut program = Program::<1>::new(0.002).unwrap();
    program.push(segment).unwrap();
    let (mut sample, mut out) = (Sample::default(), SasOutput::default());
    let mut k = 0;
    let mut nominal = q;
    while program.sample(k, &mut sample) {
        k += 1;
        assert_eq!(sas.step(&sample, &mut out), SasStatus::Nominal);
        nominal = robot.inverse_near_matrix(&sample.position, sample.rotation.matrix(), &nominal).unwrap();
        assert_eq!(out.q, nominal);
        assert_eq!(out.theta, 0.0);
    }
}
