//! Orientation synthesizer (paper Fig. 4; spec §4.7): R̃ = R·Rot(ᵀk̂, θ̃), ω̃ = ω + θ̃̇ k₀,
//! α̃ = α + θ̃̈ k₀ + θ̃̇ (ω × k₀), with k₀ = R ᵀk̂ the axis in the base frame.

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

/// Forms R̃, ω̃, α̃ from the nominal R, ω, α and the filter state (θ̃, θ̃̇, θ̃̈).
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
    let modified = if theta == 0.0 { *rotation } else { rotation * axis_angle(axis_tool, theta).matrix() };
    Synthesized {
        rotation: modified,
        angular_velocity: angular_velocity + axis_world * theta_rate,
        angular_acceleration: angular_acceleration
            + axis_world * theta_acceleration
            + angular_velocity.cross(&axis_world) * theta_rate,
        axis_world,
    }
}
