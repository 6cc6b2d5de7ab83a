//! Forward kinematics in closed form (`docs/kinematics.md`, forward kinematics; paper eq. 5).

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::{Joints, Robot};
use crate::math::sin_cos;

/// Every link frame of Table I for one configuration, in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkFrames {
    /// `frames[0]` is Table-I frame 0 (the robot base), `frames[i]` frame i (i = 1..=6).
    pub frames: [Isometry3<f64>; 7],
    /// The tool centre point frame (frame 6 · flange · tool).
    pub tcp: Isometry3<f64>,
}

/// Closed-form quantities of one configuration in the Table-I base frame (no base, no tool).
#[derive(Clone, Copy, Debug)]
pub(crate) struct ArmPose {
    /// ⁰R₃ (frame 3 orientation).
    pub r03: Matrix3<f64>,
    /// ⁰R₆ (frame 6 orientation).
    pub r06: Matrix3<f64>,
    /// Wrist centre p4 = origin of frames 4, 5 (m).
    pub wrist: Vector3<f64>,
    /// Origin of frame 6 (m).
    pub flange: Vector3<f64>,
    /// (sin, cos) of q1, as computed on the way (the Jacobian's axes reuse it).
    pub sc1: (f64, f64),
    /// (sin, cos) of q2.
    pub sc2: (f64, f64),
    /// (sin, cos) of q4.
    pub sc4: (f64, f64),
}

/// Ry(a) Rz(b) Ry(c) · Rx(−π/2) = ³R₆ (`docs/kinematics.md`, wrist rotation) from (sin, cos) of q4, q5
/// and q6.
#[inline]
pub(crate) fn wrist_rotation_from_trig(
    (sa, ca): (f64, f64),
    (sb, cb): (f64, f64),
    (sc, cc): (f64, f64),
) -> Matrix3<f64> {
    // M = Ry(q4)Rz(q5)Ry(q6); then ·Rx(−π/2) maps columns (c1, c2, c3) → (c1, −c3, c2).
    let m11 = ca * cb * cc - sa * sc;
    let m12 = -ca * sb;
    let m13 = ca * cb * sc + sa * cc;
    let m21 = sb * cc;
    let m22 = cb;
    let m23 = sb * sc;
    let m31 = -sa * cb * cc - ca * sc;
    let m32 = sa * sb;
    let m33 = -sa * cb * sc + ca * cc;
    Matrix3::new(m11, -m13, m12, m21, -m23, m22, m31, -m33, m32)
}

/// ⁰R₃ = Rz(q1)·Rx(−π/2)·Rz(q2+q3) from (sin, cos) of q1 and q2 + q3: columns x̂3, ŷ3, ẑ3.
#[inline]
pub(crate) fn r03_from_trig((s1, c1): (f64, f64), (s23, c23): (f64, f64)) -> Matrix3<f64> {
    Matrix3::new(c1 * c23, -c1 * s23, -s1, s1 * c23, -s1 * s23, c1, -s23, -c23, 0.0)
}

impl Robot {
    /// Frames 3 and 6 and the wrist centre in the Table-I base frame.
    #[inline]
    pub(crate) fn arm_pose(&self, q: &Joints) -> ArmPose {
        let p = &self.p;
        let (s1, c1) = sin_cos(q[0]);
        let (s2, c2) = sin_cos(q[1]);
        let (s23, c23) = sin_cos(q[1] + q[2]);
        let r03 = r03_from_trig((s1, c1), (s23, c23));
        let wrist = self.wrist_from_trig((s1, c1), (s2, c2), (s23, c23));
        let sc4 = sin_cos(q[3]);
        let r06 = r03 * wrist_rotation_from_trig(sc4, sin_cos(q[4]), sin_cos(q[5]));
        let flange = wrist + r06.column(2) * p.l5;
        ArmPose { r03, r06, wrist, flange, sc1: (s1, c1), sc2: (s2, c2), sc4 }
    }

    /// The wrist centre p4 (paper eq. 5) in the Table-I base frame from (sin, cos) of q1, q2 and q2 + q3.
    #[inline]
    pub(crate) fn wrist_from_trig(
        &self,
        (s1, c1): (f64, f64),
        (s2, c2): (f64, f64),
        (s23, c23): (f64, f64),
    ) -> Vector3<f64> {
        let p = &self.p;
        let radial = p.l1 + p.l2 * c2 + p.l3 * c23 - p.l4 * s23;
        Vector3::new(c1 * radial, s1 * radial, -p.l2 * s2 - p.l3 * s23 - p.l4 * c23)
    }

    /// Frame 6 in the Table-I base frame.
    #[inline]
    pub(crate) fn arm_frame6(&self, q: &Joints) -> Isometry3<f64> {
        let a = self.arm_pose(q);
        iso(&a.r06, &a.flange)
    }

    /// Tool centre point pose in the world frame: `base · ⁰T₆(q) · flange · tool`.
    pub fn forward(&self, q: &Joints) -> Isometry3<f64> {
        let six = self.arm_frame6(q);
        let arm_tcp = if self.tcp_is_frame6 { six } else { six * self.six_to_tcp };
        if self.base_is_identity {
            arm_tcp
        } else {
            self.p.base * arm_tcp
        }
    }

    /// Tool centre point position and rotation matrix in the world frame (cheaper than [`Robot::forward`]
    /// when a rotation matrix is wanted).
    pub fn forward_matrix(&self, q: &Joints) -> (Vector3<f64>, Rotation3<f64>) {
        let a = self.arm_pose(q);
        let (mut pos, mut rot) = (a.flange, a.r06);
        if !self.tcp_is_frame6 {
            pos += rot * self.six_to_tcp.translation.vector;
            rot *= self.six_to_tcp.rotation.to_rotation_matrix().matrix();
        }
        if !self.base_is_identity {
            let br = self.p.base.rotation.to_rotation_matrix();
            pos = br * pos + self.p.base.translation.vector;
            rot = br.matrix() * rot;
        }
        (pos, Rotation3::from_matrix_unchecked(rot))
    }

    /// Wrist centre (origin of frames 4 and 5, paper eq. 5) in the world frame (m).
    pub fn wrist_center(&self, q: &Joints) -> Point3<f64> {
        self.p.base * Point3::from(self.arm_pose(q).wrist)
    }

    /// Every link frame and the TCP, in the world frame, by the general modified-DH product
    /// (independent of the closed form used by [`Robot::forward`]).
    pub fn link_frames(&self, q: &Joints) -> LinkFrames {
        let p = &self.p;
        use core::f64::consts::FRAC_PI_2;
        let dh: [(f64, f64, f64); 6] = [
            (0.0, 0.0, 0.0),
            (-FRAC_PI_2, p.l1, 0.0),
            (0.0, p.l2, 0.0),
            (-FRAC_PI_2, p.l3, p.l4),
            (FRAC_PI_2, 0.0, 0.0),
            (-FRAC_PI_2, 0.0, p.l5),
        ];
        let mut frames = [p.base; 7];
        for (i, (alpha, a, d)) in dh.iter().enumerate() {
            let step = Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), *alpha),
            ) * Isometry3::translation(*a, 0.0, 0.0)
                * Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q[i]),
                )
                * Isometry3::translation(0.0, 0.0, *d);
            frames[i + 1] = frames[i] * step;
        }
        LinkFrames { frames, tcp: frames[6] * self.six_to_tcp }
    }
}

#[inline]
pub(crate) fn iso(r: &Matrix3<f64>, t: &Vector3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(*t),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r)),
    )
}
