//! Closed-form inverse kinematics with all branches and branch continuity (`docs/kinematics.md`, inverse kinematics).

use nalgebra::{Isometry3, Matrix3, Rotation3, Vector3};

use super::forward::{r03_from_trig, wrist_rotation_from_trig};
use super::{trig, IkError, Joints, Robot};
use crate::math::{abs, acos_clamped, atan2, hypot, sin_cos, unwrap_near, wrap_to_pi, PI};
use crate::tolerances::{
    IK_HINT_MAX_RAD, IK_ROTATION_ORTHONORMAL, IK_VERIFY_ORIENTATION_RAD, IK_VERIFY_POSITION_M,
    NEAREST_PROOF_MARGIN_RELATIVE, REACH_COSINE_SLACK, SHOULDER_AXIS_M, WRIST_SINGULAR_SIN_Q5,
};

/// The checks every IK entry point makes on the requested pose: finite, and R orthonormal
/// ([`IK_ROTATION_ORTHONORMAL`]). A non-orthonormal R has no exact solution: refusing it keeps "Ok" true.
fn validate_pose(position: &Vector3<f64>, rotation: &Matrix3<f64>) -> Result<(), IkError> {
    if !position.iter().all(|v| v.is_finite()) {
        return Err(IkError::NonFinitePose);
    }
    // ‖RᵀR − I‖_F² from the six distinct entries of the symmetric RᵀR.
    let c = |i: usize, j: usize| rotation.column(i).dot(&rotation.column(j));
    let (d0, d1, d2) = (c(0, 0) - 1.0, c(1, 1) - 1.0, c(2, 2) - 1.0);
    let (o01, o02, o12) = (c(0, 1), c(0, 2), c(1, 2));
    let err2 = d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * (o01 * o01 + o02 * o02 + o12 * o12);
    if !(err2 <= IK_ROTATION_ORTHONORMAL * IK_ROTATION_ORTHONORMAL) {
        // A non-finite entry makes err2 infinite or NaN (it is a sum of squares), so it ends up here.
        if !rotation.iter().all(|v| v.is_finite()) {
            return Err(IkError::NonFinitePose);
        }
        return Err(IkError::NotARotation { error: crate::math::sqrt(err2) });
    }
    // Orthonormal with det R = −1 is a reflection (−I passes the test above): no joints give it.
    let det = rotation.determinant();
    if !(det > 0.0) {
        return Err(IkError::NotARotation { error: abs(det - 1.0) });
    }
    Ok(())
}

/// q1 of the back shoulder (ε_s = −1) from the front one's: q1 + π, wrapped to (−π, π] like every returned
/// joint (the continuity solver's fast path and the enumeration take it from here, so they agree bit for bit).
fn back_shoulder_q1(front_q1: f64) -> f64 {
    wrap_to_pi(front_q1 + PI)
}

/// True when the wrist centre is on the shoulder axis, hypot(x, y) ≤ [`SHOULDER_AXIS_M`]: the same
/// decision as that test, taken from x² + y² (whose relative rounding error is below 4·10⁻¹⁶) except
/// within a relative 10⁻⁶ of the threshold, where hypot decides.
fn on_shoulder_axis(wrist: &Vector3<f64>) -> bool {
    const BELOW: f64 = SHOULDER_AXIS_M * SHOULDER_AXIS_M * (1.0 - 1e-6);
    const ABOVE: f64 = SHOULDER_AXIS_M * SHOULDER_AXIS_M * (1.0 + 1e-6);
    let r2 = wrist.x * wrist.x + wrist.y * wrist.y;
    if r2 < BELOW {
        true
    } else if r2 > ABOVE {
        false
    } else {
        hypot(wrist.x, wrist.y) <= SHOULDER_AXIS_M
    }
}

/// A continuity hint must be finite and within ±[`IK_HINT_MAX_RAD`], where 2π unwrapping stays exact.
fn validate_hint(near: &Joints) -> Result<(), IkError> {
    // The usual case in one pass (NaN fails the bound too); the loop below names the first bad joint.
    if near.iter().all(|v| abs(*v) <= IK_HINT_MAX_RAD) {
        return Ok(());
    }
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

/// Up to eight IK solutions, each with its branch flags, in a fixed-capacity vector (no allocation).
#[derive(Clone, Debug, Default)]
pub struct IkSolutions {
    solutions: heapless::Vec<(Joints, Branch), 8>,
}

impl IkSolutions {
    /// An empty container.
    pub const fn new() -> Self {
        Self { solutions: heapless::Vec::new() }
    }
    /// Number of solutions (0..=8).
    pub fn len(&self) -> usize {
        self.solutions.len()
    }
    /// True when there is no solution.
    pub fn is_empty(&self) -> bool {
        self.solutions.is_empty()
    }
    /// The solutions with their branch flags.
    pub fn as_slice(&self) -> &[(Joints, Branch)] {
        &self.solutions
    }
    /// Iterator over the solutions.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = &Joints> + '_ {
        self.solutions.iter().map(|(q, _)| q)
    }
    /// Solution `i` with its branch flags.
    pub fn get(&self, i: usize) -> Option<(Joints, Branch)> {
        self.solutions.get(i).copied()
    }
    /// Index of the solution nearest (Euclidean) to `reference`.
    pub fn nearest_index(&self, reference: &Joints) -> Option<usize> {
        let mut best = None;
        let mut best_d = f64::INFINITY;
        for (i, s) in self.iter().enumerate() {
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
        if i < self.solutions.len() {
            self.solutions[..=i].rotate_right(1);
        }
    }
    /// Adds a solution; a ninth is ignored (there are at most eight).
    fn push(&mut self, q: Joints, b: Branch) {
        let _ = self.solutions.push((q, b));
    }
    fn clear(&mut self) {
        self.solutions.clear();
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

/// The front shoulder's q1 (ε_s = +1) with its trig and the wrist centre's radial coordinate along it.
struct FrontShoulder {
    q1: f64,
    s1: f64,
    c1: f64,
    radial: f64,
}

/// One shoulder branch: q1 with its trig, and the elbow angle β shared by both elbows.
struct ShoulderBranch {
    q1: f64,
    s1: f64,
    c1: f64,
    shoulder: i8,
    /// β = acos of the reach cosine, in [0, π]; q3 = ε_e β − φ.
    beta: f64,
    /// atan2(ρ sin β, L2 + ρ cos β): q2 = `towards_wrist` − ε_e · this (atan2 is odd in its first
    /// argument, also for ±0, so the elbow ε_e = −1 needs no second call).
    elbow_offset: f64,
    /// atan2(−z, x) of the wrist centre in the arm plane.
    towards_wrist: f64,
}

/// How many wrist solutions `wrist_solutions` wrote, and what it computed on the way that the
/// verifications reuse: sin, cos of q2 + q3, ⁰R₃ and ⁰R₃ᵀ·⁰R₆.
struct WristSolutions {
    n: usize,
    s23: f64,
    c23: f64,
    r03: Matrix3<f64>,
    n06: Matrix3<f64>,
}

/// The continuity solver's choice with the trig the verification reuses.
#[derive(Clone, Copy)]
struct NearChoice {
    q: Joints,
    d2: f64,
    s1: f64,
    c1: f64,
    s23: f64,
    c23: f64,
}

impl Robot {
    fn arm_target(&self, position: &Vector3<f64>, rotation: &Matrix3<f64>) -> ArmTarget {
        // World TCP → Table-I frame 6: ⁰T₆ = base⁻¹ · T · (six_to_tcp)⁻¹.
        let (mut pos, mut rot) = (*position, *rotation);
        let inv = &self.inverses;
        if !self.base_is_identity {
            pos = inv.base_rotation * pos + inv.base_translation;
            rot = inv.base_rotation_matrix * rot;
        }
        if !self.tcp_is_frame6 {
            pos += rot * inv.tcp_translation;
            rot *= inv.tcp_rotation_matrix;
        }
        ArmTarget { flange: pos, r06: rot }
    }

    /// The checks every IK entry point makes on the pose, its frame-6 target and the wrist centre
    /// (IK step 1).
    fn pose_target(
        &self,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
    ) -> Result<(ArmTarget, Vector3<f64>), IkError> {
        validate_pose(position, rotation)?;
        let target = self.arm_target(position, rotation);
        let wrist = target.flange - target.r06.column(2) * self.p.l5;
        Ok((target, wrist))
    }

    /// q1 of the front shoulder (ε_s = +1), its sine and cosine, and the wrist centre's radial coordinate
    /// along it. `q1_on_axis` is used when the wrist centre is on the shoulder axis.
    fn front_shoulder(wrist: &Vector3<f64>, q1_on_axis: f64) -> FrontShoulder {
        let q1 = if on_shoulder_axis(wrist) { q1_on_axis } else { atan2(wrist.y, wrist.x) };
        Self::front_shoulder_at(wrist, q1)
    }

    /// [`Robot::front_shoulder`] for a known q1.
    fn front_shoulder_at(wrist: &Vector3<f64>, q1: f64) -> FrontShoulder {
        let (s1, c1) = sin_cos(q1);
        FrontShoulder { q1, s1, c1, radial: c1 * wrist.x + s1 * wrist.y }
    }

    /// The elbow angle β of one shoulder branch (shared by both elbows), or the reach cosine and distance
    /// when the wrist centre is out of reach for that shoulder.
    fn shoulder_branch(&self, front: &FrontShoulder, z: f64, shoulder: i8) -> Result<ShoulderBranch, (f64, f64)> {
        let p = &self.p;
        // q1 + π has (sin, cos) = −(sin, cos) of q1; both elbows share atan2(−z, x) and sin/cos of ±β.
        let (q1, sign) = if shoulder > 0 { (front.q1, 1.0) } else { (back_shoulder_q1(front.q1), -1.0) };
        let x = sign * front.radial - p.l1;
        let dist2 = x * x + z * z;
        let d = (dist2 - p.l2 * p.l2 - self.rho * self.rho) / (2.0 * p.l2 * self.rho);
        if abs(d) > 1.0 + REACH_COSINE_SLACK {
            return Err((d, crate::math::sqrt(dist2)));
        }
        let beta = acos_clamped(d);
        let (sb, cb) = sin_cos(beta);
        Ok(ShoulderBranch {
            q1,
            s1: sign * front.s1,
            c1: sign * front.c1,
            shoulder,
            beta,
            elbow_offset: atan2(self.rho * sb, p.l2 + self.rho * cb),
            towards_wrist: atan2(-z, x),
        })
    }

    /// q3 of one elbow (before unwrapping).
    fn elbow_q3(&self, branch: &ShoulderBranch, elbow: i8) -> f64 {
        f64::from(elbow) * branch.beta - self.phi
    }

    /// The arm solution of one shoulder branch and one elbow.
    fn arm_solution(&self, branch: &ShoulderBranch, elbow: i8) -> ArmSolution {
        let q3 = self.elbow_q3(branch, elbow);
        // Both terms lie in (−π, π]: their difference is wrapped to a principal value, which the wrist
        // solution then uses too.
        let q2 = wrap_to_pi(branch.towards_wrist - f64::from(elbow) * branch.elbow_offset);
        ArmSolution { q: [branch.q1, q2, q3], s1: branch.s1, c1: branch.c1, shoulder: branch.shoulder, elbow }
    }

    /// Arm solutions (up to 4). `q1_on_axis` is used when the wrist centre is on the shoulder axis.
    fn arm_solutions(
        &self,
        wrist: &Vector3<f64>,
        q1_on_axis: f64,
        out: &mut [ArmSolution; 4],
    ) -> Result<usize, IkError> {
        let front = Self::front_shoulder(wrist, q1_on_axis);
        let mut n = 0;
        let mut worst = (0.0, 0.0);
        for shoulder in [1i8, -1i8] {
            let branch = match self.shoulder_branch(&front, wrist.z, shoulder) {
                Ok(b) => b,
                Err(w) => {
                    worst = w;
                    continue;
                }
            };
            for elbow in [1i8, -1i8] {
                out[n] = self.arm_solution(&branch, elbow);
                n += 1;
                if branch.beta == 0.0 || branch.beta == PI {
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
    ) -> WristSolutions {
        let (s23, c23) = sin_cos(arm.q[1] + arm.q[2]);
        let r03 = r03_from_trig((arm.s1, arm.c1), (s23, c23));
        let n06 = r03.transpose() * r06;
        // ·Rx(π/2) maps columns (c1, c2, c3) → (c1, c3, −c2).
        let m = |i: usize, j: usize| -> f64 {
            match j {
                0 => n06[(i, 0)],
                1 => n06[(i, 2)],
                _ => -n06[(i, 1)],
            }
        };
        let (m11, m12, m13, m22) = (m(0, 0), m(0, 1), m(0, 2), m(1, 1));
        let (m31, m32, m33) = (m(2, 0), m(2, 1), m(2, 2));
        let w = hypot(m12, m32);
        // m13 − m31 = (1 + c5) sin(q4 + q6), m11 + m33 = (1 + c5) cos(q4 + q6): the sum is well
        // conditioned for q5 near 0, where q4 and q6 separately are not. Computed only where it is used.
        let sum46 = || atan2(m13 - m31, m11 + m33);
        let mk = |q4: f64, q5: f64, q6: f64, wrist: i8| {
            (
                Joints::new(arm.q[0], arm.q[1], arm.q[2], q4, q5, q6),
                Branch { shoulder: arm.shoulder, elbow: arm.elbow, wrist },
            )
        };
        if w <= WRIST_SINGULAR_SIN_Q5 {
            // Only q4 ± q6 is defined: keep q4 (docs/kinematics.md, IK step 7).
            if m22 >= 0.0 {
                out[0] = mk(q4_singular, 0.0, sum46() - q4_singular, 1);
            } else {
                out[0] = mk(q4_singular, PI, q4_singular - atan2(m13, -m11), 1);
            }
            return WristSolutions { n: 1, s23, c23, r03, n06 };
        }
        let q5 = atan2(w, m22);
        let q4 = atan2(m32, -m12);
        // q6 from the well-conditioned combination on each side: q4 + q6 for |q5| < π/2, q4 − q6 beyond
        // (m13 + m31 = (1 − c5) sin(q4 − q6), m33 − m11 = (1 − c5) cos(q4 − q6)). atan2(m23, m21) alone
        // loses q6 near |q5| = π, where both entries are of size sin q5: that returned a verified wrist
        // centre with a rotation off by more than the IK's 1e-8 rad (`tests/kinematics.rs`).
        let q6 = if m22 > 0.0 { wrap_to_pi(sum46() - q4) } else { wrap_to_pi(q4 - atan2(m13 + m31, m33 - m11)) };
        out[0] = mk(q4, q5, q6, 1);
        out[1] = mk(q4 + if q4 > 0.0 { -PI } else { PI }, -q5, q6 + if q6 > 0.0 { -PI } else { PI }, -1);
        WristSolutions { n: 2, s23, c23, r03, n06 }
    }

    /// The verification of [`Robot::inverse`] (IK step 9): the flange position error (m) and the rotation
    /// error ‖R(q)ᵀ·R − I‖_F/√2 (rad) of the forward kinematics of `q`, the solution of the arm `arm` whose
    /// wrist `wrist_solutions` returned `sols`. It reuses the solver's sin, cos of q1 and q2 + q3 and ⁰R₃:
    /// R(q) = ⁰R₃·³R₆(q4, q5, q6), so ‖R(q)ᵀ·R − I‖_F = ‖³R₆ᵀ·(⁰R₃ᵀ·R) − I‖_F = ‖⁰R₃ᵀ·R − ³R₆‖_F (³R₆
    /// is orthogonal), and ⁰R₃ᵀ·R is the solver's. sin, cos of q2, q4, q5 and q6 come from the
    /// verification's [`trig::sin_cos`].
    fn verify(&self, arm: &ArmSolution, q: &Joints, sols: &WristSolutions, target: &ArmTarget) -> (f64, f64) {
        let [t2, t4, t5, t6] = trig::sin_cos_n([q[1], q[3], q[4], q[5]]);
        let w = wrist_rotation_from_trig(t4, t5, t6);
        let wrist = self.wrist_from_trig((arm.s1, arm.c1), t2, (sols.s23, sols.c23));
        let flange = wrist + sols.r03 * w.column(2) * self.p.l5;
        let pos_err = (flange - target.flange).norm();
        let rot_err = (sols.n06 - w).norm() / core::f64::consts::SQRT_2;
        (pos_err, rot_err)
    }

    /// All inverse-kinematics solutions (up to 8) of a world TCP pose, each verified by forward kinematics.
    ///
    /// Joint values are principal (q1, q2, q4, q6 in [−π, π], q3 in [−π − φ, π − φ]); joint limits are not
    /// applied: a joint whose range spans more than one turn may be within its limits only 2π away (see
    /// [`super::JointLimits::check`]). Defined values at singular configurations: on the shoulder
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
        let (target, wrist) = self.pose_target(position, rotation)?;
        // Without previous joints, a degenerate q1 (wrist centre on the shoulder axis) or q4 (q5 = 0) is
        // given the value 0.
        let mut arms = [ArmSolution { q: [0.0; 3], s1: 0.0, c1: 1.0, shoulder: 1, elbow: 1 }; 4];
        let n_arm = self.arm_solutions(&wrist, 0.0, &mut arms)?;
        let mut best = f64::INFINITY;
        let mut wr = [(Joints::zeros(), Branch::default()); 2];
        for arm in &arms[..n_arm] {
            let sols = Self::wrist_solutions(arm, &target.r06, 0.0, &mut wr);
            // The ε_w = −1 candidate (if any) is the exact mirror (q4 ± π, −q5, q6 ± π) of the ε_w = +1
            // candidate `wr[0]` (same arm, same FK): one verification for both.
            let (pe, re) = self.verify(arm, &wr[0].0, &sols, &target);
            if pe < best {
                best = pe;
            }
            if pe <= IK_VERIFY_POSITION_M && re <= IK_VERIFY_ORIENTATION_RAD {
                for (q, b) in &wr[..sols.n] {
                    out.push(*q, *b);
                }
            }
        }
        if out.is_empty() {
            Err(IkError::VerificationFailed { position_error: best })
        } else {
            Ok(())
        }
    }

    /// The IK solution nearest to the previous joints `near` (continuity solver, `docs/kinematics.md`, IK step 8).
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
    /// It first solves only the shoulder and elbow branch of `near` and keeps that solution when every other
    /// branch is provably farther (the usual case between two control samples); otherwise it enumerates
    /// every branch ([`Robot::inverse_near_matrix_enumerated`], same result bit for bit). Worst case: the fast
    /// attempt plus the enumeration, about 1.5 enumerations.
    ///
    /// # Errors
    /// As [`Robot::inverse_near`].
    pub fn inverse_near_matrix(
        &self,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
        near: &Joints,
    ) -> Result<Joints, IkError> {
        let (target, wrist) = self.near_target(position, rotation, near)?;
        let choice = match self.near_on_previous_branch(&target, &wrist, near) {
            Some(c) => c,
            None => self.near_by_enumeration(&target, &wrist, near)?,
        };
        self.verify_wrist(&choice, &wrist)
    }

    /// As [`Robot::inverse_near_matrix`], always by the full enumeration of the branches (no
    /// branch-tracking fast path). Same result bit for bit; slower. The reference for tests and benchmarks.
    ///
    /// # Errors
    /// As [`Robot::inverse_near`].
    pub fn inverse_near_matrix_enumerated(
        &self,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
        near: &Joints,
    ) -> Result<Joints, IkError> {
        let (target, wrist) = self.near_target(position, rotation, near)?;
        let choice = self.near_by_enumeration(&target, &wrist, near)?;
        self.verify_wrist(&choice, &wrist)
    }

    /// The checks and the Table-I target of both continuity solvers: the hint and the pose validated, the
    /// frame-6 target and its wrist centre.
    fn near_target(
        &self,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
        near: &Joints,
    ) -> Result<(ArmTarget, Vector3<f64>), IkError> {
        validate_hint(near)?;
        self.pose_target(position, rotation)
    }

    /// The nearest of the wrist solutions of one (already unwrapped) arm solution, if nearer than `best`.
    fn nearest_wrist(
        arm: &ArmSolution,
        target: &ArmTarget,
        near: &Joints,
        best: &mut Option<NearChoice>,
        wr: &mut [(Joints, Branch); 2],
    ) {
        let sols = Self::wrist_solutions(arm, &target.r06, near[3], wr);
        for (q, _) in &wr[..sols.n] {
            let mut u = *q;
            for j in 3..6 {
                u[j] = unwrap_near(q[j], near[j]);
            }
            let d2 = (u - near).norm_squared();
            if d2 < best.map_or(f64::INFINITY, |b| b.d2) {
                *best = Some(NearChoice { q: u, d2, s1: arm.s1, c1: arm.c1, s23: sols.s23, c23: sols.c23 });
            }
        }
    }

    /// Unwraps the arm joints of `arm` to `near` and returns the arm part of ‖q − near‖².
    fn unwrap_arm(arm: &mut ArmSolution, near: &Joints) -> f64 {
        let mut d = 0.0;
        for j in 0..3 {
            arm.q[j] = unwrap_near(arm.q[j], near[j]);
            let e = arm.q[j] - near[j];
            d += e * e;
        }
        d
    }

    /// Fast path of the continuity solver: solve only the shoulder and elbow branch of `near` (both wrist
    /// branches), and accept it only with a certificate that every other arm solution is strictly farther
    /// from `near`: ‖q − near‖² of the other elbow is at least e₁² + e₃², of the other shoulder at least
    /// e₁², with e the unwrapped joint errors computed exactly as the enumeration computes them. The
    /// enumeration then returns the same solution bit for bit (it keeps the strict minimum). `None` when no
    /// certificate (branch switch, shoulder axis, out of reach): the caller enumerates.
    fn near_on_previous_branch(&self, target: &ArmTarget, wrist: &Vector3<f64>, near: &Joints) -> Option<NearChoice> {
        if on_shoulder_axis(wrist) {
            return None;
        }
        let front = Self::front_shoulder_at(wrist, atan2(wrist.y, wrist.x));
        // q1 and q3 of both branches unwrapped to `near` (kept: `unwrap_arm` would compute the same).
        let (u1_front, u1_back) = (unwrap_near(front.q1, near[0]), unwrap_near(back_shoulder_q1(front.q1), near[0]));
        let (e1_front, e1_back) = (u1_front - near[0], u1_back - near[0]);
        let shoulder = if abs(e1_front) <= abs(e1_back) { 1i8 } else { -1i8 };
        let (u1, e1, e1_other) =
            if shoulder > 0 { (u1_front, e1_front, e1_back) } else { (u1_back, e1_back, e1_front) };
        let branch = self.shoulder_branch(&front, wrist.z, shoulder).ok()?;
        let u3 = |elbow: i8| unwrap_near(self.elbow_q3(&branch, elbow), near[2]);
        let (u3_plus, u3_minus) = (u3(1), u3(-1));
        let (e3_plus, e3_minus) = (u3_plus - near[2], u3_minus - near[2]);
        let (elbow, u3, e3_other) =
            if abs(e3_plus) <= abs(e3_minus) { (1i8, u3_plus, e3_minus) } else { (-1i8, u3_minus, e3_plus) };
        let mut arm = self.arm_solution(&branch, elbow);
        arm.q = [u1, unwrap_near(arm.q[1], near[1]), u3];
        let mut best = None;
        let mut wr = [(Joints::zeros(), Branch::default()); 2];
        Self::nearest_wrist(&arm, target, near, &mut best, &mut wr);
        let best = best?;
        let other_elbow = e1 * e1 + e3_other * e3_other;
        let other_shoulder = e1_other * e1_other;
        let beaten = best.d2 * (1.0 + NEAREST_PROOF_MARGIN_RELATIVE);
        (other_elbow > beaten && other_shoulder > beaten).then_some(best)
    }

    /// The continuity solver by enumeration: every arm solution, nearest first, pruned by the arm part of
    /// the distance (a lower bound of the whole).
    fn near_by_enumeration(
        &self,
        target: &ArmTarget,
        wrist: &Vector3<f64>,
        near: &Joints,
    ) -> Result<NearChoice, IkError> {
        let mut arms = [ArmSolution { q: [0.0; 3], s1: 0.0, c1: 1.0, shoulder: 1, elbow: 1 }; 4];
        let n_arm = self.arm_solutions(wrist, near[0], &mut arms)?;
        let mut arm_d = [f64::INFINITY; 4];
        for (i, arm) in arms[..n_arm].iter_mut().enumerate() {
            arm_d[i] = Self::unwrap_arm(arm, near);
        }
        let mut order = [0usize, 1, 2, 3];
        order[..n_arm].sort_unstable_by(|a, b| arm_d[*a].total_cmp(&arm_d[*b]));
        let mut best: Option<NearChoice> = None;
        let mut wr = [(Joints::zeros(), Branch::default()); 2];
        for &i in &order[..n_arm] {
            if best.is_some_and(|b| arm_d[i] >= b.d2) {
                break;
            }
            Self::nearest_wrist(&arms[i], target, near, &mut best, &mut wr);
        }
        best.ok_or(IkError::VerificationFailed { position_error: f64::INFINITY })
    }

    /// Hot-path verification: the wrist centre (hence the TCP position, which the SAS must keep to 1e-9 m)
    /// by the arm's forward kinematics, reusing the solver's sin, cos of q1 and q2 + q3 (those of q2 from
    /// the verification's [`trig::sin_cos`]); `inverse` verifies position and orientation of every branch.
    fn verify_wrist(&self, choice: &NearChoice, wrist: &Vector3<f64>) -> Result<Joints, IkError> {
        let q = choice.q;
        let fk_wrist = self.wrist_from_trig((choice.s1, choice.c1), trig::sin_cos(q[1]), (choice.s23, choice.c23));
        let pe = (fk_wrist - wrist).norm();
        if !(pe <= IK_VERIFY_POSITION_M) || !q.iter().all(|v| v.is_finite()) {
            return Err(IkError::VerificationFailed { position_error: pe });
        }
        Ok(q)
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
