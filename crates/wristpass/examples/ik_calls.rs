//! Calls the IK many times on fixed inputs, for instruction counts (callgrind) and for checking that two
//! builds give the same results bit for bit.
//!
//! * `all N`: [`Robot::inverse_matrix`] on N random regular poses of the ABB IRB 2400 and the KUKA KR 6
//!   (the workload of `benches/kinematics.rs`: every solution has |sin q5| ≥ 0.05, the wrist centre
//!   ≥ 0.05 m from the base axis).
//! * `near N`: [`Robot::inverse_near_matrix`] on the same poses, hinted by the source joints plus a
//!   step of up to 0.01 rad per joint.
//! * `fig10 N`: [`Robot::inverse_near_matrix`] along the Fig. 10 line (Comau Smart SiX, 0.1 mm above a
//!   wrist-singular point), N samples, each hinted by the previous solution.
//! * `checksum N`: both solvers on N random poses of every preset and of the Comau with a tool and a base,
//!   with special q5 (0, ±1e-12, ±1e-9, small), random and far hints, unreachable poses; prints a hash of
//!   every output bit (joints, branch flags, error kinds), and a second hash that also covers the values
//!   the errors report.
//!
//! Each mode prints a hash of its outputs, so the same command on two builds shows whether they agree.
//! Instruction counts: `valgrind --tool=callgrind target/release/examples/ik_calls all 100000`
//! (the set-up is a small part; `callgrind_annotate --inclusive=yes` separates it).

use std::collections::hash_map::DefaultHasher;
use std::hash::Hasher;
use std::hint::black_box;

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use wristpass::kinematics::{presets, IkError, IkSolutions, Joints, Robot};

/// SplitMix64, so that every run uses the same inputs.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// One IK input: the robot's index, the pose as position and rotation matrix, and a hint.
struct Input {
    robot: usize,
    position: Vector3<f64>,
    rotation: Matrix3<f64>,
    near: Joints,
}

fn matrix(pose: &Isometry3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    (pose.translation.vector, *pose.rotation.to_rotation_matrix().matrix())
}

/// Random regular poses (the kinematics bench's workload), `n` in all, alternating the robots.
fn regular(robots: &[Robot], n: usize) -> Vec<Input> {
    let mut rng = Rng(0xB0B);
    let mut solutions = IkSolutions::new();
    let mut v = Vec::with_capacity(n);
    while v.len() < n {
        let r = v.len() % robots.len();
        let robot = &robots[r];
        let limits = robot.limits();
        let q = Joints::from_fn(|i, _| rng.uniform(limits.lower[i], limits.upper[i]));
        let pose = robot.forward(&q);
        let wrist = robot.wrist_center(&q) - robot.parameters().base.translation.vector;
        if robot.inverse(&pose, &mut solutions).is_err()
            || solutions.iter().any(|s| s[4].sin().abs() < 0.05)
            || wrist.x.hypot(wrist.y) < 0.05
        {
            continue;
        }
        let near = q + Joints::from_fn(|_, _| rng.uniform(-0.01, 0.01));
        let (position, rotation) = matrix(&pose);
        v.push(Input { robot: r, position, rotation, near });
    }
    v
}

/// Random poses with special cases, for the checksum.
fn varied(robots: &[Robot], n: usize) -> Vec<Input> {
    const Q5: [f64; 8] = [0.0, 1e-12, -1e-12, 1e-9, -1e-9, 1e-7, 3.0e-4, -2.0e-3];
    let mut rng = Rng(0x5EED);
    let mut solutions = IkSolutions::new();
    let mut v = Vec::with_capacity(n);
    for k in 0..n {
        let r = k % robots.len();
        let robot = &robots[r];
        let mut q = Joints::from_fn(|_, _| rng.uniform(-3.0, 3.0));
        if k % 3 == 0 {
            q[4] = Q5[(k / 3) % Q5.len()];
        }
        if k % 11 == 0 {
            let p = robot.parameters();
            q[2] = -p.l4.atan2(p.l3); // stretched elbow
        }
        let mut pose = robot.forward(&q);
        if k % 13 == 0 {
            // wrist centre (almost) on the base axis
            let w = robot.wrist_center(&q) - robot.parameters().base.translation.vector;
            pose.translation.vector -= Vector3::new(w.x + rng.uniform(-1e-9, 1e-9), w.y, 0.0);
        }
        if k % 17 == 0 {
            pose.translation.vector *= 10.0; // unreachable
        }
        let near = match k % 4 {
            0 => q + Joints::from_fn(|_, _| rng.uniform(-0.01, 0.01)),
            1 => q + Joints::from_fn(|_, _| rng.uniform(-3.2, 3.2)),
            2 => match robot.inverse(&pose, &mut solutions) {
                // halfway to another branch
                Ok(()) => (q + solutions.as_slice()[k % solutions.len()].0) * 0.5,
                Err(_) => q,
            },
            _ => q + Joints::from_fn(|_, _| std::f64::consts::TAU * rng.uniform(-50.0, 50.0).round()),
        };
        let (position, rotation) = matrix(&pose);
        v.push(Input { robot: r, position, rotation, near });
    }
    v
}

/// The Fig. 10 line: `n` samples, constant orientation.
fn fig10(n: usize) -> (Vec<Vector3<f64>>, Matrix3<f64>, Joints) {
    let robot = presets::comau_smart_six();
    let q_sing = Joints::new(0.0, -std::f64::consts::FRAC_PI_4, 0.0, 0.0, 0.0, 0.0);
    let (centre, rotation) = robot.forward_matrix(&q_sing);
    let centre = centre + Vector3::new(0.0, 0.0, 1e-4);
    let d = Vector3::new(0.0, 1.0, 0.0);
    let points = (0..n).map(|k| centre + d * (0.58 * k as f64 / n.max(2).saturating_sub(1) as f64 - 0.29)).collect();
    (points, *rotation.matrix(), q_sing)
}

fn hash_joints(h: &mut DefaultHasher, q: &Joints) {
    for v in q.iter() {
        h.write_u64(v.to_bits());
    }
}

/// The error's kind into `h`, its whole text (with the values it reports) into `detail`.
fn hash_error(h: &mut DefaultHasher, detail: &mut DefaultHasher, e: &IkError) {
    let text = format!("{e:?}");
    h.write(text.split([' ', '{', '(']).next().unwrap_or("").as_bytes());
    detail.write(text.as_bytes());
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map_or("all", String::as_str);
    let n: usize = args.get(2).and_then(|v| v.parse().ok()).unwrap_or(100_000);
    let mut h = DefaultHasher::new();
    let mut detail = DefaultHasher::new();
    let mut solutions = IkSolutions::new();
    let mut failures = 0usize;
    match mode {
        "all" | "near" => {
            let robots = [presets::abb_irb2400_10(), presets::kuka_kr6_r700_sixx()];
            let inputs = regular(&robots, 1000.min(n));
            for k in 0..n {
                let x = &inputs[k % inputs.len()];
                let robot = black_box(&robots[x.robot]);
                if mode == "all" {
                    match robot.inverse_matrix(&x.position, &x.rotation, &mut solutions) {
                        Ok(()) => {
                            for (q, _) in solutions.as_slice() {
                                hash_joints(&mut h, q);
                            }
                        }
                        Err(_) => failures += 1,
                    }
                } else {
                    match robot.inverse_near_matrix(&x.position, &x.rotation, &x.near) {
                        Ok(q) => hash_joints(&mut h, &q),
                        Err(_) => failures += 1,
                    }
                }
            }
        }
        "fig10" => {
            let robot = presets::comau_smart_six();
            let (points, rotation, mut q) = fig10(n);
            for p in &points {
                match black_box(&robot).inverse_near_matrix(p, &rotation, &q) {
                    Ok(next) => {
                        hash_joints(&mut h, &next);
                        q = next;
                    }
                    Err(_) => failures += 1,
                }
            }
        }
        "checksum" => {
            let mut robots: Vec<Robot> = presets::PRESETS.iter().map(|p| (p.build)()).collect();
            let tool = Isometry3::from_parts(
                Translation3::new(0.02, -0.01, 0.15),
                UnitQuaternion::from_euler_angles(0.1, -0.3, 0.7),
            );
            let base = Isometry3::from_parts(
                Translation3::new(0.3, -0.2, 0.45),
                UnitQuaternion::from_euler_angles(0.0, 0.1, 0.4),
            );
            robots.push(presets::comau_smart_six().with_tool(tool).unwrap().with_base(base).unwrap());
            for x in varied(&robots, n) {
                let robot = &robots[x.robot];
                match robot.inverse_matrix(&x.position, &x.rotation, &mut solutions) {
                    Ok(()) => {
                        for (q, b) in solutions.as_slice() {
                            hash_joints(&mut h, q);
                            h.write(&[b.shoulder as u8, b.elbow as u8, b.wrist as u8]);
                        }
                    }
                    Err(e) => {
                        failures += 1;
                        hash_error(&mut h, &mut detail, &e);
                    }
                }
                match robot.inverse_near_matrix(&x.position, &x.rotation, &x.near) {
                    Ok(q) => hash_joints(&mut h, &q),
                    Err(e) => {
                        failures += 1;
                        hash_error(&mut h, &mut detail, &e);
                    }
                }
            }
        }
        other => {
            eprintln!("unknown mode {other:?}: expected all, near, fig10 or checksum");
            std::process::exit(2);
        }
    }
    println!(
        "{mode} {n}: hash {:016x}, {failures} errors (hash with the errors' values {:016x})",
        h.finish(),
        detail.finish()
    );
}
