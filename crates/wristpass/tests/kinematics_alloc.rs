//! The kinematics API allocates nothing: FK (closed form and DH product), IK (all solutions and the
//! continuity solver), Jacobian, bias acceleration, decoupled joint rates and accelerations, also on their
//! error paths, for every preset and for a robot with a tool and a base.
//!
//! A counting global allocator wraps `System`; it counts on the current thread only (thread-local
//! counter), so tests running concurrently on other threads do not interfere.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector6};
use wristpass::kinematics::{presets, IkSolutions, Joints, Robot};

/// Calls per function and robot inside the counted region.
const CALLS: usize = 200;

struct CountingAllocator;

thread_local! {
    static THREAD_ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count_one() {
    // `try_with`: the allocator may run while the thread-local is being torn down.
    let _ = THREAD_ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every call is forwarded unchanged to `System`; the counter has no effect on the memory.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Allocations made on this thread while `f` runs.
fn allocations_in<R>(f: impl FnOnce() -> R) -> u64 {
    let before = THREAD_ALLOCATIONS.with(Cell::get);
    black_box(f());
    THREAD_ALLOCATIONS.with(Cell::get) - before
}

/// Every preset, plus the paper robot with a tool and a rotated, shifted base (non-identity fast paths).
fn robots() -> Vec<(String, Robot)> {
    let mut v: Vec<(String, Robot)> = presets::PRESETS.iter().map(|p| (p.name.to_string(), (p.build)())).collect();
    let tool =
        Isometry3::from_parts(Translation3::new(0.02, -0.01, 0.15), UnitQuaternion::from_euler_angles(0.1, -0.3, 0.7));
    let base =
        Isometry3::from_parts(Translation3::new(0.3, -0.2, 0.45), UnitQuaternion::from_euler_angles(0.0, 0.1, 0.4));
    let comau = presets::comau_smart_six().with_tool(tool).and_then(|r| r.with_base(base));
    v.push(("comau-smart-six + tool + base".to_string(), comau.unwrap()));
    v
}

/// Fixed configurations: regular, wrist-singular (q5 = 0) and nearly singular, prepared before counting.
fn configurations() -> [Joints; 4] {
    [
        Joints::new(0.3, -1.2, 0.4, 0.5, 0.6, -0.2),
        Joints::new(-0.7, -0.4, -0.3, 1.1, -1.3, 2.0),
        Joints::new(0.2, -0.9, 0.1, 0.4, 0.0, 0.3),
        Joints::new(1.0, -1.0, 0.2, -0.6, 1e-7, 0.9),
    ]
}

#[test]
fn the_counter_sees_allocations_on_this_thread() {
    let n = allocations_in(|| {
        let v: Vec<u64> = black_box((0..100).collect());
        v.len()
    });
    assert!(n >= 1, "the counting allocator does not count ({n})");
}

#[test]
fn forward_kinematics_allocates_nothing() {
    for (name, robot) in robots() {
        for q in configurations() {
            let n = allocations_in(|| {
                let mut acc = 0.0;
                for _ in 0..CALLS {
                    acc += black_box(&robot).forward(black_box(&q)).translation.x;
                    acc += robot.forward_matrix(black_box(&q)).0.y;
                    acc += robot.link_frames(black_box(&q)).tcp.translation.z;
                    acc += robot.wrist_center(black_box(&q)).x;
                }
                acc
            });
            assert_eq!(n, 0, "{name}: forward / forward_matrix / link_frames / wrist_center allocated {n} times");
        }
    }
}

#[test]
fn inverse_kinematics_allocates_nothing() {
    for (name, robot) in robots() {
        for q in configurations() {
            let pose = robot.forward(&q);
            let (position, rotation) = robot.forward_matrix(&q);
            let near = q + Joints::repeat(0.01);
            let mut solutions = IkSolutions::new();
            let n = allocations_in(|| {
                let mut acc = 0usize;
                for _ in 0..CALLS {
                    robot.inverse(black_box(&pose), &mut solutions).unwrap();
                    acc += solutions.len();
                    robot.inverse_matrix(black_box(&position), rotation.matrix(), &mut solutions).unwrap();
                    acc += solutions.nearest_index(&near).unwrap_or(0);
                    acc += robot.inverse_near(black_box(&pose), black_box(&near)).is_ok() as usize;
                    acc += robot.inverse_near_matrix(&position, rotation.matrix(), black_box(&near)).is_ok() as usize;
                    acc += robot.inverse_near_rotation(&position, &rotation, black_box(&near)).is_ok() as usize;
                }
                acc
            });
            assert_eq!(n, 0, "{name}: inverse / inverse_matrix / inverse_near* allocated {n} times");
        }
    }
}

#[test]
fn inverse_kinematics_error_paths_allocate_nothing() {
    for (name, robot) in robots() {
        let far = Isometry3::translation(50.0, 0.0, 0.0);
        let nan = Isometry3::translation(f64::NAN, 0.0, 0.0);
        let pose = robot.forward(&configurations()[0]);
        let bad_near = Joints::repeat(f64::INFINITY);
        let mut solutions = IkSolutions::new();
        let n = allocations_in(|| {
            let mut errors = 0usize;
            for _ in 0..CALLS {
                errors += robot.inverse(black_box(&far), &mut solutions).is_err() as usize;
                errors += robot.inverse(black_box(&nan), &mut solutions).is_err() as usize;
                errors += robot.inverse_near(black_box(&far), &Joints::zeros()).is_err() as usize;
                errors += robot.inverse_near(black_box(&pose), black_box(&bad_near)).is_err() as usize;
            }
            errors
        });
        assert_eq!(n, 0, "{name}: IK error paths allocated {n} times");
    }
}

#[test]
fn differential_kinematics_allocates_nothing() {
    let twist = Vector6::new(0.1, -0.2, 0.05, 0.3, -0.1, 0.2);
    let acceleration = Vector6::new(-0.5, 0.2, 0.1, 0.4, 0.3, -0.2);
    let qd = Joints::new(0.4, -0.3, 0.2, 1.0, -0.8, 0.6);
    for (name, robot) in robots() {
        for q in configurations() {
            let n = allocations_in(|| {
                let mut acc = 0.0;
                for _ in 0..CALLS {
                    acc += black_box(&robot).jacobian(black_box(&q))[(0, 0)];
                    acc += robot.bias_acceleration(black_box(&q), black_box(&qd))[2];
                    // Singular configurations return errors; both paths must be allocation-free.
                    acc += robot.joint_velocities(black_box(&q), black_box(&twist)).map_or(1.0, |v| v[0]);
                    acc +=
                        robot.joint_accelerations(black_box(&q), &qd, black_box(&acceleration)).map_or(1.0, |v| v[5]);
                    acc += robot.wrist_axes_in_tool(black_box(&q)).z5.x;
                    acc += robot.angular_manipulability(black_box(&q)).semi_axes[0];
                }
                acc
            });
            assert_eq!(n, 0, "{name}: differential kinematics allocated {n} times");
        }
        // Non-finite input (error path).
        let n = allocations_in(|| robot.joint_velocities(&Joints::repeat(f64::NAN), &twist).is_err());
        assert_eq!(n, 0, "{name}: joint_velocities error path allocated");
    }
}
