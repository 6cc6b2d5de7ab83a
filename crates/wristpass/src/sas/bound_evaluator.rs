//! Equivalent bound evaluator (paper Fig. 4, eqs. 20–21; `docs/sas.md`): turns the joint bounds (18)–(19)
//! into intervals on θ̃̇ and θ̃̈, and (our addition) into an exact interval on the filter's acceleration for
//! the sampled joint positions.

use nalgebra::{Cholesky, Matrix6, Vector3, Vector6};

use super::config::{JointBounds, LeastViolation};
use super::filter::FilterBounds;
use super::joint_history::{bound_ratio, JointHistory};
use crate::kinematics::{Decoupled, DifferentialError, IkError, Joints, Robot};
use crate::math::abs;
use crate::tolerances::{FALLBACK_DAMPING, G_NEGLIGIBLE};

/// Intervals are clamped to ±this (rad/s, rad/s²) so that ill-conditioned Jacobians never give ±∞.
pub const INTERVAL_CLAMP: f64 = 1e3;

/// Affine joint-rate model of one sample: q̇ = q̇0 + g·θ̃̇, q̈ = h + g·θ̃̈.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointRateModel {
    /// q̇0 = J⁻¹[v; ω] (rad/s).
    pub qd0: Joints,
    /// g = J⁻¹[0; k₀] (rad per rad).
    pub g: Joints,
    /// h = J⁻¹([a; α + θ̃̇ (ω × k₀)] − J̇q̇) (rad/s²).
    pub h: Joints,
    /// True when the Jacobian was singular and a damped least-squares solve was used.
    pub singular: bool,
}

/// J⁻¹·rhs by the decoupled solve factored at the configuration, or a damped least-squares solve (and
/// `singular` set) where it is singular.
fn solve(
    robot_axes: &crate::kinematics::Axes,
    solver: &Result<Decoupled, DifferentialError>,
    rhs: &Vector6<f64>,
    singular: &mut bool,
) -> Vector6<f64> {
    match solver {
        Ok(d) => d.solve(rhs),
        Err(_) => {
            *singular = true;
            let j: Matrix6<f64> = Robot::jacobian_from_axes(robot_axes);
            let jjt = j * j.transpose() + Matrix6::identity() * (FALLBACK_DAMPING * FALLBACK_DAMPING);
            match Cholesky::new(jjt) {
                Some(ch) => j.transpose() * ch.solve(rhs),
                None => Vector6::zeros(),
            }
        }
    }
}

/// Builds the affine model at configuration `q` for the nominal twist `[v; ω]`, acceleration `[a; α]`,
/// base-frame axis `axis_world` and current θ̃̇ (`docs/sas.md`, equivalent bound evaluator).
#[allow(clippy::too_many_arguments)]
pub fn joint_rate_model(
    robot: &Robot,
    q: &Joints,
    velocity: &Vector3<f64>,
    angular_velocity: &Vector3<f64>,
    acceleration: &Vector3<f64>,
    angular_acceleration: &Vector3<f64>,
    axis_world: &Vector3<f64>,
    theta_rate: f64,
) -> JointRateModel {
    let ax = robot.axes(q);
    let solver = Robot::decoupled(&ax);
    let mut singular = false;
    let twist =
        Vector6::new(velocity.x, velocity.y, velocity.z, angular_velocity.x, angular_velocity.y, angular_velocity.z);
    let qd0 = solve(&ax, &solver, &twist, &mut singular);
    let g = solve(&ax, &solver, &Vector6::new(0.0, 0.0, 0.0, axis_world.x, axis_world.y, axis_world.z), &mut singular);
    let qd = qd0 + g * theta_rate;
    let bias = Robot::bias_from_axes(&ax, &qd);
    let alpha = angular_acceleration + angular_velocity.cross(axis_world) * theta_rate;
    let rhs = Vector6::new(acceleration.x, acceleration.y, acceleration.z, alpha.x, alpha.y, alpha.z) - bias;
    let h = solve(&ax, &solver, &rhs, &mut singular);
    JointRateModel { qd0, g, h, singular }
}

/// Intersection over the joints of `lo·μ ≤ base_i + g_i·x ≤ hi·μ`, as an interval on x (may be empty).
pub fn interval(base: &Joints, g: &Joints, lo: &[f64; 6], hi: &[f64; 6], margin: f64) -> (f64, f64) {
    let (mut lower, mut upper) = (-INTERVAL_CLAMP, INTERVAL_CLAMP);
    for i in 0..6 {
        let (l, u) = (lo[i] * margin - base[i], hi[i] * margin - base[i]);
        // A NaN or infinite quantity (huge sample rates overflow the Jacobian solves) is no constraint met:
        // `max`/`min` would drop a NaN and `l > 0.0 || u < 0.0` would pass it.
        if abs(g[i]) < G_NEGLIGIBLE {
            if !(l <= 0.0 && u >= 0.0 && l.is_finite() && u.is_finite()) {
                return (INTERVAL_CLAMP, -INTERVAL_CLAMP);
            }
            continue;
        }
        let (a, b) = if g[i] > 0.0 { (l / g[i], u / g[i]) } else { (u / g[i], l / g[i]) };
        if !(a.is_finite() && b.is_finite()) {
            return (INTERVAL_CLAMP, -INTERVAL_CLAMP);
        }
        lower = lower.max(a);
        upper = upper.min(b);
    }
    (lower.clamp(-INTERVAL_CLAMP, INTERVAL_CLAMP), upper.clamp(-INTERVAL_CLAMP, INTERVAL_CLAMP))
}

/// The filter bounds [θ̇⁻, θ̇⁺], [θ̈⁻, θ̈⁺] of eqs. 20–21 from the affine model and the joint bounds.
pub fn equivalent_bounds(model: &JointRateModel, bounds: &JointBounds, margin: f64) -> FilterBounds {
    let (velocity_min, velocity_max) =
        interval(&model.qd0, &model.g, &bounds.velocity_min, &bounds.velocity_max, margin);
    let (acceleration_min, acceleration_max) =
        interval(&model.h, &model.g, &bounds.acceleration_min, &bounds.acceleration_max, margin);
    FilterBounds { velocity_min, velocity_max, acceleration_min, acceleration_max }
}

/// Minimises a convex function of one variable on [`lower`, `upper`] by golden-section search (bounded
/// work: 80 iterations, interval shrinks by 0.618⁸⁰). For the least-violating u (`docs/sas.md`, A11).
pub fn minimize_convex(f: impl Fn(f64) -> f64, lower: f64, upper: f64) -> f64 {
    const G: f64 = 0.618_033_988_749_894_8;
    let (mut a, mut b) = (lower, upper);
    let mut c = b - G * (b - a);
    let mut d = a + G * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..80 {
        if fc <= fd {
            b = d;
            d = c;
            fd = fc;
            c = b - G * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + G * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

/// Most secant refinements of the discrete clamp per sample (bounded work).
pub const DISCRETE_ITERATIONS: usize = 3;

/// Discrete enforcement (our addition to the block): the joint bounds (18)–(19) applied to the backward
/// differences of the *sampled* joint positions, which is what a drive and the strict checker see.
#[derive(Clone, Copy, Debug)]
pub struct SampledJointBounds<'a> {
    /// The joint bounds.
    pub bounds: &'a JointBounds,
    /// The last commanded positions.
    pub history: &'a JointHistory,
    /// Sample time T (s).
    pub sample_time: f64,
    /// Margin on the bounds of the intervals (`SasConfig::discrete_margin`).
    pub margin: f64,
    /// How the least-violating u is found (`SasConfig::least_violation`).
    pub least_violation: LeastViolation,
}

impl SampledJointBounds<'_> {
    /// Largest ratio |backward difference| / bound over the joints for candidate q_k (≤ 1: feasible).
    /// Meaningful once a position has been commanded.
    pub fn ratio(&self, q: &Joints) -> f64 {
        let t = self.sample_time;
        let b = self.bounds;
        let v = self.history.velocity(q, t);
        let a = self.history.acceleration(q, t);
        let use_acc = self.history.has_acceleration();
        let mut worst = f64::NEG_INFINITY;
        for i in 0..6 {
            worst = worst.max(bound_ratio(v[i], b.velocity_min[i], b.velocity_max[i]));
            if use_acc {
                worst = worst.max(bound_ratio(a[i], b.acceleration_min[i], b.acceleration_max[i]));
            }
        }
        worst
    }

    /// Chooses the filter acceleration u so that the sampled joint positions' backward differences stay
    /// within the bounds, closest to the filter's wish `u_filter`, within the deviation cap `cap`.
    /// `ik(θ̃)` gives q_k for a deviation θ̃, which is `predicted + (T²/2)·u`. q_k(u) is modelled as affine,
    /// q_ref + G·(u − u_ref), with G first from the Jacobian (G = g·T²/2) and then refined by secants
    /// through the exact IK (at most [`DISCRETE_ITERATIONS`] IK solves). Returns (u, q_k(u), infeasible).
    ///
    /// # Errors
    /// The IK's error.
    pub fn enforce(
        &self,
        g: &Joints,
        predicted: f64,
        u_filter: f64,
        cap: (f64, f64),
        ik: impl Fn(f64) -> Result<Joints, IkError>,
    ) -> Result<(f64, Joints, bool), IkError> {
        let t = self.sample_time;
        let c = 0.5 * t * t;
        let m = self.margin;
        let bounds = self.bounds;
        let history = self.history;
        let u_wish = clamp_to(u_filter, cap);
        let mut u_ref = u_wish;
        let mut q_ref = ik(predicted + c * u_ref)?;
        let ratio_ref = self.ratio(&q_ref);
        if ratio_ref <= 1.0 {
            // The common case: the filter's choice is feasible as sampled.
            return Ok((u_ref, q_ref, false));
        }
        let mut slope = g * c;
        let mut best = (u_ref, q_ref, ratio_ref);
        for _ in 0..DISCRETE_ITERATIONS {
            let base = q_ref - slope * u_ref;
            let base_v = history.velocity(&base, t);
            let slope_v = slope / t;
            let (mut lo, mut hi) = interval(&base_v, &slope_v, &bounds.velocity_min, &bounds.velocity_max, m);
            let base_a = history.acceleration(&base, t);
            let slope_a = slope / (t * t);
            if history.has_acceleration() {
                let (la, ha) = interval(&base_a, &slope_a, &bounds.acceleration_min, &bounds.acceleration_max, m);
                lo = lo.max(la);
                hi = hi.min(ha);
            }
            lo = lo.max(cap.0);
            hi = hi.min(cap.1);
            let u = if lo <= hi {
                u_wish.clamp(lo, hi)
            } else {
                // Empty: the least-violating u (docs/sas.md, A11), within the deviation cap: the exact
                // minimum of the worst ratio; where it is flat, the point nearest the wish.
                match self.least_violation {
                    LeastViolation::Exact => {
                        let mut lines = RatioLines::new();
                        lines.push_bounds(&base_v, &slope_v, &bounds.velocity_min, &bounds.velocity_max);
                        if history.has_acceleration() {
                            lines.push_bounds(&base_a, &slope_a, &bounds.acceleration_min, &bounds.acceleration_max);
                        }
                        lines.minimize(cap.0, cap.1, u_wish)
                    }
                    LeastViolation::GoldenSection => {
                        // The ratios evaluated as before issue #14 (each quantity's larger ratio is the one
                        // of its sign's bound; the search only compares them, where ±0 are equal), so
                        // preset v1 keeps its records bit for bit.
                        let use_acc = history.has_acceleration();
                        let worst = |x: f64| -> f64 {
                            let mut w = f64::NEG_INFINITY;
                            for i in 0..6 {
                                let v = base_v[i] + slope_v[i] * x;
                                w = w.max(bound_ratio(v, bounds.velocity_min[i], bounds.velocity_max[i]));
                                if use_acc {
                                    let a = base_a[i] + slope_a[i] * x;
                                    w = w.max(bound_ratio(a, bounds.acceleration_min[i], bounds.acceleration_max[i]));
                                }
                            }
                            w
                        };
                        minimize_convex(worst, cap.0, cap.1)
                    }
                }
            };
            // A tilt the IK cannot reach (near the edge of reach) ends the search with the best verified
            // solution so far: failing the step would hold the joints, a velocity jump to 0.
            let Ok(q) = ik(predicted + c * u) else { break };
            let ratio = self.ratio(&q);
            if ratio < best.2 {
                best = (u, q, ratio);
            }
            if ratio <= 1.0 {
                return Ok((u, q, false));
            }
            // Secant through the exact IK for the next model.
            let du = u - u_ref;
            if abs(du) > crate::tolerances::SECANT_MIN_STEP {
                slope = (q - q_ref) / du;
            }
            u_ref = u;
            q_ref = q;
        }
        Ok((best.0, best.1, best.2 > 1.0))
    }
}

/// Most lines a [`RatioLines`] holds: two bounds (upper, lower) × six joints × velocity and acceleration.
pub const RATIO_LINES_MAX: usize = 24;

/// The worst bound ratio w(x) = maxᵢ (aᵢ + bᵢ·x) of affine joint quantities (base + slope·x) over their
/// bounds: the piecewise-linear convex function whose minimum is the least-violating filter acceleration
/// of the discrete enforcement (docs/sas.md). Fixed capacity, no allocation.
#[derive(Clone, Debug, Default)]
pub struct RatioLines {
    /// (aᵢ, bᵢ) of each line.
    lines: heapless::Vec<(f64, f64), RATIO_LINES_MAX>,
}

impl RatioLines {
    /// No line (w = −∞).
    pub const fn new() -> Self {
        Self { lines: heapless::Vec::new() }
    }

    /// Adds the ratios (baseᵢ + slopeᵢ·x)/upperᵢ and (baseᵢ + slopeᵢ·x)/lowerᵢ of the six joints (upper > 0 >
    /// lower, as [`JointBounds`] validates). Lines beyond [`RATIO_LINES_MAX`] are ignored.
    pub fn push_bounds(&mut self, base: &Joints, slope: &Joints, lower: &[f64; 6], upper: &[f64; 6]) {
        for i in 0..6 {
            for bound in [upper[i], lower[i]] {
                // Full: the line is ignored, as documented.
                let _ = self.lines.push((base[i] / bound, slope[i] / bound));
            }
        }
    }

    /// w(x) = maxᵢ (aᵢ + bᵢ·x) (−∞ without lines).
    pub fn value(&self, x: f64) -> f64 {
        self.lines.iter().fold(f64::NEG_INFINITY, |w, (a, b)| w.max(a + b * x))
    }

    /// The exact minimiser of w on [`lower`, `upper`], by walking the upper envelope from `lower`: from the
    /// line on top, the next breakpoint is the nearest intersection with a steeper line; the walk stops at
    /// the first line that does not descend. Where w is flat at its minimum, the point of the flat part
    /// nearest to `prefer`. Bounded work: at most [`RATIO_LINES_MAX`] steps of [`RATIO_LINES_MAX`] lines;
    /// the result is always in [`lower`, `upper`] (`lower` if the interval is empty or w has no line).
    pub fn minimize(&self, lower: f64, upper: f64, prefer: f64) -> f64 {
        let lines = &self.lines[..];
        if lines.is_empty() || !(lower <= upper) {
            return lower;
        }
        let flat = |from: f64, to: f64| if prefer.is_nan() { from } else { prefer.clamp(from, to) };
        // The line on top at `lower` (ties: the steeper, which stays on top to the right).
        let mut cur = 0;
        for (j, (a, b)) in lines.iter().enumerate() {
            let (ca, cb) = lines[cur];
            let (v, cv) = (a + b * lower, ca + cb * lower);
            if v > cv || (v == cv && *b > cb) {
                cur = j;
            }
        }
        let mut x = lower;
        for _ in 0..lines.len() {
            let (a, b) = lines[cur];
            if !(b <= 0.0) {
                return x; // ascending (or NaN slope): x is the minimum
            }
            // The steeper line that overtakes the current one first.
            let mut next: Option<(usize, f64)> = None;
            for (j, (aj, bj)) in lines.iter().enumerate() {
                if *bj > b {
                    let xj = ((a - aj) / (bj - b)).max(x);
                    if next.is_none_or(|(k, xk)| xj < xk || (xj == xk && *bj > lines[k].1)) {
                        next = Some((j, xj));
                    }
                }
            }
            match next {
                Some((j, xj)) if xj < upper => {
                    if b == 0.0 {
                        return flat(x, xj);
                    }
                    cur = j;
                    x = xj;
                }
                _ => return if b == 0.0 { flat(x, upper) } else { upper },
            }
        }
        x
    }
}

/// `u` clamped to `[cap.0, cap.1]` as `f64::clamp` does, without its panic when the interval is empty or NaN
/// (then `cap.1` wins): per-sample code must not panic whatever the plan.
#[inline]
pub(crate) fn clamp_to(u: f64, cap: (f64, f64)) -> f64 {
    if cap.0 <= cap.1 {
        u.clamp(cap.0, cap.1)
    } else {
        u.max(cap.0).min(cap.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::IkError;

    /// A NaN or infinite quantity makes the interval empty (a NaN bound was dropped by `max`, and a NaN
    /// joint with a negligible gain passed as within its bounds).
    #[test]
    fn non_finite_quantities_give_an_empty_interval() {
        let (lo, hi) = ([-10.0; 6], [10.0; 6]);
        let mut base = Joints::zeros();
        let g = Joints::repeat(1.0);
        assert!(interval(&base, &g, &lo, &hi, 1.0).0 <= interval(&base, &g, &lo, &hi, 1.0).1);
        for bad in [f64::NAN, f64::INFINITY] {
            base[2] = bad;
            let (a, b) = interval(&base, &g, &lo, &hi, 1.0);
            assert!(a > b, "{bad}: [{a}, {b}]");
            let mut small = g;
            small[2] = 0.0;
            let (a, b) = interval(&base, &small, &lo, &hi, 1.0);
            assert!(a > b, "{bad}, negligible gain: [{a}, {b}]");
        }
    }

    /// An IK failure inside the search keeps the verified solution of the filter's own choice (the step
    /// failed and held the joints).
    #[test]
    fn an_unreachable_correction_keeps_the_best_solution_so_far() {
        let bounds = JointBounds::symmetric(10.0, 25.0);
        let history = JointHistory::from_parts(Joints::zeros(), Joints::zeros(), 2);
        let sampled = SampledJointBounds {
            bounds: &bounds,
            history: &history,
            sample_time: 0.002,
            margin: 1.0,
            least_violation: LeastViolation::Exact,
        };
        let calls = core::cell::Cell::new(0);
        let first = Joints::repeat(0.1); // 50 rad/s: over the bound
        let ik = |_theta: f64| {
            calls.set(calls.get() + 1);
            if calls.get() == 1 {
                Ok(first)
            } else {
                Err(IkError::Unreachable { reach_cosine: 1.5, wrist_distance: 2.0 })
            }
        };
        let (u, q, infeasible) = sampled.enforce(&Joints::repeat(1.0), 0.0, 3.0, (-1e3, 1e3), ik).unwrap();
        assert!(calls.get() >= 2, "the search asked for another tilt");
        assert_eq!((u, q, infeasible), (3.0, first, true));
    }
}
