//! The safety rules that do not depend on the protocol: the start check, the tracking error, and the
//! braking stop that replaces the program's commands after its end or on any fault.
//!
//! A stop by "repeat the last command" would ask a moving joint for an infinite deceleration. The
//! [`Brake`] instead slows every joint at its acceleration bound until it stands, so every step it sends
//! keeps the velocity and acceleration bounds (checked by the same backward differences as the strict
//! checker). The joints then leave the Cartesian path for the few cycles of the stop.

use wristpass::kinematics::Joints;
use wristpass::sas::JointBounds;

/// Share of the acceleration bound the brake uses, so that rounding never crosses the bound.
const BRAKE_SHARE: f64 = 1.0 - 1e-6;

/// The joint farthest from `expected`: (joint 1..=6, |actual − expected| in rad).
pub fn largest_difference(actual: &Joints, expected: &Joints) -> (usize, f64) {
    let mut worst = (1, 0.0);
    for i in 0..6 {
        let d = (actual[i] - expected[i]).abs();
        // NaN compares false: keep it visible as the worst.
        if d.is_nan() || d > worst.1 {
            worst = (i + 1, d);
            if d.is_nan() {
                break;
            }
        }
    }
    worst
}

/// A braking stop in joint space, at the acceleration bounds, then standing still.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Brake {
    q: Joints,
    v: Joints,
    deceleration: [f64; 6],
    sample_time: f64,
}

impl Brake {
    /// Starts from the last two commands (`newest`, `previous`), i.e. from the velocity
    /// (newest − previous)/T, with the per-joint deceleration allowed by `bounds`.
    pub fn new(newest: &Joints, previous: &Joints, bounds: &JointBounds, sample_time: f64) -> Self {
        let v = (newest - previous) / sample_time;
        let deceleration = core::array::from_fn(|i| {
            // Slowing a positive velocity is a negative acceleration, bounded by q̈⁻, and vice versa.
            let bound = if v[i] > 0.0 { -bounds.acceleration_min[i] } else { bounds.acceleration_max[i] };
            bound * BRAKE_SHARE
        });
        Self { q: *newest, v, deceleration, sample_time }
    }

    /// The next command.
    pub fn step(&mut self) -> Joints {
        for i in 0..6 {
            let dv = self.deceleration[i] * self.sample_time;
            self.v[i] = if self.v[i].abs() <= dv { 0.0 } else { self.v[i] - dv.copysign(self.v[i]) };
            self.q[i] += self.v[i] * self.sample_time;
        }
        self.q
    }

    /// True once every joint stands.
    pub fn at_rest(&self) -> bool {
        self.v.iter().all(|v| *v == 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wristpass::kinematics::JointLimits;
    use wristpass::sas::StrictChecker;

    #[test]
    fn the_brake_stops_within_the_bounds() {
        let bounds = JointBounds::symmetric(10.0, 25.0);
        let t = 0.004;
        let previous = Joints::new(0.0, 0.1, -0.2, 0.3, 0.0, 1.0);
        let newest = previous + Joints::new(9.9, -9.9, 0.5, 0.0, -3.0, 1e-9) * t;
        // The brake keeps the rate bounds; positions are not its business here.
        let mut checker =
            StrictChecker::with_limits(JointLimits::unlimited(), bounds, t).with_history(newest, previous, 2);
        let mut brake = Brake::new(&newest, &previous, &bounds, t);
        let mut cycles = 0;
        while !brake.at_rest() {
            assert!(checker.push(&brake.step()), "{:?}", checker.first_violation);
            cycles += 1;
            assert!(cycles < 200);
        }
        // 9.9 rad/s at 25 rad/s² stops in 0.396 s, i.e. 100 cycles of 4 ms.
        assert!((99..=101).contains(&cycles), "{cycles}");
        let rest = brake.step();
        assert_eq!(rest, brake.step());
        assert!(checker.push(&rest));
    }

    #[test]
    fn the_largest_difference_names_the_joint() {
        let a = Joints::new(0.0, 0.1, 0.0, 0.0, -0.3, 0.0);
        assert_eq!(largest_difference(&a, &Joints::zeros()), (5, 0.3));
        let mut b = a;
        b[2] = f64::NAN;
        assert!(largest_difference(&b, &Joints::zeros()).1.is_nan());
    }
}
