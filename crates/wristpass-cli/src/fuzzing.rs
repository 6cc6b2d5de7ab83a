//! The fuzz targets' bodies (see `docs/reliability.md`). The cargo-fuzz crate in `fuzz/` (nightly,
//! libFuzzer) and the stable smoke test `tests/fuzz_smoke.rs` (CI) call the same functions, so what CI
//! exercises is what the fuzzer explores. Each function takes arbitrary bytes and panics only when an
//! invariant is broken:
//!
//! * [`trajectory_file`]: parsing and validating any text as a trajectory file never panics, and a
//!   file that validates has a bounded, non-empty program;
//! * [`sas_step`]: after a valid `begin_segment`, any sequence of samples (the bytes spoil the fields of
//!   a real sample) gives OK statuses only for joints that FK maps onto the sample's position within
//!   1e-9 m and its orientation within the deviation bound;
//! * [`ik`]: any position, matrix and hint gives `Ok` only for joints that FK maps onto the pose within
//!   1e-9 m and 1e-9 rad (the continuity IK and every solution of the full IK).
//!
//! The RSI datagram decoder of `wristpass serve` (issue #15) is not on this branch yet: its target slot
//! is documented in `fuzz/README.md`.

use nalgebra::{Matrix3, Rotation3, Vector3};
use wristpass::kinematics::{presets, IkSolutions, Joints, Robot};
use wristpass::math::rotation_angle_between;
use wristpass::sas::{JointBounds, Sas, SasConfig, SasOutput, SasStatus};
use wristpass::tolerances::ORTHONORMAL;
use wristpass::trajectory::{Line, Orientation, Path, Sample, Segment, TimeLaw};

use crate::spec::{self, Overrides, Source, MAX_SAMPLES};

/// What FK must reproduce of an `Ok` or an OK status (m).
pub const FK_POSITION_M: f64 = 1e-9;
/// Slack on angles recovered from FK (rad).
pub const FK_ANGLE_RAD: f64 = 1e-9;

/// Reads the input as a sequence of f64 (8 bytes each, little endian; a short tail is zero-padded).
struct Floats<'a>(&'a [u8]);

impl Floats<'_> {
    fn next(&mut self) -> Option<f64> {
        if self.0.is_empty() {
            return None;
        }
        let mut b = [0u8; 8];
        let n = self.0.len().min(8);
        b[..n].copy_from_slice(&self.0[..n]);
        self.0 = &self.0[n..];
        Some(f64::from_le_bytes(b))
    }

    fn byte(&mut self) -> Option<u8> {
        let (&b, rest) = self.0.split_first()?;
        self.0 = rest;
        Some(b)
    }
}

fn is_rotation(r: &Matrix3<f64>) -> bool {
    r.iter().all(|x| x.is_finite())
        && (r.transpose() * r - Matrix3::identity()).abs().max() <= ORTHONORMAL
        && (r.determinant() - 1.0).abs() <= ORTHONORMAL
}

/// Panics unless `q` is finite and FK maps it onto `(p, r)`.
fn assert_fk_reproduces(robot: &Robot, q: &Joints, p: &Vector3<f64>, r: &Matrix3<f64>, what: &str) {
    assert!(is_rotation(r), "{what}: Ok for a non-rotation {r:?}");
    assert!(q.iter().all(|x| x.is_finite()), "{what}: non-finite joints {q:?}");
    let (pf, rf) = robot.forward_matrix(q);
    let pe = (pf - p).norm();
    assert!(pe <= FK_POSITION_M, "{what}: FK position error {pe:e} m (q = {q:?}, p = {p:?})");
    let re = rotation_angle_between(&Rotation3::from_matrix_unchecked(*r), &rf);
    assert!(re <= FK_ANGLE_RAD, "{what}: FK orientation error {re:e} rad (q = {q:?})");
}

/// Target `trajectory_file`: any bytes as a trajectory file.
pub fn trajectory_file(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    // No directory: a `coefficients = "..."` path is resolved against the working directory; the reads
    // are capped, so even `/dev/zero` is harmless.
    let source = Source { name: "fuzz.toml".into(), text: text.to_string(), dir: None };
    if let Ok(spec) = spec::load(source, Overrides::default()) {
        let n = spec.program.sample_count();
        assert!((1..=MAX_SAMPLES).contains(&n), "a valid file with {n} samples");
        assert!(spec.title.chars().all(|c| !c.is_control()), "control characters in the title");
    }
}

/// Target `ik`: 3 position floats, 9 rotation-matrix floats (row-major), 6 hint floats, each applied to
/// a reachable pose of the Smart SiX: a value below 1 in magnitude is a small perturbation of it (±1 m
/// on a coordinate, ±1e-3 on a matrix entry), any other value replaces it. A missing float keeps the
/// pose's value (and a zero hint), so that short inputs explore near the workspace.
pub fn ik(data: &[u8]) {
    let robot = presets::comau_smart_six();
    let mut f = Floats(data);
    let (p0, r0) = robot.forward_matrix(&Joints::new(0.3, -0.6, 0.2, 0.4, 0.8, -0.5));
    let mut p = p0;
    for i in 0..3 {
        if let Some(v) = f.next() {
            // Small values are offsets from the reachable pose; others are taken as they are.
            p[i] = if v.abs() < 1.0 { p0[i] + v } else { v };
        }
    }
    let mut r = r0.into_inner();
    for i in 0..9 {
        if let Some(v) = f.next() {
            let entry = &mut r[(i / 3, i % 3)];
            *entry = if v.abs() < 1.0 { *entry + v * 1e-3 } else { v };
        }
    }
    let mut near = Joints::zeros();
    for i in 0..6 {
        if let Some(v) = f.next() {
            near[i] = v;
        }
    }
    if let Ok(q) = robot.inverse_near_matrix(&p, &r, &near) {
        assert_fk_reproduces(&robot, &q, &p, &r, "inverse_near_matrix");
    }
    let mut all = IkSolutions::new();
    if robot.inverse_matrix(&p, &r, &mut all).is_ok() {
        for q in all.iter() {
            assert_fk_reproduces(&robot, q, &p, &r, "inverse_matrix");
        }
    }
}

/// Target `sas_step`: the Fig. 10 line through the wrist singularity, planned by a valid
/// `begin_segment`, then sampled; the bytes pick, per command, a sample index, a field and a value to
/// plant (or a 1 m jump, or a spoiled rotation).
pub fn sas_step(data: &[u8]) {
    let robot = presets::comau_smart_six();
    let q_sing = Joints::new(0.0, -std::f64::consts::FRAC_PI_4, 0.0, 0.0, 0.0, 0.0);
    let (centre, rotation) = robot.forward_matrix(&q_sing);
    let lift = Vector3::new(0.0, 0.0, 1e-4);
    let Ok(line) =
        Line::new(centre + lift - Vector3::new(0.0, 0.29, 0.0), centre + lift + Vector3::new(0.0, 0.29, 0.0))
    else {
        return;
    };
    let Ok(law) = TimeLaw::constant_speed(line.length(), 0.4) else { return };
    let Ok(segment) = Segment::new(Path::Line(line), Orientation::constant(rotation), law) else { return };
    let config = SasConfig::default();
    let Ok(mut sas) = Sas::new(robot, JointBounds::symmetric(10.0, 25.0), config) else { return };
    let (p0, r0) = segment.pose_at_s(0.0);
    let Ok(q0) = robot.inverse_near_matrix(&p0, r0.matrix(), &q_sing) else { return };
    if sas.reset(&q0).is_err() || sas.begin_segment(&segment).is_err() {
        return;
    }
    let n = (segment.duration() / config.sample_time).ceil() as usize;
    // Commands: (sample index, what, value); at most 64.
    let mut commands = [(usize::MAX, 0u8, 0.0f64); 64];
    let mut f = Floats(data);
    for c in &mut commands {
        let (Some(at), Some(what)) = (f.byte(), f.byte()) else { break };
        let Some(value) = f.next() else { break };
        *c = ((usize::from(at) * n) / 255, what, value);
    }
    let mut sample = Sample::default();
    let mut out = SasOutput::default();
    for k in 0..=n {
        segment.sample_at((k as f64 * config.sample_time).min(segment.duration()), &mut sample);
        for &(_, what, value) in commands.iter().filter(|c| c.0 == k) {
            spoil(&mut sample, what, value);
        }
        let status = sas.step(&sample, &mut out);
        if matches!(status, SasStatus::Nominal | SasStatus::Active | SasStatus::BoundsInfeasible) {
            let r = sample.rotation.matrix();
            assert!(is_rotation(r), "sample {k}: {status:?} for a non-rotation {r:?}");
            assert!(out.q.iter().all(|x| x.is_finite()), "sample {k}: {status:?} with joints {:?}", out.q);
            let (pf, rf) = robot.forward_matrix(&out.q);
            let pe = (pf - sample.position).norm();
            assert!(pe <= FK_POSITION_M, "sample {k}: {status:?} with an FK position error of {pe:e} m");
            let dev = rotation_angle_between(&sample.rotation, &rf);
            assert!(dev <= config.max_deviation + FK_ANGLE_RAD, "sample {k}: {status:?} with a deviation {dev} rad");
        }
    }
}

/// Plants `value` into the field `what` of `s` (19 scalar fields, 9 rotation entries, a 1 m jump).
fn spoil(s: &mut Sample, what: u8, value: f64) {
    match what % 30 {
        0 => s.t = value,
        1 => s.s = value,
        2 => s.speed = value,
        3 => s.path_acceleration = value,
        w @ 4..=18 => {
            let (vector, k) = ((w - 4) / 3, usize::from((w - 4) % 3));
            match vector {
                0 => s.position[k] = value,
                1 => s.velocity[k] = value,
                2 => s.acceleration[k] = value,
                3 => s.angular_velocity[k] = value,
                _ => s.angular_acceleration[k] = value,
            }
        }
        w @ 19..=27 => {
            let mut m = s.rotation.into_inner();
            let i = usize::from(w - 19);
            m[(i / 3, i % 3)] = value;
            s.rotation = Rotation3::from_matrix_unchecked(m);
        }
        28 => {
            // A 1 m jump along a direction picked by the value's bits.
            let bits = value.to_bits();
            let d = Vector3::new(
                (bits & 0xff) as f64 - 127.5,
                ((bits >> 8) & 0xff) as f64 - 127.5,
                ((bits >> 16) & 0xff) as f64 - 127.5,
            );
            s.position += d.normalize();
        }
        _ => s.rotation = Rotation3::from_matrix_unchecked(s.rotation.into_inner() * value),
    }
}
