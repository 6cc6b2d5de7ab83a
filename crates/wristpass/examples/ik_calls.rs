//! Calls the IK many times on fixed inputs, for instruction counts (callgrind) and for checking that two
//! builds give the same results bit for bit.
//!
//! * `all N`: [`Robot::inverse_matrix`], N calls over the poses of `benches/kinematics.rs` (64 random
//!   regular poses of the ABB IRB 2400 and 64 of the KUKA KR 6, the same seeds); `rs-opw-all N`: rs-opw's
//!   `inverse` on the same poses.
//! * `near N`: [`Robot::inverse_near_matrix`] on the same poses with the bench's hints (the source joints
//!   plus up to 0.01 rad per joint); `rs-opw-near N`: rs-opw's `inverse_continuing`.
//! * `fig10 N`: [`Robot::inverse_near_matrix`] along the samples of the Fig. 10 line
//!   (`benches/common/fig10.rs`), each hinted by the previous solution, N calls (the line is restarted
//!   from its first sample when it ends, as in `benches/step_latency.rs`).
//! * `checksum N`: both wristpass solvers on N random poses of every preset and of the Comau with a tool and
//!   a base, with special q5 (0, ±1e-12, ±1e-9, small), stretched elbows, wrist centres on the base axis,
//!   unreachable poses, small, large, half-way and many-turn hints.
//!
//! Each mode prints a hash of every output bit (joints, branch flags, error kinds), and a second hash that
//! also covers the values the errors report, so the same command on two builds shows whether they agree.
//! Instruction counts: `valgrind --tool=callgrind target/release/examples/ik_calls all 100000`, then
//! `callgrind_annotate --inclusive=yes` for the solver's own share (the set-up is separate).

use std::collections::hash_map::DefaultHasher;
use std::hash::Hasher;
use std::hint::black_box;

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use rs_opw_kinematics::kinematic_traits::Kinematics;
use rs_opw_kinematics::kinematics_impl::OPWKinematics;
use rs_opw_kinematics::parameters::opw_kinematics::Parameters;
use wristpass::kinematics::{presets, IkError, IkSolutions, Joints, Robot};
use wristpass::trajectory::Sample;

#[path = "../benches/common/fig10.rs"]
mod fig10;
#[path = "../benches/common/ik_workload.rs"]
mod ik_workload;
use ik_workload::{workload, Rng};

/// Poses per robot, as in the kinematics bench.
const POSES: usize = 64;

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
        "all" | "near" | "rs-opw-all" | "rs-opw-near" => {
            let robots = [presets::abb_irb2400_10(), presets::kuka_kr6_r700_sixx()];
            let opw =
                [OPWKinematics::new(Parameters::irb2400_10()), OPWKinematics::new(Parameters::kuka_kr6_r700_sixx())];
            let loads = [workload(&robots[0], 0xB0B, POSES), workload(&robots[1], 0xCAFE, POSES)];
            let inputs: Vec<(usize, usize, Vector3<f64>, Matrix3<f64>)> = (0..2 * POSES)
                .map(|i| {
                    let (r, k) = (i / POSES, i % POSES);
                    let (p, m) = matrix(&loads[r].poses[k]);
                    (r, k, p, m)
                })
                .collect();
            for i in 0..n {
                let (r, k, p, m) = &inputs[i % inputs.len()];
                let (robot, w) = (black_box(&robots[*r]), &loads[*r]);
                match mode {
                    "all" => match robot.inverse_matrix(p, m, &mut solutions) {
                        Ok(()) => {
                            for (q, _) in solutions.as_slice() {
                                hash_joints(&mut h, q);
                            }
                        }
                        Err(_) => failures += 1,
                    },
                    "near" => match robot.inverse_near_matrix(p, m, &w.near_table[*k]) {
                        Ok(q) => hash_joints(&mut h, &q),
                        Err(_) => failures += 1,
                    },
                    "rs-opw-all" => {
                        for q in black_box(&opw[*r]).inverse(&w.poses_glam[*k]) {
                            hash_joints(&mut h, &Joints::from_row_slice(&q));
                        }
                    }
                    _ => {
                        for q in black_box(&opw[*r]).inverse_continuing(&w.poses_glam[*k], &w.near_maker[*k]) {
                            hash_joints(&mut h, &Joints::from_row_slice(&q));
                        }
                    }
                }
            }
        }
        "fig10" => {
            let (sas, _, q0, program) = fig10::setup();
            let robot = *sas.robot();
            let mut samples = Vec::new();
            let mut s = Sample::default();
            while program.sample(samples.len(), &mut s) {
                samples.push(s);
            }
            let mut q = q0;
            for i in 0..n {
                if i % samples.len() == 0 {
                    q = q0;
                }
                let x = &samples[i % samples.len()];
                match black_box(&robot).inverse_near_matrix(&x.position, x.rotation.matrix(), &q) {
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
            eprintln!("unknown mode {other:?}: expected all, near, rs-opw-all, rs-opw-near, fig10 or checksum");
            std::process::exit(2);
        }
    }
    println!(
        "{mode} {n}: hash {:016x}, {failures} errors (hash with the errors' values {:016x})",
        h.finish(),
        detail.finish()
    );
}
