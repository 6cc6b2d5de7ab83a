//! Kinematics benchmarks: wristpass vs `rs-opw-kinematics` 3.0.0, side by side on the same poses.
//!
//! For each robot, one group per operation (FK, IK all solutions, continuity IK, Jacobian), each with the
//! wristpass and the rs-opw variants. Every iteration runs the operation on a fixed set of [`POSES`] random,
//! regular (away from singularities) configurations, so criterion's time per iteration is for
//! [`POSES`] calls (throughput is reported per call).
//!
//! Each solver gets its native input: Table-I joints / nalgebra isometries for wristpass, the manufacturer's
//! joints / glam poses for rs-opw, all converted before timing.
//!
//! Run: `cargo bench -p wristpass --bench kinematics -- --warm-up-time 1 --measurement-time 3`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::Isometry3;
use rs_opw_kinematics::glam::{DQuat, DVec3};
use rs_opw_kinematics::jacobian::Jacobian;
use rs_opw_kinematics::kinematic_traits::{Kinematics, Pose};
use rs_opw_kinematics::kinematics_impl::OPWKinematics;
use rs_opw_kinematics::parameters::opw_kinematics::Parameters;
use wristpass::kinematics::{presets, IkSolutions, Joints, Robot};
use wristpass::math::wrap_to_pi;

/// Poses per benchmark iteration.
const POSES: usize = 64;
/// Poses are regular: every IK solution has |sin q5| at least this ...
const MIN_SIN_Q5: f64 = 0.05;
/// ... and the source joints' q5 too (m: wrist centre at least this far from the base axis).
const MIN_WRIST_RADIUS_M: f64 = 0.05;
/// Continuity benchmarks: the previous joints are the source joints plus a step of this size (rad).
const CONTINUITY_STEP_RAD: f64 = 0.01;
/// rs-opw's numerical Jacobian step (rad), the value of its examples.
const RS_OPW_JACOBIAN_STEP: f64 = 1e-6;

/// SplitMix64, so that every run benchmarks the same poses.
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

/// The same configurations and poses in both libraries' native types.
struct Workload {
    q_table: Vec<Joints>,
    q_maker: Vec<[f64; 6]>,
    near_table: Vec<Joints>,
    near_maker: Vec<[f64; 6]>,
    poses: Vec<Isometry3<f64>>,
    poses_glam: Vec<Pose>,
}

fn to_glam(pose: &Isometry3<f64>) -> Pose {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    Pose::from_parts(DVec3::new(t.x, t.y, t.z), DQuat::from_xyzw(q.i, q.j, q.k, q.w))
}

fn as_array(q: &Joints) -> [f64; 6] {
    [q[0], q[1], q[2], q[3], q[4], q[5]]
}

fn workload(robot: &Robot, seed: u64) -> Workload {
    let conv = robot.parameters().convention;
    let limits = robot.limits();
    let mut rng = Rng(seed);
    let mut w = Workload {
        q_table: Vec::new(),
        q_maker: Vec::new(),
        near_table: Vec::new(),
        near_maker: Vec::new(),
        poses: Vec::new(),
        poses_glam: Vec::new(),
    };
    let mut solutions = IkSolutions::new();
    while w.poses.len() < POSES {
        let q = Joints::from_fn(|i, _| rng.uniform(limits.lower[i], limits.upper[i]));
        let pose = robot.forward(&q);
        let wrist = robot.wrist_center(&q) - robot.parameters().base.translation.vector;
        if robot.inverse(&pose, &mut solutions).is_err()
            || solutions.iter().any(|s| s[4].sin().abs() < MIN_SIN_Q5)
            || wrist.x.hypot(wrist.y) < MIN_WRIST_RADIUS_M
        {
            continue;
        }
        let near = q + Joints::from_fn(|_, _| rng.uniform(-CONTINUITY_STEP_RAD, CONTINUITY_STEP_RAD));
        w.q_table.push(q);
        w.q_maker.push(as_array(&conv.to_maker(&q)));
        w.near_table.push(near);
        w.near_maker.push(as_array(&conv.to_maker(&near)));
        w.poses_glam.push(to_glam(&pose));
        w.poses.push(pose);
    }
    w
}

/// rs-opw continuity alternative: the solution of `inverse()` nearest to `prev`, unwrapped to it.
fn nearest_of(solutions: &[[f64; 6]], prev: &[f64; 6]) -> Option<[f64; 6]> {
    let unwrap = |s: &[f64; 6]| core::array::from_fn::<f64, 6, _>(|i| prev[i] + wrap_to_pi(s[i] - prev[i]));
    let dist = |s: &[f64; 6]| (0..6).map(|i| (s[i] - prev[i]).powi(2)).sum::<f64>();
    solutions.iter().map(unwrap).min_by(|a, b| dist(a).total_cmp(&dist(b)))
}

fn bench_robot(c: &mut Criterion, name: &str, robot: &Robot, theirs: Parameters, seed: u64) {
    let w = workload(robot, seed);
    let opw = OPWKinematics::new(theirs);

    let mut g = c.benchmark_group(format!("{name}/fk"));
    g.throughput(Throughput::Elements(POSES as u64));
    g.bench_function("wristpass", |b| {
        b.iter(|| {
            for q in &w.q_table {
                black_box(black_box(robot).forward(black_box(q)));
            }
        })
    });
    g.bench_function("wristpass_forward_matrix", |b| {
        b.iter(|| {
            for q in &w.q_table {
                black_box(black_box(robot).forward_matrix(black_box(q)));
            }
        })
    });
    g.bench_function("rs-opw", |b| {
        b.iter(|| {
            for q in &w.q_maker {
                black_box(black_box(&opw).forward(black_box(q)));
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group(format!("{name}/ik_all"));
    g.throughput(Throughput::Elements(POSES as u64));
    g.bench_function("wristpass", |b| {
        let mut solutions = IkSolutions::new();
        b.iter(|| {
            for pose in &w.poses {
                black_box(robot).inverse(black_box(pose), &mut solutions).unwrap();
                black_box(&solutions);
            }
        })
    });
    g.bench_function("rs-opw", |b| {
        b.iter(|| {
            for pose in &w.poses_glam {
                black_box(black_box(&opw).inverse(black_box(pose)));
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group(format!("{name}/ik_near"));
    g.throughput(Throughput::Elements(POSES as u64));
    g.bench_function("wristpass", |b| {
        b.iter(|| {
            for (pose, near) in w.poses.iter().zip(&w.near_table) {
                black_box(black_box(robot).inverse_near(black_box(pose), black_box(near)).unwrap());
            }
        })
    });
    g.bench_function("rs-opw_inverse_continuing", |b| {
        b.iter(|| {
            for (pose, prev) in w.poses_glam.iter().zip(&w.near_maker) {
                black_box(black_box(&opw).inverse_continuing(black_box(pose), black_box(prev)));
            }
        })
    });
    g.bench_function("rs-opw_nearest_of_inverse", |b| {
        b.iter(|| {
            for (pose, prev) in w.poses_glam.iter().zip(&w.near_maker) {
                black_box(nearest_of(&black_box(&opw).inverse(black_box(pose)), prev));
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group(format!("{name}/jacobian"));
    g.throughput(Throughput::Elements(POSES as u64));
    g.bench_function("wristpass", |b| {
        b.iter(|| {
            for q in &w.q_table {
                black_box(black_box(robot).jacobian(black_box(q)));
            }
        })
    });
    g.bench_function("rs-opw", |b| {
        b.iter(|| {
            for q in &w.q_maker {
                black_box(Jacobian::new(black_box(&opw), black_box(q), RS_OPW_JACOBIAN_STEP));
            }
        })
    });
    g.finish();
}

fn kinematics(c: &mut Criterion) {
    bench_robot(c, "abb-irb2400-10", &presets::abb_irb2400_10(), Parameters::irb2400_10(), 0xB0B);
    bench_robot(c, "kuka-kr6-r700-sixx", &presets::kuka_kr6_r700_sixx(), Parameters::kuka_kr6_r700_sixx(), 0xCAFE);
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
