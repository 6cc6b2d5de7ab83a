//! Time laws `s(t)` along a path of length `L`, with exact `ṡ` and `s̈`.

use super::{check_finite, check_positive, TrajectoryError};
use crate::math;
use crate::tolerances::TIME_LAW_REACH_SLACK_RELATIVE as REACH_SLACK_RELATIVE;

/// The state of the path parameter at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PathState {
    /// Arc length `s` (m), in `[0, L]`.
    pub s: f64,
    /// Path speed `ṡ` (m/s).
    pub speed: f64,
    /// Path acceleration `s̈` (m/s²).
    pub acceleration: f64,
}

/// Constant speed: `s = v t` over `[0, L/v]`; the segment is entered and left at `v`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantSpeed {
    length: f64,
    speed: f64,
}

/// Trapezoidal speed profile with bounded acceleration: ramp from the start speed `v0` to the peak `vp`
/// at `+a`, cruise at `vp`, ramp to the end speed `v1` at `−a`. When the requested maximum speed cannot be
/// reached the cruise vanishes and the peak is lowered to `vp = √(a L + (v0² + v1²)/2)` (triangular
/// profile).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trapezoid {
    length: f64,
    start_speed: f64,
    end_speed: f64,
    max_speed: f64,
    peak_speed: f64,
    acceleration: f64,
    t_acc: f64,
    t_cruise: f64,
    t_dec: f64,
    s_acc: f64,
    duration: f64,
}

/// Jerk-limited, rest-to-rest double-S profile (Biagiotti & Melchiorri, *Trajectory Planning for
/// Automatic Machines and Robots*, §3.4), symmetric: jerk `+j` for `Tj`, acceleration `a_lim` until
/// `Ta − Tj`, jerk `−j` until `Ta`, cruise at `v_lim` for `Tv`, then the mirror image. When the requested
/// peaks cannot be reached within `L` they are lowered (first `v_lim`, then `a_lim`), see
/// [`TimeLaw::double_s`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DoubleS {
    length: f64,
    max_speed: f64,
    max_acceleration: f64,
    jerk: f64,
    peak_speed: f64,
    peak_acceleration: f64,
    t_jerk: f64,
    t_acc: f64,
    t_cruise: f64,
    duration: f64,
}

/// A time law `s(t)`, `t ∈ [0, T]`, `s ∈ [0, L]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeLaw {
    /// See [`ConstantSpeed`].
    ConstantSpeed(ConstantSpeed),
    /// See [`Trapezoid`].
    Trapezoid(Trapezoid),
    /// See [`DoubleS`].
    DoubleS(DoubleS),
}

impl TimeLaw {
    /// Constant speed `speed` (m/s) along `length` (m): the segment is entered and left at `speed` (the
    /// paper's campaign).
    ///
    /// # Errors
    /// [`TrajectoryError::NonFinite`] / [`TrajectoryError::NonPositive`] naming `"time_law.length"` or
    /// `"time_law.speed"`.
    pub fn constant_speed(length: f64, speed: f64) -> Result<Self, TrajectoryError> {
        check_positive("time_law.length", length)?;
        check_positive("time_law.speed", speed)?;
        Ok(Self::ConstantSpeed(ConstantSpeed { length, speed }))
    }

    /// Rest-to-rest trapezoidal profile over `length` (m) with speed at most `max_speed` (m/s) and
    /// acceleration `±max_acceleration` (m/s²). If `max_speed` cannot be reached (`v² > a L`) the peak is
    /// lowered to `√(a L)` (triangular profile): see [`peak_speed`](Self::peak_speed), or use
    /// [`require_max_speed`](Self::require_max_speed) to reject such a law instead.
    ///
    /// # Errors
    /// [`TrajectoryError::NonFinite`] / [`TrajectoryError::NonPositive`] naming `"time_law.length"`,
    /// `"time_law.max_speed"` or `"time_law.max_acceleration"`.
    pub fn trapezoid(length: f64, max_speed: f64, max_acceleration: f64) -> Result<Self, TrajectoryError> {
        Self::trapezoid_with_speeds(length, 0.0, max_speed, 0.0, max_acceleration)
    }

    /// Trapezoidal profile entered at `start_speed` and left at `end_speed` (m/s, both in
    /// `[0, max_speed]`), so that segments can be chained with a continuous `ṡ`. The peak is lowered when
    /// `max_speed` cannot be reached, as in [`trapezoid`](Self::trapezoid).
    ///
    /// # Errors
    /// [`TrajectoryError::NonFinite`] / [`TrajectoryError::NonPositive`] naming `"time_law.length"`,
    /// `"time_law.max_speed"` or `"time_law.max_acceleration"`; [`TrajectoryError::NonFinite`] /
    /// [`TrajectoryError::OutOfRange`] naming `"time_law.start_speed"` or `"time_law.end_speed"`;
    /// [`TrajectoryError::SpeedNotReachable`] naming `"time_law.end_speed"` when `|v1² − v0²| > 2 a L`
    /// (`reachable` is the end speed closest to the request).
    pub fn trapezoid_with_speeds(
        length: f64,
        start_speed: f64,
        max_speed: f64,
        end_speed: f64,
        max_acceleration: f64,
    ) -> Result<Self, TrajectoryError> {
        let l = check_positive("time_law.length", length)?;
        let vmax = check_positive("time_law.max_speed", max_speed)?;
        let a = check_positive("time_law.max_acceleration", max_acceleration)?;
        let v0 = check_speed_in_range("time_law.start_speed", start_speed, vmax)?;
        let v1 = check_speed_in_range("time_law.end_speed", end_speed, vmax)?;
        let (v0s, v1s) = (v0 * v0, v1 * v1);
        let budget = 2.0 * a * l * (1.0 + REACH_SLACK_RELATIVE);
        if v1s - v0s > budget {
            let reachable = math::sqrt(v0s + 2.0 * a * l);
            return Err(TrajectoryError::SpeedNotReachable { field: "time_law.end_speed", requested: v1, reachable });
        }
        if v0s - v1s > budget {
            let reachable = math::sqrt(v0s - 2.0 * a * l);
            return Err(TrajectoryError::SpeedNotReachable { field: "time_law.end_speed", requested: v1, reachable });
        }
        let peak = math::sqrt(a * l + 0.5 * (v0s + v1s)).min(vmax).max(v0).max(v1);
        let t_acc = (peak - v0) / a;
        let t_dec = (peak - v1) / a;
        let s_acc = 0.5 * (v0 + peak) * t_acc;
        let s_dec = 0.5 * (v1 + peak) * t_dec;
        // A lowered peak means no cruise at all (not a rounding residue of one).
        let t_cruise = if peak < vmax { 0.0 } else { ((l - s_acc - s_dec) / peak).max(0.0) };
        Ok(Self::Trapezoid(Trapezoid {
            length: l,
            start_speed: v0,
            end_speed: v1,
            max_speed: vmax,
            peak_speed: peak,
            acceleration: a,
            t_acc,
            t_cruise,
            t_dec,
            s_acc,
            duration: t_acc + t_cruise + t_dec,
        }))
    }

    /// Rest-to-rest, jerk-limited double-S profile over `length` (m) with `|ṡ| ≤ max_speed` (m/s),
    /// `|s̈| ≤ max_acceleration` (m/s²) and `|s⃛| ≤ max_jerk` (m/s³), time-optimal under these bounds.
    ///
    /// Peaks are lowered when needed: if `max_speed` cannot be reached the cruise vanishes and the peak speed
    /// becomes the largest reachable one; if moreover the acceleration phase is too short to reach
    /// `max_acceleration`, the peak acceleration is lowered to `j Tj` with `Tj = ∛(L / 2j)`. See
    /// [`peak_speed`](Self::peak_speed), [`peak_acceleration`](Self::peak_acceleration) and
    /// [`require_max_speed`](Self::require_max_speed).
    ///
    /// # Errors
    /// [`TrajectoryError::NonFinite`] / [`TrajectoryError::NonPositive`] naming `"time_law.length"`,
    /// `"time_law.max_speed"`, `"time_law.max_acceleration"` or `"time_law.max_jerk"`;
    /// [`TrajectoryError::OutOfRange`] naming `"time_law.max_jerk"` when the jerk is so small against the
    /// length and the acceleration that the profile overflows (`L/2j` or `a²/j²` beyond `f64::MAX`).
    pub fn double_s(
        length: f64,
        max_speed: f64,
        max_acceleration: f64,
        max_jerk: f64,
    ) -> Result<Self, TrajectoryError> {
        let l = check_positive("time_law.length", length)?;
        let vmax = check_positive("time_law.max_speed", max_speed)?;
        let a = check_positive("time_law.max_acceleration", max_acceleration)?;
        let j = check_positive("time_law.max_jerk", max_jerk)?;
        // Largest peak speed reachable within L with no cruise: L = v·Ta(v).
        let saturated = l >= 2.0 * a * a * a / (j * j);
        let reachable = if saturated {
            // a_max reached: Ta = a/j + v/a  ⇒  v²/a + v a/j − L = 0.
            0.5 * a * (math::sqrt(a * a / (j * j) + 4.0 * l / a) - a / j)
        } else {
            // a_max not reached: Ta = 2Tj, v = j Tj²  ⇒  L = 2 j Tj³.
            let tj = cbrt(l / (2.0 * j));
            j * tj * tj
        };
        // A jerk so small that L/2j or a²/j² overflows makes `reachable` ∞ or NaN (∛∞ is NaN here), and
        // `vmax.min(NaN)` would silently keep a speed the law cannot reach.
        if !reachable.is_finite() {
            // The smallest jerk for which the branch taken does not overflow.
            let min = if saturated { a / math::sqrt(f64::MAX) } else { 0.5 * l / f64::MAX };
            return Err(TrajectoryError::OutOfRange { field: "time_law.max_jerk", value: j, min, max: f64::MAX });
        }
        let peak = vmax.min(reachable);
        let (t_jerk, t_acc, peak_acceleration) = if peak * j >= a * a {
            (a / j, a / j + peak / a, a)
        } else {
            let tj = math::sqrt(peak / j);
            (tj, 2.0 * tj, j * tj)
        };
        let t_cruise = if peak < vmax { 0.0 } else { (l / peak - t_acc).max(0.0) };
        Ok(Self::DoubleS(DoubleS {
            length: l,
            max_speed: vmax,
            max_acceleration: a,
            jerk: j,
            peak_speed: peak,
            peak_acceleration,
            t_jerk,
            t_acc,
            t_cruise,
            duration: 2.0 * t_acc + t_cruise,
        }))
    }

    /// Returns the law unchanged if it reaches its requested maximum speed, so that lowered peaks can be
    /// treated as errors rather than accepted.
    ///
    /// # Errors
    /// [`TrajectoryError::SpeedNotReachable`] naming `"time_law.max_speed"` when
    /// [`peak_speed`](Self::peak_speed) is below the requested maximum.
    pub fn require_max_speed(self) -> Result<Self, TrajectoryError> {
        let requested = self.max_speed();
        let reachable = self.peak_speed();
        if reachable >= requested * (1.0 - REACH_SLACK_RELATIVE) {
            Ok(self)
        } else {
            Err(TrajectoryError::SpeedNotReachable { field: "time_law.max_speed", requested, reachable })
        }
    }

    /// Duration `T` (s).
    pub fn duration(&self) -> f64 {
        match self {
            Self::ConstantSpeed(c) => c.length / c.speed,
            Self::Trapezoid(p) => p.duration,
            Self::DoubleS(p) => p.duration,
        }
    }

    /// Path length `L` (m).
    pub fn length(&self) -> f64 {
        match self {
            Self::ConstantSpeed(c) => c.length,
            Self::Trapezoid(p) => p.length,
            Self::DoubleS(p) => p.length,
        }
    }

    /// `s`, `ṡ`, `s̈` at time `t` (s), clamped to `[0, T]` (NaN propagates). The law is piecewise polynomial;
    /// at a switching instant the piece that starts there is used, except at `t = T` (the left limit).
    pub fn at(&self, t: f64) -> PathState {
        match self {
            Self::ConstantSpeed(c) => {
                let t = t.clamp(0.0, c.length / c.speed);
                PathState { s: (c.speed * t).min(c.length), speed: c.speed, acceleration: 0.0 }
            }
            Self::Trapezoid(p) => p.at(t),
            Self::DoubleS(p) => p.at(t),
        }
    }

    /// `ṡ(0)` (m/s).
    pub fn start_speed(&self) -> f64 {
        match self {
            Self::ConstantSpeed(c) => c.speed,
            Self::Trapezoid(p) => p.start_speed,
            Self::DoubleS(_) => 0.0,
        }
    }

    /// `ṡ(T)` (m/s).
    pub fn end_speed(&self) -> f64 {
        match self {
            Self::ConstantSpeed(c) => c.speed,
            Self::Trapezoid(p) => p.end_speed,
            Self::DoubleS(_) => 0.0,
        }
    }

    /// The highest speed actually reached (m/s): at most the requested maximum, lower when the segment
    /// is too short to reach it.
    pub fn peak_speed(&self) -> f64 {
        match self {
            Self::ConstantSpeed(c) => c.speed,
            Self::Trapezoid(p) => p.peak_speed,
            Self::DoubleS(p) => p.peak_speed,
        }
    }

    /// The requested maximum speed (m/s): the constant speed itself for [`TimeLaw::constant_speed`].
    pub fn max_speed(&self) -> f64 {
        match self {
            Self::ConstantSpeed(c) => c.speed,
            Self::Trapezoid(p) => p.max_speed,
            Self::DoubleS(p) => p.max_speed,
        }
    }

    /// The largest `|s̈|` actually used (m/s²): zero at constant speed, the bound for a trapezoid with a
    /// ramp, possibly lowered for a double-S.
    pub fn peak_acceleration(&self) -> f64 {
        match self {
            Self::ConstantSpeed(_) => 0.0,
            Self::Trapezoid(p) => {
                if p.t_acc > 0.0 || p.t_dec > 0.0 {
                    p.acceleration
                } else {
                    0.0
                }
            }
            Self::DoubleS(p) => p.peak_acceleration,
        }
    }

    /// The instants (s) at which the law switches polynomial piece, ascending, from `0` to `T`, padded
    /// with `T` (constant speed: `[0, T, …]`; trapezoid: `[0, Ta, Ta + Tv, T, …]`; double-S: all eight).
    pub fn breakpoints(&self) -> [f64; 8] {
        let total = self.duration();
        let mut out = [total; 8];
        out[0] = 0.0;
        match self {
            Self::ConstantSpeed(_) => {}
            Self::Trapezoid(p) => {
                out[1] = p.t_acc;
                out[2] = p.t_acc + p.t_cruise;
            }
            Self::DoubleS(p) => {
                out[1] = p.t_jerk;
                out[2] = p.t_acc - p.t_jerk;
                out[3] = p.t_acc;
                out[4] = p.t_acc + p.t_cruise;
                out[5] = p.t_acc + p.t_cruise + p.t_jerk;
                out[6] = total - p.t_jerk;
            }
        }
        out
    }

    /// The time (s) at which the law reaches arc length `s` (m, clamped to `[0, L]`): closed form for
    /// constant speed and trapezoid, a safeguarded Newton iteration (at most 100 steps, typically < 10)
    /// for double-S.
    pub fn time_at_s(&self, s: f64) -> f64 {
        let s = s.clamp(0.0, self.length());
        match self {
            Self::ConstantSpeed(c) => s / c.speed,
            Self::Trapezoid(p) => p.time_at_s(s),
            Self::DoubleS(p) => p.time_at_s(s),
        }
    }

    /// The planned speed `ṡ` (m/s) at arc length `s` (m, clamped to `[0, L]`); bounded work, see
    /// [`time_at_s`](Self::time_at_s).
    pub fn speed_at_s(&self, s: f64) -> f64 {
        let s = s.clamp(0.0, self.length());
        match self {
            Self::ConstantSpeed(c) => c.speed,
            Self::Trapezoid(p) => p.speed_at_s(s),
            Self::DoubleS(p) => p.at(p.time_at_s(s)).speed,
        }
    }
}

impl Trapezoid {
    fn at(&self, t: f64) -> PathState {
        let t = t.clamp(0.0, self.duration);
        let a = self.acceleration;
        if t < self.t_acc {
            PathState { s: self.start_speed * t + 0.5 * a * t * t, speed: self.start_speed + a * t, acceleration: a }
        } else if t < self.t_acc + self.t_cruise || self.t_dec <= 0.0 {
            let s = self.s_acc + self.peak_speed * (t - self.t_acc);
            PathState { s: s.min(self.length), speed: self.peak_speed, acceleration: 0.0 }
        } else {
            let tau = (self.duration - t).max(0.0);
            let s = self.length - (self.end_speed * tau + 0.5 * a * tau * tau);
            PathState { s: s.max(0.0), speed: self.end_speed + a * tau, acceleration: -a }
        }
    }

    fn s_dec_start(&self) -> f64 {
        self.s_acc + self.peak_speed * self.t_cruise
    }

    fn time_at_s(&self, s: f64) -> f64 {
        let a = self.acceleration;
        if s < self.s_acc {
            ramp_time(s, self.start_speed, a)
        } else if s < self.s_dec_start() || self.t_dec <= 0.0 {
            (self.t_acc + (s - self.s_acc) / self.peak_speed).min(self.duration)
        } else {
            (self.duration - ramp_time(self.length - s, self.end_speed, a)).max(0.0)
        }
    }

    fn speed_at_s(&self, s: f64) -> f64 {
        let a = self.acceleration;
        if s < self.s_acc {
            math::sqrt(self.start_speed * self.start_speed + 2.0 * a * s)
        } else if s < self.s_dec_start() || self.t_dec <= 0.0 {
            self.peak_speed
        } else {
            math::sqrt(self.end_speed * self.end_speed + 2.0 * a * (self.length - s).max(0.0))
        }
    }
}

impl DoubleS {
    /// The acceleration phase, `t ∈ [0, Ta]`, from rest at `s = 0`.
    fn acceleration_phase(&self, t: f64) -> PathState {
        let (j, tj, ta, v) = (self.jerk, self.t_jerk, self.t_acc, self.peak_speed);
        if t < tj {
            PathState { s: j * t * t * t / 6.0, speed: 0.5 * j * t * t, acceleration: j * t }
        } else if t < ta - tj {
            let a = self.peak_acceleration;
            PathState {
                s: a / 6.0 * (3.0 * t * t - 3.0 * tj * t + tj * tj),
                speed: a * (t - 0.5 * tj),
                acceleration: a,
            }
        } else {
            let tau = (ta - t).max(0.0);
            PathState {
                s: 0.5 * v * ta - v * tau + j * tau * tau * tau / 6.0,
                speed: v - 0.5 * j * tau * tau,
                acceleration: j * tau,
            }
        }
    }

    fn at(&self, t: f64) -> PathState {
        let t = t.clamp(0.0, self.duration);
        let state = if t <= self.t_acc {
            self.acceleration_phase(t)
        } else if t < self.t_acc + self.t_cruise {
            let v = self.peak_speed;
            PathState { s: 0.5 * v * self.t_acc + v * (t - self.t_acc), speed: v, acceleration: 0.0 }
        } else {
            // Deceleration: the mirror image of the acceleration phase.
            let mirror = self.acceleration_phase(self.duration - t);
            PathState { s: self.length - mirror.s, speed: mirror.speed, acceleration: -mirror.acceleration }
        };
        PathState { s: state.s.clamp(0.0, self.length), ..state }
    }

    fn time_at_s(&self, s: f64) -> f64 {
        // s(t) is strictly increasing: safeguarded Newton on a shrinking bracket.
        let (mut lo, mut hi) = (0.0, self.duration);
        let mut t = self.duration * (s / self.length);
        let tolerance = 4.0 * f64::EPSILON * self.length;
        for _ in 0..100 {
            let state = self.at(t);
            let residual = state.s - s;
            if math::abs(residual) <= tolerance {
                break;
            }
            if residual < 0.0 {
                lo = t;
            } else {
                hi = t;
            }
            let newton = t - residual / state.speed;
            t = if state.speed > 0.0 && newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
            if hi - lo <= f64::EPSILON * self.duration {
                break;
            }
        }
        t
    }
}

/// Time to cover `distance ≥ 0` from speed `v ≥ 0` at acceleration `a > 0` (stable root of
/// `a t²/2 + v t = d`).
fn ramp_time(distance: f64, v: f64, a: f64) -> f64 {
    if distance > 0.0 {
        2.0 * distance / (v + math::sqrt(v * v + 2.0 * a * distance))
    } else {
        0.0
    }
}

/// `Err` unless `0 ≤ value ≤ max`.
fn check_speed_in_range(field: &'static str, value: f64, max: f64) -> Result<f64, TrajectoryError> {
    check_finite(field, value)?;
    if (0.0..=max).contains(&value) {
        Ok(value)
    } else {
        Err(TrajectoryError::OutOfRange { field, value, min: 0.0, max })
    }
}

/// ∛x for finite `x > 0` (`crate::math` has no cube root): exponent-thirding first guess, then Newton.
fn cbrt(x: f64) -> f64 {
    // Dividing the bit pattern by three divides the exponent by three; the constant restores the bias.
    let mut y = f64::from_bits(x.to_bits() / 3 + 0x2A9F_7893_782D_A1CE);
    for _ in 0..20 {
        let next = (2.0 * y + x / (y * y)) / 3.0;
        if next == y {
            break;
        }
        y = next;
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_jerk_too_small_to_compute_with_is_refused_by_name() {
        // L/2j overflows: ∛∞ is NaN, and the law ran at the requested speed instead of refusing.
        match TimeLaw::double_s(1.0, 1.0, 1.0, 1e-309) {
            Err(TrajectoryError::OutOfRange { field: "time_law.max_jerk", value, min, max }) => {
                assert_eq!(value, 1e-309);
                assert!(value < min && min < 1e-308 && max == f64::MAX, "[{min}, {max}]");
            }
            other => panic!("{other:?}"),
        }
        // A small jerk that can still be computed with is accepted, its peaks lowered.
        let law = TimeLaw::double_s(1.0, 1.0, 1.0, 1e-200).unwrap();
        assert!(law.peak_speed() < 1e-60 && law.duration().is_finite(), "{law:?}");
    }

    #[test]
    fn cube_root() {
        for x in [1e-300, 1e-30, 1e-9, 0.001, 0.5, 1.0, 2.0, 27.0, 1e9, 1e300] {
            let y = cbrt(x);
            assert!((y * y * y - x).abs() <= 4.0 * f64::EPSILON * x, "{x}: {y}");
        }
    }
}
