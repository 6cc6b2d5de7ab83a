//! Scalar maths that works with and without `std`, plus small rotation helpers shared by every block.
//!
//! With the `std` feature the functions call the platform's libm through `num-traits`; without it they
//! use the pure-Rust `libm`. Either way they are plain `f64` functions.

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use num_traits::Float;

/// Full circle, 2π.
pub const TAU: f64 = core::f64::consts::TAU;
/// π.
pub const PI: f64 = core::f64::consts::PI;

/// sin x.
#[inline(always)]
pub fn sin(x: f64) -> f64 {
    Float::sin(x)
}
/// cos x.
#[inline(always)]
pub fn cos(x: f64) -> f64 {
    Float::cos(x)
}
/// (sin x, cos x).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    Float::sin_cos(x)
}
/// atan2(y, x).
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    Float::atan2(y, x)
}
/// acos x (x is clamped to [−1, 1] first, so rounding never yields NaN).
#[inline(always)]
pub fn acos_clamped(x: f64) -> f64 {
    Float::acos(x.clamp(-1.0, 1.0))
}
/// √x.
#[inline(always)]
pub fn sqrt(x: f64) -> f64 {
    Float::sqrt(x)
}
/// |x|.
#[inline(always)]
pub fn abs(x: f64) -> f64 {
    Float::abs(x)
}
/// ⌊x⌋.
#[inline(always)]
pub fn floor(x: f64) -> f64 {
    Float::floor(x)
}
/// ⌈x⌉.
#[inline(always)]
pub fn ceil(x: f64) -> f64 {
    Float::ceil(x)
}
/// x rounded half away from zero. Bit for bit `f64::round`, without its library call for |x| < 2⁵²
/// (every angle the solvers unwrap): the integer conversion truncates exactly there, and x − trunc x is exact.
#[inline(always)]
pub fn round(x: f64) -> f64 {
    const EXACT: f64 = 4_503_599_627_370_496.0; // 2⁵²: beyond it every f64 is an integer
    if Float::abs(x) < EXACT {
        let t = x as i64 as f64;
        let f = x - t;
        if f >= 0.5 {
            t + 1.0
        } else if f <= -0.5 {
            t - 1.0
        } else {
            Float::copysign(t, x) // keeps −0.0 for −0.5 < x ≤ −0.0
        }
    } else {
        Float::round(x)
    }
}
/// hypot(x, y) = √(x² + y²) without undue overflow.
#[inline(always)]
pub fn hypot(x: f64, y: f64) -> f64 {
    Float::hypot(x, y)
}

/// Wraps an angle to (−π, π].
#[inline]
pub fn wrap_to_pi(angle: f64) -> f64 {
    // Already there: the reduction below would return it unchanged, bit for bit (|angle/2π| < 1/2 rounds
    // to 0), so it is skipped (most calls).
    if angle > -PI && angle < PI {
        return angle;
    }
    let wrapped = angle - TAU * round(angle / TAU);
    if wrapped <= -PI {
        wrapped + TAU
    } else {
        wrapped
    }
}

/// The value `angle + 2πn` (integer n) nearest to `reference`.
#[inline]
pub fn unwrap_near(angle: f64, reference: f64) -> f64 {
    reference + wrap_to_pi(angle - reference)
}

/// Skew-symmetric matrix `[v]×` such that `[v]× w = v × w`.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation by `angle` (rad) about the unit axis `axis` (Rodrigues' formula).
#[inline]
pub fn axis_angle(axis: &Unit<Vector3<f64>>, angle: f64) -> Rotation3<f64> {
    let (s, c) = sin_cos(angle);
    let k = skew(axis.as_ref());
    Rotation3::from_matrix_unchecked(Matrix3::identity() + k * s + k * k * (1.0 - c))
}

/// Angle (rad, in [0, π]) of the relative rotation `aᵀ b`, computed robustly for small angles.
#[inline]
pub fn rotation_angle_between(a: &Rotation3<f64>, b: &Rotation3<f64>) -> f64 {
    let (sin_angle, cos_angle) = rotation_angle_parts(a, b);
    atan2(sin_angle, cos_angle)
}

/// (sin θ, cos θ) of the angle θ of `aᵀ b`, unnormalised as computed (sin θ ≥ 0, or NaN):
/// [`rotation_angle_between`] is `atan2` of these, bit for bit.
#[inline]
pub fn rotation_angle_parts(a: &Rotation3<f64>, b: &Rotation3<f64>) -> (f64, f64) {
    let rel = a.matrix().transpose() * b.matrix();
    let sin_half_vec = Vector3::new(rel[(2, 1)] - rel[(1, 2)], rel[(0, 2)] - rel[(2, 0)], rel[(1, 0)] - rel[(0, 1)]);
    // 2 sin θ = ‖vee(R − Rᵀ)‖, 1 + 2 cos θ = tr R: atan2 keeps full precision near 0 and near π.
    (0.5 * sin_half_vec.norm(), 0.5 * (rel.trace() - 1.0))
}

/// True if every element is finite.
#[inline]
pub fn all_finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_and_unwrap() {
        assert!((wrap_to_pi(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_to_pi(-PI) - PI).abs() < 1e-12);
        assert!((unwrap_near(0.1, 2.0 * TAU) - (2.0 * TAU + 0.1)).abs() < 1e-12);
    }

    #[test]
    fn rodrigues_matches_nalgebra() {
        let axis = Unit::new_normalize(Vector3::new(0.3, -0.2, 0.9));
        let ours = axis_angle(&axis, 0.7);
        let theirs = Rotation3::from_axis_angle(&axis, 0.7);
        assert!((ours.matrix() - theirs.matrix()).norm() < 1e-14);
        assert!((rotation_angle_between(&Rotation3::identity(), &ours) - 0.7).abs() < 1e-14);
    }
}

/// A number as error messages show it: the shortest text that parses back to the same `f64`, in exponent
/// form below 1e-5 and from 1e16 in magnitude, so that `1e-300` is not printed with 300 digits (−0 is shown
/// as `0`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shown(pub f64);

impl core::fmt::Display for Shown {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let v = self.0;
        if v == 0.0 {
            f.write_str("0")
        } else if (1e-5..1e16).contains(&abs(v)) {
            write!(f, "{v}")
        } else {
            write!(f, "{v:e}")
        }
    }
}
