//! The kinematics benchmarks' workload (`benches/kinematics.rs`, also used by `examples/ik_calls.rs`):
//! random regular configurations of a robot, their poses, and continuity hints, in wristpass's and
//! rs-opw-kinematics' native types.
#![allow(dead_code)] // each includer uses a part

use nalgebra::Isometry3;
use rs_opw_kinematics::glam::{DQuat, DVec3};
use rs_opw_kinematics::kinematic_traits::Pose;
use wristpass::kinematics::{IkSolutions, Joints, Robot};

/// Poses are regular: every IK solution has |sin q5| at least this ...
pub const MIN_SIN_Q5: f64 = 0.05;
/// ... and the source joints' q5 too (m: wrist centre at least this far from the base axis).
pub const MIN_WRIST_RADIUS_M: f64 = 0.05;
/// Continuity benchmarks: the previous joints are the source joints plus a step of this size (rad).
pub const CONTINUITY_STEP_RAD: f64 = 0.01;

/// SplitMix64, so that every run benchmarks the same poses.
pub struct Rng(pub u64);

impl Rng {
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// The same configurations and poses in both libraries' native types.
pub struct Workload {
    pub q_table: Vec<Joints>,
    pub q_maker: Vec<[f64; 6]>,
    pub near_table: Vec<Joints>,
    pub near_maker: Vec<[f64; 6]>,
    pub poses: Vec<Isometry3<f64>>,
    pub poses_glam: Vec<Pose>,
}

pub fn to_glam(pose: &Isometry3<f64>) -> Pose {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    Pose::from_parts(DVec3::new(t.x, t.y, t.z), DQuat::from_xyzw(q.i, q.j, q.k, q.w))
}

pub fn as_array(q: &Joints) -> [f64; 6] {
    [q[0], q[1], q[2], q[3], q[4], q[5]]
}

/// `poses` random regular poses of `robot` (and their hints), the same for the same seed.
pub fn workload(robot: &Robot, seed: u64, poses: usize) -> Workload {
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
    while w.poses.len() < poses {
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
