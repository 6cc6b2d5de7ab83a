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
use rs_opw_kinematics::jacobian::Jacobian;
use rs_opw_kinematics::kinematic_traits::Kinematics;
use rs_opw_kinematics::kinematics_impl::OPWKinematics;
use rs_opw_kinematics::parameters::opw_kinematics::Parameters;
use wristpass::kinematics::{presets, IkSolutions, Robot};
use wristpass::math::wrap_to_pi;

#[path = "common/ik_workload.rs"]
mod ik_workload;
use ik_workload::workload;

/// Poses per benchmark iteration.
const POSES: usize = 64;
/// rs-opw's numerical Jacobian step (rad), the value of its examples.
const RS_OPW_JACOBIAN_STEP: f64 = 1e-6;

/// rs-opw continuity alternative: the solution of `inverse()` nearest to `prev`, unwrapped to it.
fn nearest_of(solutions: &[[f64; 6]], prev: &[f64; 6]) -> Option<[f64; 6]> {
    let unwrap = |s: &[f64; 6]| core::array::from_fn::<f64, 6, _>(|i| prev[i] + wrap_to_pi(s[i] - prev[i]));
    let dist = |s: &[f64; 6]| (0..6).map(|i| (s[i] - prev[i]).powi(2)).sum::<f64>();
    solutions.iter().map(unwrap).min_by(|a, b| dist(a).total_cmp(&dist(b)))
}

fn bench_robot(c: &mut Criterion, name: &str, robot: &Robot, theirs: Parameters, seed: u64) {
    let w = workload(robot, seed, POSES);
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
