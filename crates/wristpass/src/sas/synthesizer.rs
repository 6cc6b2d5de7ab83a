//! Orientation synthesizer (paper Fig. 4; `docs/sas.md`, orientation synthesizer): R̃ = R·Rot(ᵀk̂, θ̃),
//! ω̃ = ω + θ̃̇ k₀, α̃ = α + θ̃̈ k₀ + θ̃̇ (ω × k₀), with k₀ = R ᵀk̂ the axis in the base frame.

use nalgebra::{Matrix3, Unit, Vector3};

use crate::math::axis_angle;

/// The modified orientation and its derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Synthesized {
    /// R̃ (world frame).
    pub rotation: Matrix3<f64>,
    /// ω̃ (rad/s).
    pub angular_velocity: Vector3<f64>,
    /// α̃ (rad/s²).
    pub angular_acceleration: Vector3<f64>,
    /// k₀ = R ᵀk̂ (unit, world frame).
    pub axis_world: Vector3<f64>,
}

/// R̃ = R·Rot(ᵀk̂, θ̃) (world frame); exactly R when θ̃ = 0. This is what the IK receives every sample.
#[inline]
pub fn modified_rotation(rotation: &Matrix3<f64>, axis_tool: &Unit<Vector3<f64>>, theta: f64) -> Matrix3<f64> {
    if theta == 0.0 {
        *rotation
    } else {
        rotation * axis_angle(axis_tool, theta).matrix()
    }
}

/// Forms R̃, ω̃, α̃ from the nominal R, ω, α and the filter state (θ̃, θ̃̇, θ̃̈): the full output of the
/// block, e.g. for velocity and acceleration feed-forward.
pub fn synthesize(
    rotation: &Matrix3<f64>,
    angular_velocity: &Vector3<f64>,
    angular_acceleration: &Vector3<f64>,
    axis_tool: &Unit<Vector3<f64>>,
    theta: f64,
    theta_rate: f64,
    theta_acceleration: f64,
) -> Synthesized {
    let axis_world = rotation * axis_tool.as_ref();
    let modified = modified_rotation(rotation, axis_tool, theta);
    Synthesized {
        rotation: modified,
        angular_velocity: angular_velocity + axis_world * theta_rate,
        angular_acceleration: angular_acceleration
            + axis_world * theta_acceleration
            + angular_velocity.cross(&axis_world) * theta_rate,
        axis_world,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angular_velocity_and_acceleration_match_finite_differences() {
        // R(t) = Rz(ω t) with ω along z; θ̃(t) = θ0 + θ̇ t + θ̈ t²/2 about a tool-frame axis.
        let w = 0.7;
        let axis = Unit::new_normalize(Vector3::new(0.3, -0.8, 0.1));
        let (th0, thd, thdd) = (0.05, 0.4, -2.0);
        let at = |t: f64| {
            let r = *nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), w * t).matrix();
            let theta = th0 + thd * t + 0.5 * thdd * t * t;
            let rate = thd + thdd * t;
            synthesize(&r, &Vector3::new(0.0, 0.0, w), &Vector3::zeros(), &axis, theta, rate, thdd)
        };
        let (t, h) = (0.3, 1e-5);
        let now = at(t);
        // ω̃ from the skew part of dR̃/dt · R̃ᵀ.
        let d = (at(t + h).rotation - at(t - h).rotation) / (2.0 * h) * now.rotation.transpose();
        let omega = Vector3::new(d[(2, 1)] - d[(1, 2)], d[(0, 2)] - d[(2, 0)], d[(1, 0)] - d[(0, 1)]) * 0.5;
        assert!((omega - now.angular_velocity).norm() < 1e-8, "{omega:?} vs {:?}", now.angular_velocity);
        let alpha = (at(t + h).angular_velocity - at(t - h).angular_velocity) / (2.0 * h);
        assert!((alpha - now.angular_acceleration).norm() < 1e-6, "{alpha:?} vs {:?}", now.angular_acceleration);
        assert_eq!(modified_rotation(&now.rotation, &axis, 0.0), now.rotation);
    }
}
