//! The controller (`wristpass::Controller`): the same commands as the low-level protocol it replaces
//! (reset, `begin_segment_at` / `begin_segment_deferred` with the grid offset, `step`, `advance`), its
//! predictions, the end of the program, the validation at construction, and no allocation per cycle.

use nalgebra::Vector3;
use wristpass::kinematics::{presets, Joints, Robot};
use wristpass::sas::{
    ClippedWindow, JointBounds, LookaheadConfig, LookaheadSearch, Manageability, Prediction, Sas, SasConfig, SasOutput,
    SasStatus,
};
use wristpass::trajectory::{Line, Orientation, Path, Program, Sample, Segment, TimeLaw};
use wristpass::{Controller, ControllerConfig, ControllerError, ControllerOutput, InitialState, Mode, Status};

#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

const BOUNDS: (f64, f64) = (10.0, 25.0);

fn bounds() -> JointBounds {
    JointBounds::symmetric(BOUNDS.0, BOUNDS.1)
}

fn q_sing() -> Joints {
    Joints::new(0.0, -std::f64::consts::FRAC_PI_4, 0.0, 0.0, 0.0, 0.0)
}

/// Two segments at `speed`: a line through the wrist singularity (offset `offset` m above it), then a
/// line at right angles. 0.29 m at 0.4 m/s is 362.5 periods: the second segment starts between samples.
fn two_segments(speed: f64, offset: f64) -> (Robot, Program<2>) {
    let robot = presets::comau_smart_six();
    let (centre, rotation) = robot.forward_matrix(&q_sing());
    let centre = centre + Vector3::new(0.0, 0.0, offset);
    let d = Vector3::new(0.0, 1.0, 0.0);
    let (a, b) = (centre - d * 0.29, centre);
    let c = b + Vector3::new(-0.1, 0.0, 0.0);
    let first =
        Segment::new(Path::Line(Line::new(a, b).unwrap()), Orientation::constant(rotation), law(0.29, speed)).unwrap();
    let second =
        Segment::new(Path::Line(Line::new(b, c).unwrap()), Orientation::constant(rotation), law(0.1, speed)).unwrap();
    let mut program = Program::<2>::new(0.002).unwrap();
    program.push(first).unwrap();
    program.push(second).unwrap();
    (robot, program)
}

fn law(length: f64, speed: f64) -> TimeLaw {
    TimeLaw::constant_speed(length, speed).unwrap()
}

fn start_joints(robot: &Robot, program: &Program<2>) -> Joints {
    let mut s = Sample::default();
    assert!(program.sample(0, &mut s));
    robot.inverse_near_matrix(&s.position, s.rotation.matrix(), &q_sing()).unwrap()
}

/// The controller's configuration for these tests. They are about the per-cycle protocol, and the junction
/// tests need a window that opens at a segment's first sample: their minimum is narrower than one sample.
/// The default (preset v6, `ClippedWindow::SkipNarrow`) plans such a window at a junction passed at speed
/// but leaves it to the IK at the program's start; clipped windows are planned everywhere here, as in
/// preset v5, so that every segment of these programs has its window.
fn config(mode: Mode, samples_per_cycle: Option<usize>) -> ControllerConfig {
    let base = ControllerConfig::new(mode);
    ControllerConfig { samples_per_cycle, sas: SasConfig { clipped_window: ClippedWindow::Plan, ..base.sas }, ..base }
}

/// The protocol every front end wrote by hand before the controller, kept here as the reference: plan each
/// segment at its first sample on the program's grid (`Program::segment_grid`; the old CLI gave the offset
/// `ceil(start / T)·T − start` instead, whose samples differ from the program's in the last bits), step, and
/// advance a spread search after each step. With `ahead`, a spread look-ahead's
/// later segments are planned as the controller plans them ahead: as if the whole search ran at their first
/// sample (which it did, from the same state, during the segment before).
fn reference_run(
    robot: Robot,
    program: &Program<2>,
    mode: Mode,
    spread: Option<usize>,
    ahead: bool,
) -> (Vec<(SasStatus, SasOutput)>, Vec<Prediction>) {
    let c = config(mode, spread);
    let mut sas =
        Sas::new(robot, bounds(), c.effective_sas()).unwrap().with_lookahead(c.effective_lookahead()).unwrap();
    sas.reset(&start_joints(&robot, program)).unwrap();
    let mut predictions: Vec<Prediction> = Vec::new();
    let mut search: Option<(usize, LookaheadSearch)> = None;
    let (mut sample, mut out) = (Sample::default(), SasOutput::default());
    let mut trace = Vec::new();
    let mut k = 0;
    while program.sample(k, &mut sample) {
        k += 1;
        while predictions.len() <= sample.segment_index {
            let index = predictions.len();
            let segment = program.segments()[index];
            let grid = program.segment_grid(index).unwrap();
            let prediction = match spread.filter(|_| !(ahead && index > 0)) {
                None => sas.begin_segment_on(&segment, &grid, None).unwrap(),
                Some(n) => {
                    let (mut prediction, mut deferred) = sas.begin_segment_deferred_on(&segment, &grid, None).unwrap();
                    search = None;
                    match deferred.advance(&mut sas, n) {
                        Some(m) => prediction.manageable = m,
                        None => search = Some((index, deferred.clone())),
                    }
                    prediction.plan = sas.current_plans().first().copied();
                    prediction.lookahead = *deferred.report();
                    prediction
                }
            };
            predictions.push(prediction);
        }
        let status = sas.step(&sample, &mut out);
        trace.push((status, out));
        if let (Some((index, deferred)), Some(n)) = (search.as_mut(), spread) {
            let verdict = deferred.advance(&mut sas, n);
            let p = &mut predictions[*index];
            p.lookahead = *deferred.report();
            p.plan = sas.current_plans().first().copied();
            if let Some(m) = verdict {
                p.manageable = m;
                search = None;
            }
        }
    }
    (trace, predictions)
}

fn controller_run(
    robot: Robot,
    program: &Program<2>,
    mode: Mode,
    spread: Option<usize>,
) -> (Vec<(SasStatus, SasOutput)>, Vec<Prediction>) {
    let q0 = start_joints(&robot, program);
    let mut controller =
        Controller::new(robot, bounds(), config(mode, spread), program.clone(), InitialState::Joints(q0)).unwrap();
    let mut out = ControllerOutput::default();
    let mut trace = Vec::new();
    loop {
        let status = match controller.update(&mut out) {
            Ok(Status::Finished) => break,
            Ok(Status::Nominal) => SasStatus::Nominal,
            Ok(Status::Active) => SasStatus::Active,
            Ok(Status::BoundsInfeasible) => SasStatus::BoundsInfeasible,
            Err(ControllerError::IkFailed { error, .. }) => SasStatus::IkFailed(error),
            Err(ControllerError::OutOfLimits { joint, value, lower, upper, .. }) => {
                SasStatus::OutOfLimits { joint, value, lower, upper }
            }
            Err(e) => panic!("{e}"),
        };
        assert_eq!(out.k + 1, controller.sample_index());
        trace.push((status, out.command));
    }
    let predictions = (0..2).map(|i| controller.prediction(i).unwrap().clone()).collect();
    (trace, predictions)
}

#[test]
fn the_controller_commands_what_the_low_level_protocol_commands() {
    for (speed, offset) in [(0.4, 1e-4), (0.25, 0.0), (0.1, 2e-3)] {
        let (robot, program) = two_segments(speed, offset);
        assert!(program.first_sample_offset(1).unwrap() > 0.0 || speed != 0.4);
        for (mode, spread) in [
            (Mode::Paper, None),
            (Mode::Predictive, None),
            (Mode::Predictive, Some(100)),
            (Mode::Predictive, Some(5000)),
            (Mode::Paper, Some(50)),
            (Mode::Bypass, None),
        ] {
            let (want, want_pred) = reference_run(robot, &program, mode, spread, true);
            let (got, got_pred) = controller_run(robot, &program, mode, spread);
            let case = format!("v = {speed}, offset = {offset}, {mode:?}, spread {spread:?}");
            assert_eq!(got.len(), want.len(), "{case}");
            for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                assert_eq!(g, w, "{case}: sample {k}");
            }
            // A segment planned ahead has its search spread over the cycles of the segment before.
            let mut want_pred = want_pred;
            if spread.is_some() {
                want_pred[1].lookahead.cycles = got_pred[1].lookahead.cycles;
            }
            assert_eq!(got_pred, want_pred, "{case}");
        }
    }
}

#[test]
fn a_spread_lookahead_ends_with_the_verdict_of_the_blocking_one() {
    // At 0.1 m/s the first window opens about 2 s in: 50 samples per cycle finish the search before it.
    let (robot, program) = two_segments(0.1, 1e-4);
    let (_, blocking) = controller_run(robot, &program, Mode::Predictive, None);
    let (_, spread) = controller_run(robot, &program, Mode::Predictive, Some(50));
    assert_ne!(blocking[0].manageable, Manageability::NotChecked);
    assert_eq!(spread[0].manageable, blocking[0].manageable);
    assert_eq!(spread[0].plan, blocking[0].plan);
    assert!(spread[0].lookahead.cycles > 10, "{} cycles", spread[0].lookahead.cycles);
    assert_eq!(blocking[0].lookahead.cycles, 1);
}

#[test]
fn after_the_last_sample_the_controller_holds_the_final_joints() {
    let (robot, program) = two_segments(0.4, 1e-4);
    let q0 = start_joints(&robot, &program);
    let mut c =
        Controller::new(robot, bounds(), ControllerConfig::default(), program.clone(), InitialState::Joints(q0))
            .unwrap();
    let mut out = ControllerOutput::default();
    let mut cycles = 0;
    while c.update(&mut out).unwrap() != Status::Finished {
        cycles += 1;
    }
    assert_eq!(cycles, program.sample_count());
    assert!(c.is_finished());
    let last = out.command.q;
    for _ in 0..3 {
        assert_eq!(c.update(&mut out).unwrap(), Status::Finished);
        assert_eq!(out.command.q, last);
        assert_eq!(out.command.qd, Joints::zeros());
    }
    // Two holds in a row: the second backward difference is zero too.
    assert_eq!(out.command.qdd, Joints::zeros());
}

#[test]
fn the_start_pose_with_a_configuration_hint_gives_the_same_run_as_its_joints() {
    let (robot, program) = two_segments(0.4, 1e-4);
    let q0 = start_joints(&robot, &program);
    let run = |initial| {
        let mut c = Controller::new(robot, bounds(), ControllerConfig::default(), program.clone(), initial).unwrap();
        let mut out = ControllerOutput::default();
        let mut qs = Vec::new();
        while c.update(&mut out).unwrap() != Status::Finished {
            qs.push(out.command.q);
        }
        qs
    };
    assert_eq!(run(InitialState::AtStartNear(q_sing())), run(InitialState::Joints(q0)));
}

#[test]
fn bad_settings_and_initial_states_are_named_errors() {
    let (robot, program) = two_segments(0.4, 1e-4);
    let q0 = start_joints(&robot, &program);
    let new = |config: ControllerConfig, program: Program<2>, initial| {
        Controller::new(robot, bounds(), config, program, initial).map(|_| ())
    };
    let ok = ControllerConfig::default();
    assert_eq!(new(ok, program.clone(), InitialState::Joints(q0)), Ok(()));
    assert_eq!(
        new(ok, Program::<2>::new(0.002).unwrap(), InitialState::Joints(q0)),
        Err(ControllerError::EmptyProgram)
    );
    let slow = ControllerConfig { sas: SasConfig { sample_time: 0.004, ..SasConfig::default() }, ..ok };
    assert_eq!(
        new(slow, program.clone(), InitialState::Joints(q0)),
        Err(ControllerError::SampleTimeMismatch { program: 0.002, sas: 0.004 })
    );
    let zero_share = ControllerConfig { samples_per_cycle: Some(0), ..ok };
    let e = new(zero_share, program.clone(), InitialState::Joints(q0)).unwrap_err();
    assert!(e.to_string().contains("samples_per_cycle"), "{e}");
    let bad_lookahead = ControllerConfig { lookahead: LookaheadConfig { max_samples: 0, ..ok.lookahead }, ..ok };
    let e = new(bad_lookahead, program.clone(), InitialState::Joints(q0)).unwrap_err();
    assert!(e.to_string().contains("lookahead.max_samples"), "{e}");
    let mut nan = q0;
    nan[3] = f64::NAN;
    assert_eq!(new(ok, program.clone(), InitialState::Joints(nan)), Err(ControllerError::NonFiniteInitialJoints));
    assert_eq!(new(ok, program.clone(), InitialState::AtStartNear(nan)), Err(ControllerError::NonFiniteInitialJoints));
    let mut moved = q0;
    moved[0] += 1e-3;
    match new(ok, program.clone(), InitialState::Joints(moved)) {
        Err(ControllerError::InitialPoseMismatch { position_gap, .. }) => assert!(position_gap > 1e-4),
        other => panic!("{other:?}"),
    }
    let bad_bounds = JointBounds::symmetric(-1.0, 25.0);
    assert!(matches!(
        Controller::new(robot, bad_bounds, ok, program.clone(), InitialState::Joints(q0)),
        Err(ControllerError::Config(_))
    ));
}

/// A short line from the wrist-singular pose, then a second segment that runs 5 m away: out of reach.
fn out_of_reach() -> (Robot, Program<2>) {
    let robot = presets::comau_smart_six();
    let (centre, rotation) = robot.forward_matrix(&q_sing());
    let b = centre + Vector3::new(0.0, 0.1, 0.0);
    let c = b + Vector3::new(5.0, 0.0, 0.0);
    let mut program = Program::<2>::new(0.002).unwrap();
    let first = Segment::new(Path::Line(Line::new(centre, b).unwrap()), Orientation::constant(rotation), law(0.1, 0.4));
    let second = Segment::new(Path::Line(Line::new(b, c).unwrap()), Orientation::constant(rotation), law(5.0, 0.4));
    program.push(first.unwrap()).unwrap();
    program.push(second.unwrap()).unwrap();
    (robot, program)
}

#[test]
fn a_segment_out_of_reach_stops_the_controller_with_its_index() {
    let (robot, program) = out_of_reach();
    let mut controller =
        Controller::new(robot, bounds(), ControllerConfig::default(), program, InitialState::AtStartNear(q_sing()))
            .unwrap();
    let mut out = ControllerOutput::default();
    let error = loop {
        match controller.update(&mut out) {
            Ok(Status::Finished) => panic!("the program cannot finish"),
            Ok(_) => {}
            Err(e) => break e,
        }
    };
    assert!(matches!(error, ControllerError::Segment { index: 1, .. }), "{error}");
    let held = out.command.q;
    assert_eq!(controller.update(&mut out), Err(error));
    assert_eq!(out.command.q, held);
}

/// The same program with a spread look-ahead: planning the second segment ahead fails (its detection
/// leaves the workspace) and is not tried again; the segment is then planned at its first sample, and that
/// cycle, which stops the controller, says so and already holds the joints.
#[test]
fn a_segment_that_cannot_be_planned_ahead_is_tried_once() {
    let (robot, program) = out_of_reach();
    let config = config(Mode::Predictive, Some(10));
    let mut controller =
        Controller::new(robot, bounds(), config, program, InitialState::AtStartNear(q_sing())).unwrap();
    let mut out = ControllerOutput::default();
    let mut planned = Vec::new();
    let error = loop {
        let result = controller.update(&mut out);
        if out.planned_segment {
            planned.push(out.k);
        }
        match result {
            Ok(Status::Finished) => panic!("the program cannot finish"),
            Ok(_) => {}
            Err(e) => break e,
        }
    };
    assert!(matches!(error, ControllerError::Segment { index: 1, .. }), "{error}");
    // Once ahead (it fails), once at the segment's first sample (it fails and stops the controller).
    assert_eq!(planned.len(), 2, "planned in cycles {planned:?}");
    assert!(out.planned_segment && !out.lookahead_running && out.lookahead_samples == 0);
    let held = out.command;
    assert_eq!(held.qd, wristpass::kinematics::Joints::zeros(), "the failing cycle holds the joints");
    assert_eq!(controller.update(&mut out), Err(error));
    assert_eq!(out.command.q, held.q);
}

#[test]
fn update_allocates_nothing() {
    for (mode, spread) in [(Mode::Paper, None), (Mode::Predictive, Some(300)), (Mode::Bypass, None)] {
        let (robot, program) = two_segments(0.4, 1e-4);
        let q0 = start_joints(&robot, &program);
        let mut controller =
            Controller::new(robot, bounds(), config(mode, spread), program, InitialState::Joints(q0)).unwrap();
        let mut out = ControllerOutput::default();
        let before = allocations();
        let mut cycles = 0usize;
        // Through both segments (the second is planned inside `update`) and past the end.
        while cycles < 2000 {
            let _ = controller.update(&mut out);
            cycles += 1;
        }
        assert_eq!(allocations(), before, "{mode:?}");
        assert!(controller.is_finished());
    }
}

/// A line at right angles ending `before` m ahead of a wrist-singular point, then the line through it.
fn window_at_the_junction(speed: f64, before: f64) -> (Robot, Program<2>) {
    approach_then_singular(speed, before, 0.15)
}

/// [`window_at_the_junction`] with a first line `approach` m long.
fn approach_then_singular(speed: f64, before: f64, approach: f64) -> (Robot, Program<2>) {
    let robot = presets::comau_smart_six();
    let (centre, rotation) = robot.forward_matrix(&q_sing());
    let centre = centre + Vector3::new(0.0, 0.0, 1e-4);
    let d = Vector3::new(0.0, 1.0, 0.0);
    let b = centre - d * before;
    let (a, c) = (b + Vector3::new(0.0, 0.0, -approach), centre + d * 0.25);
    let first =
        Segment::new(Path::Line(Line::new(a, b).unwrap()), Orientation::constant(rotation), law(approach, speed))
            .unwrap();
    let second =
        Segment::new(Path::Line(Line::new(b, c).unwrap()), Orientation::constant(rotation), law(before + 0.25, speed))
            .unwrap();
    let mut program = Program::<2>::new(0.002).unwrap();
    program.push(first).unwrap();
    program.push(second).unwrap();
    (robot, program)
}

#[test]
fn a_spread_lookahead_plans_the_next_segment_ahead_and_commits_at_the_junction() {
    // 6 cm before the singular point at 0.4 m/s: the second segment's window opens at its first sample.
    let (robot, program) = window_at_the_junction(0.4, 0.06);
    let share = 150;
    // What planning ahead must give: the second segment planned with the whole search at its first sample.
    let (blocking, blocking_pred) = reference_run(robot, &program, Mode::Predictive, Some(share), true);
    let window = blocking_pred[1].plan.expect("the second segment has a singular point");
    assert_eq!(window.s_activate, 0.0, "the window must open at the second segment's first sample");
    // The protocol without planning ahead loses the search: it starts at the junction, the SAS enters the
    // window at once, and only the paper's plan is judged.
    let (_, protocol_pred) = reference_run(robot, &program, Mode::Predictive, Some(share), false);
    let tried = blocking_pred[1].lookahead.candidates_tried;
    assert!(protocol_pred[1].lookahead.candidates_tried < tried, "{:?}", protocol_pred[1].lookahead);

    let q0 = start_joints(&robot, &program);
    let config = config(Mode::Predictive, Some(share));
    let mut controller = Controller::new(robot, bounds(), config, program.clone(), InitialState::Joints(q0)).unwrap();
    let mut out = ControllerOutput::default();
    let mut trace = Vec::new();
    let mut junction = None;
    while !matches!(controller.update(&mut out), Ok(Status::Finished)) {
        if out.started_segment && out.sample.segment_index == 1 {
            junction = Some(out.k);
            // Planned ahead: the whole search ran during the first segment; its verdict and plan are there
            // in the junction cycle, before the segment's first sample was stepped.
            let p = controller.prediction(1).unwrap();
            assert!(p.lookahead.cycles > 1, "{:?}", p.lookahead);
            assert!(!out.lookahead_running);
            assert_eq!(p.plan, blocking_pred[1].plan);
            assert_eq!(p.manageable, blocking_pred[1].manageable);
        }
        trace.push(out.command);
    }
    assert!(junction.is_some());
    let p = controller.prediction(1).unwrap();
    assert_eq!(p.lookahead.candidates_tried, tried);
    assert_eq!(p.lookahead.expired, 0);
    assert_eq!(p.lookahead.chosen, blocking_pred[1].lookahead.chosen);
    // The controller commands what that reference commands, sample for sample.
    assert_eq!(p.manageable, blocking_pred[1].manageable);
    assert_eq!(trace.len(), blocking.len());
    for (k, (g, (_, w))) in trace.iter().zip(&blocking).enumerate() {
        assert_eq!(g, w, "sample {k}");
    }
}

/// The spread look-ahead's budget holds in every cycle: at most `samples_per_cycle` simulated samples per
/// `update` (`ControllerOutput::lookahead_samples`), the cycles that start a segment included: there the
/// slice before the step and the one after it share the cycle's budget. The programs have searches still
/// under way when the next segment starts, and the reported samples add up to the searches' reports.
#[test]
fn no_cycle_simulates_more_than_its_share() {
    let share = 10;
    // The last two: a short first line, so that the second one's search is still under way at the junction.
    let programs =
        [two_segments(0.4, 1e-4), approach_then_singular(0.4, 0.1, 0.03), approach_then_singular(0.2, 0.2, 0.02)];
    let mut shared_starts = 0;
    for (robot, program) in programs {
        let q0 = start_joints(&robot, &program);
        let config = config(Mode::Predictive, Some(share));
        let mut controller =
            Controller::new(robot, bounds(), config, program.clone(), InitialState::Joints(q0)).unwrap();
        // What the construction's planning of the first segment simulated (before any cycle).
        let at_construction = controller.prediction(0).unwrap().lookahead.samples_simulated;
        let mut out = ControllerOutput::default();
        let (mut total, mut full_cycles) = (0, 0);
        while !matches!(controller.update(&mut out), Ok(Status::Finished)) {
            assert!(
                out.lookahead_samples <= share,
                "cycle {}: {} samples, share {share}",
                out.k,
                out.lookahead_samples
            );
            total += out.lookahead_samples;
            full_cycles += usize::from(out.lookahead_samples == share);
            shared_starts += usize::from(out.started_segment && out.lookahead_samples > 0);
        }
        assert!(full_cycles > 10, "the budget is used: {full_cycles} full cycles");
        // Every search sample is counted in some cycle; the steps planning ahead come on top.
        let searched: usize = (0..2).map(|i| controller.prediction(i).unwrap().lookahead.samples_simulated).sum();
        assert!(total >= searched - at_construction, "{total} counted, {searched} searched");
    }
    assert!(shared_starts > 0, "no segment started with a search under way in its cycle");
}

/// The detector's march and the paper's plan of a segment are a cycle's whole planning work: a cycle that
/// runs them (at the junction planned ahead, or at a segment's first sample) simulates no look-ahead sample,
/// so the cycle costs the larger of the detection and the share, not their sum.
#[test]
fn a_cycle_that_plans_a_segment_simulates_nothing() {
    // Share 10: the second segment is planned ahead. Share 1: the first segment's search is still under way at
    // the junction, so the second is planned at its first sample.
    let programs = [
        (two_segments(0.4, 1e-4), 10),
        (approach_then_singular(0.4, 0.1, 0.03), 10),
        (approach_then_singular(0.2, 0.2, 0.02), 10),
        (two_segments(0.4, 1e-4), 1),
    ];
    let (mut ahead, mut at_start, mut adopted) = (0, 0, 0);
    for ((robot, program), share) in programs {
        let q0 = start_joints(&robot, &program);
        let mut controller =
            Controller::new(robot, bounds(), config(Mode::Predictive, Some(share)), program, InitialState::Joints(q0))
                .unwrap();
        let mut out = ControllerOutput::default();
        let mut planned_cycles = 0;
        while !matches!(controller.update(&mut out), Ok(Status::Finished)) {
            if out.planned_segment {
                assert_eq!(out.lookahead_samples, 0, "cycle {} planned a segment and simulated samples", out.k);
                planned_cycles += 1;
            }
            ahead += usize::from(out.planned_segment && !out.started_segment);
            at_start += usize::from(out.planned_segment && out.started_segment);
            adopted += usize::from(out.started_segment && !out.planned_segment);
        }
        // Each program has two segments: the second is planned once, ahead or at its first sample.
        assert_eq!(planned_cycles, 1, "the second segment is planned in exactly one cycle");
        assert!(controller.prediction(1).is_some_and(|p| p.lookahead.samples_simulated > 0));
    }
    assert!(
        ahead > 0 && adopted > 0 && at_start > 0,
        "planned ahead {ahead}, adopted {adopted}, at the start {at_start}"
    );
    // Without a spread look-ahead the cycle of a segment's first sample plans it.
    let (robot, program) = two_segments(0.4, 1e-4);
    let q0 = start_joints(&robot, &program);
    let mut controller =
        Controller::new(robot, bounds(), config(Mode::Predictive, None), program, InitialState::Joints(q0)).unwrap();
    let mut out = ControllerOutput::default();
    let mut planned = 0;
    while !matches!(controller.update(&mut out), Ok(Status::Finished)) {
        planned += usize::from(out.planned_segment);
        assert_eq!(out.planned_segment, out.started_segment, "cycle {}", out.k);
        assert_eq!(out.lookahead_samples, 0);
    }
    assert_eq!(planned, 1);
}

/// θ of eq. 24 goes negative for θ̄ < θ̄0 above v_ref. With the plan's θ as the deviation cap (presets
/// v1–v3) that was an empty cap interval, and `f64::clamp` panicked in the per-sample step; θ is floored
/// at 0 now (no tilt), and the step's clamp cannot panic.
#[test]
fn a_negative_theta_from_the_law_plans_no_tilt_and_never_panics() {
    let (robot, program) = two_segments(0.8, 1e-4);
    let mut sas = SasConfig::preset("v3").unwrap();
    sas.theta_law = wristpass::sas::ThetaLaw { a: 0.0, b: 0.0, c: 1.6, theta0: 0.1, reference_speed: 0.4 };
    assert_eq!(sas.validate(), Ok(()));
    for mode in [Mode::Paper, Mode::Predictive] {
        let base = ControllerConfig::new(mode);
        let config = ControllerConfig { sas: SasConfig { mode: base.sas.mode, ..sas }, ..base };
        let q0 = start_joints(&robot, &program);
        let mut controller =
            Controller::new(robot, bounds(), config, program.clone(), InitialState::Joints(q0)).unwrap();
        let mut out = ControllerOutput::default();
        while !matches!(controller.update(&mut out), Ok(Status::Finished)) {}
        let plan = controller.prediction(0).unwrap().plan;
        assert!(plan.is_none_or(|p| p.theta >= 0.0), "{mode:?}: {plan:?}");
    }
}
