//! The campaign's SAS runs did not change when they moved to the controller: a deterministic subsample of
//! the test set runs through the low-level sequence the runner used before (kept here as the reference
//! protocol: `reset`, `begin_segment` or `begin_segment_deferred` with a share before the first step and
//! after every step, the prediction patched at the end) and through [`Runner::run_sas`], and every field
//! of every record must be equal.

use wristpass::kinematics::presets;
use wristpass::sas::{
    detector, DetectorConfig, LookaheadConfig, Manageability, Sas, SasConfig, SasMode, SharedDetection, StarDistance,
};
use wristpass::trajectory::{Program, Segment};

use crate::judge::Failure;
use crate::run::{
    empty_record, fill_judge, fill_prediction, simulate, simulate_with, Method, Runner, RunnerConfig, Trajectory,
};
use crate::testset::{lines_for_offset, subsample, TestSetConfig};

/// The runner's `run_sas` before the controller, verbatim but for the template it is handed.
fn reference_run_sas(
    runner: &Runner,
    template: &Sas,
    t: &Trajectory,
    segment: &Segment,
    program: &Program<1>,
    method: Method,
) -> crate::run::Record {
    let mut r = empty_record(t, method.name());
    let mut sas = template.clone();
    let mut judge = runner.new_judge();
    if sas.reset(&t.line.q_start).is_err() {
        r.failure = Some(Failure::Ik);
        return r;
    }
    let mut k = 0;
    let infeasible;
    if method == Method::PredictiveSpread {
        let Ok((mut prediction, mut search)) = sas.begin_segment_deferred(segment, 0.0) else {
            r.failure = Some(Failure::Ik);
            r.failure_sample = Some(0);
            return r;
        };
        let per_cycle = runner.config().spread_samples_per_cycle;
        search.advance(&mut sas, per_cycle);
        infeasible = simulate_with(&mut sas, program, &mut k, &mut judge, None, false, |sas| {
            search.advance(sas, per_cycle);
        });
        prediction.manageable = search.outcome().unwrap_or(Manageability::NotChecked);
        prediction.lookahead = *search.report();
        prediction.plan = sas.current_plans().first().copied();
        fill_prediction(&mut r, &prediction);
    } else {
        match sas.begin_segment(segment) {
            Ok(prediction) => fill_prediction(&mut r, &prediction),
            Err(_) => {
                r.failure = Some(Failure::Ik);
                r.failure_sample = Some(0);
                return r;
            }
        }
        infeasible = simulate(&mut sas, program, &mut k, &mut judge, None, false);
    }
    fill_judge(&mut r, &judge);
    infeasible.fill(&mut r);
    r
}

#[test]
fn campaign_records_through_the_controller_equal_the_low_level_protocol() {
    let robot = presets::comau_smart_six();
    let testset = TestSetConfig::default();
    let (mut compared, mut with_infeasible, mut paper_plan_kept) = (0, 0, 0);
    for (offset_mm, share) in [(0.0, 500), (2.0, 60)] {
        let methods = vec![Method::Paper, Method::Predictive, Method::PredictiveSpread, Method::Bypass];
        let config = RunnerConfig { spread_samples_per_cycle: share, ..RunnerConfig::paper(robot, methods.clone()) };
        let runner = Runner::new(config.clone()).unwrap();
        let build = |sas: SasConfig, la: LookaheadConfig| {
            Sas::new(robot, config.bounds, sas).unwrap().with_lookahead(la).unwrap()
        };
        let paper = build(config.sas, config.paper_lookahead);
        let predictive = build(config.sas, config.predictive_lookahead);
        let bypass = build(SasConfig { mode: SasMode::Bypass, ..config.sas }, LookaheadConfig::default());
        let (lines, _) = lines_for_offset(&robot, &testset, &[], offset_mm);
        for line in subsample(&lines, Some(10)) {
            for speed in [0.1, 0.4] {
                let t = Trajectory { line, speed };
                let (segment, program) = line.program(speed, config.sas.sample_time).unwrap();
                let got = runner.run(&t);
                // The predictive run that keeps the paper's plan takes the paper run's outcome
                // (`Runner::run_sas_reusing`): it must still equal a run of its own.
                paper_plan_kept += usize::from(
                    got[1].chosen_gamma.is_none()
                        && got[1].theta == got[0].theta
                        && got[1].activation_distance == got[0].activation_distance,
                );
                for (m, record) in methods.iter().zip(&got) {
                    let template = match m {
                        Method::Paper => &paper,
                        Method::Bypass => &bypass,
                        _ => &predictive,
                    };
                    let want = reference_run_sas(&runner, template, &t, &segment, &program, *m);
                    assert_eq!(record, &want, "{} {}", t.id(), m.name());
                    compared += 1;
                    with_infeasible += usize::from(want.bounds_infeasible_samples > 0);
                }
            }
        }
    }
    assert_eq!(compared, 2 * 10 * 2 * 4);
    // The `bounds_infeasible_samples` columns are compared on runs that have some, not only zeros.
    assert!(with_infeasible > 0, "no compared run had a BoundsInfeasible sample");
    assert!(paper_plan_kept > 0, "no predictive run kept the paper's plan: the reused outcome went untested");
}

#[test]
fn one_detection_per_line_gives_the_records_of_detecting_per_run() {
    // `Runner::run_line` shares the detection between speeds (and methods); `Runner::run` detects in
    // every method of every run. Every field of every record must be equal.
    let robot = presets::comau_smart_six();
    let testset = TestSetConfig::default();
    let methods = vec![Method::Paper, Method::Predictive, Method::PredictiveSpread, Method::Bypass, Method::Static];
    let mut config = RunnerConfig { spread_samples_per_cycle: 60, ..RunnerConfig::paper(robot, methods.clone()) };
    config.paper_lookahead.enabled = true;
    let runner = Runner::new(config.clone()).unwrap();
    let speeds = [0.1, 0.2, 0.3, 0.4];
    let (mut compared, mut shared) = (0, 0);
    for offset_mm in [0.0, 5.0] {
        let (lines, _) = lines_for_offset(&robot, &testset, &[], offset_mm);
        for line in subsample(&lines, Some(6)) {
            let got = runner.run_line(&line, &speeds);
            for (speed, records) in speeds.iter().zip(&got) {
                let want = runner.run(&Trajectory { line, speed: *speed });
                assert_eq!(records, &want, "{} m/s", speed);
                compared += want.len();
            }
            // The sharing is real: the 0.1 m/s detection applies to the 0.4 m/s segment, and gives its
            // detection exactly.
            let ts = config.sas.sample_time;
            let (slow, fast) = (line.segment(0.1, ts).unwrap(), line.segment(0.4, ts).unwrap());
            let d = &config.sas.detector;
            let from_slow = SharedDetection::detect(&robot, &slow, &line.q_start, d).unwrap();
            if let Some(reused) = from_slow.for_segment(&robot, &fast, &line.q_start, d) {
                assert_eq!(reused, detector::detect(&robot, &fast, &line.q_start, d).unwrap());
                shared += 1;
            }
            // It does not apply to other start joints, nor with a speed-dependent s*.
            let mut q = line.q_start;
            q[0] += 1e-9;
            assert!(!from_slow.applies_to(&robot, &fast, &q, d));
            let scaled = DetectorConfig { star_distance: StarDistance::SpeedScaled { reference_speed: 0.4 }, ..*d };
            assert!(!from_slow.applies_to(&robot, &slow, &line.q_start, &scaled));
        }
    }
    assert_eq!(compared, 2 * 6 * 4 * methods.len());
    assert_eq!(shared, 2 * 6, "every line's path is the same at 0.1 and 0.4 m/s");
}
