//! `Sas::step` and `Sas::begin_segment` allocate nothing, and `step` reports (never panics on) NaN/inf.
//! Runs in debug and in release (`.ci/run` runs this file with `--release` too).

use nalgebra::Vector3;
use wristpass::kinematics::{presets, Joints};
use wristpass::sas::{JointBounds, LookaheadConfig, Sas, SasConfig, SasOutput, SasStatus};
use wristpass::trajectory::{Line, Orientation, Path, Program, Sample, Segment, TimeLaw};

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

fn crossing_segment(offset: f64) -> (Segment, Joints) {
    let robot = presets::comau_smart_six();
    let q_sing = Joints::new(0.0, -std::f64::consts::FRAC_PI_4, 0.0, 0.0, 0.0, 0.0);
    let (centre, rotation) = robot.forward_matrix(&q_sing);
    let centre = centre + Vector3::new(0.0, 0.0, offset);
    let d = Vector3::new(0.0, 1.0, 0.0);
    let line = Line::new(centre - d * 0.29, centre + d * 0.29).unwrap();
    let seg =
        Segment::new(Path::Line(line), Orientation::constant(rotation), TimeLaw::constant_speed(0.58, 0.4).unwrap())
            .unwrap();
    (seg, q_sing)
}

/// The crossing segment at `offset`, its program, the start joints and a predictive SAS, all built before
/// the allocation count starts (construction is not the real-time path).
fn predictive_setup(offset: f64) -> (Segment, Program<1>, Joints, Sas) {
    let robot = presets::comau_smart_six();
    let (segment, q_sing) = crossing_segment(offset);
    let mut program = Program::<1>::new(0.002).unwrap();
    program.push(segment).unwrap();
    let (p0, r0) = segment.pose_at_s(0.0);
    let q0 = robot.inverse_near_matrix(&p0, r0.matrix(), &q_sing).unwrap();
    let sas = Sas::new(robot, JointBounds::symmetric(10.0, 25.0), SasConfig::default())
        .unwrap()
        .with_lookahead(LookaheadConfig::predictive())
        .unwrap();
    (segment, program, q0, sas)
}

#[test]
fn step_and_begin_segment_allocate_nothing_over_1e5_samples() {
    let (segment, program, q0, mut sas) = predictive_setup(1e-4);
    let (mut sample, mut out) = (Sample::default(), SasOutput::default());
    let before = allocations();
    let mut steps = 0usize;
    let mut active = 0usize;
    while steps < 100_000 {
        sas.reset(&q0).unwrap();
        sas.begin_segment(&segment).unwrap();
        let mut k = 0;
        while program.sample(k, &mut sample) && steps < 100_000 {
            let status = sas.step(&sample, &mut out);
            active += usize::from(status == SasStatus::Active);
            k += 1;
            steps += 1;
        }
    }
    assert_eq!(allocations() - before, 0, "the SAS allocated");
    assert!(active > 10_000, "the transient was exercised ({active} active samples)");
}

#[test]
fn spread_lookahead_allocates_nothing() {
    let (segment, program, q0, mut sas) = predictive_setup(2e-3);
    let (mut sample, mut out) = (Sample::default(), SasOutput::default());
    let before = allocations();
    let mut cycles = 0usize;
    for _ in 0..20 {
        sas.reset(&q0).unwrap();
        let (_, mut search) = sas.begin_segment_deferred(&segment, 0.0).unwrap();
        search.advance(&mut sas, 50);
        let mut k = 0;
        while program.sample(k, &mut sample) {
            sas.step(&sample, &mut out);
            search.advance(&mut sas, 50);
            k += 1;
        }
        cycles += search.report().cycles;
    }
    assert_eq!(allocations() - before, 0, "the spread look-ahead allocated");
    assert!(cycles > 20 * 5, "the search was spread ({cycles} cycles)");
}

#[test]
fn non_finite_samples_are_reported_not_panicked() {
    let robot = presets::comau_smart_six();
    let (segment, q_sing) = crossing_segment(0.0);
    let mut sas = Sas::new(robot, JointBounds::symmetric(10.0, 25.0), SasConfig::default()).unwrap();
    let mut out = SasOutput::default();
    let mut sample = Sample::default();
    assert_eq!(sas.step(&sample, &mut out), SasStatus::NotReady);
    let (p0, r0) = segment.pose_at_s(0.0);
    sas.reset(&robot.inverse_near_matrix(&p0, r0.matrix(), &q_sing).unwrap()).unwrap();
    sas.begin_segment(&segment).unwrap();
    segment.sample_at(0.0, &mut sample);
    assert_eq!(sas.step(&sample, &mut out), SasStatus::Nominal);
    let held = out.q;
    for poison in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut bad = sample;
        bad.position.x = poison;
        assert_eq!(sas.step(&bad, &mut out), SasStatus::InvalidSample);
        assert_eq!(out.q, held);
        let mut bad = sample;
        bad.angular_acceleration.z = poison;
        assert_eq!(sas.step(&bad, &mut out), SasStatus::InvalidSample);
        let mut bad = sample;
        bad.s = poison;
        assert_eq!(sas.step(&bad, &mut out), SasStatus::InvalidSample);
    }
    // Unreachable sample: a typed IK failure, joints held.
    let mut far = sample;
    far.position = Vector3::new(5.0, 0.0, 0.0);
    assert!(matches!(sas.step(&far, &mut out), SasStatus::IkFailed(_)));
    assert_eq!(out.q, held);
    assert!(sas.reset(&Joints::repeat(f64::NAN)).is_err());
}

#[test]
fn the_search_object_stays_within_32_kib() {
    // docs/sas.md tells controllers how much memory a deferred look-ahead takes.
    let size = std::mem::size_of::<wristpass::sas::LookaheadSearch>();
    assert!(size <= 32 * 1024, "LookaheadSearch is {size} bytes");
}

#[test]
fn holding_at_a_joint_limit_allocates_nothing() {
    // With preset v4 the paper's turn takes q4 past +210° on this line (tests/joint_limits.rs): every
    // later sample is held at the limit with the typed status. (The default, v6 like v5, turns the other way.)
    let robot = presets::comau_smart_six();
    let q_pose = Joints::new(0.0, -std::f64::consts::FRAC_PI_4, 0.0, 150f64.to_radians(), 0.0, 0.0);
    let (centre, rotation) = robot.forward_matrix(&q_pose);
    let centre = centre + Vector3::new(0.0, 0.0, 0.001);
    let d = Vector3::new(1.0, 1.0, 0.0).normalize();
    let line = Line::new(centre - d * 0.29, centre + d * 0.29).unwrap();
    let segment =
        Segment::new(Path::Line(line), Orientation::constant(rotation), TimeLaw::constant_speed(0.58, 0.4).unwrap())
            .unwrap();
    let mut program = Program::<1>::new(0.002).unwrap();
    program.push(segment).unwrap();
    let (p0, r0) = segment.pose_at_s(0.0);
    let q0 = robot.inverse_near_matrix(&p0, r0.matrix(), &q_pose).unwrap();
    let mut sas = Sas::new(robot, JointBounds::symmetric(10.0, 25.0), SasConfig::fidelity_v4()).unwrap();
    let (mut sample, mut out) = (Sample::default(), SasOutput::default());
    let before = allocations();
    let mut held = 0usize;
    for _ in 0..5 {
        sas.reset(&q0).unwrap();
        sas.begin_segment(&segment).unwrap();
        let mut k = 0;
        while program.sample(k, &mut sample) {
            held += usize::from(matches!(sas.step(&sample, &mut out), SasStatus::OutOfLimits { joint: 4, .. }));
            k += 1;
        }
    }
    assert_eq!(allocations() - before, 0, "the SAS allocated");
    assert!(held > 0, "the limit was reached");
}
