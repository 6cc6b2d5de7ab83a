//! Differential kinematics: analytic geometric Jacobian, bias acceleration `J̇q̇`, decoupled joint-rate
//! solves and the wrist manipulability ellipsoid (`docs/kinematics.md`, differential kinematics).

use core::fmt;

use nalgebra::{Matrix3, Matrix6, SymmetricEigen, Unit, Vector3, Vector6};

use super::{Joints, Robot};
use crate::math::{abs, sin_cos};
use crate::tolerances::SINGULAR_DETERMINANT;

/// Joint rates cannot be computed because a 3×3 block of the Jacobian is singular.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DifferentialError {
    /// The position (arm) block is singular: elbow at full stretch or wrist centre on the shoulder axis.
    ArmSingular {
        /// det of the 3×3 arm block (m³).
        determinant: f64,
    },
    /// The wrist block [ẑ4 ẑ5 ẑ6] is singular: q5 ≈ 0 (det = −sin q5 up to sign).
    WristSingular {
        /// det [ẑ4 ẑ5 ẑ6].
        determinant: f64,
    },
    /// Non-finite input.
    NonFinite,
}

impl fmt::Display for DifferentialError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::ArmSingular { determinant } => write!(f, "arm Jacobian block singular (det {determinant:e} m³)"),
            Self::WristSingular { determinant } => write!(f, "wrist singular: det[z4 z5 z6] = {determinant:e}"),
            Self::NonFinite => write!(f, "non-finite joint values or twist"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for DifferentialError {}

/// Joint axes ẑᵢ and origins oᵢ (world frame), and the TCP position, of one configuration.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Axes {
    pub z: [Vector3<f64>; 6],
    pub o: [Vector3<f64>; 6],
    pub tcp: Vector3<f64>,
    pub wrist: Vector3<f64>,
}

/// The wrist axes in the TCP frame: ᵀẑ4, ᵀẑ5, ᵀẑ6 (columns of the angular wrist Jacobian;
/// `docs/kinematics.md`, wrist axes in the tool frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WristAxes {
    /// ᵀẑ4 (frame 6 coordinates: `[s5c6, −s5s6, c5]`), expressed in the TCP frame.
    pub z4: Vector3<f64>,
    /// ᵀẑ5 (frame 6 coordinates: `[−s6, −c6, 0]`), expressed in the TCP frame.
    pub z5: Vector3<f64>,
    /// ᵀẑ6 (frame 6: `[0, 0, 1]`), expressed in the TCP frame.
    pub z6: Vector3<f64>,
}

/// Principal axes of the angular velocity-manipulability ellipsoid of the wrist,
/// `{ω = J_w q̇_w : ‖q̇_w‖ ≤ 1}`, in the TCP frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngularEllipsoid {
    /// Unit principal axes, major first (TCP frame).
    pub axes: [Unit<Vector3<f64>>; 3],
    /// Semi-axis lengths (rad/s per unit joint-rate norm), descending.
    pub semi_axes: [f64; 3],
    /// Major axis of the ellipse restricted to the tool xy-plane, = ᵀẑ5 (`docs/kinematics.md`, wrist
    /// manipulability ellipsoid).
    pub xy_major_axis: Unit<Vector3<f64>>,
}

/// A 3×3 block ready for Cramer's rule: the adjugate's rows and the determinant.
#[derive(Clone, Copy, Debug)]
struct Cramer3 {
    adjugate: [Vector3<f64>; 3],
    det: f64,
}

impl Cramer3 {
    #[inline]
    fn new(m: &Matrix3<f64>) -> Self {
        // Cramer's rule with the adjugate: no pivoting needed for these well-scaled 3×3 blocks.
        let c0 = m.column(1).cross(&m.column(2));
        let c1 = m.column(2).cross(&m.column(0));
        let c2 = m.column(0).cross(&m.column(1));
        let det = m.column(0).dot(&c0);
        Self { adjugate: [c0, c1, c2], det }
    }

    #[inline]
    fn solve(&self, rhs: &Vector3<f64>) -> Vector3<f64> {
        let [c0, c1, c2] = &self.adjugate;
        Vector3::new(c0.dot(rhs), c1.dot(rhs), c2.dot(rhs)) / self.det
    }
}

/// `J(q)·x = rhs` by the spherical-wrist decoupling, factored once per configuration for several
/// right-hand sides ([`Robot::decoupled`]); each solve is [`Robot::solve_decoupled`] bit for bit.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Decoupled {
    arm: Cramer3,
    wrist: Cramer3,
    /// TCP − wrist centre.
    s: Vector3<f64>,
    z: [Vector3<f64>; 3],
}

impl Decoupled {
    /// x with J·x = rhs.
    #[inline]
    pub(crate) fn solve(&self, rhs: &Vector6<f64>) -> Vector6<f64> {
        let v = Vector3::new(rhs[0], rhs[1], rhs[2]);
        let w = Vector3::new(rhs[3], rhs[4], rhs[5]);
        let vw = v - w.cross(&self.s);
        let qa = self.arm.solve(&vw);
        let rest = w - self.z[0] * qa.x - self.z[1] * qa.y - self.z[2] * qa.z;
        let qw = self.wrist.solve(&rest);
        Vector6::new(qa.x, qa.y, qa.z, qw.x, qw.y, qw.z)
    }
}

impl Robot {
    pub(crate) fn axes(&self, q: &Joints) -> Axes {
        let p = &self.p;
        let a = self.arm_pose(q);
        let ((s1, c1), (s2, c2), (s4, c4)) = (a.sc1, a.sc2, a.sc4);
        let z1 = Vector3::z();
        let z2 = Vector3::new(-s1, c1, 0.0);
        let x3 = a.r03.column(0).into_owned();
        let z4 = a.r03.column(1).into_owned();
        let z5 = x3 * s4 + z2 * c4;
        let z6 = a.r06.column(2).into_owned();
        let o2 = Vector3::new(c1 * p.l1, s1 * p.l1, 0.0);
        let o3 = Vector3::new(c1 * (p.l1 + p.l2 * c2), s1 * (p.l1 + p.l2 * c2), -p.l2 * s2);
        let mut tcp = a.flange;
        if !self.tcp_is_frame6 {
            tcp += a.r06 * self.six_to_tcp.translation.vector;
        }
        let mut axes = Axes {
            z: [z1, z2, z2, z4, z5, z6],
            o: [Vector3::zeros(), o2, o3, a.wrist, a.wrist, a.wrist],
            tcp,
            wrist: a.wrist,
        };
        if !self.base_is_identity {
            let br = self.p.base.rotation;
            let bt = self.p.base.translation.vector;
            for i in 0..6 {
                axes.z[i] = br * axes.z[i];
                axes.o[i] = br * axes.o[i] + bt;
            }
            axes.tcp = br * axes.tcp + bt;
            axes.wrist = br * axes.wrist + bt;
        }
        axes
    }

    /// Geometric Jacobian of the TCP in the world frame, rows `[v; ω]`:
    /// `J_v,i = ẑᵢ × (p_T − oᵢ)`, `J_ω,i = ẑᵢ`.
    pub fn jacobian(&self, q: &Joints) -> Matrix6<f64> {
        let ax = self.axes(q);
        Self::jacobian_from_axes(&ax)
    }

    pub(crate) fn jacobian_from_axes(ax: &Axes) -> Matrix6<f64> {
        let mut j = Matrix6::zeros();
        for i in 0..6 {
            let v = ax.z[i].cross(&(ax.tcp - ax.o[i]));
            j.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
            j.fixed_view_mut::<3, 1>(3, i).copy_from(&ax.z[i]);
        }
        j
    }

    /// Bias acceleration `J̇(q, q̇)·q̇` of the TCP, `[a; α]` at q̈ = 0 (m/s², rad/s²), by the velocity
    /// recursion: `ẑᵢ' = ωᵢ₋₁ × ẑᵢ`, `ȯᵢ = ȯᵢ₋₁ + ωᵢ₋₁ × (oᵢ − oᵢ₋₁)`.
    pub fn bias_acceleration(&self, q: &Joints, qd: &Joints) -> Vector6<f64> {
        let ax = self.axes(q);
        Self::bias_from_axes(&ax, qd)
    }

    pub(crate) fn bias_from_axes(ax: &Axes, qd: &Joints) -> Vector6<f64> {
        // Angular velocity of link i−1 (before joint i) and linear velocities of the origins and TCP.
        let mut omega = Vector3::zeros();
        let mut tcp_vel = Vector3::zeros();
        for i in 0..6 {
            tcp_vel += ax.z[i].cross(&(ax.tcp - ax.o[i])) * qd[i];
        }
        let mut lin = Vector3::zeros();
        let mut ang = Vector3::zeros();
        // ȯᵢ = ȯᵢ₋₁ + ωᵢ₋₁ × (oᵢ − oᵢ₋₁): each origin lies on its joint axis, so it moves with both links.
        let mut odot = Vector3::zeros();
        for i in 0..6 {
            if i > 0 {
                odot += omega.cross(&(ax.o[i] - ax.o[i - 1]));
            }
            let zdot = omega.cross(&ax.z[i]);
            lin += (zdot.cross(&(ax.tcp - ax.o[i])) + ax.z[i].cross(&(tcp_vel - odot))) * qd[i];
            ang += zdot * qd[i];
            omega += ax.z[i] * qd[i];
        }
        Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
    }

    /// Solves `J(q)·x = rhs` by the spherical-wrist decoupling (`docs/kinematics.md`, decoupled solve): the arm block
    /// from the wrist-centre motion, then the wrist block.
    pub(crate) fn solve_decoupled(ax: &Axes, rhs: &Vector6<f64>) -> Result<Vector6<f64>, DifferentialError> {
        Self::decoupled(ax).map(|d| d.solve(rhs))
    }

    /// The decoupled solve of [`Robot::solve_decoupled`] factored at `ax`, for several right-hand sides.
    ///
    /// # Errors
    /// [`DifferentialError::ArmSingular`] or [`DifferentialError::WristSingular`], as `solve_decoupled`.
    pub(crate) fn decoupled(ax: &Axes) -> Result<Decoupled, DifferentialError> {
        let arm = Matrix3::from_columns(&[
            ax.z[0].cross(&(ax.wrist - ax.o[0])),
            ax.z[1].cross(&(ax.wrist - ax.o[1])),
            ax.z[2].cross(&(ax.wrist - ax.o[2])),
        ]);
        let arm = Cramer3::new(&arm);
        if !(abs(arm.det) > SINGULAR_DETERMINANT) {
            return Err(DifferentialError::ArmSingular { determinant: arm.det });
        }
        let wrist = Cramer3::new(&Matrix3::from_columns(&[ax.z[3], ax.z[4], ax.z[5]]));
        if !(abs(wrist.det) > SINGULAR_DETERMINANT) {
            return Err(DifferentialError::WristSingular { determinant: wrist.det });
        }
        Ok(Decoupled { arm, wrist, s: ax.tcp - ax.wrist, z: [ax.z[0], ax.z[1], ax.z[2]] })
    }

    /// Joint velocities for a TCP twist `[v; ω]` (m/s, rad/s, world frame): q̇ = J⁻¹ ξ, decoupled solve.
    ///
    /// # Errors
    /// [`DifferentialError`] at arm or wrist singularities, or for non-finite input.
    pub fn joint_velocities(&self, q: &Joints, twist: &Vector6<f64>) -> Result<Joints, DifferentialError> {
        if !(q.iter().chain(twist.iter()).all(|v| v.is_finite())) {
            return Err(DifferentialError::NonFinite);
        }
        Self::solve_decoupled(&self.axes(q), twist)
    }

    /// Joint accelerations for a TCP acceleration `[a; α]` (world frame) at joint velocities `qd`:
    /// q̈ = J⁻¹ (`[a; α]` − J̇q̇).
    ///
    /// # Errors
    /// As [`Robot::joint_velocities`].
    pub fn joint_accelerations(
        &self,
        q: &Joints,
        qd: &Joints,
        acceleration: &Vector6<f64>,
    ) -> Result<Joints, DifferentialError> {
        if !(q.iter().chain(qd.iter()).chain(acceleration.iter()).all(|v| v.is_finite())) {
            return Err(DifferentialError::NonFinite);
        }
        let ax = self.axes(q);
        let rhs = acceleration - Self::bias_from_axes(&ax, qd);
        Self::solve_decoupled(&ax, &rhs)
    }

    /// Wrist-singularity measure |sin q5| ∈ [0, 1] (0 at the singularity; = |det[ẑ4 ẑ5 ẑ6]|).
    pub fn wrist_singularity_measure(q: &Joints) -> f64 {
        abs(crate::math::sin(q[4]))
    }

    /// ᵀẑ4, ᵀẑ5, ᵀẑ6 in the TCP frame (`docs/kinematics.md`, wrist axes in the tool frame).
    pub fn wrist_axes_in_tool(&self, q: &Joints) -> WristAxes {
        let (s5, c5) = sin_cos(q[4]);
        let (s6, c6) = sin_cos(q[5]);
        let to_tcp = self.six_to_tcp.rotation.inverse();
        WristAxes {
            z4: to_tcp * Vector3::new(s5 * c6, -s5 * s6, c5),
            z5: to_tcp * Vector3::new(-s6, -c6, 0.0),
            z6: to_tcp * Vector3::z(),
        }
    }

    /// Principal axes of the wrist's angular manipulability ellipsoid in the TCP frame (`docs/kinematics.md`,
    /// wrist manipulability ellipsoid).
    pub fn angular_manipulability(&self, q: &Joints) -> AngularEllipsoid {
        let w = self.wrist_axes_in_tool(q);
        let jw = Matrix3::from_columns(&[w.z4, w.z5, w.z6]);
        let eig = SymmetricEigen::new(jw * jw.transpose());
        let mut idx = [0usize, 1, 2];
        idx.sort_unstable_by(|a, b| eig.eigenvalues[*b].total_cmp(&eig.eigenvalues[*a]));
        let axis = |k: usize| Unit::new_normalize(eig.eigenvectors.column(idx[k]).into_owned());
        let semi = |k: usize| crate::math::sqrt(eig.eigenvalues[idx[k]].max(0.0));
        AngularEllipsoid {
            axes: [axis(0), axis(1), axis(2)],
            semi_axes: [semi(0), semi(1), semi(2)],
            xy_major_axis: Unit::new_normalize(w.z5),
        }
    }
}
