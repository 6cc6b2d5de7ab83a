//! Tool orientation along a path, `R(s)`, and its derivatives with respect to the arc length.

use nalgebra::{Matrix3, Quaternion, Rotation3, Unit, UnitQuaternion, Vector3};

use super::{check_finite, check_positive, TrajectoryError};
use crate::{math, tolerances};

/// The orientation at arc length `s`, in the base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientationPoint {
    /// `R(s)`.
    pub rotation: Rotation3<f64>,
    /// `w(s)`, the angular velocity per unit path speed (rad/m), base frame: `ω = w ṡ`.
    pub angular_rate: Vector3<f64>,
    /// `w′(s) = dw/ds` (rad/m²), base frame: `α = w s̈ + w′ ṡ²`.
    pub angular_rate_derivative: Vector3<f64>,
}

/// SLERP from `R0` to `R1` spread over a path of length `L`, rotation proportional to `s`:
/// `R(s) = R0 · Exp((s/L) · θ [k]×)`, where `(k, θ)` is the axis–angle of `R0ᵀ R1`,
/// `θ ∈ [0, π −` [`SLERP_MAX_ANGLE_MARGIN_RAD`](tolerances::SLERP_MAX_ANGLE_MARGIN_RAD)`]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slerp {
    start: Rotation3<f64>,
    end: Rotation3<f64>,
    axis: Unit<Vector3<f64>>,
    angle: f64,
    path_length: f64,
    angular_rate: Vector3<f64>,
}

impl Slerp {
    /// `R0`.
    pub fn start(&self) -> Rotation3<f64> {
        self.start
    }

    /// The requested `R1` (as given; [`Orientation::end`] returns the computed `R(L)`).
    pub fn target(&self) -> Rotation3<f64> {
        self.end
    }

    /// Unit axis `k` of `R0ᵀ R1`, in the frame of `R0` (the base-frame axis is `R0 k`).
    pub fn axis(&self) -> Unit<Vector3<f64>> {
        self.axis
    }

    /// Total rotation angle `θ ∈ [0, π − ε]` (rad), `ε =`
    /// [`SLERP_MAX_ANGLE_MARGIN_RAD`](tolerances::SLERP_MAX_ANGLE_MARGIN_RAD).
    pub fn angle(&self) -> f64 {
        self.angle
    }

    /// Path length `L` (m) over which the rotation is spread.
    pub fn path_length(&self) -> f64 {
        self.path_length
    }

    /// The constant base-frame angular rate `R0 k θ / L` (rad/m).
    pub fn angular_rate(&self) -> Vector3<f64> {
        self.angular_rate
    }
}

/// How the tool orientation evolves along a path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Orientation {
    /// The same orientation all along the path.
    Constant(Rotation3<f64>),
    /// SLERP to a target orientation, rotation proportional to `s` (see [`Slerp`]).
    Slerp(Slerp),
}

impl Orientation {
    /// A constant orientation.
    pub fn constant(r: Rotation3<f64>) -> Self {
        Self::Constant(r)
    }

    /// SLERP from `start` to `end` over a path of length `path_length` (m), the shorter way round. A turn of
    /// (nearly) π is refused: its direction is ambiguous, so rounding would pick it; split it in two.
    ///
    /// # Errors
    /// [`TrajectoryError::NonFinite`] / [`TrajectoryError::NonPositive`] naming
    /// `"orientation.path_length"`; [`TrajectoryError::NonFinite`] / [`TrajectoryError::NotOrthonormal`]
    /// naming `"orientation.start"` or `"orientation.end"`; [`TrajectoryError::TurnTooLarge`] naming
    /// `"orientation.end"` when the angle of `startᵀ end` exceeds `π −`
    /// [`SLERP_MAX_ANGLE_MARGIN_RAD`](tolerances::SLERP_MAX_ANGLE_MARGIN_RAD).
    pub fn slerp(start: Rotation3<f64>, end: Rotation3<f64>, path_length: f64) -> Result<Self, TrajectoryError> {
        check_positive("orientation.path_length", path_length)?;
        check_rotation("orientation.start", &start)?;
        check_rotation("orientation.end", &end)?;
        let (axis, angle) = log_rotation(&(start.matrix().transpose() * end.matrix()));
        let max = math::PI - tolerances::SLERP_MAX_ANGLE_MARGIN_RAD;
        if angle.is_nan() || angle > max {
            return Err(TrajectoryError::TurnTooLarge { field: "orientation.end", angle, max });
        }
        let angular_rate = start * axis.into_inner() * (angle / path_length);
        Ok(Self::Slerp(Slerp { start, end, axis, angle, path_length, angular_rate }))
    }

    /// `R(s)`, `w(s)`, `w′(s)` at arc length `s` (m), clamped to `[0, L]` (NaN propagates).
    pub fn at(&self, s: f64) -> OrientationPoint {
        match self {
            Self::Constant(rotation) => OrientationPoint {
                rotation: *rotation,
                angular_rate: Vector3::zeros(),
                angular_rate_derivative: Vector3::zeros(),
            },
            Self::Slerp(slerp) => {
                let lambda = s.clamp(0.0, slerp.path_length) / slerp.path_length;
                OrientationPoint {
                    rotation: slerp.start * math::axis_angle(&slerp.axis, lambda * slerp.angle),
                    angular_rate: slerp.angular_rate,
                    angular_rate_derivative: Vector3::zeros(),
                }
            }
        }
    }

    /// `R(0)`.
    pub fn start(&self) -> Rotation3<f64> {
        match self {
            Self::Constant(rotation) => *rotation,
            Self::Slerp(slerp) => slerp.start,
        }
    }

    /// `R(L)` as evaluated by [`at`](Self::at) (equal to the SLERP target within rounding).
    pub fn end(&self) -> Rotation3<f64> {
        match self {
            Self::Constant(rotation) => *rotation,
            Self::Slerp(slerp) => self.at(slerp.path_length).rotation,
        }
    }

    /// The path length this orientation was built for (m), `None` for a constant orientation.
    pub fn path_length(&self) -> Option<f64> {
        match self {
            Self::Constant(_) => None,
            Self::Slerp(slerp) => Some(slerp.path_length),
        }
    }
}

/// The rotation of the quaternion `q = [w, x, y, z]`.
///
/// # Errors
/// [`TrajectoryError::NonFinite`] naming `field` when a component is not finite;
/// [`TrajectoryError::NonUnitQuaternion`] naming `field` when `|‖q‖ − 1| >`
/// [`UNIT_QUATERNION_NORM`](crate::tolerances::UNIT_QUATERNION_NORM). Otherwise `q` is normalised first.
///
/// ```
/// use wristpass::trajectory::rotation_from_quaternion_wxyz;
/// let half = core::f64::consts::FRAC_1_SQRT_2;
/// let r = rotation_from_quaternion_wxyz("target", [half, 0.0, 0.0, half]).unwrap(); // 90° about z
/// assert!((r * nalgebra::Vector3::x() - nalgebra::Vector3::y()).norm() < 1e-15);
/// assert!(rotation_from_quaternion_wxyz("target", [1.0, 1.0, 0.0, 0.0]).is_err());
/// ```
pub fn rotation_from_quaternion_wxyz(field: &'static str, q: [f64; 4]) -> Result<Rotation3<f64>, TrajectoryError> {
    for value in q {
        check_finite(field, value)?;
    }
    let [w, x, y, z] = q;
    let norm = math::sqrt(w * w + x * x + y * y + z * z);
    if math::abs(norm - 1.0) > tolerances::UNIT_QUATERNION_NORM {
        return Err(TrajectoryError::NonUnitQuaternion { field, norm });
    }
    Ok(UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z) / norm).to_rotation_matrix())
}

/// `Err` unless `r` is finite, orthonormal and proper. The reported error is
/// `max(‖RᵀR − I‖, |det R − 1|)`.
pub(crate) fn check_rotation(field: &'static str, r: &Rotation3<f64>) -> Result<(), TrajectoryError> {
    for &value in r.matrix().iter() {
        check_finite(field, value)?;
    }
    let m = r.matrix();
    let error = (m.transpose() * m - Matrix3::identity()).norm().max(math::abs(m.determinant() - 1.0));
    if error <= tolerances::ORTHONORMAL {
        Ok(())
    } else {
        Err(TrajectoryError::NotOrthonormal { field, error })
    }
}

/// Axis–angle `(k, θ)`, `θ ∈ [0, π]`, of a rotation matrix, accurate at every angle: the axis comes from
/// the skew part for `θ ≤ π/2` and from the symmetric part (sign from the skew part) above.
fn log_rotation(m: &Matrix3<f64>) -> (Unit<Vector3<f64>>, f64) {
    let vee = Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]);
    let cos = (0.5 * (m.trace() - 1.0)).clamp(-1.0, 1.0);
    let angle = math::atan2(0.5 * vee.norm(), cos);
    let axis = if cos >= 0.0 {
        vee
    } else {
        // (R + Rᵀ)/2 − cos θ I = (1 − cos θ) k kᵀ: its largest-diagonal column is the best-conditioned.
        let b = (m + m.transpose()) * 0.5 - Matrix3::identity() * cos;
        let (d0, d1, d2) = (b[(0, 0)], b[(1, 1)], b[(2, 2)]);
        let column = if d0 >= d1 && d0 >= d2 {
            b.column(0).into_owned()
        } else if d1 >= d2 {
            b.column(1).into_owned()
        } else {
            b.column(2).into_owned()
        };
        if column.dot(&vee) < 0.0 {
            -column
        } else {
            column
        }
    };
    match Unit::try_new(axis, 0.0) {
        Some(axis) => (axis, angle),
        // No rotation at all: any axis will do, the angle is zero.
        None => (Vector3::x_axis(), 0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_is_accurate_near_zero_and_pi() {
        let axis = Unit::new_normalize(Vector3::new(0.3, -0.5, 0.8));
        for angle in [0.0, 1e-12, 1e-6, 0.5, 1.6, 3.0, math::PI - 1e-9, math::PI] {
            let r = math::axis_angle(&axis, angle);
            let (k, theta) = log_rotation(r.matrix());
            assert!((theta - angle).abs() < 1e-12, "{angle}: {theta}");
            if angle > 0.0 {
                let back = math::axis_angle(&k, theta);
                assert!((back.matrix() - r.matrix()).norm() < 1e-12, "{angle}");
            }
        }
    }
}
