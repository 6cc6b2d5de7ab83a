//! Damped-least-squares closed-loop inverse kinematics baseline (Nakamura & Hanafusa 1986; Chiaverini
//! 1997 / Chiaverini, Siciliano & Egeland 1994 for the manipulability-scheduled damping):
//!
//! `q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ (ξ + K e)`, `q_{k+1} = q_k + T q̇`,
//!
//! with the nominal twist ξ = [v; ω] of the sample, the pose error e = [p_k − p(q_k); log(R_k R(q_k)ᵀ)]
//! (world frame), and `λ² = λ_max² (1 − (w/w0)²)` for `w < w0`, 0 otherwise, where w is the wrist measure
//! |sin q5| or |det J|. It keeps neither the path nor hard joint bounds: it is a baseline.

use nalgebra::{Matrix6, Vector6};
use serde::Serialize;
use wristpass::kinematics::{Joints, Robot};
use wristpass::math::Shown;

/// Which manipulability measure schedules the damping.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum DlsMeasure {
    /// w = |sin q5| (the wrist-singularity measure).
    Wrist,
    /// w = |det J| (Yoshikawa's measure of the square Jacobian, m³).
    Determinant,
}

/// DLS settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DlsConfig {
    /// λ_max: damping at the singularity (m or rad, mixed units as J). Default 0.08.
    pub lambda_max: f64,
    /// w0: the damping is on for w < w0. Default 0.1 (|sin q5| ≈ 5.7°).
    pub w0: f64,
    /// Measure w.
    pub measure: DlsMeasure,
    /// Closed-loop gain K (1/s) on the pose error. Default 50.
    pub gain: f64,
}

impl Default for DlsConfig {
    fn default() -> Self {
        Self { lambda_max: 0.08, w0: 0.1, measure: DlsMeasure::Wrist, gain: 50.0 }
    }
}

impl DlsConfig {
    /// Checks the fields.
    ///
    /// # Errors
    /// A message naming the bad field.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [("dls.lambda_max", self.lambda_max), ("dls.w0", self.w0), ("dls.gain", self.gain)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name}: must be finite and >= 0, got {}", Shown(v)));
            }
        }
        Ok(())
    }

    /// λ² at configuration `q` with Jacobian `j`.
    pub fn damping_squared(&self, q: &Joints, j: &Matrix6<f64>) -> f64 {
        let w = match self.measure {
            DlsMeasure::Wrist => Robot::wrist_singularity_measure(q),
            DlsMeasure::Determinant => j.determinant().abs(),
        };
        if w < self.w0 && self.w0 > 0.0 {
            let r = w / self.w0;
            self.lambda_max * self.lambda_max * (1.0 - r * r)
        } else {
            0.0
        }
    }
}

/// One DLS integration step from `q` (the commanded joints of the previous sample, judged against the
/// previous nominal pose `p_prev`, `r_prev`) with the twist `xi` of the new sample; returns the new joints.
pub fn step(
    robot: &Robot,
    config: &DlsConfig,
    q: &Joints,
    p_prev: &nalgebra::Vector3<f64>,
    r_prev: &nalgebra::Rotation3<f64>,
    xi: &Vector6<f64>,
    sample_time: f64,
) -> Joints {
    let (p, r) = robot.forward_matrix(q);
    let ep = p_prev - p;
    let eo = (r_prev * r.inverse()).scaled_axis();
    let e = Vector6::new(ep.x, ep.y, ep.z, eo.x, eo.y, eo.z);
    let j = robot.jacobian(q);
    let lambda2 = config.damping_squared(q, &j);
    let rhs = xi + e * config.gain;
    let jjt = j * j.transpose() + Matrix6::identity() * lambda2.max(1e-12);
    let qd = match jjt.cholesky() {
        Some(ch) => j.transpose() * ch.solve(&rhs),
        None => Vector6::zeros(),
    };
    q + qd * sample_time
}
