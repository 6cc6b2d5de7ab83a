//! SAS invariants on random lines through and near wrist-singular configurations: the position path is
//! kept at every sample, the orientation deviation never exceeds θ ≤ the configured maximum, and far from
//! singularities the output is the nominal IK exactly.

use nalgebra::{Unit, Vector3};
use proptest::prelude::*;
use wristpass::kinematics::{presets, JointLimits, Joints, Robot};
use wristpass::math::rotation_angle_between;
use wristpass::sas::detector::Detection;
use wristpass::sas::orientation_modifier::rotation_axis_with;
use wristpass::sas::{
    Activation, DeviationCap, GammaSign, JointBounds, LookaheadConfig, Manageability, Plans, Sas, SasConfig, SasOutput,
    SasStatus, StrictChecker,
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
    /// `None`: 0.4 m through the pose at constant speed. `Some((f, a))`: from 0.2 m before the pose, with
    /// the pose at the fraction f of the line, rest to rest (trapezoid, `speed`, a m/s²).
    stop: Option<(f64, f64)>,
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
            stop: None,
        })
}

/// The same lines ending at rest, with the pose between the middle and 90 % of the line
/// (`docs/sas.md`, "A segment that ends at rest").
fn rest_case() -> impl Strategy<Value = Case> {
    (case(), 0.5f64..0.9, 0.8f64..3.0).prop_map(|(mut c, fraction, acceleration)| {
        c.stop = Some((fraction, acceleration));
        c
    })
}

/// The same lines with q4 of the pose drawn within 120°…200° of 0, either way: the wrist turn often
/// reaches the ±210° limit of q4 (`docs/sas.md`, joint position limits).
fn near_q4_limit_case() -> impl Strategy<Value = Case> {
    (case(), prop_oneof![2.1f64..3.5, -3.5f64..-2.1]).prop_map(|(mut c, q4)| {
        c.q_pose[3] = q4;
        c
    })
}

/// Wider and slower near misses than [`case`]: offsets of 5–40 mm in any direction at 0.05–0.3 m/s, where
/// the nominal path often stays within the bounds (the need test's cases, docs/sas.md, "After `v4`").
fn wide_miss_case() -> impl Strategy<Value = Case> {
    (case(), 0.005f64..0.04, (-1.5f64..1.5, 0.0f64..std::f64::consts::TAU), 0.05f64..0.3).prop_map(
        |(mut c, off, (el, az), speed)| {
            c.offset = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin()) * off;
            c.speed = speed;
            c
        },
    )
}

/// [`wide_miss_case`] rest to rest (the s̈ term of the need test's bound).
fn wide_miss_rest_case() -> impl Strategy<Value = Case> {
    (wide_miss_case(), 0.5f64..0.9, 0.3f64..3.0).prop_map(|(mut c, fraction, acceleration)| {
        c.stop = Some((fraction, acceleration));
        c
    })
}

/// How the look-ahead runs.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    /// The paper's SAS, look-ahead at `begin_segment`.
    Paper,
    /// The predictive SAS, look-ahead at `begin_segment`.
    Predictive,
    /// The predictive SAS, look-ahead spread over the cycles, at most this many samples per cycle.
    Spread(usize),
    /// The predictive SAS judging the paper's plan before the nominal run (`LookaheadConfig::paper_first`).
    PaperFirst,
    /// [`Mode::PaperFirst`], spread over the cycles as [`Mode::Spread`].
    SpreadPaperFirst(usize),
}

impl Mode {
    /// The most samples per cycle of a spread look-ahead (`None`: run at once).
    fn slice(self) -> Option<usize> {
        match self {
            Mode::Spread(n) | Mode::SpreadPaperFirst(n) => Some(n),
            _ => None,
        }
    }
}

/// The segment of `c` and the IK of its start nearest the pose.
fn segment_of(c: &Case) -> Option<(Segment, Joints)> {
    let robot = presets::comau_smart_six();
    let (centre, rotation) = robot.forward_matrix(&c.q_pose);
    let centre = centre + c.offset;
    let start = centre - c.direction * 0.2;
    let (line, law) = match c.stop {
        None => (Line::new(start, centre + c.direction * 0.2).ok()?, TimeLaw::constant_speed(0.4, c.speed).ok()?),
        Some((fraction, acceleration)) => {
            let length = 0.2 / fraction;
            (
                Line::new(start, start + c.direction * length).ok()?,
                TimeLaw::trapezoid(length, c.speed, acceleration).ok()?,
            )
        }
    };
    let segment = Segment::new(Path::Line(line), Orientation::constant(rotation), law).ok()?;
    let (p0, r0) = segment.pose_at_s(0.0);
    let q0 = robot.inverse_near_matrix(&p0, r0.matrix(), &c.q_pose).ok()?;
    Some((segment, q0))
}

/// Resets `sas` at the start `q0` of `c`: a line that starts at rest starts from a robot standing at q0
/// (`Sas::reset_at_rest`, as the controller does), and is judged so too.
fn reset(sas: &mut Sas, c: &Case, q0: &Joints) {
    if c.stop.is_some() { sas.reset_at_rest(q0) } else { sas.reset(q0) }.unwrap();
}

fn run_case(c: &Case, mode: Mode) -> Option<(bool, Manageability)> {
    run_case_to_the_end(c, mode).map(|o| (o.feasible, o.manageable))
}

/// What a run showed, and what was predicted of it.
struct Outcome {
    feasible: bool,
    manageable: Manageability,
    /// θ̃ = 0 and θ̃̇ = 0 at the last sample.
    at_rest: bool,
    /// The look-ahead's report: the committed plan ends tilted at the stop.
    ended_tilted: bool,
}

fn run_case_to_the_end(c: &Case, mode: Mode) -> Option<Outcome> {
    let robot = presets::comau_smart_six();
    let (segment, q0) = segment_of(c)?;
    let bounds = JointBounds::symmetric(10.0, 25.0);
    let mut sas = Sas::new(robot, bounds, SasConfig::default()).unwrap();
    if mode != Mode::Paper {
        let paper_first = matches!(mode, Mode::PaperFirst | Mode::SpreadPaperFirst(_));
        sas = sas.with_lookahead(LookaheadConfig { paper_first, ..LookaheadConfig::predictive() }).unwrap();
    }
    reset(&mut sas, c, &q0);
    let (mut manageable, mut search, mut ended_tilted) = if mode.slice().is_some() {
        let (prediction, search) = sas.begin_segment_deferred(&segment, 0.0).ok()?;
        (prediction.manageable, Some(search), false)
    } else {
        let prediction = sas.begin_segment(&segment).ok()?;
        (prediction.manageable, None, prediction.lookahead.ended_tilted)
    };
    // One slice of the spread search after the sample at `s_now`: bounded work, the verdict once over, and
    // a switch away from the followed plan only while neither window has been reached.
    let mut advance = |sas: &mut Sas, s_now: f64| {
        if let (Some(search), Some(slice)) = (search.as_mut(), mode.slice()) {
            let before = search.report().samples_simulated;
            let plans_before = sas.current_plans().clone();
            if let Some(m) = search.advance(sas, slice) {
                manageable = m;
                ended_tilted = search.report().ended_tilted;
            }
            assert!(search.report().samples_simulated - before <= slice, "a slice exceeded its share");
            let plans = sas.current_plans().clone();
            if plans != plans_before {
                let start = |p: &Plans| p.first().map_or(f64::INFINITY, |p| p.s_activate);
                // docs/sas.md: a choice is committed only while the real SAS has reached neither its window
                // nor the window of the plan it follows (the paper's until the first commit).
                assert!(s_now < start(&plans) && s_now < start(&plans_before), "switched inside a window");
            }
        }
    };
    advance(&mut sas, f64::NEG_INFINITY);
    // θ of every plan the SAS has followed (a spread search may commit a new one on the way).
    let plans_theta = |sas: &Sas| sas.current_plans().iter().map(|p| p.theta).fold(0.0, f64::max);
    let mut max_theta = plans_theta(&sas);
    let mut program = Program::<1>::new(0.002).unwrap();
    program.push(segment).unwrap();
    let (mut sample, mut out) = (Sample::default(), SasOutput::default());
    let mut checker = StrictChecker::new(&robot, bounds, 0.002);
    if c.stop.is_some() {
        checker = checker.with_history(q0, q0, 2);
    }
    let mut nominal = q0;
    let mut k = 0;
    while program.sample(k, &mut sample) {
        k += 1;
        let status = sas.step(&sample, &mut out);
        if matches!(status, SasStatus::IkFailed(_)) {
            return None; // the path left the workspace: nothing to check
        }
        if matches!(status, SasStatus::OutOfLimits { .. }) {
            // Held at a position limit: not feasible.
            return Some(Outcome { feasible: false, manageable, at_rest: false, ended_tilted });
        }
        checker.push(&out.q);
        advance(&mut sas, sample.s);
        max_theta = max_theta.max(plans_theta(&sas));
        assert!(max_theta <= 0.18, "θ {max_theta} above the maximum deviation");
        let (p, r) = robot.forward_matrix(&out.q);
        assert!((p - sample.position).norm() <= POSITION_KEPT_M, "position not kept at k = {k}");
        let dev = rotation_angle_between(&sample.rotation, &r);
        assert!(dev <= out.theta.abs() + DEVIATION_SLACK_RAD, "deviation {dev} above θ̃ {}", out.theta);
        // The deviation bound comes first (docs/sas.md): the plan's θ (v1–v3) or the maximum deviation (v4).
        let cap = match SasConfig::default().deviation_cap {
            DeviationCap::Plan => max_theta,
            DeviationCap::MaxDeviation => SasConfig::default().max_deviation,
        };
        assert!(out.theta.abs() <= cap, "θ̃ {} above its cap {}", out.theta, cap);
        // While θ̃ = 0 the output is the nominal branch-continuous IK, bit for bit.
        if status == SasStatus::Nominal {
            nominal = robot.inverse_near_matrix(&sample.position, sample.rotation.matrix(), &nominal).unwrap();
            assert_eq!(out.q, nominal);
        } else {
            nominal = out.q;
        }
    }
    let at_rest = out.theta == 0.0 && out.theta_rate == 0.0;
    Some(Outcome { feasible: checker.feasible(), manageable, at_rest, ended_tilted })
}

/// The prediction never lies either way: manageable ⇒ the run passed the strict checker, unmanageable ⇒
/// it failed.
fn check_prediction(feasible: bool, manageable: Manageability) -> Result<(), TestCaseError> {
    match manageable {
        Manageability::Manageable | Manageability::NoSingularity => {
            prop_assert!(feasible, "predicted manageable, then infeasible")
        }
        Manageability::Unmanageable(u) => prop_assert!(!feasible, "predicted unmanageable ({u:?}), then feasible"),
        Manageability::NotChecked => {}
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn path_kept_deviation_bounded_nominal_when_idle(c in case()) {
        if let Some((feasible, manageable)) = run_case(&c, Mode::Paper) {
            check_prediction(feasible, manageable)?;
        }
    }

    #[test]
    fn predictive_prediction_never_lies(c in case()) {
        for mode in [Mode::Predictive, Mode::PaperFirst] {
            if let Some((feasible, manageable)) = run_case(&c, mode) {
                check_prediction(feasible, manageable)?;
            }
        }
    }

    #[test]
    fn prediction_never_lies_near_the_q4_limit(c in near_q4_limit_case()) {
        for mode in [Mode::Paper, Mode::Predictive] {
            if let Some((feasible, manageable)) = run_case(&c, mode) {
                check_prediction(feasible, manageable)?;
            }
        }
    }

    /// On a segment that ends at rest the look-ahead's `ended_tilted` is the truth both ways: a manageable
    /// plan it does not report tilted ends exactly at rest, one it reports tilted does not.
    #[test]
    fn at_a_stop_the_tilted_end_report_never_lies(c in rest_case()) {
        let modes =
            [Mode::Paper, Mode::Predictive, Mode::PaperFirst, Mode::Spread(300), Mode::SpreadPaperFirst(300)];
        for mode in modes {
            if let Some(o) = run_case_to_the_end(&c, mode) {
                check_prediction(o.feasible, o.manageable)?;
                if o.manageable == Manageability::Manageable {
                    prop_assert_eq!(o.at_rest, !o.ended_tilted, "{:?}: at rest {}, reported tilted {}", mode, o.at_rest, o.ended_tilted);
                }
            }
        }
    }

    #[test]
    fn spread_lookahead_is_bounded_per_cycle_and_never_lies(c in case(), slice in 20usize..800) {
        for mode in [Mode::Spread(slice), Mode::SpreadPaperFirst(slice)] {
            if let Some((feasible, manageable)) = run_case(&c, mode) {
                check_prediction(feasible, manageable)?;
            }
        }
    }
}

/// `begin_segment` of the predictive SAS with the look-ahead `lookahead` on the line of `c`: the verdict,
/// the simulated samples and whether the budget ran out.
fn predictive_plan(c: &Case, bounds: JointBounds, lookahead: LookaheadConfig) -> Option<(Manageability, usize, bool)> {
    let (segment, q0) = segment_of(c)?;
    let mut sas =
        Sas::new(presets::comau_smart_six(), bounds, SasConfig::default()).unwrap().with_lookahead(lookahead).unwrap();
    reset(&mut sas, c, &q0);
    let p = sas.begin_segment(&segment).ok()?;
    Some((p.manageable, p.lookahead.samples_simulated, p.lookahead.budget_exhausted))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// docs/sas.md: the first-feasible search solves the same lines as the least-deviation one (its runs
    /// are a prefix of that search's), with at most as many simulated samples.
    #[test]
    fn first_feasible_solves_what_least_deviation_solves(c in case()) {
        let bounds = JointBounds::symmetric(10.0, 25.0);
        let first = LookaheadConfig { least_deviation: false, ..LookaheadConfig::predictive() };
        let least = LookaheadConfig { least_deviation: true, ..first };
        if let (Some((first, first_samples, first_out)), Some((least, least_samples, least_out))) =
            (predictive_plan(&c, bounds, first), predictive_plan(&c, bounds, least))
        {
            prop_assert!(first_samples <= least_samples, "{first_samples} > {least_samples} samples");
            if !first_out && !least_out {
                prop_assert_eq!(first, least);
            }
        }
    }

    /// docs/sas.md: the order of the nominal run and the paper's plan (`LookaheadConfig::paper_first`)
    /// changes which feasible plan is committed, never the verdict (unless the sample budget runs out).
    #[test]
    fn paper_first_solves_what_nominal_first_solves(
        c in prop_oneof![case(), rest_case()],
        tight in 0.05f64..0.4,
    ) {
        let bounds = JointBounds::symmetric(10.0 * tight, 25.0 * tight);
        let nominal_first = LookaheadConfig { paper_first: false, ..LookaheadConfig::predictive() };
        let paper_first = LookaheadConfig { paper_first: true, ..nominal_first };
        if let (Some((a, _, a_out)), Some((b, _, b_out))) =
            (predictive_plan(&c, bounds, nominal_first), predictive_plan(&c, bounds, paper_first))
        {
            if !a_out && !b_out {
                prop_assert_eq!(a, b);
            }
        }
    }
}

/// `begin_segment` with the need test (`Activation::WhenNeeded`, docs/sas.md, "After `v4`") and without it:
/// whether the test took away the plans the SAS makes without it, and the paper look-ahead's verdict on
/// the run with the test.
fn need_test_outcome(c: &Case) -> Option<(bool, Manageability)> {
    let (segment, q0) = segment_of(c)?;
    let begin = |activation| {
        let config = SasConfig { activation, ..SasConfig::default() };
        let mut sas = Sas::new(presets::comau_smart_six(), JointBounds::symmetric(10.0, 25.0), config).unwrap();
        reset(&mut sas, c, &q0);
        let p = sas.begin_segment(&segment).ok()?;
        Some((sas.current_plans().is_empty(), p.manageable))
    };
    let (unplanned, manageable) = begin(Activation::WhenNeeded { margin: 0.9 })?;
    let (unplanned_always, _) = begin(Activation::Always)?;
    Some((unplanned && !unplanned_always, manageable))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A segment the need test leaves without a plan runs nominal, and the nominal run passes the strict
    /// checker (the look-ahead's verdict, itself checked by the properties above): on constant-speed lines,
    /// on rest-to-rest ones (the s̈ term of the bound), and near the q4 limit (the position limits).
    #[test]
    fn the_need_test_leaves_unplanned_only_segments_the_nominal_path_passes(
        c in prop_oneof![
            3 => wide_miss_case(),
            3 => wide_miss_rest_case(),
            1 => case(),
            1 => rest_case(),
            1 => near_q4_limit_case(),
        ]
    ) {
        if let Some((true, manageable)) = need_test_outcome(&c) {
            prop_assert_eq!(manageable, Manageability::Manageable);
        }
    }
}

/// The plans of `begin_segment` on `robot` with preset `v5`, every segment planned, and the sign of γ by
/// `sign`; the detection they were made from; and the segment.
fn plans_with_sign(c: &Case, robot: Robot, sign: GammaSign) -> Option<(Plans, Detection, Segment)> {
    let (segment, q0) = segment_of(c)?;
    let config = SasConfig { gamma_sign: sign, activation: Activation::Always, ..SasConfig::near_miss_v5() };
    let mut sas = Sas::new(robot, JointBounds::symmetric(10.0, 25.0), config).unwrap();
    reset(&mut sas, c, &q0);
    let prediction = sas.begin_segment(&segment).ok()?;
    Some((sas.current_plans().clone(), prediction.detection, segment))
}

/// The clearance test's march step (m): half the SAS's own, so the clearance is computed independently of it.
const FINER_STEP: f64 = 0.0005;

/// The continuity IK's joints on the path tilted by a constant `theta` about `axis` (tool frame) over
/// [a, b], marched from `q` in `step` (rounded to a whole number of steps over [a, b]), the first tilted
/// pose included; None where the IK fails.
fn tilted_march(
    robot: &Robot,
    segment: &Segment,
    axis: &Unit<Vector3<f64>>,
    theta: f64,
    (a, b): (f64, f64),
    step: f64,
    mut q: Joints,
) -> Option<Vec<Joints>> {
    let n = ((b - a) / step).ceil().max(1.0) as usize;
    let tilt = wristpass::math::axis_angle(axis, theta);
    (0..=n)
        .map(|i| {
            let (p, r) = segment.pose_at_s(a + (b - a) * i as f64 / n as f64);
            q = robot.inverse_near_matrix(&p, &(r.matrix() * tilt.matrix()), &q).ok()?;
            Some(q)
        })
        .collect()
}

/// Smallest |q5| of a tilted path's joints ([`tilted_march`]).
fn clearance(joints: &[Joints]) -> f64 {
    joints.iter().map(|q| q[4].abs()).fold(f64::INFINITY, f64::min)
}

/// Largest wrist turn per step, max(|Δq4|, |Δq6|) (rad), of a tilted path's joints ([`tilted_march`]), from
/// the first tilted pose on.
fn largest_turn(joints: &[Joints]) -> f64 {
    let turn = |w: &[Joints]| (w[1][3] - w[0][3]).abs().max((w[1][5] - w[0][5]).abs());
    joints.windows(2).map(turn).fold(0.0, f64::max)
}

/// A measure of one side's tilted path: the march step (m) and the value of its joints.
type SideMeasure = (f64, fn(&[Joints]) -> f64);

/// The sign rule `rule` against `base` on random lines (wide near misses and the crossings of [`case`]) and
/// a robot without position limits: it must change only the side of the tilt (the same windows and θ, an
/// axis ᵀk̂(±γ)), and `holds(mine, other)` must accept `measure` on [s*, s_d + trail·d_a] of the side it took
/// against the other side. Returns (plans checked, plans whose side differs from `base`'s).
fn compare_sign_rules(
    base: GammaSign,
    rule: GammaSign,
    measure: SideMeasure,
    holds: fn(f64, f64) -> bool,
) -> (usize, usize) {
    use proptest::strategy::ValueTree;
    let robot = presets::comau_smart_six().with_limits(JointLimits::unlimited()).unwrap();
    let config = SasConfig::near_miss_v5();
    let strategy = prop_oneof![3 => wide_miss_case(), 1 => case()];
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut checked, mut differs) = (0, 0);
    for _ in 0..40 {
        let c = strategy.new_tree(&mut runner).unwrap().current();
        let (Some((base_plans, detection, segment)), Some((plans, _, _))) =
            (plans_with_sign(&c, robot, base), plans_with_sign(&c, robot, rule))
        else {
            continue;
        };
        assert_eq!(base_plans.len(), plans.len(), "{c:?}");
        for (a, k) in base_plans.iter().zip(plans.iter()) {
            assert_eq!(
                (a.theta, a.s_activate, a.s_deactivate, a.s_star, a.s_singular),
                (k.theta, k.s_activate, k.s_deactivate, k.s_star, k.s_singular),
                "{c:?}"
            );
            // A plan of one singular point (merged windows keep the first point's axis).
            let Some(x) = detection.iter().find(|x| x.s_star == k.s_star && x.s_singular == k.s_singular) else {
                continue;
            };
            let sides = [config.gamma, -config.gamma].map(|g| rotation_axis_with(&robot, x, g, config.axis));
            let chosen = sides.iter().position(|s| *s == k.axis_tool).expect("the axis is one of the two sides");
            let end = (k.s_deactivate + config.window.trail * k.activation_distance).min(segment.path.length());
            let range = (x.s_star.min(end), end);
            let (step, value) = measure;
            let on = |side: &Unit<Vector3<f64>>| {
                tilted_march(&robot, &segment, side, k.theta, range, step, x.q_star).map(|q| value(&q))
            };
            let (mine, other) = (on(&sides[chosen]), on(&sides[1 - chosen]));
            if let (Some(mine), Some(other)) = (mine, other) {
                assert!(holds(mine, other), "{c:?}: chosen side {mine}, other side {other}");
                checked += 1;
            }
            differs += usize::from(a.axis_tool != k.axis_tool);
        }
    }
    (checked, differs)
}

/// `GammaSign::Clearance` (docs/sas.md, rotation axis, item 5), on random lines (wide near misses and the
/// crossings of [`case`]) and a robot without position limits, where only |q5| decides: it changes only
/// the side of the tilt (the same windows and θ as `AwayFromSingularity`, an axis ᵀk̂(±γ)), and the side
/// it takes keeps at least the smallest |q5| of the other side on [s*, s_d + trail·d_a], recomputed here
/// on a finer march. The cases must include plans where it chooses differently from `away`.
#[test]
fn the_clearance_sign_takes_the_side_with_the_larger_clearance() {
    // The two marches sample differently: a V-shaped minimum can differ by slope × step.
    let larger = |mine: f64, other: f64| mine >= other - 2e-3;
    let (checked, differs) =
        compare_sign_rules(GammaSign::AwayFromSingularity, GammaSign::Clearance, (FINER_STEP, clearance), larger);
    assert!(checked >= 10, "only {checked} plans checked");
    assert!(differs > 0, "the clearance sign never chose differently from `away`: the cases test nothing");
}

/// `GammaSign::WristTurn` (docs/sas.md, "After `v6`"), on the cases of the clearance test: it changes only
/// the side of the tilt (the windows and θ of `Clearance`), and the side it takes has the smaller largest
/// wrist turn per step on [s*, s_d + trail·d_a], recomputed here. The cases must include plans where it
/// chooses differently from `Clearance`.
#[test]
fn the_turn_sign_takes_the_side_with_the_gentler_wrist_turn() {
    let gentler = |mine: f64, other: f64| mine <= other;
    // The rule's own measure in its own steps: the per-step turn depends on the step (a crossing of q5 = 0
    // turns the wrist between two steps).
    let measure = (SasConfig::near_miss_v5().detector.step, largest_turn as fn(&[Joints]) -> f64);
    let (checked, differs) = compare_sign_rules(GammaSign::Clearance, GammaSign::WristTurn, measure, gentler);
    assert!(checked >= 10, "only {checked} plans checked");
    assert!(differs > 0, "the turn sign never chose differently from `clearance`: the cases test nothing");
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

/// A line 2 mm from the singular pose of the Fig. 10 test, at `speed`.
fn near_miss_segment(speed: f64) -> (Segment, Joints) {
    let robot = presets::comau_smart_six();
    let q_sing = Joints::new(0.0, -std::f64::consts::FRAC_PI_4, 0.0, 0.0, 0.0, 0.0);
    let (centre, rotation) = robot.forward_matrix(&q_sing);
    let centre = centre + Vector3::new(0.0, 0.0, 0.002);
    let d = Vector3::new(0.3, 1.0, 0.2).normalize();
    let line = Line::new(centre - d * 0.29, centre + d * 0.29).unwrap();
    let segment = Segment::new(
        Path::Line(line),
        Orientation::constant(rotation),
        TimeLaw::constant_speed(line.length(), speed).unwrap(),
    )
    .unwrap();
    let (p0, r0) = segment.pose_at_s(0.0);
    (segment, robot.inverse_near_matrix(&p0, r0.matrix(), &q_sing).unwrap())
}

fn predictive_sas() -> Sas {
    Sas::new(presets::comau_smart_six(), JointBounds::symmetric(10.0, 25.0), SasConfig::default())
        .unwrap()
        .with_lookahead(LookaheadConfig::predictive())
        .unwrap()
}

#[test]
fn deferred_search_run_at_once_is_begin_segment() {
    for speed in [0.1, 0.25, 0.4] {
        let (segment, q0) = near_miss_segment(speed);
        let mut blocking = predictive_sas();
        blocking.reset(&q0).unwrap();
        let prediction = blocking.begin_segment(&segment).unwrap();
        let mut deferred = predictive_sas();
        deferred.reset(&q0).unwrap();
        let (_, mut search) = deferred.begin_segment_deferred(&segment, 0.0).unwrap();
        let verdict = search.advance(&mut deferred, usize::MAX);
        assert_eq!(verdict, Some(prediction.manageable), "v = {speed}");
        assert_eq!(*search.report(), prediction.lookahead, "v = {speed}");
        assert_eq!(deferred.current_plans(), blocking.current_plans(), "v = {speed}");
        assert_eq!(search.report().cycles, 1);
    }
}

#[test]
fn spread_search_with_enough_lead_time_commits_the_blocking_choice() {
    // At 0.1 m/s the window opens about 2 s into the segment: 100 samples per cycle are plenty.
    let (segment, q0) = near_miss_segment(0.1);
    let mut blocking = predictive_sas();
    blocking.reset(&q0).unwrap();
    let prediction = blocking.begin_segment(&segment).unwrap();
    assert!(prediction.plan.is_some() && prediction.lookahead.samples_simulated > 1000);

    let mut sas = predictive_sas();
    sas.reset(&q0).unwrap();
    let (early, mut search) = sas.begin_segment_deferred(&segment, 0.0).unwrap();
    assert_eq!(early.manageable, Manageability::NotChecked);
    let mut program = Program::<1>::new(0.002).unwrap();
    program.push(segment).unwrap();
    let (mut sample, mut out) = (Sample::default(), SasOutput::default());
    let (mut k, mut verdict, mut decided_at) = (0, None, None);
    while program.sample(k, &mut sample) {
        sas.step(&sample, &mut out);
        k += 1;
        if verdict.is_none() {
            verdict = search.advance(&mut sas, 100);
            decided_at = verdict.map(|_| sample.s);
        }
    }
    assert_eq!(verdict, Some(prediction.manageable));
    assert_eq!(sas.current_plans(), blocking.current_plans());
    assert_eq!(search.report().expired, 0);
    assert!(search.report().cycles > 10, "spread over {} cycles", search.report().cycles);
    let window = blocking.current_plans().first().map_or(f64::INFINITY, |p| p.s_activate);
    assert!(decided_at.unwrap() < window, "decided at s = {decided_at:?}, window at {window}");
}
