//! Joint position limits are enforced, not only reported (`docs/sas.md`, joint position limits).
//!
//! The case: the Smart SiX (q4 within ±210°) on a 0.58 m line at 0.4 m/s along (1, 1, 0)/√2, 1 mm above
//! the singular pose q = (0, −45°, 0, 150°, 0, 0). The line starts with q4 ≈ 135°, and the paper's turn
//! takes q4 up past +210° (to ≈ 341° on a robot without limits); turned the other way it stays inside.
//!
//! The paper SAS here is preset `v4`, whose sign of γ (`GammaSign::AwayFromSingularity`) makes that turn:
//! the tests are about what happens at the limit. With the default (`v6`, like `v5`: `GammaSign::Clearance`) the paper
//! SAS already turns the other way on this line (the last test).

use nalgebra::Vector3;
use wristpass::kinematics::{presets, JointLimits, Joints, Robot};
use wristpass::sas::{
    JointBounds, LookaheadConfig, Manageability, Sas, SasConfig, SasOutput, SasStatus, StrictChecker, Unmanageable,
    Violation,
};
use wristpass::trajectory::{Line, Orientation, Path, Program, Sample, Segment, TimeLaw};
use wristpass::{Controller, ControllerConfig, ControllerError, ControllerOutput, InitialState, Mode};

const Q4_UPPER_DEG: f64 = 210.0;

fn bounds() -> JointBounds {
    JointBounds::symmetric(10.0, 25.0)
}

/// The segment, its program and the start joints (q4 ≈ 135°).
fn case() -> (Segment, Program<1>, Joints) {
    line_case(150.0, Vector3::new(1.0, 1.0, 0.0).normalize())
}

/// A 0.4 m/s line along `d` through a point 1 mm above the singular pose with q4 = `q4_deg`: its segment,
/// program and start joints (IK near that pose).
fn line_case(q4_deg: f64, d: Vector3<f64>) -> (Segment, Program<1>, Joints) {
    let robot = presets::comau_smart_six();
    let q_pose = Joints::new(0.0, -std::f64::consts::FRAC_PI_4, 0.0, q4_deg.to_radians(), 0.0, 0.0);
    let (centre, rotation) = robot.forward_matrix(&q_pose);
    let centre = centre + Vector3::new(0.0, 0.0, 0.001);
    let line = Line::new(centre - d * 0.29, centre + d * 0.29).unwrap();
    let segment =
        Segment::new(Path::Line(line), Orientation::constant(rotation), TimeLaw::constant_speed(0.58, 0.4).unwrap())
            .unwrap();
    let mut program = Program::<1>::new(0.002).unwrap();
    program.push(segment).unwrap();
    let (p0, r0) = segment.pose_at_s(0.0);
    let q0 = robot.inverse_near_matrix(&p0, r0.matrix(), &q_pose).unwrap();
    (segment, program, q0)
}

struct Run {
    statuses: Vec<SasStatus>,
    q: Vec<Joints>,
    manageable: Manageability,
}

fn run(robot: Robot, lookahead: LookaheadConfig) -> Run {
    run_with(robot, lookahead, SasConfig::fidelity_v4())
}

fn run_with(robot: Robot, lookahead: LookaheadConfig, config: SasConfig) -> Run {
    let (segment, program, q0) = case();
    let mut sas = Sas::new(robot, bounds(), config).unwrap().with_lookahead(lookahead).unwrap();
    sas.reset(&q0).unwrap();
    let manageable = sas.begin_segment(&segment).unwrap().manageable;
    let (mut sample, mut out) = (Sample::default(), SasOutput::default());
    let (mut statuses, mut q) = (Vec::new(), Vec::new());
    let mut k = 0;
    while program.sample(k, &mut sample) {
        k += 1;
        statuses.push(sas.step(&sample, &mut out));
        q.push(out.q);
    }
    Run { statuses, q, manageable }
}

/// Smallest and largest q4 (rad).
fn q4_range(q: &[Joints]) -> (f64, f64) {
    q.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| (lo.min(q[3]), hi.max(q[3])))
}

#[test]
fn the_case_starts_inside_and_the_papers_turn_passes_the_q4_limit() {
    let robot = presets::comau_smart_six();
    assert_eq!(robot.limits().upper[3], Q4_UPPER_DEG.to_radians());
    let (_, _, q0) = case();
    assert!(robot.limits().check(&q0).is_ok(), "{q0:?}");
    // On the same robot without limits the paper's SAS is feasible and turns q4 past +210°.
    let free = run(robot.with_limits(JointLimits::unlimited()).unwrap(), LookaheadConfig::default());
    assert_eq!(free.manageable, Manageability::Manageable);
    let (_, hi) = q4_range(&free.q);
    assert!(hi.to_degrees() > Q4_UPPER_DEG + 90.0, "q4 peaks at {}°", hi.to_degrees());
}

#[test]
fn the_strict_checker_flags_a_joint_past_its_limit() {
    let robot = presets::comau_smart_six();
    let free = run(robot.with_limits(JointLimits::unlimited()).unwrap(), LookaheadConfig::default());
    let mut checker = StrictChecker::new(&robot, bounds(), 0.002);
    for q in &free.q {
        checker.push(q);
    }
    let first_out = free.q.iter().position(|q| q[3] > robot.limits().upper[3]).unwrap();
    match checker.first_violation {
        Some(Violation::Position { k, joint: 4, value }) => {
            assert_eq!(k, first_out);
            assert_eq!(value, free.q[first_out][3]);
        }
        other => panic!("expected a q4 position violation, got {other:?}"),
    }
    assert!(!checker.feasible());
    // The same joints with unlimited limits: only the velocity/acceleration bounds, which hold.
    let mut unlimited = StrictChecker::with_limits(JointLimits::unlimited(), bounds(), 0.002);
    for q in &free.q {
        unlimited.push(q);
    }
    assert!(unlimited.feasible(), "{:?}", unlimited.first_violation);
}

#[test]
fn the_paper_sas_holds_at_the_limit_with_a_typed_status_and_predicts_it() {
    let robot = presets::comau_smart_six();
    let limits = *robot.limits();
    let paper = run(robot, LookaheadConfig::default());
    match paper.manageable {
        Manageability::Unmanageable(Unmanageable::Position(Violation::Position { joint: 4, value, .. })) => {
            assert!(value > limits.upper[3]);
        }
        other => panic!("expected unmanageable by the q4 limit, got {other:?}"),
    }
    let k = paper.statuses.iter().position(|s| matches!(s, SasStatus::OutOfLimits { .. })).unwrap();
    match paper.statuses[k] {
        SasStatus::OutOfLimits { joint: 4, value, lower, upper } => {
            assert!(value > upper);
            assert_eq!((lower, upper), (limits.lower[3], limits.upper[3]));
        }
        other => panic!("{other:?}"),
    }
    // Held: the joints of the failing sample are the last in-limit ones.
    assert_eq!(paper.q[k], paper.q[k - 1]);
    for q in &paper.q {
        assert!(limits.check(q).is_ok(), "{q:?} commanded outside the limits");
    }
}

#[test]
fn the_controller_reports_the_limit_and_holds_the_joints() {
    let robot = presets::comau_smart_six();
    let (_, program, q0) = case();
    let config = ControllerConfig { sas: SasConfig::fidelity_v4(), ..ControllerConfig::new(Mode::Paper) };
    let mut controller = Controller::new(robot, bounds(), config, program, InitialState::Joints(q0)).unwrap();
    let mut out = ControllerOutput::default();
    let mut previous = q0;
    loop {
        match controller.update(&mut out) {
            Ok(wristpass::Status::Finished) => panic!("the run should stop at the q4 limit"),
            Ok(_) => previous = out.command.q,
            Err(ControllerError::OutOfLimits { k, joint, value, upper, .. }) => {
                assert_eq!(joint, 4);
                assert!(value > upper);
                assert_eq!(k, out.k);
                assert_eq!(out.command.q, previous, "the last in-limit joints are held");
                assert!(controller
                    .prediction(0)
                    .is_some_and(|p| matches!(p.manageable, Manageability::Unmanageable(Unmanageable::Position(_)))));
                break;
            }
            Err(e) => panic!("unexpected {e}"),
        }
    }
}

#[test]
fn initial_joints_outside_the_limits_are_refused_at_construction() {
    let robot = presets::comau_smart_six();
    // The pose with q4 at 170° puts this line's start at q4 ≈ 252°, past +210°.
    let (_, program, q0) = line_case(170.0, Vector3::new(0.0, 1.0, 0.0));
    assert!(q0[3] > robot.limits().upper[3]);
    let built = Controller::new(robot, bounds(), ControllerConfig::new(Mode::Paper), program, InitialState::Joints(q0));
    assert!(matches!(
        built.map(|_| ()),
        Err(ControllerError::InitialOutOfLimits(wristpass::kinematics::IkError::OutOfLimits { joint: 4, .. }))
    ));
}

#[test]
fn the_predictive_sas_turns_the_other_way_and_stays_inside() {
    let robot = presets::comau_smart_six();
    let limits = *robot.limits();
    let (_, _, q0) = case();
    let free = run(robot.with_limits(JointLimits::unlimited()).unwrap(), LookaheadConfig::default());
    let predictive = run(robot, LookaheadConfig::predictive());
    // The paper's turn raises q4; the predictive one lowers it (the wrist goes round the other way).
    let (free_lo, free_hi) = q4_range(&free.q);
    assert!(free_lo >= q0[3] - 1e-9 && free_hi > limits.upper[3]);
    assert_feasible_the_other_way(&robot, &predictive, &q0);
}

/// `run` was predicted manageable, stepped without a bad status, passes the strict checker on `robot`
/// (limits included), and turned q4 down from `q0`'s by more than π/2, staying below its upper limit.
fn assert_feasible_the_other_way(robot: &Robot, run: &Run, q0: &Joints) {
    assert_eq!(run.manageable, Manageability::Manageable);
    assert!(
        run.statuses.iter().all(|s| matches!(s, SasStatus::Nominal | SasStatus::Active)),
        "{:?}",
        run.statuses.iter().find(|s| !matches!(s, SasStatus::Nominal | SasStatus::Active))
    );
    let mut checker = StrictChecker::new(robot, bounds(), 0.002);
    for q in &run.q {
        checker.push(q);
    }
    assert!(checker.feasible(), "{:?}", checker.first_violation);
    let (lo, hi) = q4_range(&run.q);
    assert!(hi < robot.limits().upper[3] && lo < q0[3] - std::f64::consts::FRAC_PI_2, "q4 in [{lo}, {hi}] rad");
}

#[test]
fn the_default_paper_sas_turns_the_way_that_stays_inside() {
    // With the limits (the clearance sign checks them on both sides' tilted paths) and without them.
    let robot = presets::comau_smart_six();
    let (_, _, q0) = case();
    let limited = run_with(robot, LookaheadConfig::default(), SasConfig::default());
    assert_feasible_the_other_way(&robot, &limited, &q0);
    // On the robot without limits the sign is the same here: the clearance along the path decides.
    let free = run_with(
        robot.with_limits(JointLimits::unlimited()).unwrap(),
        LookaheadConfig::default(),
        SasConfig::default(),
    );
    assert_eq!(free.q, limited.q);
}
