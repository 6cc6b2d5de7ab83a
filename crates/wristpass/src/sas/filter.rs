//! Nonlinear second-order filter of the SAS (paper Fig. 4, block "Nonlinear filter"; `docs/filter.md`).
//!
//! The filter turns the rotation-angle reference `r` (rad) into a smooth angle `θ̃ = x` whose rate
//! `θ̃̇ = ẋ` (rad/s) and acceleration `θ̃̈ = u` (rad/s²) respect the bounds produced by the equivalent bound
//! evaluator (`docs/sas.md`, equivalent bound evaluator), which may be asymmetric, change at every sample
//! and even be empty.
//!
//! # Model (`docs/filter.md`, model)
//!
//! A discrete double integrator with a zero-order hold on the acceleration, sample time `T`:
//!
//! ```text
//! ẋ_{k+1} = ẋ_k + T·u_k
//! x_{k+1} = x_k + T·ẋ_k + T²·u_k/2
//! ```
//!
//! The reference is `r_k`; its rate is the backward difference `ṙ_k = (r_k − r_{k−1})/T` (as in the
//! published filter) or, with [`ReferenceDerivative::Zero`], `ṙ_k = 0` (`docs/sas.md`, A8). The error is
//! `e = x − r`, `ė = ẋ − ṙ`.
//!
//! # Control law (the naive asymmetric law of `docs/filter.md`, made exact)
//!
//! 1. `ζ = e + T·ė/2` (this is `T²·ζ` of the naive law, in rad). If `ζ > 0` the filter must move down and brakes
//!    with `U_b = a⁺`; otherwise it moves up and brakes with `U_b = −a⁻`. `U_b` is guarded to at least
//!    [`MIN_BRAKING_ACCELERATION`]. (A rounding margin of a few ulps, [`BRAKING_MARGIN_ULPS`], is left
//!    out of the formulas below.)
//! 2. Distance to go `d`, speed towards the target `s`, `c = d − T·s/2 = |ζ| ≥ 0`. With
//!    `n = c/(T²U_b)` and `k = ⌈(√(1 + 8n) − 1)/2⌉` (the `m` of Zanasi et al.), the largest speed towards
//!    the target at the next sample from which full braking with `U_b` still ends *exactly* at rest on
//!    the target is `s⁺ = c/(T·k) + T·U_b·(k − 1)/2` (`s⁺ = 2c/T` when `c = 0`).
//! 3. The proposed acceleration is `(s⁺ − s)/T` towards the target. This equals `−U_b·σ` of the published
//!    law (identically, for every `σ`); the difference from the naive law is that it is saturated at the *true*
//!    bounds `[a⁻, a⁺]` and not at `±U_b`, which is what keeps arrival exact when `|a⁻| ≠ a⁺`.
//! 4. Projection with acceleration priority: `u = clamp(clamp(u, (v⁻ − ẋ)/T, (v⁺ − ẋ)/T), a⁻, a⁺)`.
//!    When the two intervals intersect this is the clamp into the intersection (step 5 of the naive law);
//!    otherwise it is the acceleration bound that drives `ẋ` towards `[v⁻, v⁺]` fastest.
//! 5. Arrival snap: when the integrated state lies within a few ulps of rest on the predicted reference,
//!    it is set exactly there, so that the filter sits *exactly* at rest (`θ̃ ≡ 0` far from the SAS window,
//!    `docs/sas.md`, orientation synthesizer) and `u = 0` exactly afterwards.
//!
//! The law is the discrete time-optimal one: from rest (and from any moving state) it reaches a constant
//! reference in the minimum number of samples of any ZOH acceleration sequence in `[a⁻, a⁺]`, with exact
//! arrival and no overshoot unless one is unavoidable (checked against a brute-force optimum in
//! `tests/filter.rs`), also when the optimum has no slack (e.g. `r = n²T²U` exactly). One caveat: with
//! [`ReferenceDerivative::BackwardDifference`] the one-sample `ṙ` spike of a step makes steps smaller than
//! about `T²A²/(2B)` overshoot slightly (see [`ReferenceDerivative`]). Velocity-limited rise times are within two samples of `r/V + V/(2A) + V/(2B)`.
//!
//! # Example
//!
//! ```
//! use wristpass::sas::filter::{FilterBounds, FilterLaw, FilterStatus, SecondOrderFilter};
//!
//! let mut filter = SecondOrderFilter::new(0.002, FilterLaw::Asymmetric).unwrap();
//! let bounds = FilterBounds::symmetric(10.0, 25.0); // |θ̇| ≤ 10 rad/s, |θ̈| ≤ 25 rad/s²
//! let mut samples = 0;
//! while filter.state().position != 0.18 || filter.state().velocity != 0.0 {
//!     let (state, status) = filter.step(0.18, &bounds);
//!     assert_eq!(status, FilterStatus::Tracking);
//!     assert!(state.acceleration.abs() <= 25.0 && state.position <= 0.18);
//!     samples += 1;
//! }
//! // Continuous-time minimum 2·√(r/U) = 0.1697 s = 84.9 samples.
//! assert_eq!(samples, 85);
//! let (state, _) = filter.step(0.18, &bounds);
//! assert_eq!((state.position, state.velocity, state.acceleration), (0.18, 0.0, 0.0));
//! ```

use crate::math::Shown;
use core::fmt;

use crate::math;

pub use crate::tolerances::MIN_BRAKING_ACCELERATION;

/// Arrival snap tolerance, as a multiple of the machine epsilon of the magnitudes involved in the last two
/// updates (dimensionless). The correction actually made is a few ulps; its bound, expressed as an
/// acceleration, is `≈ 2·32·ε·(|x| + |r|)/T²` ≈ 1e-9 rad/s² for 0.18 rad and T = 2 ms, well inside the
/// strict checker's tolerance (`crate::tolerances::STRICT_BOUND_RATIO` of the bound).
pub const ARRIVAL_SNAP_ULPS: f64 = 32.0;

/// Rounding margin of the switching curve, as a multiple of the machine epsilon of the positions involved
/// (dimensionless). With `k` braking samples to go, the law aims `(k − 1)·μ` short of the braking curve,
/// `μ = BRAKING_MARGIN_ULPS·ε·(|x| + |r| + T|ẋ|)` (a few ulps of the angle). Each braking sample then
/// has a slack of `μ` to correct the rounding of the update instead of saturating at the bound and
/// letting it accumulate, and the margin is gone at the final (linear) sample, whose residual of a few ulps
/// the arrival snap removes. This is what makes arrival exact *in the optimal number of samples* in
/// floating point, even when the optimum has no slack at all.
pub const BRAKING_MARGIN_ULPS: f64 = 8.0;

/// Velocity reachability slack for the status, as a multiple of the machine epsilon of the velocities
/// involved (dimensionless): a velocity bound missed by less than this is still reported as
/// [`FilterStatus::Tracking`].
const REACH_ULPS: f64 = 4.0;

/// Bounds for one sample, all in SI: velocities in rad/s (constrain `ẋ_{k+1}`), accelerations in rad/s²
/// (constrain `u_k`), `docs/sas.md`, equivalent bound evaluator, "Timing".
///
/// `velocity_min ≤ velocity_max` and `acceleration_min ≤ acceleration_max` are **not** required: the
/// equivalent bound evaluator may produce empty intervals, and the filter then uses a defined fallback
/// (see [`FilterStatus`]). Neither interval has to contain 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterBounds {
    /// Lower bound `v⁻` on the next velocity `ẋ_{k+1}` (rad/s).
    pub velocity_min: f64,
    /// Upper bound `v⁺` on the next velocity `ẋ_{k+1}` (rad/s).
    pub velocity_max: f64,
    /// Lower bound `a⁻` on the acceleration `u_k` (rad/s²).
    pub acceleration_min: f64,
    /// Upper bound `a⁺` on the acceleration `u_k` (rad/s²).
    pub acceleration_max: f64,
}

impl FilterBounds {
    /// Bounds from their four values (rad/s, rad/s, rad/s², rad/s²).
    pub const fn new(velocity_min: f64, velocity_max: f64, acceleration_min: f64, acceleration_max: f64) -> Self {
        Self { velocity_min, velocity_max, acceleration_min, acceleration_max }
    }

    /// `|ẋ| ≤ velocity` (rad/s) and `|u| ≤ acceleration` (rad/s²). The values are used as given: a negative
    /// value yields an empty interval.
    pub const fn symmetric(velocity: f64, acceleration: f64) -> Self {
        Self::new(-velocity, velocity, -acceleration, acceleration)
    }

    /// True if all four values are finite (neither NaN nor ±∞).
    pub fn is_finite(&self) -> bool {
        self.velocity_min.is_finite()
            && self.velocity_max.is_finite()
            && self.acceleration_min.is_finite()
            && self.acceleration_max.is_finite()
    }

    /// True if the acceleration `u` (rad/s²) lies within [a⁻, a⁺] and takes the velocity `velocity`
    /// (rad/s) into [v⁻, v⁺] in one sample of `t` (s), up to the few roundings of the update that the
    /// filter's [`FilterStatus::Tracking`] allows.
    pub fn admits(&self, velocity: f64, u: f64, t: f64) -> bool {
        let slack = reach_slack(velocity, self, t);
        u >= self.acceleration_min
            && u <= self.acceleration_max
            && u >= (self.velocity_min - velocity) / t - slack
            && u <= (self.velocity_max - velocity) / t + slack
    }

    /// True if `velocity_min > velocity_max`.
    pub fn velocity_interval_empty(&self) -> bool {
        self.velocity_min > self.velocity_max
    }

    /// True if `acceleration_min > acceleration_max`.
    pub fn acceleration_interval_empty(&self) -> bool {
        self.acceleration_min > self.acceleration_max
    }
}

/// What the filter could honour in one sample. Checked in this order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterStatus {
    /// Both bounds honoured: `u ∈ [a⁻, a⁺]` exactly and `ẋ_{k+1} ∈ [v⁻, v⁺]` (up to one rounding of the
    /// update). The filter follows the reference as fast as these bounds allow. This includes velocity
    /// intervals that do not contain 0 (e.g. `[0.5, 2]` rad/s) as long as they can be reached this sample.
    Tracking,
    /// The velocity constraint cannot be met at `k + 1`: either `v⁻ > v⁺`, or `[v⁻, v⁺]` is out of reach
    /// of `ẋ_k + T·[a⁻, a⁺]`. The acceleration bounds are honoured exactly and `ẋ_{k+1}` is moved towards
    /// the interval as fast as they allow (towards its midpoint `(v⁻ + v⁺)/2` if it is empty, which
    /// minimises the larger of the two one-sided violations).
    VelocityIntervalEmpty,
    /// `a⁻ > a⁺`: `u = (a⁻ + a⁺)/2`, the value minimising the larger of the two one-sided violations.
    /// The velocity bounds are ignored. (The per-joint least-violating acceleration belongs to the SAS:
    /// `docs/sas.md`, least-violating acceleration.)
    AccelerationIntervalEmpty,
    /// A NaN/±∞ reference or bound (or a reference rate or error that overflows): `u = 0`. Through
    /// [`SecondOrderFilter::step`] the state is then held in the sense of the ZOH integrator with zero
    /// acceleration (velocity kept, position advanced by `T·ẋ`), and the previous reference is kept.
    InvalidInput,
}

/// Filter output for one sample: `θ̃`, `θ̃̇`, `θ̃̈` of the paper.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FilterState {
    /// `θ̃ = x_{k+1}` (rad).
    pub position: f64,
    /// `θ̃̇ = ẋ_{k+1}` (rad/s).
    pub velocity: f64,
    /// `θ̃̈ = u_k`, the acceleration applied during the last sample (rad/s²).
    pub acceleration: f64,
}

/// Which control law shapes the acceleration inside the bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FilterLaw {
    /// Asymmetric, time-varying law (`docs/filter.md`; the naive law with the exactness fix of the module docs):
    /// uses `[a⁻, a⁺]` and `[v⁻, v⁺]` as they are.
    #[default]
    Asymmetric,
    /// The conservative published symmetric filter (`docs/filter.md`, symmetric law) run on the largest
    /// symmetric sub-box, `U = max(min(a⁺, −a⁻), 0)` and `ẋ_M = max(min(v⁺, −v⁻), 0)`. The true bounds are
    /// still enforced afterwards with the same projection and statuses as [`FilterLaw::Asymmetric`]; with
    /// symmetric bounds the two laws coincide.
    Symmetric,
}

/// How the reference rate `ṙ_k` is obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ReferenceDerivative {
    /// `ṙ_k = (r_k − r_{k−1})/T` (as in the published filter). Exact for ramps; at a step of size `Δr` it produces one
    /// sample with `ṙ = Δr/T`, which makes the first sample more aggressive. This only matters for steps
    /// smaller than about `T²·A²/(2B)` (`A` the accelerating, `B` the braking bound), which can then
    /// overshoot slightly before arriving exactly.
    #[default]
    BackwardDifference,
    /// `ṙ_k = 0`: the reference is treated as piecewise constant (`docs/sas.md`, A8: `r = θ·1[s_a ≤ s ≤ s_d]`).
    /// Time-optimal for steps of any size; ramps are followed with a lag of one sample.
    Zero,
}

/// Invalid filter configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FilterError {
    /// The sample time (s) is not positive (or so small that `T²` underflows).
    NonPositiveSampleTime {
        /// The value given (s).
        value: f64,
    },
    /// A value that must be finite is NaN or ±∞.
    NonFinite {
        /// Name of the offending argument.
        field: &'static str,
        /// The value given.
        value: f64,
    },
}

impl fmt::Display for FilterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonPositiveSampleTime { value } => {
                write!(f, "filter sample_time must be positive, got {} s", Shown(*value))
            }
            Self::NonFinite { field, value } => write!(f, "filter {field} must be finite, got {}", Shown(*value)),
        }
    }
}

impl core::error::Error for FilterError {}

/// The nonlinear second-order filter (paper Fig. 4; Zanasi et al. 2000 generalised as in the paper's ref. \[32\];
/// `docs/filter.md`).
///
/// Fixed size, no allocation, no panics, `O(1)` work per sample (one `sqrt` and one `floor`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondOrderFilter {
    sample_time: f64,
    law: FilterLaw,
    reference_derivative: ReferenceDerivative,
    state: FilterState,
    previous_reference: f64,
    /// Magnitude (rad) of the terms of the previous update, for the arrival snap: the rounding error left
    /// by the cancellation in `x + T·ẋ + T²u/2` near the target shows up one sample later.
    previous_update_scale: f64,
}

impl SecondOrderFilter {
    /// A filter at rest at 0 with previous reference 0. `sample_time` is `T` (s), e.g. 0.002.
    ///
    /// # Errors
    /// [`FilterError::NonFinite`] if `sample_time` is NaN or ±∞, [`FilterError::NonPositiveSampleTime`] if it
    /// is `≤ 0` or `T²` is not a normal number.
    pub fn new(sample_time: f64, law: FilterLaw) -> Result<Self, FilterError> {
        if !sample_time.is_finite() {
            return Err(FilterError::NonFinite { field: "sample_time", value: sample_time });
        }
        if sample_time <= 0.0 || !(sample_time * sample_time).is_normal() {
            return Err(FilterError::NonPositiveSampleTime { value: sample_time });
        }
        Ok(Self {
            sample_time,
            law,
            reference_derivative: ReferenceDerivative::default(),
            state: FilterState::default(),
            previous_reference: 0.0,
            previous_update_scale: 0.0,
        })
    }

    /// The same filter with another way of computing `ṙ` (builder style).
    pub fn with_reference_derivative(mut self, reference_derivative: ReferenceDerivative) -> Self {
        self.reference_derivative = reference_derivative;
        self
    }

    /// Sample time `T` (s).
    pub fn sample_time(&self) -> f64 {
        self.sample_time
    }

    /// The control law.
    pub fn law(&self) -> FilterLaw {
        self.law
    }

    /// How `ṙ` is computed.
    pub fn reference_derivative(&self) -> ReferenceDerivative {
        self.reference_derivative
    }

    /// The reference given at the last [`step`](Self::step)/[`apply`](Self::apply) (rad), or the position of
    /// the last [`reset`](Self::reset).
    pub fn previous_reference(&self) -> f64 {
        self.previous_reference
    }

    /// Puts the filter at `position` (rad) with `velocity` (rad/s), acceleration 0, and sets the previous
    /// reference to `position`. A non-finite argument is replaced by 0; use [`try_reset`](Self::try_reset)
    /// to be told instead.
    pub fn reset(&mut self, position: f64, velocity: f64) {
        let position = if position.is_finite() { position } else { 0.0 };
        let velocity = if velocity.is_finite() { velocity } else { 0.0 };
        self.state = FilterState { position, velocity, acceleration: 0.0 };
        self.previous_reference = position;
        self.previous_update_scale = 0.0;
    }

    /// As [`reset`](Self::reset), but leaves the filter unchanged and reports a non-finite argument.
    ///
    /// # Errors
    /// [`FilterError::NonFinite`] naming `position` or `velocity`.
    pub fn try_reset(&mut self, position: f64, velocity: f64) -> Result<(), FilterError> {
        if !position.is_finite() {
            return Err(FilterError::NonFinite { field: "position", value: position });
        }
        if !velocity.is_finite() {
            return Err(FilterError::NonFinite { field: "velocity", value: velocity });
        }
        self.reset(position, velocity);
        Ok(())
    }

    /// Current state `x_k`, `ẋ_k`, and the acceleration `u_{k−1}` of the last sample.
    pub fn state(&self) -> FilterState {
        self.state
    }

    /// One sample: reference `r_k` (rad) and the bounds valid for this sample. Returns `x_{k+1}`,
    /// `ẋ_{k+1}`, `u_k` and the status. Identical to [`peek_acceleration`](Self::peek_acceleration)
    /// followed by [`apply`](Self::apply).
    pub fn step(&mut self, reference: f64, bounds: &FilterBounds) -> (FilterState, FilterStatus) {
        let (acceleration, status) = self.peek_acceleration(reference, bounds);
        (self.apply(reference, acceleration), status)
    }

    /// The acceleration `u_k` (rad/s²) that [`step`](Self::step) would apply, and its status, without
    /// changing the filter (for look-ahead).
    pub fn peek_acceleration(&self, reference: f64, bounds: &FilterBounds) -> (f64, FilterStatus) {
        let t = self.sample_time;
        let FilterState { position: x, velocity: xd, .. } = self.state;
        let reference_rate = self.reference_rate(reference);
        let error = x - reference;
        let error_rate = xd - reference_rate;
        if !(bounds.is_finite() && error.is_finite() && error_rate.is_finite() && x.is_finite()) {
            return (0.0, FilterStatus::InvalidInput);
        }
        let FilterBounds { velocity_min: v_lo, velocity_max: v_hi, acceleration_min: a_lo, acceleration_max: a_hi } =
            *bounds;
        if a_lo > a_hi {
            return (0.5 * a_lo + 0.5 * a_hi, FilterStatus::AccelerationIntervalEmpty);
        }
        let scale = math::abs(x) + math::abs(reference) + t * math::abs(xd);
        let proposal = match self.law {
            FilterLaw::Asymmetric => time_optimal(error, error_rate, t, a_lo, a_hi, scale),
            FilterLaw::Symmetric => {
                let u_max = a_hi.min(-a_lo).max(0.0);
                let v_max = v_hi.min(-v_lo).max(0.0);
                let u = time_optimal(error, error_rate, t, -u_max, u_max, scale);
                clamp(clamp(u, (-v_max - xd) / t, (v_max - xd) / t), -u_max, u_max)
            }
        };
        project(proposal, xd, t, bounds)
    }

    /// Applies the acceleration `u` (rad/s²) for one sample (exact ZOH double integrator, `docs/filter.md`, model) and
    /// records `reference` (rad) as the previous reference. A non-finite `acceleration` is taken as 0; a
    /// non-finite `reference` is not recorded.
    ///
    /// If the result lies within [`ARRIVAL_SNAP_ULPS`] ulps of rest on the predicted reference
    /// (`r_k + T·ṙ_k`, velocity `ṙ_k`), it is set exactly there.
    pub fn apply(&mut self, reference: f64, acceleration: f64) -> FilterState {
        let t = self.sample_time;
        let u = if acceleration.is_finite() { acceleration } else { 0.0 };
        let FilterState { position: x, velocity: xd, .. } = self.state;
        let mut velocity = xd + t * u;
        let mut position = x + t * xd + 0.5 * t * t * u;
        let update_scale = math::abs(x) + t * math::abs(xd) + 0.5 * t * t * math::abs(u);
        if reference.is_finite() {
            let reference_rate = self.reference_rate(reference);
            let target = reference + t * reference_rate;
            if target.is_finite() {
                let position_scale = update_scale.max(self.previous_update_scale) + math::abs(target);
                let velocity_scale = math::abs(xd) + t * math::abs(u) + math::abs(reference_rate) + position_scale / t;
                let tolerance = ARRIVAL_SNAP_ULPS * f64::EPSILON;
                if math::abs(position - target) <= tolerance * position_scale
                    && math::abs(velocity - reference_rate) <= tolerance * velocity_scale
                {
                    position = target;
                    velocity = reference_rate;
                }
            }
            self.previous_reference = reference;
        }
        self.previous_update_scale = if update_scale.is_finite() { update_scale } else { 0.0 };
        self.state = FilterState { position, velocity, acceleration: u };
        self.state
    }

    /// Clamps the position to [−`bound`, `bound`] (rad) and returns the state. An acceleration chosen so
    /// that x_{k+1} lands on a bound can round one unit in the last place beyond it; the SAS's deviation
    /// bound |θ̃| ≤ θ is exact (`docs/sas.md`, "The deviation bound comes first"). A NaN or negative `bound` leaves the state as it is.
    pub fn limit_position(&mut self, bound: f64) -> FilterState {
        if bound >= 0.0 {
            if self.state.position > bound {
                self.state.position = bound;
            } else if self.state.position < -bound {
                self.state.position = -bound;
            }
        }
        self.state
    }

    /// `ṙ_k` (rad/s) for the reference `r_k`.
    fn reference_rate(&self, reference: f64) -> f64 {
        match self.reference_derivative {
            ReferenceDerivative::BackwardDifference => (reference - self.previous_reference) / self.sample_time,
            ReferenceDerivative::Zero => 0.0,
        }
    }
}

/// NaN-free clamp that never panics: `max` first, then `min` (so `hi` wins if `lo > hi`).
#[inline]
fn clamp(value: f64, lo: f64, hi: f64) -> f64 {
    value.max(lo).min(hi)
}

/// Discrete time-optimal acceleration (rad/s²) for the error `e` (rad), `ė` (rad/s) with braking bounds
/// `a_lo < 0 < a_hi` (guarded), before the projection onto the bounds (`docs/filter.md`, greedy law).
/// `scale` (rad) is the magnitude of the positions involved, which sets the rounding margin.
#[inline]
fn time_optimal(error: f64, error_rate: f64, t: f64, a_lo: f64, a_hi: f64, scale: f64) -> f64 {
    let zeta = error + 0.5 * t * error_rate;
    if zeta > 0.0 {
        // Above the target: move down, brake upwards with U_b = a⁺.
        -towards(error, -error_rate, t, a_hi.max(MIN_BRAKING_ACCELERATION), scale)
    } else {
        // Below (or on the one-step line ζ = 0): move up, brake downwards with U_b = −a⁻.
        towards(-error, error_rate, t, (-a_lo).max(MIN_BRAKING_ACCELERATION), scale)
    }
}

/// Acceleration towards the target (rad/s²) that puts the next state exactly on the discrete braking curve
/// of capacity `braking` (rad/s²), for distance to go `distance` (rad) and speed towards the target
/// `speed` (rad/s), with `c = distance − T·speed/2 ≥ 0` (up to rounding). `scale` (rad) is the magnitude
/// of the positions involved, which sets the rounding margin.
#[inline]
fn towards(distance: f64, speed: f64, t: f64, braking: f64, scale: f64) -> f64 {
    let c = distance - 0.5 * t * speed;
    let next_speed = if c <= 0.0 {
        // One-step arrival line (and its rounding neighbourhood): linear dead-beat.
        2.0 * c / t
    } else {
        let n = c / (t * t * braking);
        // k = ⌈(√(1 + 8n) − 1)/2⌉ ≥ 1: the number of braking samples (the `m` of Zanasi et al.).
        let k = (-math::floor(-0.5 * (math::sqrt(1.0 + 8.0 * n) - 1.0))).max(1.0);
        // Rounding margin: aim (k − 1)·μ short of the curve, μ = BRAKING_MARGIN_ULPS·ε·scale. It shrinks
        // by μ per braking sample (slack to correct rounding, so braking never saturates and rounding never
        // accumulates) and vanishes on the final linear step.
        let c = c - (k - 1.0) * BRAKING_MARGIN_ULPS * f64::EPSILON * scale;
        let s = c / (t * k) + 0.5 * t * braking * (k - 1.0);
        // Only an infinite `c` (overflow far from the target) gives NaN: go full speed towards it.
        if s.is_nan() {
            f64::INFINITY
        } else {
            s
        }
    };
    (next_speed - speed) / t
}

/// Reachability of [v⁻, v⁺] is judged up to a few roundings of the update (rad/s²), so that a one-ulp miss
/// is not reported.
fn reach_slack(velocity: f64, bounds: &FilterBounds, t: f64) -> f64 {
    REACH_ULPS * f64::EPSILON * (math::abs(velocity) + math::abs(bounds.velocity_min) + math::abs(bounds.velocity_max))
        / t
}

/// Projection onto the bounds with acceleration priority and the status (`docs/filter.md`, projection onto
/// the bounds).
#[inline]
fn project(proposal: f64, velocity: f64, t: f64, bounds: &FilterBounds) -> (f64, FilterStatus) {
    let FilterBounds { velocity_min: v_lo, velocity_max: v_hi, acceleration_min: a_lo, acceleration_max: a_hi } =
        *bounds;
    if v_lo > v_hi {
        let middle = 0.5 * v_lo + 0.5 * v_hi;
        return (clamp((middle - velocity) / t, a_lo, a_hi), FilterStatus::VelocityIntervalEmpty);
    }
    let u_lo = (v_lo - velocity) / t;
    let u_hi = (v_hi - velocity) / t;
    // Nested clamp: the intersection when the intervals meet, else the acceleration bound nearest to the
    // velocity window (full acceleration towards [v⁻, v⁺]).
    let u = clamp(clamp(proposal, u_lo, u_hi), a_lo, a_hi);
    let slack = reach_slack(velocity, bounds, t);
    let status = if u_lo - slack <= a_hi && u_hi + slack >= a_lo {
        FilterStatus::Tracking
    } else {
        FilterStatus::VelocityIntervalEmpty
    };
    (u, status)
}
