//! Closed-form inverse kinematics with all branches and branch continuity (spec §2.3).

use nalgebra::{Isometry3, Matrix3, Rotation3, Vector3};

use super::{IkError, Joints, Robot};
use crate::math::{abs, acos_clamped, atan2, hypot, sin_cos, unwrap_near, wrap_to_pi, PI};
use crate::tolerances::{
    IK_HINT_MAX_RAD, IK_ROTATION_ORTHONORMAL, IK_VERIFY_ORIENTATION_RAD, IK_VERIFY_POSITION_M, REACH_COSINE_SLACK,
    SHOULDER_AXIS_M, WRIST_SINGULAR_SIN_Q5,
};

/// The checks every IK entry point makes on the requested pose: finite, and R orthonormal
/// ([`IK_ROTATION_ORTHONORMAL`]). A non-orthonormal R has no exact solution: refusing it keeps "Ok" true.
fn validate_pose(position: &Vector3<f64>, rotation: &Matrix3<f64>) -> Result<(), IkError> {
    if !(position.iter().all(|v| v.is_finite()) && rotation.iter().all(|v| v.is_finite())) {
        return Err(IkError::NonFinitePose);
    }
    // ‖RᵀR − I‖_F² from the six distinct entries of the symmetric RᵀR.
    let c = |i: usize, j: usize| rotation.column(i).dot(&rotation.column(j));
    let (d0, d1, d2) = (c(0, 0) - 1.0, c(1, 1) - 1.0, c(2, 2) - 1.0);
    let (o01, o02, o12) = (c(0, 1), c(0, 2), c(1, 2));
    let err2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * (o01 * o01 + o02 * o02 + o12 * o12);
    if !(err2 <= IK_ROTATION_ORTHONORMAL * IK_ROTATION_ORTHONORMAL) {
        return Err(IkError::NotARotation { error: crate::math::sqrt(err2) });
    }
    // Orthonormal with det R = −1 is a reflection (−I passes the test above): no joints give it.
    let det = rotation.determinant();
    if !(det > 0.0) {
        return Err(IkError::NotARotation { error: abs(det - 1.0) });
    }
    Ok(())
}

/// A continuity hint must be finite and within ±[`IK_HINT_MAX_RAD`], where 2π unwrapping stays exact.
fn validate_hint(near: &Joints) -> Result<(), IkError> {
    for (i, v) in near.iter().enumerate() {
        if !v.is_finite() {
            return Err(IkError::NonFinitePose);
        }
        if !(abs(*v) <= IK_HINT_MAX_RAD) {
            return Err(IkError::HintOutOfRange { joint: i + 1, value: *v });
        }
    }
    Ok(())
}

/// Branch flags of one IK solution (each +1 or −1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Branch {
    /// Shoulder ε_s: +1 → q1 = atan2(p_wy, p_wx) (wrist in front), −1 → q1 + π (wrist behind).
    pub shoulder: i8,
    /// Elbow ε_e: sign of β = q3 + φ.
    pub elbow: i8,
    /// Wrist ε_w: sign of q5 (+1 at q5 = 0).
    pub wrist: i8,
}

/// Up to eight IK solutions in a fixed-capacity container (no allocation).
#[derive(Clone, Copy, Debug)]
pub struct IkSolutions {
    solutions: [Joints; 8],
    branches: [Branch; 8],
    len: usize,
}

impl Default for IkSolutions {
    fn default() -> Self {
        Self::new()
    }
}

impl IkSolutions {
    /// An empty container.
    pub const fn new() -> Self {
        Self {
            solutions: [Joints::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0); 8],
            branches: [Branch { shoulder: 1, elbow: 1, wrist: 1 }; 8],
            len: 0,
        }
    }
    /// Number of solutions (0..=8).
    pub fn len(&self) -> usize {
        self.len
    }
    /// True when there is no solution.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The solutions.
    pub fn as_slice(&self) -> &[Joints] {
        &self.solutions[..self.len]
    }
    /// Iterator over the solutions.
    pub fn iter(&self) -> core::slice::Iter<'_, Joints> {
        self.as_slice().iter()
    }
    /// Solution `i` with its branch flags.
    pub fn get(&self, i: usize) -> Option<(Joints, Branch)> {
        (i < self.len).then(|| (self.solutions[i], self.branches[i]))
    }
    /// Index of the solution nearest (Euclidean) to `reference`.
    pub fn nearest_index(&self, reference: &Joints) -> Option<usize> {
        let mut best = None;
        let mut best_d = f64::INFINITY;
        for (i, s) in self.as_slice().iter().enumerate() {
            let d = (s - reference).norm_squared();
            if d < best_d {
                best_d = d;
                best = Some(i);
            }
        }
        best
    }
    /// Moves solution `i` to the front (keeps the others in order).
    pub fn move_to_front(&mut self, i: usize) {
        if i < self.len {
            self.solutions[..=i].rotate_right(1);
            self.branches[..=i].rotate_right(1);
        }
    }
    fn push(&mut self, q: Joints, b: Branch) {
        if self.len < 8 {
            self.solutions[self.len] = q;
            self.branches[self.len] = b;
            self.len += 1;
        }
    }
    fn clear(&mut self) {
        self.len = 0;
    }
}

/// Input of the solver in the Table-I base frame: frame-6 position and rotation.
struct ArmTarget {
    flange: Vector3<f64>,
    r06: Matrix3<f64>,
}

/// An arm solution (q1, q2, q3) and its frame-3 rotation, before the wrist.
#[derive(Clone, Copy)]
struct ArmSolution {
    q: [f64; 3],
    /// sin q1, cos q1 (unchanged by 2π unwrapping).
    s1: f64,
    c1: f64,
    shoulder: i8,
    elbow: i8,
}

impl Robot {
    fn arm_target(&self, position: &Vector3<f64>, rotation: &Matrix3<f64>) -> ArmTarget {
        // World TCP → Table-I frame 6: ⁰T₆ = base⁻¹ · T · (six_to_tcp)⁻¹.
        let (mut pos, mut rot) = (*position, *rotation);
        if !self.base_is_identity {
            let bi = self.p.base.inverse();
            pos = bi.rotation * pos + bi.translation.vector;
            rot = bi.rotation.to_rotation_matrix().matrix() * rot;
        }
        if !self.tcp_is_frame6 {
            let ti = self.six_to_tcp.inverse();
            pos += rot * ti.translation.vector;
            rot *= ti.rotation.to_rotation_matrix().matrix();
        }
        ArmTarget { flange: pos, r06: rot }
    }

    /// Arm solutions (up to 4). `q1_on_axis` is used when the wrist centre is on the shoulder axis.
    fn arm_solutions(
        &self,
        wrist: &Vector3<f64>,
        q1_on_axis: f64,
        out: &mut [ArmSolution; 4],
    ) -> Result<usize, IkError> {
        let p = &self.p;
        let q1_front = if hypot(wrist.x, wrist.y) <= SHOULDER_AXIS_M { q1_on_axis } else { atan2(wrist.y, wrist.x) };
        let mut n = 0;
        let mut worst = (0.0, 0.0);
        // q1 + π has (sin, cos) = −(sin, cos) of q1; both elbows share atan2(−z, x) and sin/cos of ±β.
        let (s1f, c1f) = sin_cos(q1_front);
        let radial = c1f * wrist.x + s1f * wrist.y;
        for (shoulder, q1, sign) in [(1i8, q1_front, 1.0), (-1i8, q1_front + PI, -1.0)] {
            let x = sign * radial - p.l1;
            let z = wrist.z;
            let dist2 = x * x + z * z;
            let d = (dist2 - p.l2 * p.l2 - self.rho * self.rho) / (2.0 * p.l2 * self.rho);
            if abs(d) > 1.0 + REACH_COSINE_SLACK {
                worst = (d, crate::math::sqrt(dist2));
                continue;
            }
            let beta = acos_clamped(d);
            let (sb, cb) = sin_cos(beta);
            let towards_wrist = atan2(-z, x);
            for elbow in [1i8, -1i8] {
                let e = f64::from(elbow);
                let q3 = e * beta - self.phi;
                let q2 = towards_wrist - atan2(self.rho * sb * e, p.l2 + self.rho * cb);
                out[n] = ArmSolution { q: [q1, q2, q3], s1: sign * s1f, c1: sign * c1f, shoulder, elbow };
                n += 1;
                if beta == 0.0 || beta == PI {
                    break; // both elbows coincide at full stretch / fold
                }
            }
        }
        if n == 0 {
            return Err(IkError::Unreachable { reach_cosine: worst.0, wrist_distance: worst.1 });
        }
        Ok(n)
    }

    /// Wrist solutions (1 or 2) for one arm solution: M = ⁰R₃ᵀ·⁰R₆·Rx(π/2) = Ry(q4)Rz(q5)Ry(q6).
    /// `q4_singular` is the q4 kept when q5 = 0 (only q4 + q6 is then defined).
    fn wrist_solutions(
        arm: &ArmSolution,
        r06: &Matrix3<f64>,
        q4_singular: f64,
        out: &mut [(Joints, Branch); 2],
    ) -> usize {
        let (s1, c1) = (arm.s1, arm.c1);
        let (s23, c23) = sin_cos(arm.q[1] + arm.q[2]);
        let r03 = Matrix3::new(c1 * c23, -c1 * s23, -s1, s1 * c23, -s1 * s23, c1, -s23, -c23, 0.0);
        let n06 = r03.transpose() * r06;
        // ·Rx(π/2) maps columns (c1, c2, c3) → (c1, c3, −c2).
        let m = |i: usize, j: usize| -> f64 {
            match j {
                0 => n06[(i, 0)],
                1 => n06[(i, 2)],
                _ => -n06[(i, 1)],
            }
        };
        let (m11, m12, m13, m21, m22, m23) = (m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2));
        let (m31, m32, m33) = (m(2, 0), m(2, 1), m(2, 2));
        let w = hypot(m12, m32);
        // m13 − m31 = (1 + c5) sin(q4 + q6), m11 + m33 = (1 + c5) cos(q4 + q6): the sum is well
        // conditioned for q5 near 0, where q4 and q6 separately are not.
        let sum46 = atan2(m13 - m31, m11 + m33);
        let mk = |q4: f64, q5: f64, q6: f64, wrist: i8| {
            (
                Joints::new(arm.q[0], arm.q[1], arm.q[2], q4, q5, q6),
                Branch { shoulder: arm.shoulder, elbow: arm.elbow, wrist },
            )
        };
        if w <= WRIST_SINGULAR_SIN_Q5 {
            // Only q4 ± q6 is defined: keep q4 (spec §2.3 step 7).
            if m22 >= 0.0 {
                out[0] = mk(q4_singular, 0.0, sum46 - q4_singular, 1);
            } else {
                out[0] = mk(q4_singular, PI, q4_singular - atan2(m13, -m11), 1);
            }
            return 1;
        }
        let q5 = atan2(w, m22);
        let q4 = atan2(m32, -m12);
        let q6 = if m22 > 0.0 { wrap_to_pi(sum46 - q4) } else { atan2(m23, m21) };
        out[0] = mk(q4, q5, q6, 1);
        out[1] = mk(q4 + if q4 > 0.0 { -PI } else { PI }, -q5, q6 + if q6 > 0.0 { -PI } else { PI }, -1);
        2
    }

    fn verify(&self, q: &Joints, target: &ArmTarget) -> (f64, f64) {
        let a = self.arm_pose(q);
        let pos_err = (a.flange - target.flange).norm();
        let rel = a.r06.transpose() * target.r06;
        let rot_err = (rel - Matrix3::identity()).norm() / core::f64::consts::SQRT_2;
        (pos_err, rot_err)
    }

    /// All inverse-kinematics solutions (up to 8) of a world TCP pose, each verified by forward kinematics.
    ///
    /// Joint values are principal (q1, q2, q4, q6 in (−π, π], q3 in (−π − φ, π − φ]); joint limits are not
    /// applied (use [`super::JointLimits::check`]). Defined values at singular configurations: on the shoulder
    /// axis q1 = 0; at q5 = 0 (|sin q5| ≤ [`WRIST_SINGULAR_SIN_Q5`]) q4 = 0 and q6 carries q4 + q6.
    ///
    /// # Errors
    /// [`IkError::NonFinitePose`], [`IkError::NotARotation`], [`IkError::Unreachable`], or
    /// [`IkError::VerificationFailed`].
    pub fn inverse(&self, pose: &Isometry3<f64>, out: &mut IkSolutions) -> Result<(), IkError> {
        let r = pose.rotation.to_rotation_matrix();
        self.inverse_matrix(&pose.translation.vector, r.matrix(), out)
    }

    /// As [`Robot::inverse`], with the TCP pose as position (m) and rotation matrix.
    ///
    /// # Errors
    /// As [`Robot::inverse`].
    pub fn inverse_matrix(
        &self,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
        out: &mut IkSolutions,
    ) -> Result<(), IkError> {
        out.clear();
        // The ε_w = −1 candidate is the exact mirror (q4 ± π, −q5, q6 ± π) of the ε_w = +1 candidate visited
        // just before it (same arm, same FK): it reuses that verification.
        let mut last = (f64::INFINITY, false);
        let best = self.candidates(position, rotation, |q, b, target, robot| {
            if b.wrist > 0 {
                let (pe, re) = robot.verify(&q, target);
                last = (pe, pe <= IK_VERIFY_POSITION_M && re <= IK_VERIFY_ORIENTATION_RAD);
            }
            if last.1 {
                out.push(q, b);
            }
            last.0
        })?;
        if out.is_empty() {
            Err(IkError::VerificationFailed { position_error: best })
        } else {
            Ok(())
        }
    }

    /// Runs `visit` on every candidate; returns the smallest value `visit` returned. Without previous
    /// joints, a degenerate q1 (wrist centre on the shoulder axis) or q4 (q5 = 0) is given the value 0.
    fn candidates<F>(&self, position: &Vector3<f64>, rotation: &Matrix3<f64>, mut visit: F) -> Result<f64, IkError>
    where
        F: FnMut(Joints, Branch, &ArmTarget, &Robot) -> f64,
    {
        validate_pose(position, rotation)?;
        let target = self.arm_target(position, rotation);
        let wrist = target.flange - target.r06.column(2) * self.p.l5;
        let mut arms = [ArmSolution { q: [0.0; 3], s1: 0.0, c1: 1.0, shoulder: 1, elbow: 1 }; 4];
        let n_arm = self.arm_solutions(&wrist, 0.0, &mut arms)?;
        let mut best = f64::INFINITY;
        let mut wr = [(Joints::zeros(), Branch::default()); 2];
        for arm in &arms[..n_arm] {
            let n_wr = Self::wrist_solutions(arm, &target.r06, 0.0, &mut wr);
            for (q, b) in &wr[..n_wr] {
                let v = visit(*q, *b, &target, self);
                if v < best {
                    best = v;
                }
            }
        }
        Ok(best)
    }

    /// The IK solution nearest to the previous joints `near` (continuity solver, spec §2.3 step 8).
    ///
    /// Every joint is unwrapped by a multiple of 2π to the value nearest to `near`, and the solution with
    /// the smallest ‖q − near‖ is returned. At q5 ≈ 0 only q4 + q6 is defined: q4 keeps its previous value.
    /// On the shoulder axis q1 keeps its previous value. Joint limits are not applied.
    ///
    /// # Errors
    /// [`IkError::NonFinitePose`] (also for non-finite `near`), [`IkError::NotARotation`],
    /// [`IkError::HintOutOfRange`], [`IkError::Unreachable`], or [`IkError::VerificationFailed`].
    pub fn inverse_near(&self, pose: &Isometry3<f64>, near: &Joints) -> Result<Joints, IkError> {
        let r = pose.rotation.to_rotation_matrix();
        self.inverse_near_matrix(&pose.translation.vector, r.matrix(), near)
    }

    /// As [`Robot::inverse_near`], with the TCP pose as position (m) and rotation matrix. This is the IK
    /// block of the SAS: no allocation, bounded work (at most eight candidates; the chosen one's wrist centre is
    /// verified by forward kinematics).
    ///
    /// # Errors
    /// As [`Robot::inverse_near`].
    pub fn inverse_near_matrix(
        &self,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
        near: &Joints,
    ) -> Result<Joints, IkError> {
        validate_hint(near)?;
        validate_pose(position, rotation)?;
        let target = self.arm_target(position, rotation);
        let wrist = target.flange - target.r06.column(2) * self.p.l5;
        let mut arms = [ArmSolution { q: [0.0; 3], s1: 0.0, c1: 1.0, shoulder: 1, elbow: 1 }; 4];
        let n_arm = self.arm_solutions(&wrist, near[0], &mut arms)?;
        // The arm part of the distance is a lower bound of the whole: visit the arm solutions nearest
        // first and stop as soon as an arm alone is farther than the best full solution.
        let mut arm_d = [f64::INFINITY; 4];
        for (i, arm) in arms[..n_arm].iter_mut().enumerate() {
            let mut d = 0.0;
            for j in 0..3 {
                arm.q[j] = unwrap_near(arm.q[j], near[j]);
                let e = arm.q[j] - near[j];
                d += e * e;
            }
            arm_d[i] = d;
        }
        let mut order = [0usize, 1, 2, 3];
        order[..n_arm].sort_unstable_by(|a, b| arm_d[*a].total_cmp(&arm_d[*b]));
        let mut best = Joints::zeros();
        let mut best_d = f64::INFINITY;
        let mut wr = [(Joints::zeros(), Branch::default()); 2];
        for &i in &order[..n_arm] {
            if arm_d[i] >= best_d {
                break;
            }
            let n_wr = Self::wrist_solutions(&arms[i], &target.r06, near[3], &mut wr);
            for (q, _) in &wr[..n_wr] {
                let mut u = *q;
                for j in 3..6 {
                    u[j] = unwrap_near(q[j], near[j]);
                }
                let d = (u - near).norm_squared();
                if d < best_d {
                    best_d = d;
                    best = u;
                }
            }
        }
        // Hot path: verify the wrist centre (hence the TCP position, which the SAS must keep to 1e-9 m) by
        // the arm's forward kinematics; `inverse` verifies position and orientation of every branch.
        let p = &self.p;
        let (s1, c1) = sin_cos(best[0]);
        let (s2, c2) = sin_cos(best[1]);
        let (s23, c23) = sin_cos(best[1] + best[2]);
        let radial = p.l1 + p.l2 * c2 + p.l3 * c23 - p.l4 * s23;
        let fk_wrist = Vector3::new(c1 * radial, s1 * radial, -p.l2 * s2 - p.l3 * s23 - p.l4 * c23);
        let pe = (fk_wrist - wrist).norm();
        if !(pe <= IK_VERIFY_POSITION_M) || !best.iter().all(|v| v.is_finite()) {
            return Err(IkError::VerificationFailed { position_error: pe });
        }
        Ok(best)
    }

    /// As [`Robot::inverse_near_matrix`] for a [`Rotation3`].
    ///
    /// # Errors
    /// As [`Robot::inverse_near`].
    pub fn inverse_near_rotation(
        &self,
        position: &Vector3<f64>,
        rotation: &Rotation3<f64>,
        near: &Joints,
    ) -> Result<Joints, IkError> {
        self.inverse_near_matrix(position, rotation.matrix(), near)
    }
}
