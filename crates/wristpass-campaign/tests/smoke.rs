//! CI smoke test of the campaign on a small deterministic subset: the test-set construction, the strict
//! checker on known-feasible and known-infeasible runs and on hand-made joint sequences, and determinism
//! across thread counts.

use nalgebra::{Rotation3, Vector3};
use wristpass::kinematics::{presets, Joints, Robot};
use wristpass::sas::JointBounds;
use wristpass::trajectory::{Path, Sample};
use wristpass_campaign::campaign::{build_lines, run_campaign, trajectories, CampaignConfig, NoProgress};
use wristpass_campaign::judge::{Failure, Judge};
use wristpass_campaign::run::{CeilingConfig, Method, Runner, RunnerConfig, Trajectory};
use wristpass_campaign::tables::{self, paper};
use wristpass_campaign::testset::{
    centres, directions, lines_for_offset, singular_poses, workspace_filter, Direction, TestLine, TestSetConfig,
};

const T: f64 = 0.002;

fn robot() -> Robot {
    presets::comau_smart_six()
}

#[test]
fn test_set_matches_the_protocol() {
    let robot = robot();
    let cfg = TestSetConfig::default();
    let dirs = directions(&cfg);
    assert_eq!(dirs.len(), 370);
    assert_eq!((dirs[0].elevation_deg, dirs[0].azimuth_deg), (-90.0, 0.0));
    assert_eq!((dirs[369].elevation_deg, dirs[369].azimuth_deg), (90.0, 360.0));
    for d in &dirs {
        assert!((d.unit().norm() - 1.0).abs() < 1e-15);
    }
    let poses = singular_poses(&robot, &cfg);
    assert_eq!(poses.len(), 12);
    // idx = 4·j + i + 1, q2 fastest: pose 2 is (q2, q3) = (−45°, −30°), pose 5 is (−90°, 0°).
    assert!((poses[1].q[1].to_degrees() + 45.0).abs() < 1e-12 && (poses[1].q[2].to_degrees() + 30.0).abs() < 1e-12);
    assert!((poses[4].q[1].to_degrees() + 90.0).abs() < 1e-12 && poses[4].q[2] == 0.0);
    for p in &poses {
        assert_eq!(p.q[4], 0.0);
        assert!(p.tangent.dot(&p.n1).abs() < 1e-12 && p.n2.dot(&p.n1).abs() < 1e-12);
        // The offset centres are d away from the singular point, normal to the singular circle.
        for c in centres(p, 0.005) {
            assert!(((c - p.centre).norm() - 0.005).abs() < 1e-15);
            assert!((c - p.centre).dot(&p.tangent).abs() < 1e-12);
        }
    }
    // Workspace filter at d = 0: the per-pose counts of docs/campaign.md (total 3108, paper 3110).
    let (lines, count) = lines_for_offset(&robot, &cfg, &[], 0.0);
    assert_eq!(count.candidates, 4440);
    assert_eq!(count.per_pose, paper::PROTOTYPE_PER_POSE_D0.to_vec());
    assert_eq!(lines.len(), paper::PROTOTYPE_WORKSPACE_COUNT_D0);
    assert_eq!(count.per_pose[8], 370, "pose 9 keeps the whole star");
    // Every speed gives samples exactly T apart (0.58 m at 0.3 m/s is truncated to 966 samples).
    for speed in [0.1, 0.2, 0.3, 0.4] {
        let (segment, program) = lines[0].program(speed, T).unwrap();
        let n = program.sample_count();
        for k in 1..n {
            let dt = program.sample_instant(k) - program.sample_instant(k - 1);
            assert!((dt - T).abs() < 1e-12, "speed {speed}: sample {k} is {dt} s after the previous one");
        }
        let short = 2.0 * cfg.half_length - segment.path.length();
        assert!((0.0..=speed * T).contains(&short), "speed {speed}: {short} m shorter");
    }
}

/// A line of the test set by pose, offset, centre and direction.
fn line(pose: usize, offset_mm: f64, centre: usize, elevation_deg: f64, azimuth_deg: f64) -> TestLine {
    let robot = robot();
    let cfg = TestSetConfig::default();
    let p = singular_poses(&robot, &cfg)[pose - 1];
    let c = centres(&p, offset_mm * 1e-3)[centre];
    let dir = Direction { index: 0, azimuth_deg, elevation_deg };
    let (start, end) = (c - dir.unit() * cfg.half_length, c + dir.unit() * cfg.half_length);
    let branch = wristpass_campaign::testset::branch_of(&robot, &p.q);
    let q_start =
        workspace_filter(&robot, &cfg, &start, &end, &p.rotation, branch, &p.q).expect("inside the workspace");
    TestLine {
        pose,
        direction: dir,
        offset_mm,
        centre,
        start,
        end,
        via: None,
        rotation: p.rotation,
        q_start,
        q_pose: p.q,
    }
}

#[test]
fn bypass_fails_near_the_singularity_and_a_slow_line_far_from_it_passes() {
    let robot = robot();
    let runner = Runner::new(RunnerConfig::paper(robot, vec![Method::Bypass, Method::Paper])).unwrap();
    // Pose 6 (the paper's Fig. 10 configuration), a horizontal line 1 mm off the singular point at 0.4 m/s.
    let near = Trajectory { line: line(6, 1.0, 2, 0.0, 90.0), speed: 0.4 };
    let records = runner.run(&near);
    let bypass = &records[0];
    assert_eq!(bypass.method, "bypass");
    assert!(!bypass.success && !bypass.bounds_respected, "{bypass:?}");
    assert!(matches!(bypass.failure, Some(Failure::Velocity | Failure::Acceleration)));
    assert!(bypass.peak_velocity_ratio > 1.0 || bypass.peak_acceleration_ratio > 1.0);
    assert!(bypass.path_kept && bypass.max_position_error <= 1e-9 && bypass.max_deviation < 1e-12);
    assert!(records[1].min_abs_q5.unwrap() < 0.01);

    // A slow, short line with the wrist far from singular (q5 = 0.9 rad).
    let q = Joints::new(0.2, -0.9, 0.1, 0.3, 0.9, -0.2);
    let (p, r) = robot.forward_matrix(&q);
    let d = Vector3::new(0.0, 1.0, 0.0);
    let far = TestLine {
        pose: 0,
        direction: Direction { index: 0, azimuth_deg: 90.0, elevation_deg: 0.0 },
        offset_mm: 0.0,
        centre: 0,
        start: p - d * 0.05,
        end: p + d * 0.05,
        via: None,
        rotation: r,
        q_start: robot.inverse_near_matrix(&(p - d * 0.05), r.matrix(), &q).unwrap(),
        q_pose: q,
    };
    for rec in runner.run(&Trajectory { line: far, speed: 0.1 }) {
        assert!(rec.success, "{rec:?}");
        assert_eq!(rec.singularities, 0);
        assert!(rec.peak_velocity_ratio < 0.2 && rec.peak_acceleration_ratio < 0.2);
    }
}

fn sample_for(robot: &Robot, q: &Joints) -> Sample {
    let (position, rotation) = robot.forward_matrix(q);
    Sample { position, rotation, ..Sample::default() }
}

/// Judges q_k = q0 + e_joint · x_k for the given x_k.
fn judge_sequence(joint: usize, x: &[f64]) -> Judge {
    let robot = robot();
    let q0 = Joints::new(0.1, -0.8, 0.2, 0.3, 0.7, 0.1);
    let mut judge = Judge::new(robot, JointBounds::symmetric(10.0, 25.0), T, 0.18);
    for xi in x {
        let mut q = q0;
        q[joint] += xi;
        judge.push(&sample_for(&robot, &q), &q);
    }
    judge
}

#[test]
fn the_checker_catches_exactly_one_violated_bound_and_passes_the_exact_limit() {
    for joint in 0..6 {
        for sign in [1.0, -1.0] {
            // Velocity exactly at ±10 rad/s passes; 1e-6 above is a velocity violation.
            let ok = judge_sequence(joint, &(0..40).map(|k| sign * 10.0 * T * f64::from(k)).collect::<Vec<_>>());
            assert!(ok.success(), "joint {joint}: {:?}", ok.first_failure);
            assert!((ok.checker.peak_velocity_ratio - 1.0).abs() < 1e-9);
            let bad = judge_sequence(
                joint,
                &(0..40).map(|k| sign * 10.0 * (1.0 + 1e-6) * T * f64::from(k)).collect::<Vec<_>>(),
            );
            assert_eq!(bad.first_failure, Some((1, Failure::Velocity)), "joint {joint}");
            assert!(bad.first_path_failure.is_none());
            // Acceleration exactly at ±25 rad/s² from rest passes (velocity stays below 10 rad/s);
            // 1e-6 above is an acceleration violation and nothing else.
            let acc = |a: f64| (0..60).map(|k| sign * 0.5 * a * (T * f64::from(k)).powi(2)).collect::<Vec<_>>();
            let ok = judge_sequence(joint, &acc(25.0));
            assert!(ok.success(), "joint {joint}: {:?}", ok.first_failure);
            assert!((ok.checker.peak_acceleration_ratio - 1.0).abs() < 1e-6);
            let bad = judge_sequence(joint, &acc(25.0 * (1.0 + 1e-6)));
            assert!(
                matches!(bad.first_failure, Some((_, Failure::Acceleration))),
                "joint {joint}: {:?}",
                bad.first_failure
            );
            assert!(bad.checker.peak_velocity_ratio < 1.0);
        }
    }
}

#[test]
fn the_judge_catches_position_and_deviation_errors() {
    let robot = robot();
    let q = Joints::new(0.1, -0.8, 0.2, 0.3, 0.7, 0.1);
    let bounds = JointBounds::symmetric(10.0, 25.0);
    let mut s = sample_for(&robot, &q);
    let mut j = Judge::new(robot, bounds, T, 0.18);
    s.position += Vector3::new(0.0, 0.0, 2e-9);
    j.push(&s, &q);
    assert_eq!(j.first_failure, Some((0, Failure::Position)));
    let mut s = sample_for(&robot, &q);
    let mut j = Judge::new(robot, bounds, T, 0.18);
    s.rotation *= Rotation3::from_axis_angle(&Vector3::x_axis(), 0.18);
    j.push(&s, &q);
    assert!(j.success(), "exactly the maximum deviation passes");
    s.rotation *= Rotation3::from_axis_angle(&Vector3::x_axis(), 1e-6);
    j.push(&s, &q);
    assert_eq!(j.first_failure, Some((1, Failure::Deviation)));
}

#[test]
fn records_do_not_depend_on_the_thread_count() {
    let robot = robot();
    let mut cfg = CampaignConfig::paper(robot, vec![Method::Paper, Method::Bypass, Method::Static]);
    cfg.poses = vec![6, 9];
    cfg.offsets_mm = vec![0.0, 2.0];
    cfg.speeds = vec![0.4];
    cfg.limit_lines = Some(12);
    cfg.threads = 1;
    let one = run_campaign(&cfg, &NoProgress).unwrap();
    cfg.threads = 2;
    let two = run_campaign(&cfg, &NoProgress).unwrap();
    assert_eq!(one.records.len(), 2 * 12 * 3);
    assert_eq!(one.records, two.records);
    assert_eq!(one.workspace, two.workspace);
    assert_eq!(one.workspace[0].per_pose, vec![360, 370]);
    let cells = tables::cells(&one.records);
    assert_eq!(cells.len(), 2);
    let json = tables::table2_json(&cells, &one.workspace, "comau-smart-six", serde_json::json!({}));
    let c0 = &json["cells"][0];
    assert_eq!(c0["offset_mm"], 0.0);
    assert_eq!(c0["speed"], 0.4);
    assert_eq!(c0["total"], 12);
    let rate = c0["successes"].as_f64().unwrap() / 12.0;
    assert!((c0["rate"].as_f64().unwrap() - rate).abs() < 1e-15);
    assert!(c0["bypass"]["total"] == 12 && c0["paper_ntp_percent"] == 92.3);
    // The paper SAS predicted (its look-ahead is on here): the text table reports its prediction errors.
    let text = tables::table2_text(&cells);
    assert!(text.contains("FP/FN paper"), "{text}");
    assert_eq!(text.lines().filter(|l| l.trim_end().ends_with(" 0/0")).count(), 2, "{text}");
    assert_eq!(json["workspace_count"], 730);
}

#[test]
fn bad_settings_are_rejected_with_the_field_named() {
    let mut cfg = CampaignConfig::paper(robot(), vec![Method::Paper]);
    cfg.speeds = vec![0.1, -0.2];
    assert!(run_campaign(&cfg, &NoProgress).unwrap_err().starts_with("speeds"));
    cfg.speeds = vec![0.1];
    cfg.poses = vec![13];
    assert!(run_campaign(&cfg, &NoProgress).unwrap_err().starts_with("poses"));
    assert!(Method::parse("nope").unwrap_err().contains("nope"));
}

#[test]
fn the_arc_test_set_bends_through_the_star_centres() {
    let robot = robot();
    let cfg = TestSetConfig { arc_radius: Some(0.5), ..TestSetConfig::default() };
    let (lines, count) = lines_for_offset(&robot, &cfg, &[9], 0.0);
    assert_eq!(count.candidates, 370);
    assert!(count.inside > 300, "pose 9 keeps most arcs: {}", count.inside);
    for line in lines.iter().step_by(37) {
        let centre = line.via.expect("an arc");
        let segment = line.segment(0.4, cfg.sample_time).unwrap();
        let Path::Arc(arc) = segment.path else { panic!("not an arc") };
        assert!((arc.radius() - 0.5).abs() < 1e-9);
        // 2h = 0.58 m is 725 samples at 0.4 m/s: the arc is not truncated, and its middle is the centre.
        assert!((segment.path.length() - 0.58).abs() < 1e-9);
        assert!((segment.path.point(0.29).position - centre).norm() < 1e-9);
        assert!((segment.path.point(0.29).tangent - line.direction.unit()).norm() < 1e-9);
    }
    let bad = TestSetConfig { arc_radius: Some(0.1), ..TestSetConfig::default() };
    assert!(bad.validate().unwrap_err().contains("arc_radius"));
}

/// The pattern search of the predictive look-ahead rescues a line that no candidate of the list manages
/// (pose 12, 1 mm off, centre 0, direction 235, at 0.4 m/s: found by the campaign), and the ceiling's
/// longer offline search is at least as good.
#[test]
fn the_pattern_search_rescues_a_line_the_candidate_list_does_not() {
    let robot = robot();
    let cfg = TestSetConfig::default();
    let direction = directions(&cfg)[235];
    let test_line = line(12, 1.0, 0, direction.elevation_deg, direction.azimuth_deg);
    let trajectory = Trajectory { line: test_line, speed: 0.4 };
    let run = |refine_runs: usize, ceiling: bool| {
        let mut config = RunnerConfig::paper(robot, vec![Method::Predictive]);
        config.predictive_lookahead.refine_runs = refine_runs;
        if ceiling {
            config.ceiling = Some(CeilingConfig::default());
        }
        Runner::new(config).unwrap().run(&trajectory)
    };
    let list_only = &run(0, false)[0];
    assert!(!list_only.success, "the list alone already manages it: {list_only:?}");
    assert_eq!(list_only.predicted_manageable, Some(false));
    let records = run(48, true);
    let (refined, ceiling) = (&records[0], &records[1]);
    assert!(refined.success && refined.predicted_manageable == Some(true), "{refined:?}");
    assert!(refined.lookahead_candidates > list_only.lookahead_candidates);
    assert!(refined.max_deviation <= 0.18 + 1e-12 && refined.max_position_error <= 1e-9);
    assert_eq!(ceiling.method, "ceiling");
    assert!(ceiling.success, "{ceiling:?}");
}

/// A line that fails at its first samples whatever is done (pose 1, 1 mm off, centre 0, direction 203, at
/// 0.1 m/s): the ceiling fails too, and its record carries the paper SAS's outcome (its peaks, flags and
/// sample count), not empty fields that the tables would count as a near miss with zero peaks.
#[test]
fn a_failed_ceiling_record_carries_the_paper_outcome() {
    let robot = robot();
    let cfg = TestSetConfig::default();
    let direction = directions(&cfg)[203];
    let test_line = line(1, 1.0, 0, direction.elevation_deg, direction.azimuth_deg);
    let trajectory = Trajectory { line: test_line, speed: 0.1 };
    let mut config = RunnerConfig::paper(robot, vec![Method::Paper]);
    config.ceiling = Some(CeilingConfig::default());
    let records = Runner::new(config).unwrap().run(&trajectory);
    let (paper, ceiling) = (&records[0], &records[1]);
    assert_eq!((paper.method, ceiling.method), ("paper", "ceiling"));
    assert!(!paper.success && !ceiling.success, "{paper:?} {ceiling:?}");
    assert!(paper.peak_acceleration_ratio > 1.0 && paper.samples > 0);
    assert_eq!(
        (ceiling.failure, ceiling.failure_sample, ceiling.samples, ceiling.bounds_respected),
        (paper.failure, paper.failure_sample, paper.samples, paper.bounds_respected)
    );
    assert_eq!(ceiling.peak_acceleration_ratio, paper.peak_acceleration_ratio);
    assert_eq!(ceiling.peak_velocity_ratio, paper.peak_velocity_ratio);
}

#[test]
fn streamed_records_are_the_per_trajectory_runs_in_trajectory_order() {
    // The campaign runs one line at all its speeds per job (sharing the detection) and streams the
    // records through a reorder buffer: they must be the records of running every trajectory on its own,
    // in the order of `trajectories`, for any thread count.
    let robot = robot();
    let mut cfg = CampaignConfig::paper(robot, vec![Method::Paper, Method::Bypass, Method::Static]);
    cfg.poses = vec![6, 9];
    cfg.offsets_mm = vec![0.0, 2.0];
    cfg.speeds = vec![0.4, 0.3, 0.2];
    cfg.limit_lines = Some(4);
    let (lines, _) = build_lines(&cfg);
    let (all, _) = trajectories(&cfg, &lines);
    let runner = Runner::new(cfg.runner.clone()).unwrap();
    let want: Vec<_> = all.iter().flat_map(|t| runner.run(t)).collect();
    assert_eq!(want.len(), 2 * 4 * 3 * 3);
    for threads in [1, 2, 3] {
        cfg.threads = threads;
        let got = run_campaign(&cfg, &NoProgress).unwrap();
        assert_eq!(got.records, want, "{threads} threads");
        assert_eq!(got.timing.trajectories, 2 * 4 * 3);
    }
}

/// The tuning's settings that used to pass and then misled: activation speeds without the reference speed
/// (every fit then "too few points"), repeated speeds, γs or poses (their lines weighed twice), a test set
/// sampled at another rate than the SAS.
#[test]
fn tuning_settings_that_mislead_are_refused() {
    use wristpass_campaign::tune::TuneConfig;
    let ok = TuneConfig::paper(presets::comau_smart_six());
    assert_eq!(ok.validate(), Ok(()));
    let cases = [
        (TuneConfig { activation_speeds: vec![0.1, 0.2], ..ok.clone() }, "must include the reference speed 0.4"),
        (TuneConfig { activation_speeds: vec![0.1, 0.4, 0.1], ..ok.clone() }, "0.1 m/s is given twice"),
        (TuneConfig { gammas: vec![0.85, 0.85], ..ok.clone() }, "gammas: 0.85 is given twice"),
        (TuneConfig { poses: vec![3, 1, 3], ..ok.clone() }, "pose 3 is given twice"),
        (
            TuneConfig { testset: TestSetConfig { sample_time: 0.004, ..TestSetConfig::default() }, ..ok.clone() },
            "the test set's 0.004 s differs",
        ),
    ];
    for (cfg, message) in cases {
        let e = cfg.validate().unwrap_err();
        assert!(e.contains(message), "{e}");
    }
}

/// The split of d̄ (eq. 26) keeps d̄(v) ≥ 0 at every tuned speed, above the reference speed too (only the
/// speeds below it were capped).
#[test]
fn the_fitted_d_bar_stays_positive_at_every_speed() {
    use wristpass_campaign::tune::fit_d1;
    let d_bar = |d_ref: f64, d1: f64, v: f64| d_ref + d1 * (v / 0.4 - 1.0);
    // Falling with speed, steeply: the least-squares slope would make d̄(0.8) negative.
    let falling = [(0.4, 0.1), (0.6, 0.0), (0.8, -0.2)];
    let d1 = fit_d1(0.1, &falling, 0.4, &[0.4, 0.6, 0.8]);
    assert!(d_bar(0.1, d1, 0.8) >= -1e-15, "d1 = {d1}");
    assert!((d_bar(0.1, d1, 0.8)).abs() < 1e-12, "the cap binds: d1 = {d1}");
    // Rising with speed below v_ref: d̄(0.1) would be negative.
    let rising = [(0.1, -0.3), (0.2, -0.1), (0.4, 0.1)];
    let d1 = fit_d1(0.1, &rising, 0.4, &[0.1, 0.2, 0.4]);
    assert!(d_bar(0.1, d1, 0.1) >= -1e-15, "d1 = {d1}");
    // A gentle slope is the least-squares one.
    let gentle = [(0.1, 0.07), (0.4, 0.1)];
    assert!((fit_d1(0.1, &gentle, 0.4, &[0.1, 0.4]) - 0.04).abs() < 1e-12);
}
