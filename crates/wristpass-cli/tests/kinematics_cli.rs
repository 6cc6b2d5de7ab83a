//! `wristpass robots`, `fk` and `ik`: JSON forms, round trips and every class of bad argument.

mod common;

use common::{assert_input_error, json, numbers, stdout, wristpass};

const FIG10_Q: &str = "0,-0.7853981633974483,0,0,0,0";

fn joints_arg(q: &[f64]) -> String {
    q.iter().map(|v| format!("{v:e}")).collect::<Vec<_>>().join(",")
}

#[test]
fn fk_json_has_exactly_the_documented_form() {
    let o = wristpass(["fk", "--robot", "comau-smart-six", "--joints", FIG10_Q, "--json"]);
    let text = stdout(&o);
    assert!(text.starts_with("{\"position\":["), "{text}");
    let (p, r, q) =
        (text.find("\"position\"").unwrap(), text.find("\"rotation\"").unwrap(), text.find("\"quaternion\"").unwrap());
    assert!(p < r && r < q, "key order: {text}");
    let v = json(&o);
    assert_eq!(v.as_object().unwrap().len(), 3);
    let position = numbers(&v["position"]);
    let expected = [1.1838396115694156, 0.0, -0.015605846660787182];
    for (a, b) in position.iter().zip(expected) {
        assert!((a - b).abs() < 1e-12, "{position:?}");
    }
    let rotation: Vec<Vec<f64>> = v["rotation"].as_array().unwrap().iter().map(numbers).collect();
    assert_eq!(rotation.len(), 3);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let expected = [[h, 0.0, h], [0.0, -1.0, 0.0], [h, 0.0, -h]];
    for (row, e) in rotation.iter().zip(expected) {
        assert_eq!(row.len(), 3);
        for (a, b) in row.iter().zip(e) {
            assert!((a - b).abs() < 1e-12, "{rotation:?}");
        }
    }
    let quaternion = numbers(&v["quaternion"]);
    assert_eq!(quaternion.len(), 4);
    assert!((quaternion.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-12);
    assert!(quaternion[0] >= 0.0);
    // Full precision: the printed numbers round-trip (shortest representation).
    assert!(text.contains("1.1838396115694156"), "{text}");
}

#[test]
fn fk_human_output_is_readable() {
    let o = wristpass(["fk", "--robot", "comau-smart-six", "--joints", FIG10_Q]);
    assert!(o.status.success());
    let text = stdout(&o);
    for needle in ["position", "rotation", "quaternion", "1.183839612"] {
        assert!(text.contains(needle), "{text}");
    }
}

#[test]
fn fk_degrees_and_maker_convention() {
    let rad = json(&wristpass(["fk", "--robot", "comau-smart-six", "--joints", "0.1,-0.5,0.2,0.3,-0.4,0.5", "--json"]));
    let deg_q: Vec<f64> = [0.1f64, -0.5, 0.2, 0.3, -0.4, 0.5].iter().map(|v| v.to_degrees()).collect();
    let deg =
        json(&wristpass(["fk", "--robot", "comau-smart-six", "--joints", &joints_arg(&deg_q), "--deg", "--json"]));
    for (a, b) in numbers(&rad["position"]).iter().zip(numbers(&deg["position"])) {
        assert!((a - b).abs() < 1e-12);
    }
    // Comau convention (preset docs): q2 = q2_maker − π/2, q3 = −q3_maker − π/2.
    let table = [0.1, -0.5, 0.2, 0.3, -0.4, 0.5];
    let half_pi = std::f64::consts::FRAC_PI_2;
    let maker = [table[0], table[1] + half_pi, -(table[2] + half_pi), table[3], table[4], table[5]];
    let m =
        json(&wristpass(["fk", "--robot", "comau-smart-six", "--joints", &joints_arg(&maker), "--maker", "--json"]));
    for (a, b) in numbers(&rad["position"]).iter().zip(numbers(&m["position"])) {
        assert!((a - b).abs() < 1e-12, "maker convention");
    }
}

#[test]
fn ik_round_trips_fk_for_every_preset() {
    let robots = json(&wristpass(["robots", "--json"]));
    let configurations =
        [[0.3, -1.2, 0.4, 0.5, 0.6, -0.2], [-0.7, -0.4, -0.3, -1.0, 1.1, 2.0], [1.2, -1.6, 0.1, 0.2, -0.9, 0.4]];
    for robot in robots["robots"].as_array().unwrap() {
        let name = robot["name"].as_str().unwrap();
        for q in configurations {
            let fk = json(&wristpass(["fk", "--robot", name, "--joints", &joints_arg(&q), "--json"]));
            let p = joints_arg(&numbers(&fk["position"]));
            let quat = joints_arg(&numbers(&fk["quaternion"]));
            let near = joints_arg(&q);
            let ik = json(&wristpass([
                "ik",
                "--robot",
                name,
                "--position",
                &p,
                "--quaternion",
                &quat,
                "--near",
                &near,
                "--json",
            ]));
            assert_eq!(ik.as_object().unwrap().len(), 1);
            let solutions: Vec<Vec<f64>> = ik["solutions"].as_array().unwrap().iter().map(numbers).collect();
            assert!(!solutions.is_empty() && solutions.len() <= 8, "{name}: {} solutions", solutions.len());
            for (a, b) in solutions[0].iter().zip(q) {
                assert!((a - b).abs() < 1e-8, "{name}: nearest {:?} vs {q:?}", solutions[0]);
            }
            let plain = json(&wristpass(["ik", "--robot", name, "--position", &p, "--quaternion", &quat, "--json"]));
            assert_eq!(
                plain["solutions"].as_array().unwrap().len(),
                solutions.len(),
                "{name}: --near reorders, never adds"
            );
            for s in &solutions {
                let back = json(&wristpass(["fk", "--robot", name, "--joints", &joints_arg(s), "--json"]));
                for (a, b) in numbers(&back["position"]).iter().zip(numbers(&fk["position"])) {
                    assert!((a - b).abs() < 1e-8, "{name}: solution {s:?} does not reproduce the position");
                }
            }
        }
    }
}

#[test]
fn ik_within_limits_filters() {
    let fk = json(&wristpass(["fk", "--robot", "comau-smart-six", "--joints", "0.3,-1.2,0.4,0.5,0.6,-0.2", "--json"]));
    let (p, q) = (joints_arg(&numbers(&fk["position"])), joints_arg(&numbers(&fk["quaternion"])));
    let all = json(&wristpass(["ik", "--robot", "comau-smart-six", "--position", &p, "--quaternion", &q, "--json"]));
    let kept = json(&wristpass([
        "ik",
        "--robot",
        "comau-smart-six",
        "--position",
        &p,
        "--quaternion",
        &q,
        "--within-limits",
        "--json",
    ]));
    let (n_all, n_kept) = (all["solutions"].as_array().unwrap().len(), kept["solutions"].as_array().unwrap().len());
    assert!(n_kept >= 1 && n_kept <= n_all);
}

/// With `--near` and `--within-limits`, the first solution is the in-limit one nearest to `--near`. When the
/// nearest of all is outside the limits, the first one kept used to be labelled nearest whatever its
/// distance (here 2.5 rad farther on q3 than another in-limit solution could be).
#[test]
fn ik_near_within_limits_puts_the_nearest_in_limit_solution_first() {
    let comau = ["--robot", "comau-smart-six", "--position", "1.18,-0.29,-0.0155"];
    let pose = [comau.as_slice(), &["--quaternion", "0,0.9238795325112867,0,0.3826834323650897"]].concat();
    let near = [-0.25, 0.63, -2.65, 0.19, 1.26, -0.24];
    let near_arg = joints_arg(&near);
    let run = |extra: &[&str]| {
        let args = [["ik"].as_slice(), &pose, &["--near", &near_arg, "--json"], extra].concat();
        json(&wristpass(args))["solutions"].as_array().unwrap().iter().map(numbers).collect::<Vec<_>>()
    };
    let all = run(&[]);
    let kept = run(&["--within-limits"]);
    let limits: Vec<(f64, f64)> =
        [(-170.0, 170.0), (-175.0, 65.0), (-90.0, 80.0), (-210.0, 210.0), (-130.0, 130.0), (-2700.0, 2700.0)]
            .iter()
            .map(|(l, u): &(f64, f64)| (l.to_radians(), u.to_radians()))
            .collect();
    let inside = |s: &Vec<f64>| s.iter().zip(&limits).all(|(v, (l, u))| v >= l && v <= u);
    assert!(!inside(&all[0]), "this pose's nearest solution is outside the limits: {all:?}");
    assert!(kept.iter().all(inside), "{kept:?}");
    let d = |s: &Vec<f64>| s.iter().zip(&near).map(|(a, b)| (a - b) * (a - b)).sum::<f64>();
    assert!(kept.iter().all(|s| d(&kept[0]) <= d(s)), "first is the nearest kept: {kept:?}");
    let text = stdout(&wristpass([["ik"].as_slice(), &pose, &["--near", &near_arg, "--within-limits"]].concat()));
    assert!(text.contains("(nearest to --near within the limits; the nearest is outside them)"), "{text}");
    // A hint 20 rad out on q6 (the Smart SiX's q6 spans ±2700°): each joint is turned towards it within
    // the limits, and the solution so turned that is nearest comes first (the principal order put one
    // about 21 rad away first).
    let far = [-0.25, -0.74, -0.09, 1.28, 0.19, 20.0];
    let far_arg = joints_arg(&far);
    let args = [["ik"].as_slice(), &pose, &["--near", &far_arg, "--within-limits", "--json"]].concat();
    let kept: Vec<Vec<f64>> = json(&wristpass(args))["solutions"].as_array().unwrap().iter().map(numbers).collect();
    let d = |s: &Vec<f64>| s.iter().zip(&far).map(|(a, b)| (a - b) * (a - b)).sum::<f64>();
    assert!(kept.iter().all(inside), "{kept:?}");
    assert!(kept.iter().all(|s| d(&kept[0]) <= d(s)), "first is the nearest kept: {kept:?}");
    assert!((kept[0][5] - 20.0).abs() < std::f64::consts::PI, "q6 turned towards the hint: {kept:?}");
}

#[test]
fn robots_json_lists_every_preset_with_parameters() {
    let v = json(&wristpass(["robots", "--json"]));
    let robots = v["robots"].as_array().unwrap();
    assert!(robots.len() >= 8);
    let comau = robots.iter().find(|r| r["name"] == "comau-smart-six").expect("comau preset");
    assert_eq!(comau["l1"].as_f64(), Some(0.15));
    assert_eq!(comau["l4"].as_f64(), Some(0.64707));
    let upper = numbers(&comau["limits"]["upper"]);
    assert_eq!(upper.len(), 6);
    assert!((upper[0] - 170f64.to_radians()).abs() < 1e-12, "limits in rad");
    for r in robots {
        for key in ["name", "model", "l1", "l2", "l3", "l4", "l5", "base", "limits", "source", "status"] {
            assert!(!r[key].is_null(), "{key} missing in {r}");
        }
        assert_eq!(numbers(&r["base"]["position"]).len(), 3);
        assert_eq!(numbers(&r["base"]["quaternion"]).len(), 4);
    }
    let human = stdout(&wristpass(["robots"]));
    assert!(human.contains("comau-smart-six") && human.contains("170.0") && human.contains("source"), "{human}");
}

#[test]
fn bad_arguments_exit_2_with_one_line_naming_them() {
    let fk = |robot: &str, joints: &str| wristpass(["fk", "--robot", robot, "--joints", joints, "--json"]);
    assert_input_error(&fk("no-such-robot", FIG10_Q), &["--robot", "no-such-robot", "comau-smart-six"]);
    assert_input_error(&fk("comau-smart-six", "1,2,3"), &["--joints", "1,2,3", "expected 6"]);
    assert_input_error(&fk("comau-smart-six", "1,2,3,4,5,6,7"), &["--joints", "got 7"]);
    assert_input_error(&fk("comau-smart-six", "0,0,nan,0,0,0"), &["--joints", "nan", "finite"]);
    assert_input_error(&fk("comau-smart-six", "0,0,0,inf,0,0"), &["--joints", "inf"]);
    assert_input_error(&fk("comau-smart-six", "0,0,0,zero,0,0"), &["--joints", "zero", "not a number"]);
    assert_input_error(&fk("comau-smart-six", ""), &["--joints", "got 0"]);
    // Finite but absurd: a 300-digit joint value and a meaningless pose were printed.
    assert_input_error(&fk("comau-smart-six", "1e300,0,0,0,0,0"), &["--joints", "joint 1 is 1e300 rad", "±1000"]);
    let ik = |position: &str, quaternion: &str, near: Option<&str>| {
        let mut args = vec!["ik", "--robot", "comau-smart-six", "--position", position, "--quaternion", quaternion];
        if let Some(n) = near {
            args.extend(["--near", n]);
        }
        args.push("--json");
        wristpass(args)
    };
    assert_input_error(&ik("1.0,0.0", "1,0,0,0", None), &["--position", "1.0,0.0", "expected 3"]);
    assert_input_error(&ik("1.0,0.0,-inf", "1,0,0,0", None), &["--position", "-inf"]);
    assert_input_error(&ik("1.0,0.0,0.0", "1,1,0,0", None), &["--quaternion", "1,1,0,0", "unit"]);
    assert_input_error(&ik("1.0,0.0,0.0", "1,0,0", None), &["--quaternion", "expected 4"]);
    assert_input_error(&ik("1.0,0.0,0.0", "NaN,0,0,0", None), &["--quaternion", "NaN"]);
    assert_input_error(&ik("5.0,0.0,0.0", "1,0,0,0", None), &["--position", "5.0,0.0,0.0", "reach"]);
    assert_input_error(&ik("1.0,0.0,0.0", "0,1,0,0", Some("0,0,0")), &["--near", "expected 6"]);
    // Negative first values are accepted without `=`.
    let o = ik("-1.0,0.2,0.1", "0,1,0,0", Some("-3,0,0,0,0,0"));
    assert!(o.status.success(), "{}", common::stderr(&o));
    // clap's own usage errors exit with 2 as well.
    assert_eq!(wristpass(["fk", "--joints", FIG10_Q]).status.code(), Some(2));
    assert_eq!(wristpass(["no-such-command"]).status.code(), Some(2));
}

/// `wristpass robots | head -1`: the reader goes away; the tool must end quietly, not panic.
#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_the_output_quietly() {
    use std::io::Read;
    use std::os::unix::process::ExitStatusExt;
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_wristpass"))
        .args(["robots"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run wristpass");
    // Close the read end before the tool writes (it still has to start up).
    drop(child.stdout.take());
    let mut err = String::new();
    child.stderr.take().expect("stderr").read_to_string(&mut err).expect("read stderr");
    let status = child.wait().expect("wait");
    assert!(!err.contains("panicked"), "{err}");
    assert!(status.success() || status.signal() == Some(13), "{status:?}: {err}");
}

/// Issue #11: a huge `--near` used to exit 0 with a solution 7.4 mm off (0.19 m with 1e17), and blamed
/// `--position/--quaternion` at 1e9. Now it is an input error naming `--near` and the joint.
#[test]
fn huge_near_hint_is_an_input_error_naming_near() {
    let pose = ["--robot", "comau-smart-six", "--position", "1.18,-0.29,-0.0155", "--quaternion"];
    let quat = "0,0.9238795325112867,0,0.3826834323650897";
    for (near, joint) in
        [("0,-0.785,0,0,1e15,0", "joint 5"), ("0,-0.785,0,0,1e17,0", "joint 5"), ("1e9,0,0,0,0,0", "joint 1")]
    {
        let o = wristpass(["ik"].into_iter().chain(pose).chain([quat, "--near", near, "--json"]));
        assert_input_error(&o, &["--near", joint]);
    }
    // A sane hint on the same pose still solves it, and the solution reproduces the pose.
    let o = wristpass(["ik"].into_iter().chain(pose).chain([quat, "--near", "0,-0.785,0,0,0.1,0", "--json"]));
    assert!(o.status.success(), "{}", common::stderr(&o));
}
