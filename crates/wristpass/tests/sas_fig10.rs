//! The paper's Fig. 10 case: a horizontal straight line through a wrist-singular configuration of the
//! Comau Smart SiX at 0.4 m/s, bounds ±10 rad/s and ±25 rad/s².

use nalgebra::Vector3;
use wristpass::kinematics::{presets, Joints};
use wristpass::math::rotation_angle_between;
use wristpass::sas::{JointBounds, Manageability, Sas, SasConfig, SasMode, SasOutput, SasStatus, StrictChecker};
use wristpass::tolerances::POSITION_KEPT_M;
use wristpass::trajectory::{Program, Sample, Segment};

struct Run {
    outputs: Vec<SasOutput>,
    checker: StrictChecker,
    manageable: Manageability,
    max_position_error: f64,
    max_deviation: f64,
}

#[path = "common/fig10.rs"]
mod fig10;

fn fig10_segment(direction: Vector3<f64>, offset: Vector3<f64>) -> (Segment, Joints) {
    (fig10::line_through(direction, offset, 0.4), fig10::q_sing())
}

fn run(direction: Vector3<f64>, offset: Vector3<f64>, mode: SasMode) -> Run {
    let robot = presets::comau_smart_six();
    let (segment, q_sing) = fig10_segment(direction, offset);
    let bounds = JointBounds::symmetric(10.0, 25.0);
    let config = SasConfig { mode, ..SasConfig::default() };
    let mut sas = Sas::new(robot, bounds, config).unwrap();
    let (p0, r0) = segment.pose_at_s(0.0);
    sas.reset(&robot.inverse_near_matrix(&p0, r0.matrix(), &q_sing).unwrap()).unwrap();
    let prediction = sas.begin_segment(&segment).unwrap();
    let mut program = Program::<1>::new(0.002).unwrap();
    program.push(segment).unwrap();
    let mut checker = StrictChecker::new(&robot, bounds, 0.002);
    let (mut sample, mut out) = (Sample::default(), SasOutput::default());
    let mut outputs = Vec::new();
    let (mut max_position_error, mut max_deviation) = (0.0f64, 0.0f64);
    let mut sampler = program.sampler();
    while sampler.next_sample(&mut sample) {
        let status = sas.step(&sample, &mut out);
        assert!(
            !matches!(status, SasStatus::IkFailed(_) | SasStatus::InvalidSample | SasStatus::NotReady),
            "{status:?}"
        );
        checker.push(&out.q);
        let (p, r) = robot.forward_matrix(&out.q);
        max_position_error = max_position_error.max((p - sample.position).norm());
        let dev = rotation_angle_between(&sample.rotation, &r);
        max_deviation = max_deviation.max(dev);
        assert!(dev <= out.theta.abs() + 1e-9, "deviation {dev} above θ̃ {}", out.theta);
        if mode == SasMode::Paper && !out.active {
            assert_eq!(out.theta, 0.0);
        }
        outputs.push(out);
    }
    Run { outputs, checker, manageable: prediction.manageable, max_position_error, max_deviation }
}

/// The exact crossing is feasible even without the SAS with our IK (q5 changes sign, q4/q6 stay
/// continuous); the paper's π flip comes from rounding. A line 0.1 mm off the singular point — the same
/// line to any real planner's precision — needs the flip without the SAS. See docs/sas.md.
const NEAR_CROSSING_OFFSET_M: f64 = 1e-4;

fn check_sas_run(r: &Run) {
    assert!(r.max_position_error <= POSITION_KEPT_M, "position error {}", r.max_position_error);
    assert!(r.max_deviation <= 0.18);
    assert!(r.checker.feasible(), "{:?}", r.checker.first_violation);
    assert_eq!(r.manageable, Manageability::Manageable);
    // Eq. 29: near the singular point q̇4 ≈ −q̇6, so q4 and q6 swap (each turns by about π, opposite ways).
    let first = r.outputs.first().unwrap().q;
    let last = r.outputs.last().unwrap().q;
    let (d4, d6) = (last[3] - first[3], last[5] - first[5]);
    assert!(d4 * d6 < 0.0 && d4.abs() > 2.0 && d6.abs() > 2.0, "q4, q6 must swap: Δq4 {d4}, Δq6 {d6}");
    let peak = r.outputs.iter().max_by(|a, b| a.qd[3].abs().total_cmp(&b.qd[3].abs())).unwrap();
    assert!(
        (peak.qd[3] + peak.qd[5]).abs() <= 0.2 * peak.qd[3].abs(),
        "eq. 29 at the fastest wrist sample: q̇4 {} vs q̇6 {}",
        peak.qd[3],
        peak.qd[5]
    );
    // Proposition 2: sign(q̇4), sign(q̇6) constant while the modified path passes the singular point, i.e.
    // while θ̃ is at least half of θ (the rise's first samples may still carry the nominal motion's sign).
    let theta = r.outputs.iter().map(|o| o.reference).fold(0.0, f64::max);
    let (mut s4, mut s6) = (0.0f64, 0.0f64);
    for o in r.outputs.iter().skip(2).filter(|o| o.active && o.theta.abs() >= 0.5 * theta) {
        for (s, v) in [(&mut s4, o.qd[3]), (&mut s6, o.qd[5])] {
            if v.abs() > 1e-6 {
                assert!(*s == 0.0 || s.signum() == v.signum(), "sign of q̇4/q̇6 changed during the transient");
                *s = v;
            }
        }
    }
    assert!(s4 * s6 < 0.0, "q̇4 and q̇6 have opposite signs (eq. 29)");
}

#[test]
fn fig10_line_is_feasible_with_the_sas_and_violates_bounds_without() {
    let dir = Vector3::new(0.0, 1.0, 0.0);
    let offset = Vector3::new(0.0, 0.0, NEAR_CROSSING_OFFSET_M);
    let with = run(dir, offset, SasMode::Paper);
    check_sas_run(&with);
    let without = run(dir, offset, SasMode::Bypass);
    assert!(!without.checker.feasible());
    assert!(without.checker.peak_velocity_ratio > 1.0);
}

#[test]
fn exact_crossing_is_feasible_with_the_sas() {
    let with = run(Vector3::new(0.0, 1.0, 0.0), Vector3::zeros(), SasMode::Paper);
    check_sas_run(&with);
}

/// Issue #11: a sample whose R is not orthonormal used to give `Nominal` with the tool out of place. Now the
/// step refuses it with a typed status and holds the previous joints, idle or during a transient.
#[test]
fn non_orthonormal_sample_is_a_typed_failure_never_nominal() {
    use nalgebra::{Matrix3, Rotation3};
    let robot = presets::comau_smart_six();
    let (segment, q_sing) = fig10_segment(Vector3::y(), Vector3::zeros());
    let mut sas = Sas::new(robot, JointBounds::symmetric(10.0, 25.0), SasConfig::default()).unwrap();
    let (p0, r0) = segment.pose_at_s(0.0);
    sas.reset(&robot.inverse_near_matrix(&p0, r0.matrix(), &q_sing).unwrap()).unwrap();
    let plan = sas.begin_segment(&segment).unwrap().plan.unwrap();
    let mut program = Program::<1>::new(0.002).unwrap();
    program.push(segment).unwrap();
    let (mut sample, mut out) = (Sample::default(), SasOutput::default());
    let mut sampler = program.sampler();
    let (mut idle_checked, mut active_checked) = (false, false);
    while sampler.next_sample(&mut sample) {
        let inside = plan.contains(sample.s);
        if (!inside && !idle_checked) || (inside && !active_checked) {
            let held = *sas.joints();
            let mut bad = sample;
            bad.rotation = Rotation3::from_matrix_unchecked(Matrix3::zeros());
            let status = sas.step(&bad, &mut out);
            assert!(
                matches!(status, SasStatus::IkFailed(wristpass::kinematics::IkError::NotARotation { .. })),
                "{status:?}"
            );
            assert_eq!(out.q, held);
            idle_checked |= !inside;
            active_checked |= inside;
        }
        let _ = sas.step(&sample, &mut out);
    }
    assert!(idle_checked && active_checked);
}

/// `override_plan` refuses a plan the step cannot run (a NaN θ made the deviation cap NaN, which the bound
/// evaluator's `max`/`min` dropped), and a θ above `max_deviation` never makes the deviation exceed it, with
/// the plan as deviation cap (preset `v1`).
#[test]
fn overridden_plans_are_checked_and_never_exceed_the_deviation_bound() {
    let robot = presets::comau_smart_six();
    let (segment, q_sing) = fig10_segment(Vector3::y(), Vector3::zeros());
    let bounds = JointBounds::symmetric(10.0, 25.0);
    let config = SasConfig::preset("v1").unwrap();
    let mut sas = Sas::new(robot, bounds, config).unwrap();
    let (p0, r0) = segment.pose_at_s(0.0);
    sas.reset(&robot.inverse_near_matrix(&p0, r0.matrix(), &q_sing).unwrap()).unwrap();
    sas.begin_segment(&segment).unwrap();
    let plan = sas.current_plans()[0];
    for bad in [f64::NAN, -0.1, f64::INFINITY] {
        assert!(!sas.override_plan(0, wristpass::sas::ActivationPlan { theta: bad, ..plan }), "θ = {bad}");
        assert!(!sas.override_first_point_plan(wristpass::sas::ActivationPlan { theta: bad, ..plan }));
    }
    assert!(!sas.override_plan(0, wristpass::sas::ActivationPlan { s_activate: f64::NAN, ..plan }));
    assert_eq!(sas.current_plans()[0], plan, "a refused plan changes nothing");
    let mut program = Program::<1>::new(0.002).unwrap();
    program.push(segment).unwrap();
    let run = |theta: f64| {
        let mut sas = sas.clone();
        assert!(sas.override_plan(0, wristpass::sas::ActivationPlan { theta, ..plan }));
        let (mut sample, mut out) = (Sample::default(), SasOutput::default());
        let mut sampler = program.sampler();
        let mut outputs = Vec::new();
        while sampler.next_sample(&mut sample) {
            let _ = sas.step(&sample, &mut out);
            outputs.push((out.q, out.theta));
        }
        outputs
    };
    // θ = 0.5 is run as max_deviation, the filter's reference included: the same joints bit for bit.
    let (above, at) = (run(0.5), run(config.max_deviation));
    let largest = above.iter().map(|(_, t)| t.abs()).fold(0.0, f64::max);
    assert!(largest > 0.9 * config.max_deviation, "the tilt reaches the bound: {largest}");
    assert!(largest <= config.max_deviation, "{largest} above {}", config.max_deviation);
    assert_eq!(above, at);
}
