//! The campaign's SAS runs did not change when they moved to the controller: a deterministic subsample of
//! the test set runs through the low-level sequence the runner used before (kept here as the reference
//! protocol: `reset`, `begin_segment` or `begin_segment_deferred` with a share before the first step and
//! after every step, the prediction patched at the end) and through [`Runner::run_sas`], and every field
//! of every record must be equal.

use wristpass::kinematics::presets;
use wristpass::sas::{LookaheadConfig, Manageability, Sas, SasConfig, SasMode};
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
    if method == Method::PredictiveSpread {
        let Ok((mut prediction, mut search)) = sas.begin_segment_deferred(segment, 0.0) else {
            r.failure = Some(Failure::Ik);
            r.failure_sample = Some(0);
            return r;
        };
        let per_cycle = runner.config().spread_samples_per_cycle;
        search.advance(&mut sas, per_cycle);
        simulate_with(&mut sas, program, &mut k, &mut judge, None, false, |sas| {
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
        simulate(&mut sas, program, &mut k, &mut judge, None, false);
    }
    fill_judge(&mut r, &judge);
    r
}

#[test]
fn campaign_records_through_the_controller_equal_the_low_level_protocol() {
    let robot = presets::comau_smart_six();
    let testset = TestSetConfig::default();
    let mut compared = 0;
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
                for (m, record) in methods.iter().zip(&got) {
                    let template = match m {
                        Method::Paper => &paper,
                        Method::Bypass => &bypass,
                        _ => &predictive,
                    };
                    let want = reference_run_sas(&runner, template, &t, &segment, &program, *m);
                    assert_eq!(record, &want, "{} {}", t.id(), m.name());
                    compared += 1;
                }
            }
        }
    }
    assert_eq!(compared, 2 * 10 * 2 * 4);
}
