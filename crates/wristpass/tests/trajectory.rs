//! Integration and property tests of `wristpass::trajectory`.
//!
//! Finite-difference checks use the fourth-order central difference
//! `(f(t−2h) − 8 f(t−h) + 8 f(t+h) − f(t+2h)) / 12h` (exact on the polynomial pieces of the time laws),
//! with `h = 1e-4` of the shortest time scale of the motion (segment duration, `r/ṡ` on arcs), at instants
//! at least `3h` away from the time law's switching instants, and compare with relative tolerance 1e-7 on
//! a denominator floored at 1 % of the natural scale of the quantity: its largest norm over the segment,
//! and for a and α also the largest |v| or |ω| divided by the time scale (never below 1e-3 SI units). Angular velocity is differentiated through `φ(τ) = log(R(t+τ) R(t)ᵀ)`, whose derivative at 0 is
//! the base-frame ω.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{Rotation3, Unit, Vector3};
use proptest::prelude::*;
use wristpass::math;
use wristpass::trajectory::*;

// ---------------------------------------------------------------------------------------------------------
// Counting allocator: counts allocations made on a thread while that thread has switched counting on, so
// that tests running concurrently in this binary do not disturb the no-allocation test.

struct CountingAllocator;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn note_allocation() {
    if COUNTING.try_with(Cell::get).unwrap_or(false) {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
    }
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_allocation();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Runs `f` and returns how many allocations it made on this thread.
fn allocations_during<R>(f: impl FnOnce() -> R) -> (usize, R) {
    COUNTING.with(|c| c.set(true));
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let result = f();
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(false));
    (after - before, result)
}

// ---------------------------------------------------------------------------------------------------------
// Helpers.

fn v3(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

fn rot(axis: Vector3<f64>, angle: f64) -> Rotation3<f64> {
    math::axis_angle(&Unit::new_normalize(axis), angle)
}

fn sample(segment: &Segment, t: f64) -> Sample {
    let mut out = Sample::default();
    segment.sample_at(t, &mut out);
    out
}

fn assert_close(what: &str, t: f64, analytic: Vector3<f64>, numeric: Vector3<f64>, floor: f64) {
    let denominator = analytic.norm().max(floor);
    let error = (analytic - numeric).norm() / denominator;
    assert!(
        error <= 1e-7,
        "{what} at t = {t}: analytic {analytic:?}, finite difference {numeric:?}, relative error {error:e}"
    );
}

/// Denominator floors for v, a, ω, α: 1 % of the natural scale of each (see the file documentation).
fn floors(samples: impl Iterator<Item = Sample>, time_scale: f64) -> [f64; 4] {
    let mut scale = [1e-3f64; 4];
    for s in samples {
        for (k, q) in [s.velocity, s.acceleration, s.angular_velocity, s.angular_acceleration].iter().enumerate() {
            scale[k] = scale[k].max(q.norm());
        }
    }
    scale[1] = scale[1].max(scale[0] / time_scale);
    scale[3] = scale[3].max(scale[2] / time_scale);
    scale.map(|s| 1e-2 * s)
}

/// The rotation vector of `r` (θ k), accurate for small angles (unlike an `acos`-based one).
fn log(r: &Rotation3<f64>) -> Vector3<f64> {
    let m = r.matrix();
    let vee = Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]) * 0.5;
    let sin = vee.norm();
    if sin == 0.0 {
        return Vector3::zeros();
    }
    vee * (sin.atan2(0.5 * (m.trace() - 1.0)) / sin)
}

/// Fourth-order central difference of `f` at `t` with step `h`.
fn derivative(f: impl Fn(f64) -> Vector3<f64>, t: f64, h: f64) -> Vector3<f64> {
    (f(t - 2.0 * h) - f(t - h) * 8.0 + f(t + h) * 8.0 - f(t + 2.0 * h)) / (12.0 * h)
}

/// Central differences of p, v, R, ω at `t`: (v, a, ω, α).
fn differences(at: impl Fn(f64) -> Sample, t: f64, h: f64) -> [Vector3<f64>; 4] {
    let rotation = at(t).rotation;
    [
        derivative(|t| at(t).position, t, h),
        derivative(|t| at(t).velocity, t, h),
        derivative(|t| log(&(at(t).rotation * rotation.inverse())), t, h),
        derivative(|t| at(t).angular_velocity, t, h),
    ]
}

/// Checks v, a, ω, α against central differences of p, v, R, ω at `n` instants; returns how many
/// instants were checked (those near switching instants are skipped).
fn check_derivatives(segment: &Segment, n: usize) -> usize {
    let time_scale = time_scale(segment);
    let h = 1e-4 * time_scale;
    let floor = floors((0..=400).map(|i| sample(segment, segment.duration() * i as f64 / 400.0)), time_scale);
    let breakpoints = segment.time_law.breakpoints();
    let total = segment.duration();
    let mut checked = 0;
    for i in 0..n {
        let t = total * (i as f64 + 0.5) / n as f64;
        if breakpoints.iter().any(|&b| (t - b).abs() < 3.0 * h) {
            continue;
        }
        let now = sample(segment, t);
        let [v, a, w, alpha] = differences(|t| sample(segment, t), t, h);
        assert_close("velocity", t, now.velocity, v, floor[0]);
        assert_close("acceleration", t, now.acceleration, a, floor[1]);
        assert_close("angular velocity", t, now.angular_velocity, w, floor[2]);
        assert_close("angular acceleration", t, now.angular_acceleration, alpha, floor[3]);
        checked += 1;
    }
    checked
}

/// The shortest time scale of the segment (s): its duration, or `r/ṡ` on an arc.
fn time_scale(segment: &Segment) -> f64 {
    match segment.path {
        Path::Arc(arc) => segment.duration().min(arc.radius() / segment.time_law.peak_speed()),
        Path::Line(_) => segment.duration(),
    }
}

fn laws(length: f64) -> [TimeLaw; 5] {
    [
        TimeLaw::constant_speed(length, 0.25).unwrap(),
        TimeLaw::trapezoid(length, 0.25, 1.5).unwrap(),
        TimeLaw::trapezoid(length, 5.0, 1.5).unwrap(), // triangular
        TimeLaw::double_s(length, 0.25, 1.5, 20.0).unwrap(),
        TimeLaw::double_s(length, 5.0, 50.0, 20.0).unwrap(), // neither speed nor acceleration reached
    ]
}

fn frame(axis: Vector3<f64>) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let w = axis.normalize();
    let helper = if w.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let u = w.cross(&helper).normalize();
    (u, w.cross(&u), w)
}

// ---------------------------------------------------------------------------------------------------------
// Paths.

#[test]
fn line_geometry_is_exact() {
    let line = Line::new(v3(1.0, 2.0, 3.0), v3(4.0, 6.0, 3.0)).unwrap();
    assert_eq!(line.length(), 5.0);
    let path = Path::Line(line);
    let p = path.point(2.5);
    assert!((p.position - v3(2.5, 4.0, 3.0)).norm() < 1e-15);
    assert!((p.tangent - v3(0.6, 0.8, 0.0)).norm() < 1e-15);
    assert_eq!(p.curvature_vector, Vector3::zeros());
    // Clamping.
    assert_eq!(path.point(-1.0).position, path.start());
    assert!((path.point(10.0).position - path.end()).norm() < 1e-15);
}

#[test]
fn arc_through_points_recovers_the_circle() {
    let (c, r) = (v3(0.2, -0.1, 0.4), 0.3);
    let (u, v, w) = frame(v3(0.3, 0.5, 0.8));
    let at = |phi: f64| c + (u * phi.cos() + v * phi.sin()) * r;
    let arc = Arc::through_points(at(0.0), at(2.0), at(4.5)).unwrap();
    assert!((arc.center() - c).norm() < 1e-14);
    assert!((arc.radius() - r).abs() < 1e-14);
    assert!((arc.axis() - w).norm() < 1e-14);
    assert!((arc.angle() - 4.5).abs() < 1e-13);
    let path = Path::Arc(arc);
    assert!((path.start() - at(0.0)).norm() < 1e-14);
    assert!((path.end() - at(4.5)).norm() < 1e-14);
    assert!((path.point(2.0 * r).position - at(2.0)).norm() < 1e-14);
    // Curvature vector points to the centre with magnitude 1/r, tangent is unit and orthogonal to it.
    let p = path.point(0.37);
    assert!((p.curvature_vector - (c - p.position) / (r * r)).norm() < 1e-12);
    assert!((p.tangent.norm() - 1.0).abs() < 1e-15);
    assert!(p.tangent.dot(&p.curvature_vector).abs() < 1e-12);
}

#[test]
fn arc_from_center_turns_right_handed_and_negative_angles_turn_back() {
    let arc = Arc::from_center(v3(0.0, 0.0, 1.0), v3(0.0, 0.0, 2.0), v3(1.0, 0.0, 1.0), math::PI / 2.0).unwrap();
    assert!((arc.end() - v3(0.0, 1.0, 1.0)).norm() < 1e-15);
    assert!((arc.length() - math::PI / 2.0).abs() < 1e-15);
    let back = Arc::from_center(v3(0.0, 0.0, 1.0), v3(0.0, 0.0, 1.0), v3(1.0, 0.0, 1.0), -math::PI / 2.0).unwrap();
    assert!((back.end() - v3(0.0, -1.0, 1.0)).norm() < 1e-15);
    assert!((back.axis() - v3(0.0, 0.0, -1.0)).norm() < 1e-15);
    // Full circle.
    let full = Arc::from_center(Vector3::zeros(), Vector3::z(), v3(0.5, 0.0, 0.0), math::TAU).unwrap();
    assert!((full.end() - full.start()).norm() < 1e-15);
    // The centre is moved onto the plane of the start point (within the tolerance).
    let off = Arc::from_center(v3(0.0, 0.0, 1e-11), Vector3::z(), v3(1.0, 0.0, 0.0), 1.0).unwrap();
    assert!((off.start() - v3(1.0, 0.0, 0.0)).norm() < 1e-16);
}

#[test]
fn analytic_length_equals_finely_sampled_polyline() {
    let arc = Arc::through_points(v3(0.5, 0.0, 0.2), v3(0.3, 0.3, 0.4), v3(-0.1, 0.2, 0.6)).unwrap();
    let line = Line::new(v3(0.5, 0.0, 0.2), v3(-0.1, 0.2, 0.6)).unwrap();
    for path in [Path::Arc(arc), Path::Line(line)] {
        let n = 100_000;
        let length = path.length();
        let mut polyline = 0.0;
        let mut previous = path.start();
        for i in 1..=n {
            let p = path.point(length * i as f64 / n as f64).position;
            polyline += (p - previous).norm();
            previous = p;
        }
        assert!((polyline - length).abs() <= 1e-9 * length, "{path:?}: {polyline} vs {length}");
    }
    // The same through the sampler: the polyline of the sampled positions has the path's length.
    let segment = Segment::new(
        Path::Arc(arc),
        Orientation::constant(Rotation3::identity()),
        TimeLaw::double_s(arc.length(), 0.5, 2.0, 20.0).unwrap(),
    )
    .unwrap();
    let mut program = Program::<1>::new(1e-5).unwrap();
    program.push(segment).unwrap();
    let mut polyline = 0.0;
    let mut previous = program.segments()[0].path.start();
    for s in program.sampler() {
        polyline += (s.position - previous).norm();
        previous = s.position;
    }
    assert!((polyline - arc.length()).abs() <= 1e-9 * arc.length(), "{polyline} vs {}", arc.length());
}

// ---------------------------------------------------------------------------------------------------------
// Orientation.

#[test]
fn slerp_reaches_its_target_with_constant_angular_rate() {
    let (r0, r1) = (rot(v3(1.0, 2.0, 0.5), 0.4), rot(v3(-0.3, 0.2, 1.0), 2.2));
    let orientation = Orientation::slerp(r0, r1, 0.8).unwrap();
    let Orientation::Slerp(slerp) = orientation else { panic!("not a SLERP") };
    let relative = r0.inverse() * r1;
    assert!((slerp.angle() - relative.angle()).abs() < 1e-14);
    assert!(math::rotation_angle_between(&orientation.end(), &r1) < 1e-14);
    assert!(math::rotation_angle_between(&orientation.start(), &r0) == 0.0);
    // Rotation proportional to s: halfway is half the angle from both ends.
    let mid = orientation.at(0.4).rotation;
    assert!((math::rotation_angle_between(&r0, &mid) - 0.5 * slerp.angle()).abs() < 1e-14);
    assert!((math::rotation_angle_between(&mid, &r1) - 0.5 * slerp.angle()).abs() < 1e-14);
    let expected_rate = (r0 * relative.scaled_axis()) / 0.8;
    let point = orientation.at(0.3);
    assert!((point.angular_rate - expected_rate).norm() < 1e-13);
    assert_eq!(point.angular_rate_derivative, Vector3::zeros());
    // Near a half turn (as near as it is accepted) the axis is still exact.
    let half_turn = rot(v3(0.2, -0.4, 0.9), math::PI - 2.0 * SLERP_MAX_ANGLE_MARGIN_RAD);
    let orientation = Orientation::slerp(Rotation3::identity(), half_turn, 1.0).unwrap();
    assert!(math::rotation_angle_between(&orientation.end(), &half_turn) < 1e-12);
    // No rotation at all.
    let same = Orientation::slerp(r0, r0, 1.0).unwrap();
    assert_eq!(same.at(0.5).angular_rate, Vector3::zeros());
    assert!(math::rotation_angle_between(&same.at(0.5).rotation, &r0) < 1e-15);
}

#[test]
fn quaternions_are_validated_and_normalised() {
    let half = std::f64::consts::FRAC_1_SQRT_2;
    let r = rotation_from_quaternion_wxyz("q", [half, half, 0.0, 0.0]).unwrap();
    assert!((r * Vector3::y() - Vector3::z()).norm() < 1e-15);
    // Slightly off unit norm: accepted and normalised.
    let r = rotation_from_quaternion_wxyz("q", [1.0 + 5e-7, 0.0, 0.0, 0.0]).unwrap();
    assert!((r.matrix() - Rotation3::identity().matrix()).norm() < 1e-15);
    assert_eq!(
        rotation_from_quaternion_wxyz("goal", [1.0, 0.1, 0.0, 0.0]),
        Err(TrajectoryError::NonUnitQuaternion { field: "goal", norm: (1.01f64).sqrt() })
    );
    assert!(matches!(
        rotation_from_quaternion_wxyz("goal", [0.0; 4]),
        Err(TrajectoryError::NonUnitQuaternion { field: "goal", norm: 0.0 })
    ));
    assert!(matches!(
        rotation_from_quaternion_wxyz("goal", [f64::NAN, 0.0, 0.0, 1.0]),
        Err(TrajectoryError::NonFinite { field: "goal", .. })
    ));
}

// ---------------------------------------------------------------------------------------------------------
// Time laws.

/// End conditions, bounds and internal consistency of a time law.
fn check_time_law(law: &TimeLaw, max_speed: f64, max_acceleration: f64, max_jerk: Option<f64>) {
    let (length, total) = (law.length(), law.duration());
    let start = law.at(0.0);
    let end = law.at(total);
    assert_eq!(start.s, 0.0);
    assert!((end.s - length).abs() <= 1e-12 * length, "{law:?}: s(T) = {}", end.s);
    assert!((start.speed - law.start_speed()).abs() <= 1e-12 * max_speed);
    assert!((end.speed - law.end_speed()).abs() <= 1e-12 * max_speed, "{law:?}: ṡ(T) = {}", end.speed);
    assert!(law.peak_speed() <= max_speed * (1.0 + 1e-12));
    let n = 20_000;
    let dt = total / n as f64;
    let mut previous = start;
    let mut peak: f64 = 0.0;
    for i in 1..=n {
        let now = law.at(i as f64 * dt);
        assert!(now.s >= previous.s, "{law:?}: s decreases at {}", i as f64 * dt);
        assert!(now.speed >= -1e-15 && now.speed <= max_speed * (1.0 + 1e-12), "{law:?}: ṡ = {}", now.speed);
        assert!(now.acceleration.abs() <= max_acceleration * (1.0 + 1e-12), "{law:?}: s̈ = {}", now.acceleration);
        if let Some(jerk) = max_jerk {
            let fd = (now.acceleration - previous.acceleration) / dt;
            assert!(fd.abs() <= jerk * (1.0 + 1e-6), "{law:?}: jerk {fd} at {}", i as f64 * dt);
        }
        peak = peak.max(now.speed);
        previous = now;
    }
    assert!((peak - law.peak_speed()).abs() <= 1e-6 * law.peak_speed() + 2.0 * max_acceleration * dt);
    // ṡ and s̈ are the derivatives of s and ṡ (away from switching instants).
    let breakpoints = law.breakpoints();
    let h = 1e-4 * total;
    let scalar = |f: &dyn Fn(PathState) -> f64, t: f64| derivative(|t| Vector3::repeat(f(law.at(t))), t, h).x;
    for i in 0..500 {
        let t = total * (i as f64 + 0.5) / 500.0;
        if breakpoints.iter().any(|&b| (t - b).abs() < 3.0 * h) {
            continue;
        }
        let now = law.at(t);
        let speed = scalar(&|state| state.s, t);
        let acceleration = scalar(&|state| state.speed, t);
        assert!((speed - now.speed).abs() <= 1e-7 * now.speed.abs().max(1e-2 * max_speed), "{law:?} ṡ at {t}");
        assert!(
            (acceleration - now.acceleration).abs()
                <= 1e-7 * now.acceleration.abs().max(1e-2 * max_acceleration).max(1e-3),
            "{law:?} s̈ at {t}: {acceleration} vs {}",
            now.acceleration
        );
        // The inverse map and the speed at s agree with the law.
        let back = law.time_at_s(now.s);
        assert!((law.at(back).s - now.s).abs() <= 1e-12 * length, "{law:?} time_at_s({})", now.s);
        assert!((law.speed_at_s(now.s) - now.speed).abs() <= 1e-7 * max_speed, "{law:?} speed_at_s({})", now.s);
    }
}

#[test]
fn constant_speed_law() {
    let law = TimeLaw::constant_speed(0.6, 0.2).unwrap();
    assert!((law.duration() - 3.0).abs() < 1e-15);
    assert_eq!(law.at(1.5), PathState { s: 0.30000000000000004, speed: 0.2, acceleration: 0.0 });
    assert_eq!(law.at(-1.0).s, 0.0);
    assert_eq!(law.at(10.0).s, 0.6);
    assert_eq!((law.start_speed(), law.end_speed(), law.peak_speed()), (0.2, 0.2, 0.2));
    assert_eq!(law.speed_at_s(0.3), 0.2);
    check_time_law(&law, 0.2, 0.0, None);
}

#[test]
fn trapezoid_law_reaches_the_end_at_rest_within_bounds() {
    // Cruise reached: Ta = 0.25 s, s_a = 0.0625 m, Tv = (1 − 0.125)/0.5 = 1.75 s.
    let law = TimeLaw::trapezoid(1.0, 0.5, 2.0).unwrap();
    assert!((law.duration() - 2.25).abs() < 1e-14);
    assert_eq!(law.peak_speed(), 0.5);
    assert!(law.require_max_speed().is_ok());
    check_time_law(&law, 0.5, 2.0, None);
    // Too short: triangular, peak lowered to √(a L).
    let law = TimeLaw::trapezoid(0.05, 0.5, 2.0).unwrap();
    assert!((law.peak_speed() - (0.1f64).sqrt()).abs() < 1e-15);
    assert!((law.duration() - 2.0 * (0.1f64).sqrt() / 2.0).abs() < 1e-15);
    check_time_law(&law, 0.5, 2.0, None);
    assert_eq!(
        law.require_max_speed(),
        Err(TrajectoryError::SpeedNotReachable {
            field: "time_law.max_speed",
            requested: 0.5,
            reachable: (0.1f64).sqrt()
        })
    );
}

#[test]
fn trapezoid_between_speeds() {
    // Enter at 0.3, peak 0.5, leave at 0.1.
    let law = TimeLaw::trapezoid_with_speeds(1.0, 0.3, 0.5, 0.1, 1.0).unwrap();
    assert_eq!((law.start_speed(), law.end_speed(), law.peak_speed()), (0.3, 0.1, 0.5));
    check_time_law(&law, 0.5, 1.0, None);
    // Pure ramp, exactly feasible: v1² − v0² = 2 a L.
    let law = TimeLaw::trapezoid_with_speeds(0.08, 0.0, 1.0, 0.4, 1.0).unwrap();
    assert!((law.duration() - 0.4).abs() < 1e-12);
    check_time_law(&law, 1.0, 1.0, None);
    // Pure cruise.
    let law = TimeLaw::trapezoid_with_speeds(0.5, 0.2, 0.2, 0.2, 1.0).unwrap();
    assert!((law.duration() - 2.5).abs() < 1e-15);
    assert_eq!(law.at(1.0).acceleration, 0.0);
    check_time_law(&law, 0.2, 1.0, None);
    // Cannot stop within the segment.
    assert_eq!(
        TimeLaw::trapezoid_with_speeds(0.01, 0.5, 0.5, 0.0, 1.0),
        Err(TrajectoryError::SpeedNotReachable {
            field: "time_law.end_speed",
            requested: 0.0,
            reachable: (0.23f64).sqrt()
        })
    );
    assert!(matches!(
        TimeLaw::trapezoid_with_speeds(0.01, 0.0, 0.5, 0.5, 1.0),
        Err(TrajectoryError::SpeedNotReachable { field: "time_law.end_speed", .. })
    ));
    assert!(matches!(
        TimeLaw::trapezoid_with_speeds(1.0, 0.6, 0.5, 0.0, 1.0),
        Err(TrajectoryError::OutOfRange { field: "time_law.start_speed", value: 0.6, .. })
    ));
    assert!(matches!(
        TimeLaw::trapezoid_with_speeds(1.0, 0.0, 0.5, -0.1, 1.0),
        Err(TrajectoryError::OutOfRange { field: "time_law.end_speed", .. })
    ));
}

#[test]
fn double_s_law_matches_the_textbook_durations() {
    // v j = 150 ≥ a² = 100: Tj = 1/3, Ta = 1/3 + 1/2, Tv = L/v − Ta = 2 − 5/6, T = 2 Ta + Tv = 17/6.
    let law = TimeLaw::double_s(10.0, 5.0, 10.0, 30.0).unwrap();
    let TimeLaw::DoubleS(_) = law else { panic!() };
    assert!((law.duration() - 17.0 / 6.0).abs() < 1e-14, "{}", law.duration());
    let b = law.breakpoints();
    assert!((b[1] - 1.0 / 3.0).abs() < 1e-15 && (b[3] - 5.0 / 6.0).abs() < 1e-15);
    assert_eq!((law.peak_speed(), law.peak_acceleration()), (5.0, 10.0));
    check_time_law(&law, 5.0, 10.0, Some(30.0));
    // v j < a²: no constant-acceleration phase, Tj = √(v/j).
    let law = TimeLaw::double_s(10.0, 1.0, 10.0, 4.0).unwrap();
    assert!((law.peak_acceleration() - 2.0).abs() < 1e-15);
    assert!((law.duration() - (2.0 * 1.0 + 10.0 - 1.0)).abs() < 1e-14);
    check_time_law(&law, 1.0, 10.0, Some(4.0));
}

#[test]
fn double_s_lowers_its_peaks_on_short_segments() {
    // Speed not reached, acceleration reached: L ≥ 2a³/j² = 0.02.
    let law = TimeLaw::double_s(0.5, 5.0, 1.0, 10.0).unwrap();
    assert!(law.peak_speed() < 5.0);
    assert_eq!(law.peak_acceleration(), 1.0);
    assert_eq!(law.breakpoints()[3], law.breakpoints()[4], "no cruise");
    check_time_law(&law, 5.0, 1.0, Some(10.0));
    assert!(matches!(
        law.require_max_speed(),
        Err(TrajectoryError::SpeedNotReachable { field: "time_law.max_speed", requested: 5.0, .. })
    ));
    // Neither reached (L < 2a³/j² = 0.02): L = 2 j Tj³.
    let law = TimeLaw::double_s(0.005, 5.0, 1.0, 10.0).unwrap();
    let tj = (0.005f64 / 20.0).cbrt();
    assert!((law.duration() - 4.0 * tj).abs() < 1e-14);
    assert!((law.peak_acceleration() - 10.0 * tj).abs() < 1e-14);
    assert!((law.peak_speed() - 10.0 * tj * tj).abs() < 1e-14);
    check_time_law(&law, 5.0, 1.0, Some(10.0));
    // Exactly at the threshold between the two regimes the two formulas agree.
    let law = TimeLaw::double_s(0.02, 5.0, 1.0, 10.0).unwrap();
    assert!((law.peak_speed() - 0.1).abs() < 1e-15, "{}", law.peak_speed());
    assert!((law.peak_acceleration() - 1.0).abs() < 1e-15);
    check_time_law(&law, 5.0, 1.0, Some(10.0));
}

// ---------------------------------------------------------------------------------------------------------
// Segments: derivatives against finite differences.

#[test]
fn segment_derivatives_match_finite_differences() {
    let line = Path::Line(Line::new(v3(0.6, -0.2, 0.4), v3(0.3, 0.35, 0.7)).unwrap());
    let arc = Path::Arc(Arc::through_points(v3(0.5, 0.0, 0.2), v3(0.3, 0.3, 0.4), v3(-0.1, 0.2, 0.6)).unwrap());
    let (r0, r1) = (rot(v3(0.0, 1.0, 0.0), math::PI), rot(v3(0.3, 1.0, -0.2), 2.0));
    for path in [line, arc] {
        let length = path.length();
        for orientation in [Orientation::constant(r0), Orientation::slerp(r0, r1, length).unwrap()] {
            for law in laws(length) {
                let segment = Segment::new(path, orientation, law).unwrap();
                let checked = check_derivatives(&segment, 300);
                assert!(checked > 250, "{checked} instants checked");
            }
        }
    }
}

#[test]
fn sample_fields_are_consistent() {
    let arc = Arc::from_center(v3(0.5, 0.0, 0.5), v3(0.0, 1.0, 1.0), v3(0.8, 0.0, 0.5), 1.2).unwrap();
    let law = TimeLaw::trapezoid(arc.length(), 0.3, 1.0).unwrap();
    let r1 = rot(v3(1.0, 0.0, 0.0), 0.5);
    let segment =
        Segment::new(arc.into(), Orientation::slerp(Rotation3::identity(), r1, arc.length()).unwrap(), law).unwrap();
    let s = sample(&segment, 0.7);
    let state = law.at(0.7);
    assert_eq!(
        (s.t, s.s, s.speed, s.path_acceleration, s.segment_index),
        (0.7, state.s, state.speed, state.acceleration, 0)
    );
    let (position, rotation) = segment.pose_at_s(state.s);
    assert_eq!((s.position, s.rotation), (position, rotation));
    // |v| = ṡ, and the normal component of a is ṡ²/r.
    assert!((s.velocity.norm() - s.speed).abs() < 1e-15);
    let normal = s.acceleration - s.velocity * (s.acceleration.dot(&s.velocity) / s.velocity.norm_squared());
    assert!((normal.norm() - s.speed * s.speed / arc.radius()).abs() < 1e-14);
}

// ---------------------------------------------------------------------------------------------------------
// Programs.

/// Accelerate along x, turn a quarter circle at constant speed while re-orienting, decelerate along y.
fn three_segment_program<const N: usize>(sample_time: f64) -> Program<N> {
    let speed = 0.2;
    let r0 = rot(v3(0.0, 1.0, 0.0), math::PI);
    let r1 = rot(v3(0.0, 0.0, 1.0), math::PI / 2.0) * r0;
    let first = Line::new(v3(0.4, 0.0, 0.5), v3(0.6, 0.0, 0.5)).unwrap();
    let arc = Arc::from_center(v3(0.6, 0.1, 0.5), Vector3::z(), first.end(), math::PI / 2.0).unwrap();
    let last = Line::new(arc.end(), arc.end() + v3(0.0, 0.3, 0.0)).unwrap();
    let mut program = Program::new(sample_time).unwrap();
    program
        .push(
            Segment::new(
                first.into(),
                Orientation::constant(r0),
                TimeLaw::trapezoid_with_speeds(first.length(), 0.0, speed, speed, 0.5).unwrap(),
            )
            .unwrap(),
        )
        .unwrap();
    program
        .push(
            Segment::new(
                arc.into(),
                Orientation::slerp(r0, r1, arc.length()).unwrap(),
                TimeLaw::constant_speed(arc.length(), speed).unwrap(),
            )
            .unwrap(),
        )
        .unwrap();
    program
        .push(
            Segment::new(
                last.into(),
                Orientation::constant(r1),
                TimeLaw::trapezoid_with_speeds(last.length(), speed, speed, 0.0, 0.5).unwrap(),
            )
            .unwrap(),
        )
        .unwrap();
    program
}

#[test]
fn program_samples_every_ts_and_ends_exactly_at_the_end() {
    let program: Program<4> = three_segment_program(0.004);
    let total = program.duration();
    let expected: f64 = program.segments().iter().map(Segment::duration).sum();
    assert!((total - expected).abs() < 1e-15);
    let m = (total / 0.004).floor() as usize;
    assert_eq!(
        program.sample_count(),
        m + 2,
        "T is not a multiple of Ts and the program ends at rest: one extra sample"
    );
    let mut out = Sample::default();
    let mut sampler = program.sampler();
    let mut k = 0;
    let mut previous_index = 0;
    while sampler.next_sample(&mut out) {
        let mut direct = Sample::default();
        assert!(program.sample(k, &mut direct));
        assert_eq!(direct, out);
        if k <= m {
            assert_eq!(out.t, k as f64 * 0.004);
        }
        // Segment switching: the sample belongs to the segment whose time interval contains it.
        let start = program.segment_start_time(out.segment_index).unwrap();
        let end = start + program.segments()[out.segment_index].duration();
        assert!(out.t >= start && (out.t < end || out.segment_index == 2));
        assert!(out.segment_index >= previous_index);
        previous_index = out.segment_index;
        // ṡ is continuous across the joints, ‖v‖ = ṡ ≤ 0.2.
        assert!(out.speed <= 0.2 * (1.0 + 1e-12) && (out.velocity.norm() - out.speed).abs() < 1e-15);
        k += 1;
    }
    assert_eq!(k, program.sample_count());
    assert_eq!(previous_index, 2);
    // The extra sample is on the grid, one period after t_m, and holds the end pose at rest.
    assert_eq!(out.t, (m + 1) as f64 * 0.004);
    assert!(out.t > total && out.t - total < 0.004);
    assert!((out.position - v3(0.7, 0.4, 0.5)).norm() < 1e-12);
    assert_eq!((out.speed, out.velocity), (0.0, Vector3::zeros()));
    // At rest means no deceleration either (the trapezoid's left limit at T is −a).
    assert_eq!((out.path_acceleration, out.acceleration), (0.0, Vector3::zeros()));
    assert_eq!((out.angular_velocity, out.angular_acceleration), (Vector3::zeros(), Vector3::zeros()));
    assert!(!program.sample(k, &mut out));
    assert!(!sampler.next_sample(&mut out));
    assert_eq!(program.sampler().count(), program.sample_count());
    assert_eq!(program.sampler().size_hint(), (k, Some(k)));
}

#[test]
fn the_extra_sample_holds_still_and_an_end_in_motion_is_unchanged() {
    // examples/line_trapezoid.toml's line (T = 1.533 s, the extra sample at 1.534 s), turning the tool.
    let line = Line::new(v3(1.097635, -0.287348, -0.015506), v3(1.270044, 0.287348, -0.015506)).unwrap();
    let (r0, r1) = (rot(v3(0.0, 1.0, 0.0), 2.0), rot(v3(0.3, 1.0, 0.2), 2.3));
    let law = TimeLaw::trapezoid(line.length(), 0.5, 1.5).unwrap();
    let segment = Segment::new(line.into(), Orientation::slerp(r0, r1, line.length()).unwrap(), law).unwrap();
    let mut program = Program::<1>::new(0.002).unwrap();
    program.push(segment).unwrap();
    let n = program.sample_count();
    let (mut last, mut before) = (Sample::default(), Sample::default());
    assert!(program.sample(n - 1, &mut last) && program.sample(n - 2, &mut before));
    assert!(last.t > program.duration() && before.t < program.duration(), "{} {}", before.t, last.t);
    // The sample before is still braking, with the turn under way; the extra one holds the end pose, still.
    assert!(before.path_acceleration < 0.0 && before.angular_acceleration.norm() > 0.1, "{before:?}");
    assert_eq!((last.speed, last.path_acceleration), (0.0, 0.0));
    assert_eq!((last.velocity, last.acceleration), (Vector3::zeros(), Vector3::zeros()));
    assert_eq!((last.angular_velocity, last.angular_acceleration), (Vector3::zeros(), Vector3::zeros()));
    assert!((last.position - line.end()).norm() < 1e-12);
    assert!(math::rotation_angle_between(&last.rotation, &r1) < 1e-12);
    // The look-ahead's samples (the segment's grid) are the same, bit for bit, and so is any time past T.
    let grid = program.segment_grid(0).unwrap();
    let mut other = Sample::default();
    assert!(grid.sample(&segment, n - 1 - grid.first_sample(), &mut other));
    assert_eq!(other, last);
    assert!(program.sample_at_time(program.duration() + 0.5, &mut other));
    assert_eq!((other.path_acceleration, other.angular_acceleration), (0.0, Vector3::zeros()));
    // At T itself the law's left limit is kept.
    assert!(program.sample_at_time(program.duration(), &mut other));
    assert_eq!(other.path_acceleration, -1.5);

    // A program that ends in motion has no sample past T, and past T it keeps its state at T.
    let law = TimeLaw::constant_speed(line.length(), 0.5).unwrap();
    let moving = Segment::new(line.into(), Orientation::slerp(r0, r1, line.length()).unwrap(), law).unwrap();
    let mut program = Program::<1>::new(0.002).unwrap();
    program.push(moving).unwrap();
    assert!(program.sample_instant(program.sample_count() - 1) <= program.duration());
    let (mut at_end, mut past) = (Sample::default(), Sample::default());
    assert!(program.sample_at_time(program.duration(), &mut at_end));
    assert!(program.sample_at_time(program.duration() + 0.5, &mut past));
    assert_eq!(past, at_end);
    assert!(past.speed == 0.5 && past.angular_velocity.norm() > 0.1);
}

/// Every program sample, from the grid of the segment it belongs to, bit for bit; returns how many samples
/// each segment has.
fn check_segment_grids<const N: usize>(program: &Program<N>) -> Vec<usize> {
    let mut counts = Vec::new();
    let mut next = 0;
    for (i, segment) in program.segments().iter().enumerate() {
        let grid = program.segment_grid(i).unwrap();
        assert_eq!(grid.first_sample(), next, "segment {i} starts where the previous one ended");
        let (mut from_grid, mut from_program) = (Sample::default(), Sample::default());
        let mut j = 0;
        while grid.sample(segment, j, &mut from_grid) {
            assert!(program.sample(next + j, &mut from_program));
            assert_eq!(from_grid, from_program, "segment {i}, sample {j} (program sample {})", next + j);
            j += 1;
        }
        // The next program sample (if any) belongs to a later segment.
        if program.sample(next + j, &mut from_program) {
            assert!(from_program.segment_index > i, "sample {} is segment {i}'s", next + j);
        }
        counts.push(j);
        next += j;
    }
    assert_eq!(next, program.sample_count(), "every sample belongs to one segment");
    assert!(program.segment_grid(program.segments().len()).is_none());
    counts
}

#[test]
fn a_segment_grid_gives_each_segment_exactly_the_programs_samples() {
    // Grids that hit the junctions and the end, and grids that do not (the end snapped, or an extra
    // sample at rest).
    let mut differ = 0;
    for ts in [0.004, 0.002, 0.001, 0.0037, 0.0123, 0.05] {
        let program: Program<3> = three_segment_program(ts);
        let counts = check_segment_grids(&program);
        assert!(counts.iter().all(|&n| n > 0), "Ts = {ts}: {counts:?}");
        // What the grid replaces: the later segments sampled at `first_sample_offset + j·Ts` from their
        // own start differ from the program's samples in the last bits.
        let (mut first, mut out, mut reference) = (counts[0], Sample::default(), Sample::default());
        for (i, &n) in counts.iter().enumerate().skip(1) {
            let offset = program.first_sample_offset(i).unwrap();
            for j in 0..n.saturating_sub(1) {
                program.segments()[i].sample_at(offset + j as f64 * ts, &mut out);
                assert!(program.sample(first + j, &mut reference));
                differ += usize::from(out.position != reference.position);
            }
            first += n;
        }
    }
    assert!(differ > 0, "the offset grid gave the program's samples everywhere");
    // A middle segment shorter than one sample period has no sample of its own.
    let r = rot(v3(0.0, 1.0, 0.0), math::PI);
    let mut program = Program::<3>::new(0.01).unwrap();
    let mut from = v3(0.4, 0.0, 0.5);
    for length in [0.1003, 0.0004, 0.2] {
        let line = Line::new(from, from + v3(length, 0.0, 0.0)).unwrap();
        let law = TimeLaw::constant_speed(length, 0.2).unwrap();
        program.push(Segment::new(line.into(), Orientation::constant(r), law).unwrap()).unwrap();
        from = line.end();
    }
    let counts = check_segment_grids(&program);
    assert_eq!(counts[1], 0, "{counts:?}");
}

#[test]
fn program_snaps_the_last_sample_when_the_remainder_is_negligible() {
    // 1 m at 0.5 m/s: T = 2 s = 1000 · 2 ms (up to rounding) → samples 0..=1000, the last exactly at T.
    let line = Line::new(Vector3::zeros(), Vector3::x()).unwrap();
    let segment = Segment::new(
        line.into(),
        Orientation::constant(Rotation3::identity()),
        TimeLaw::constant_speed(1.0, 0.5).unwrap(),
    )
    .unwrap();
    let mut program = Program::<1>::new(0.002).unwrap();
    assert_eq!(program.sample_count(), 0);
    let mut out = Sample::default();
    assert!(!program.sample(0, &mut out) && !program.sample_at_time(0.0, &mut out));
    program.push(segment).unwrap();
    assert_eq!(program.sample_count(), 1001);
    assert!(program.sample(1000, &mut out));
    assert_eq!((out.t, out.position), (2.0, Vector3::x()));
    // T = 3.3 Ts, ending in motion (constant speed): samples at 0, Ts, 2Ts, 3Ts only — no fake stop.
    let ts = 2.0 / 3.3;
    let mut program = Program::<1>::new(ts).unwrap();
    program.push(segment).unwrap();
    assert_eq!(program.sample_count(), 4);
    assert!(program.sample(3, &mut out));
    assert_eq!(out.t, 3.0 * ts);
    assert!((out.speed - 0.5).abs() < 1e-15);
    assert!(!program.sample(4, &mut out));
}

#[test]
fn program_derivatives_match_finite_differences_across_segments() {
    let program: Program<3> = three_segment_program(0.001);
    let h = 1e-5;
    let floor = floors(program.sampler(), 1e4 * h);
    let mut switching = [0.0; 24];
    for (j, segment) in program.segments().iter().enumerate() {
        let start = program.segment_start_time(j).unwrap();
        for (i, b) in segment.time_law.breakpoints().iter().enumerate() {
            switching[8 * j + i] = start + b;
        }
    }
    let at = |t: f64| {
        let mut out = Sample::default();
        assert!(program.sample_at_time(t, &mut out));
        out
    };
    let mut checked = 0;
    for i in 0..1000 {
        let t = program.duration() * (i as f64 + 0.5) / 1000.0;
        if switching.iter().any(|&b| (t - b).abs() < 3.0 * h) {
            continue;
        }
        let now = at(t);
        let [v, a, w, alpha] = differences(at, t, h);
        assert_close("velocity", t, now.velocity, v, floor[0]);
        assert_close("acceleration", t, now.acceleration, a, floor[1]);
        assert_close("angular velocity", t, now.angular_velocity, w, floor[2]);
        assert_close("angular acceleration", t, now.angular_acceleration, alpha, floor[3]);
        checked += 1;
    }
    assert!(checked > 950);
    // Position and orientation are continuous at the joints.
    for j in 1..3 {
        let t = program.segment_start_time(j).unwrap();
        let (before, after) = (at(t - 1e-12), at(t));
        assert_eq!((before.segment_index, after.segment_index), (j - 1, j));
        assert!((before.position - after.position).norm() < 1e-12);
        assert!(math::rotation_angle_between(&before.rotation, &after.rotation) < 1e-10);
        assert!((before.speed - after.speed).abs() < 1e-10);
    }
}

#[test]
fn sampling_never_allocates() {
    let program: Program<8> = three_segment_program(0.001);
    assert!(program.sample_count() > 1000);
    // The counter works.
    let (counted, v) = allocations_during(|| vec![1u8; 16]);
    assert!(counted >= 1 && v.len() == 16);
    let (counted, checksum) = allocations_during(|| {
        let mut out = Sample::default();
        let mut checksum = 0.0;
        let mut sampler = program.sampler();
        while sampler.next_sample(&mut out) {
            checksum += out.position.x + out.angular_velocity.z;
        }
        for k in (0..program.sample_count()).step_by(7) {
            program.sample(k, &mut out);
            checksum += out.acceleration.y;
        }
        for segment in program.segments() {
            segment.sample_at(0.5 * segment.duration(), &mut out);
            checksum += segment.time_law.speed_at_s(0.3 * segment.path.length()) + segment.pose_at_s(0.1).0.x;
        }
        checksum
    });
    assert!(checksum.is_finite());
    assert_eq!(counted, 0, "sampling allocated {counted} times");
}

// ---------------------------------------------------------------------------------------------------------
// Validation: every error, naming its field.

#[test]
fn invalid_paths_are_rejected() {
    use TrajectoryError::*;
    let o = Vector3::zeros();
    let nan = v3(f64::NAN, 0.0, 0.0);
    assert!(matches!(Line::new(nan, Vector3::x()), Err(NonFinite { field: "line.start", .. })));
    assert!(matches!(
        Line::new(o, v3(0.0, f64::INFINITY, 0.0)),
        Err(NonFinite { field: "line.end", value: f64::INFINITY })
    ));
    assert!(matches!(Line::new(o, v3(1e-10, 0.0, 0.0)), Err(DegeneratePath { field: "line.end", .. })));
    assert!(matches!(Line::new(o, v3(1e200, 1e200, 0.0) * 1e200), Err(NonFinite { .. })));

    let (a, b, c) = (v3(1.0, 0.0, 0.0), v3(0.0, 1.0, 0.0), v3(-1.0, 0.0, 0.0));
    assert!(matches!(Arc::through_points(nan, b, c), Err(NonFinite { field: "arc.start", .. })));
    assert!(matches!(Arc::through_points(a, nan, c), Err(NonFinite { field: "arc.via", .. })));
    assert!(matches!(Arc::through_points(a, b, nan), Err(NonFinite { field: "arc.end", .. })));
    assert!(matches!(Arc::through_points(a, a, c), Err(DegeneratePath { field: "arc.via", .. })));
    assert!(matches!(Arc::through_points(a, b, a), Err(DegeneratePath { field: "arc.end", .. })));
    assert!(matches!(Arc::through_points(a, b, b), Err(DegeneratePath { field: "arc.end", .. })));
    assert_eq!(
        Arc::through_points(a, v3(2.0, 0.0, 0.0), v3(3.0, 1e-12, 0.0)),
        Err(DegeneratePath { field: "arc.via", reason: "is collinear with the start and end" })
    );

    // Nearly collinear points (the sine at the start 1.0000001e-9, just above COLLINEAR_SINE): a radius of
    // 1e8 m, whose recomputed start missed the real one by 7e-9 m, and the next segment was refused.
    let (start, end) =
        (v3(1.1838396115694156, -0.1, -0.015505846660787182), v3(1.1838396115694156, 0.29, -0.015505846660787182));
    let via = v3(1.1838396117694156, 0.1, -0.015505846660787182);
    match Arc::through_points(start, via, end) {
        Err(ArcTooLarge { field: "arc.via", radius, max }) => {
            assert!(radius > 1e7 && max == ARC_MAX_RADIUS_M, "{radius}")
        }
        other => panic!("{other:?}"),
    }
    // Just within the bound, an arc starts and ends at its points far within the junction tolerance.
    let r = 0.9 * ARC_MAX_RADIUS_M;
    let centre = v3(1.0 - r, 0.0, 0.3);
    let on = |phi: f64| centre + v3(phi.cos(), phi.sin(), 0.0) * r;
    let big = Arc::through_points(on(-5e-5), on(1e-5), on(5e-5)).unwrap();
    assert!((big.radius() - r).abs() < 1e-3 && (big.start() - on(-5e-5)).norm() < 1e-3 * JUNCTION_POSITION_M);
    assert!((big.end() - on(5e-5)).norm() < 1e-9, "{}", (big.end() - on(5e-5)).norm());
    let z = Vector3::z();
    assert!(matches!(
        Arc::from_center(o, z, v3(1.1 * ARC_MAX_RADIUS_M, 0.0, 0.0), 1e-5),
        Err(ArcTooLarge { field: "arc.center", .. })
    ));
    let big = Arc::from_center(o, z, v3(r, 0.0, 0.0), 1e-4).unwrap();
    assert!((big.start() - v3(r, 0.0, 0.0)).norm() < 1e-3 * JUNCTION_POSITION_M);
    assert!(matches!(Arc::from_center(nan, z, a, 1.0), Err(NonFinite { field: "arc.center", .. })));
    assert!(matches!(Arc::from_center(o, nan, a, 1.0), Err(NonFinite { field: "arc.axis", .. })));
    assert!(matches!(Arc::from_center(o, z, nan, 1.0), Err(NonFinite { field: "arc.start", .. })));
    assert!(matches!(Arc::from_center(o, z, a, f64::NAN), Err(NonFinite { field: "arc.angle_rad", .. })));
    assert!(matches!(Arc::from_center(o, o, a, 1.0), Err(DegeneratePath { field: "arc.axis", .. })));
    assert!(matches!(Arc::from_center(o, z, v3(0.0, 0.0, 1.0), 1.0), Err(DegeneratePath { field: "arc.start", .. })));
    assert!(matches!(Arc::from_center(o, z, v3(1.0, 0.0, 0.1), 1.0), Err(DegeneratePath { field: "arc.start", .. })));
    assert!(matches!(Arc::from_center(o, z, a, 0.0), Err(DegeneratePath { field: "arc.angle_rad", .. })));
    assert!(matches!(Arc::from_center(o, z, a, 1e-12), Err(DegeneratePath { field: "arc.angle_rad", .. })));
    assert!(matches!(Arc::from_center(o, z, a, 7.0), Err(OutOfRange { field: "arc.angle_rad", value: 7.0, .. })));
}

#[test]
fn invalid_orientations_and_time_laws_are_rejected() {
    use TrajectoryError::*;
    let i = Rotation3::identity();
    let bad = Rotation3::from_matrix_unchecked(i.matrix() * 1.01);
    let reflection = Rotation3::from_matrix_unchecked(-i.matrix());
    let nan = Rotation3::from_matrix_unchecked(i.matrix() * f64::NAN);
    assert!(matches!(Orientation::slerp(i, i, 0.0), Err(NonPositive { field: "orientation.path_length", value: 0.0 })));
    assert!(matches!(Orientation::slerp(i, i, f64::NAN), Err(NonFinite { field: "orientation.path_length", .. })));
    assert!(matches!(Orientation::slerp(bad, i, 1.0), Err(NotOrthonormal { field: "orientation.start", .. })));
    assert!(matches!(Orientation::slerp(i, reflection, 1.0), Err(NotOrthonormal { field: "orientation.end", .. })));
    assert!(matches!(Orientation::slerp(i, nan, 1.0), Err(NonFinite { field: "orientation.end", .. })));
    // A half turn, or nearly: rounding would pick its direction.
    let max = math::PI - SLERP_MAX_ANGLE_MARGIN_RAD;
    let axis = v3(0.2, -0.4, 0.9);
    for angle in [math::PI, math::PI - 1e-9, math::PI - 0.5 * SLERP_MAX_ANGLE_MARGIN_RAD] {
        match Orientation::slerp(i, rot(axis, angle), 1.0) {
            Err(TurnTooLarge { field: "orientation.end", angle: found, max: m }) => {
                assert!((found - angle).abs() < 1e-12 && m == max, "{angle}: {found}");
            }
            other => panic!("{angle}: {other:?}"),
        }
    }
    assert!(Orientation::slerp(i, rot(axis, max - 1e-9), 1.0).is_ok());
    // The review's case: the tool of examples/fig10.toml turned by π about its own z axis.
    let start = rotation_from_quaternion_wxyz("start", [0.0, 0.9238795325112867, 0.0, 0.3826834323650897]).unwrap();
    let turned = rotation_from_quaternion_wxyz("end", [-0.3826834323650897, 0.0, -0.9238795325112867, 0.0]).unwrap();
    assert!(matches!(Orientation::slerp(start, turned, 0.5), Err(TurnTooLarge { .. })));

    assert!(matches!(TimeLaw::constant_speed(0.0, 1.0), Err(NonPositive { field: "time_law.length", .. })));
    assert!(matches!(TimeLaw::constant_speed(1.0, -1.0), Err(NonPositive { field: "time_law.speed", value: -1.0 })));
    assert!(matches!(TimeLaw::constant_speed(1.0, f64::INFINITY), Err(NonFinite { field: "time_law.speed", .. })));
    assert!(matches!(TimeLaw::trapezoid(1.0, 0.0, 1.0), Err(NonPositive { field: "time_law.max_speed", .. })));
    assert!(matches!(TimeLaw::trapezoid(1.0, 1.0, -2.0), Err(NonPositive { field: "time_law.max_acceleration", .. })));
    assert!(matches!(TimeLaw::trapezoid(f64::NAN, 1.0, 1.0), Err(NonFinite { field: "time_law.length", .. })));
    assert!(matches!(TimeLaw::double_s(1.0, 1.0, 1.0, 0.0), Err(NonPositive { field: "time_law.max_jerk", .. })));
    assert!(matches!(
        TimeLaw::double_s(1.0, 1.0, 0.0, 1.0),
        Err(NonPositive { field: "time_law.max_acceleration", .. })
    ));
    assert!(matches!(TimeLaw::double_s(1.0, f64::NAN, 1.0, 1.0), Err(NonFinite { field: "time_law.max_speed", .. })));
    assert!(matches!(TimeLaw::double_s(-1.0, 1.0, 1.0, 1.0), Err(NonPositive { field: "time_law.length", .. })));
}

#[test]
fn invalid_segments_and_programs_are_rejected() {
    use TrajectoryError::*;
    let i = Rotation3::identity();
    let line = Line::new(Vector3::zeros(), Vector3::x()).unwrap();
    let law = TimeLaw::constant_speed(1.0, 0.5).unwrap();
    assert!(matches!(
        Segment::new(line.into(), Orientation::constant(i), TimeLaw::constant_speed(1.1, 0.5).unwrap()),
        Err(LengthMismatch { field: "segment.time_law", expected: 1.0, found: 1.1 })
    ));
    assert!(matches!(
        Segment::new(line.into(), Orientation::slerp(i, i, 2.0).unwrap(), law),
        Err(LengthMismatch { field: "segment.orientation", expected: 1.0, found: 2.0 })
    ));
    let skewed = Rotation3::from_matrix_unchecked(i.matrix() * 2.0);
    assert!(matches!(
        Segment::new(line.into(), Orientation::constant(skewed), law),
        Err(NotOrthonormal { field: "segment.orientation", .. })
    ));

    assert!(matches!(Program::<2>::new(0.0), Err(NonPositive { field: "sample_time", .. })));
    assert!(matches!(Program::<2>::new(f64::NAN), Err(NonFinite { field: "sample_time", .. })));
    let segment = Segment::new(line.into(), Orientation::constant(i), law).unwrap();
    let mut program = Program::<2>::new(0.01).unwrap();
    program.push(segment).unwrap();
    // Does not start where the previous one ends.
    assert!(matches!(program.push(segment), Err(Discontinuity { segment: 1, field: "position", .. })));
    let next = Line::new(Vector3::x(), v3(1.0, 1.0, 0.0)).unwrap();
    let turned = Orientation::constant(rot(Vector3::z(), 1e-6));
    assert!(matches!(
        program.push(Segment::new(next.into(), turned, law).unwrap()),
        Err(Discontinuity { segment: 1, field: "orientation", .. })
    ));
    let slower = TimeLaw::constant_speed(1.0, 0.4).unwrap();
    assert!(matches!(
        program.push(Segment::new(next.into(), Orientation::constant(i), slower).unwrap()),
        Err(Discontinuity { segment: 1, field: "speed", .. })
    ));
    // A bypassed constructor is still checked.
    let mismatched = Segment {
        path: next.into(),
        orientation: Orientation::constant(i),
        time_law: TimeLaw::constant_speed(3.0, 0.5).unwrap(),
    };
    assert!(matches!(program.push(mismatched), Err(LengthMismatch { .. })));
    assert_eq!(program.segments().len(), 1);
    program.push(Segment::new(next.into(), Orientation::constant(i), law).unwrap()).unwrap();
    let third = Line::new(v3(1.0, 1.0, 0.0), v3(2.0, 1.0, 0.0)).unwrap();
    assert_eq!(
        program.push(Segment::new(third.into(), Orientation::constant(i), law).unwrap()),
        Err(ProgramFull { capacity: 2 })
    );
    assert_eq!(program.segments().len(), 2);
    assert!((program.duration() - 4.0).abs() < 1e-15);
}

#[test]
fn errors_display_their_field_and_value() {
    let half_turn = Orientation::slerp(Rotation3::identity(), rot(Vector3::z(), math::PI), 1.0).unwrap_err();
    let far = Arc::from_center(Vector3::zeros(), Vector3::z(), v3(2e4, 0.0, 0.0), 1e-5).unwrap_err();
    let cases: [(TrajectoryError, &[&str]); 6] = [
        (half_turn, &["orientation.end", "3.14159", "180°", "split"]),
        (far, &["arc.center", "20000 m", "10000 m", "line"]),
        (TimeLaw::constant_speed(1.0, -2.5).unwrap_err(), &["time_law.speed", "-2.5"]),
        (rotation_from_quaternion_wxyz("target", [2.0, 0.0, 0.0, 0.0]).unwrap_err(), &["target", "2"]),
        (TimeLaw::trapezoid(0.05, 0.5, 2.0).unwrap().require_max_speed().unwrap_err(), &["time_law.max_speed", "0.5"]),
        (Line::new(Vector3::zeros(), Vector3::zeros()).unwrap_err(), &["line.end", "coincides"]),
    ];
    for (error, needles) in cases {
        let text = error.to_string();
        for needle in needles {
            assert!(text.contains(needle), "{text:?} lacks {needle:?}");
        }
        let _: &dyn std::error::Error = &error;
    }
}

// ---------------------------------------------------------------------------------------------------------
// Property tests over random lines and arcs.

fn point() -> impl Strategy<Value = Vector3<f64>> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| v3(x, y, z))
}

fn direction() -> impl Strategy<Value = Vector3<f64>> {
    (0.0..math::TAU, -1.0..1.0f64).prop_map(|(azimuth, z)| {
        let r = (1.0 - z * z).sqrt();
        v3(r * azimuth.cos(), r * azimuth.sin(), z)
    })
}

fn rotation() -> impl Strategy<Value = Rotation3<f64>> {
    (direction(), 0.0..3.1f64).prop_map(|(axis, angle)| rot(axis, angle))
}

/// (kind, max speed, max acceleration, max jerk).
fn law_parameters() -> impl Strategy<Value = (u8, f64, f64, f64)> {
    (0u8..4, 0.05..1.0f64, 0.2..5.0f64, 2.0..100.0f64)
}

fn make_law(length: f64, (kind, v, a, j): (u8, f64, f64, f64)) -> TimeLaw {
    match kind {
        0 => TimeLaw::constant_speed(length, v),
        1 => TimeLaw::trapezoid(length, v, a),
        2 => TimeLaw::trapezoid_with_speeds(length, 0.5 * v, v, 0.0, a.max(v * v / length)),
        _ => TimeLaw::double_s(length, v, a, j),
    }
    .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_lines(start in point(), end in point(), r0 in rotation(), r1 in rotation(), params in law_parameters()) {
        prop_assume!((end - start).norm() > 0.05);
        let line = Line::new(start, end).unwrap();
        prop_assert!((line.length() - (end - start).norm()).abs() < 1e-15);
        let path = Path::Line(line);
        prop_assert!((path.point(line.length()).position - end).norm() < 1e-15);
        let law = make_law(line.length(), params);
        let segment = Segment::new(path, Orientation::slerp(r0, r1, line.length()).unwrap(), law).unwrap();
        prop_assert!(check_derivatives(&segment, 60) > 40);
        let end_sample = sample(&segment, segment.duration());
        prop_assert!((end_sample.position - end).norm() < 1e-12);
        prop_assert!(math::rotation_angle_between(&end_sample.rotation, &r1) < 1e-12);
        prop_assert!((end_sample.speed - law.end_speed()).abs() < 1e-12);
    }

    #[test]
    fn random_arcs_through_points(
        center in point(), axis in direction(), radius in 0.05..1.0f64, angle in 0.2..6.0f64, via in 0.1..0.9f64,
        r0 in rotation(), r1 in rotation(), params in law_parameters(),
    ) {
        let (u, v, w) = frame(axis);
        let at = |phi: f64| center + (u * phi.cos() + v * phi.sin()) * radius;
        let arc = Arc::through_points(at(0.0), at(via * angle), at(angle)).unwrap();
        prop_assert!((arc.center() - center).norm() < 1e-9 * (1.0 + center.norm()));
        prop_assert!((arc.radius() - radius).abs() < 1e-9);
        prop_assert!((arc.axis() - w).norm() < 1e-9);
        prop_assert!((arc.angle() - angle).abs() < 1e-9);
        let path = Path::Arc(arc);
        prop_assert!((path.point(via * angle * arc.radius()).position - at(via * angle)).norm() < 1e-9);
        prop_assert!((path.end() - at(angle)).norm() < 1e-9);
        for k in 0..=10 {
            let p = path.point(arc.length() * k as f64 / 10.0);
            prop_assert!(((p.position - arc.center()).norm() - arc.radius()).abs() < 1e-12);
            prop_assert!((p.tangent.norm() - 1.0).abs() < 1e-14);
            prop_assert!((p.curvature_vector.norm() - 1.0 / arc.radius()).abs() < 1e-12 / arc.radius());
        }
        let segment = Segment::new(path, Orientation::slerp(r0, r1, arc.length()).unwrap(), make_law(arc.length(), params)).unwrap();
        prop_assert!(check_derivatives(&segment, 60) > 40);
    }

    #[test]
    fn random_arcs_from_center(
        center in point(), axis in direction(), radius in 0.05..1.0f64, angle in -math::TAU..math::TAU, params in law_parameters(),
    ) {
        prop_assume!(angle.abs() > 0.1);
        let (u, _, _) = frame(axis);
        let start = center + u * radius;
        let arc = Arc::from_center(center, axis * 3.0, start, angle).unwrap();
        prop_assert!((arc.start() - start).norm() < 1e-14);
        prop_assert!((arc.length() - radius * angle.abs()).abs() < 1e-12);
        let expected_end = center + rot(axis, angle) * (start - center);
        prop_assert!((arc.end() - expected_end).norm() < 1e-12);
        // The polyline of the path has the analytic length.
        let n = 2000;
        let mut polyline = 0.0;
        for k in 0..n {
            let (a, b) = (arc.point(arc.length() * k as f64 / n as f64), arc.point(arc.length() * (k + 1) as f64 / n as f64));
            polyline += (b.position - a.position).norm();
        }
        let chord_error = arc.length() * (angle / n as f64).powi(2) / 24.0;
        prop_assert!((polyline - arc.length()).abs() <= 1.5 * chord_error + 1e-12);
        let segment = Segment::new(arc.into(), Orientation::constant(Rotation3::identity()), make_law(arc.length(), params)).unwrap();
        prop_assert!(check_derivatives(&segment, 60) > 40);
    }

    #[test]
    fn random_double_s_respects_its_bounds(length in 0.001..3.0f64, v in 0.01..2.0f64, a in 0.1..10.0f64, j in 1.0..500.0f64) {
        let law = TimeLaw::double_s(length, v, a, j).unwrap();
        prop_assert!(law.peak_speed() <= v * (1.0 + 1e-12));
        prop_assert!(law.peak_acceleration() <= a * (1.0 + 1e-12));
        check_time_law(&law, v, a, Some(j));
        // The textbook time: with no lowering T = L/v + v/a + a/j.
        if law.peak_speed() == v && v * j >= a * a {
            prop_assert!((law.duration() - (length / v + v / a + a / j)).abs() < 1e-9 * law.duration());
        }
    }

    #[test]
    fn random_trapezoid_respects_its_bounds(length in 0.001..3.0f64, v in 0.01..2.0f64, a in 0.1..10.0f64) {
        let law = TimeLaw::trapezoid(length, v, a).unwrap();
        check_time_law(&law, v, a, None);
        let expected = if v * v <= a * length { length / v + v / a } else { 2.0 * (length / a).sqrt() };
        prop_assert!((law.duration() - expected).abs() < 1e-12 * expected);
    }
}
