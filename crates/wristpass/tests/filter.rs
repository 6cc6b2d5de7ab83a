//! Tests of the nonlinear second-order filter (`docs/filter.md`): statuses, bounds, exact time-optimal arrival.

use proptest::prelude::*;
use wristpass::sas::filter::{
    FilterBounds, FilterError, FilterLaw, FilterState, FilterStatus, ReferenceDerivative, SecondOrderFilter,
};

const T: f64 = 0.002;

fn filter(law: FilterLaw, mode: ReferenceDerivative) -> SecondOrderFilter {
    SecondOrderFilter::new(T, law).unwrap().with_reference_derivative(mode)
}

/// Relative tolerance of one rounding of the ZOH update when checking `ẋ_{k+1} ∈ [v⁻, v⁺]`.
fn velocity_slack(bounds: &FilterBounds, velocity: f64) -> f64 {
    1e-12 * (1.0 + velocity.abs() + bounds.velocity_min.abs() + bounds.velocity_max.abs())
}

/// Smallest number of ZOH samples that brings the error `(e, ė)` exactly to `(0, 0)` with
/// `u ∈ [lo, hi]` (no velocity bound), by membership of `−Φⁿx₀` in the 2-D zonotope
/// `{Σ_j Φʲ Γ u_j}`. `slack > 0` accepts points just outside, `slack < 0` demands a margin.
fn discrete_min_steps(e: f64, ed: f64, lo: f64, hi: f64, slack: f64, n_max: usize) -> Option<usize> {
    if e == 0.0 && ed == 0.0 {
        return Some(0);
    }
    let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
    for n in 1..=n_max {
        let nf = n as f64;
        // Scaled coordinates: position / T², velocity / T. Generators g_j = (j + 1/2, 1), j = 0..n−1.
        let q = (-(e + nf * T * ed) / (T * T), -ed / T);
        let center = (mid * nf * nf / 2.0, mid * nf);
        let p = (q.0 - center.0, q.1 - center.1);
        let inside = if n == 1 {
            // A segment along g_0 = (1/2, 1): on the line, within the extent.
            let on_line = (p.0 - 0.5 * p.1).abs() <= slack.max(0.0) * (1.0 + p.0.abs() + p.1.abs());
            on_line && p.1.abs() <= half * (1.0 + slack)
        } else {
            (0..n).all(|i| {
                // Facet normal ⟂ g_i: (−1, i + 1/2); nᵢ·g_j = i − j.
                let fi = i as f64;
                let support = half * (fi * (fi + 1.0) / 2.0 + (nf - 1.0 - fi) * (nf - fi) / 2.0);
                let value = (-p.0 + (fi + 0.5) * p.1).abs();
                value <= support + slack * (support + p.0.abs() + (fi + 0.5) * p.1.abs() + 1.0)
            })
        };
        if inside {
            return Some(n);
        }
    }
    None
}

/// Result of holding a constant reference for `samples` samples.
#[derive(Debug)]
struct Trace {
    /// First sample count after which the state is exactly at rest on the reference.
    arrival: Option<usize>,
    /// Largest excursion beyond the reference in the direction of travel (rad).
    overshoot: f64,
    /// Largest |u| after arrival (rad/s²).
    u_after_arrival: f64,
    /// True if the state left the reference again after arriving.
    left_after_arrival: bool,
}

fn hold_reference(filter: &mut SecondOrderFilter, reference: f64, bounds: &FilterBounds, samples: usize) -> Trace {
    let start = filter.state().position;
    let direction = if reference >= start { 1.0 } else { -1.0 };
    let mut trace = Trace { arrival: None, overshoot: 0.0, u_after_arrival: 0.0, left_after_arrival: false };
    for k in 1..=samples {
        let (state, status) = filter.step(reference, bounds);
        assert_eq!(status, FilterStatus::Tracking, "sample {k}");
        assert!(state.acceleration >= bounds.acceleration_min && state.acceleration <= bounds.acceleration_max);
        trace.overshoot = trace.overshoot.max(direction * (state.position - reference));
        let at_rest = state.position == reference && state.velocity == 0.0;
        match trace.arrival {
            None if at_rest => trace.arrival = Some(k),
            Some(_) => {
                trace.u_after_arrival = trace.u_after_arrival.max(state.acceleration.abs());
                trace.left_after_arrival |= !at_rest;
            }
            None => {}
        }
    }
    trace
}

fn assert_exact_arrival(trace: &Trace, reference: f64) {
    assert!(trace.arrival.is_some(), "no exact arrival: {trace:?}");
    assert!(trace.overshoot <= 1e-12 * reference.abs().max(1e-300), "overshoot {trace:?}");
    assert_eq!(trace.u_after_arrival, 0.0, "chattering {trace:?}");
    assert!(!trace.left_after_arrival, "left the reference {trace:?}");
}

// ---------------------------------------------------------------------------------------------------------
// Construction and errors
// ---------------------------------------------------------------------------------------------------------

#[test]
fn new_rejects_bad_sample_times() {
    assert_eq!(
        SecondOrderFilter::new(0.0, FilterLaw::Asymmetric).unwrap_err(),
        FilterError::NonPositiveSampleTime { value: 0.0 }
    );
    assert_eq!(
        SecondOrderFilter::new(-0.002, FilterLaw::Symmetric).unwrap_err(),
        FilterError::NonPositiveSampleTime { value: -0.002 }
    );
    assert!(matches!(
        SecondOrderFilter::new(1e-200, FilterLaw::Asymmetric),
        Err(FilterError::NonPositiveSampleTime { .. })
    ));
    assert!(matches!(
        SecondOrderFilter::new(f64::NAN, FilterLaw::Asymmetric),
        Err(FilterError::NonFinite { field: "sample_time", .. })
    ));
    assert_eq!(
        SecondOrderFilter::new(f64::INFINITY, FilterLaw::Asymmetric).unwrap_err(),
        FilterError::NonFinite { field: "sample_time", value: f64::INFINITY }
    );
    let f = SecondOrderFilter::new(T, FilterLaw::Symmetric).unwrap();
    assert_eq!(f.sample_time(), T);
    assert_eq!(f.law(), FilterLaw::Symmetric);
    assert_eq!(f.reference_derivative(), ReferenceDerivative::BackwardDifference);
    assert_eq!(f.state(), FilterState::default());
    assert_eq!(FilterLaw::default(), FilterLaw::Asymmetric);
}

#[test]
fn error_display_names_field_and_value() {
    let e = FilterError::NonFinite { field: "sample_time", value: f64::NAN };
    assert_eq!(e.to_string(), "filter sample_time must be finite, got NaN");
    let e = FilterError::NonPositiveSampleTime { value: -1.5 };
    assert_eq!(e.to_string(), "filter sample_time must be positive, got -1.5 s");
}

#[test]
fn reset_sets_state_and_previous_reference() {
    let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::BackwardDifference);
    f.reset(0.3, -1.0);
    assert_eq!(f.state(), FilterState { position: 0.3, velocity: -1.0, acceleration: 0.0 });
    assert_eq!(f.previous_reference(), 0.3);
    f.reset(f64::NAN, f64::INFINITY);
    assert_eq!(f.state(), FilterState::default());
    assert_eq!(
        f.try_reset(1.0, f64::NEG_INFINITY),
        Err(FilterError::NonFinite { field: "velocity", value: f64::NEG_INFINITY })
    );
    assert!(matches!(f.try_reset(f64::NAN, 0.0), Err(FilterError::NonFinite { field: "position", .. })));
    assert_eq!(f.state(), FilterState::default());
    assert_eq!(f.try_reset(0.1, 0.2), Ok(()));
    assert_eq!(f.state().velocity, 0.2);
}

#[test]
fn symmetric_bounds_constructor() {
    let b = FilterBounds::symmetric(10.0, 25.0);
    assert_eq!(b, FilterBounds::new(-10.0, 10.0, -25.0, 25.0));
    assert!(b.is_finite() && !b.velocity_interval_empty() && !b.acceleration_interval_empty());
    let b = FilterBounds::symmetric(-1.0, -2.0);
    assert!(b.velocity_interval_empty() && b.acceleration_interval_empty());
}

// ---------------------------------------------------------------------------------------------------------
// Statuses
// ---------------------------------------------------------------------------------------------------------

#[test]
fn status_tracking() {
    let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::BackwardDifference);
    let (state, status) = f.step(0.1, &FilterBounds::symmetric(10.0, 25.0));
    assert_eq!(status, FilterStatus::Tracking);
    assert_eq!(state.acceleration, 25.0);
}

#[test]
fn status_velocity_interval_empty_uses_midpoint() {
    let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::BackwardDifference);
    // v⁻ = 0.2 > v⁺ = 0.1: aim at the midpoint 0.15 rad/s, reachable with u = 75 ∈ [−100, 100].
    let bounds = FilterBounds::new(0.2, 0.1, -100.0, 100.0);
    let (u, status) = f.peek_acceleration(0.0, &bounds);
    assert_eq!(status, FilterStatus::VelocityIntervalEmpty);
    assert!((u - 75.0).abs() < 1e-9);
    // Not reachable: the acceleration bound wins.
    let bounds = FilterBounds::new(0.2, 0.1, -10.0, 10.0);
    let (state, status) = f.step(0.0, &bounds);
    assert_eq!(status, FilterStatus::VelocityIntervalEmpty);
    assert_eq!(state.acceleration, 10.0);
}

#[test]
fn status_velocity_interval_unreachable() {
    let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::BackwardDifference);
    // From rest, [5, 6] rad/s is not reachable in one sample with 25 rad/s²: full acceleration towards it.
    let bounds = FilterBounds::new(5.0, 6.0, -25.0, 25.0);
    let (state, status) = f.step(0.0, &bounds);
    assert_eq!(status, FilterStatus::VelocityIntervalEmpty);
    assert_eq!(state.acceleration, 25.0);
    // Same downwards, even though the reference is above.
    let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::BackwardDifference);
    let (state, status) = f.step(1.0, &FilterBounds::new(-6.0, -5.0, -25.0, 25.0));
    assert_eq!(status, FilterStatus::VelocityIntervalEmpty);
    assert_eq!(state.acceleration, -25.0);
}

#[test]
fn velocity_interval_excluding_zero_is_reached_as_fast_as_possible() {
    let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::Zero);
    let bounds = FilterBounds::new(0.5, 2.0, -25.0, 25.0);
    // 0.5 rad/s needs 0.5 / (25·T) = 10 samples at full acceleration.
    for k in 1..=9 {
        let (state, status) = f.step(0.0, &bounds);
        assert_eq!(status, FilterStatus::VelocityIntervalEmpty, "sample {k}");
        assert_eq!(state.acceleration, 25.0);
    }
    for _ in 0..500 {
        let (state, status) = f.step(0.0, &bounds);
        assert_eq!(status, FilterStatus::Tracking);
        assert!(state.velocity >= 0.5 - 1e-12 && state.velocity <= 2.0 + 1e-12);
        assert!(state.acceleration.abs() <= 25.0);
    }
    // The reference (0) is behind: the filter moves as slowly as allowed.
    assert!((f.state().velocity - 0.5).abs() < 1e-12);
}

#[test]
fn status_acceleration_interval_empty_uses_midpoint() {
    let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::BackwardDifference);
    let bounds = FilterBounds::new(-1.0, 1.0, 3.0, 1.0);
    let (state, status) = f.step(0.5, &bounds);
    assert_eq!(status, FilterStatus::AccelerationIntervalEmpty);
    assert_eq!(state.acceleration, 2.0);
    assert_eq!(state.velocity, 2.0 * T);
    let mut s = filter(FilterLaw::Symmetric, ReferenceDerivative::BackwardDifference);
    assert_eq!(s.step(0.5, &bounds).1, FilterStatus::AccelerationIntervalEmpty);
    // Huge values do not overflow.
    let (u, _) = f.peek_acceleration(0.0, &FilterBounds::new(-1.0, 1.0, f64::MAX, -f64::MAX));
    assert_eq!(u, 0.0);
}

#[test]
fn status_invalid_input_holds_state() {
    let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::BackwardDifference);
    f.reset(0.1, 0.5);
    let good = FilterBounds::symmetric(10.0, 25.0);
    let cases = [
        (f64::NAN, good),
        (f64::INFINITY, good),
        (0.2, FilterBounds { velocity_min: f64::NAN, ..good }),
        (0.2, FilterBounds { velocity_max: f64::INFINITY, ..good }),
        (0.2, FilterBounds { acceleration_min: f64::NEG_INFINITY, ..good }),
        (0.2, FilterBounds { acceleration_max: f64::NAN, ..good }),
    ];
    for (reference, bounds) in cases {
        let before = f.state();
        let previous = f.previous_reference();
        assert_eq!(f.peek_acceleration(reference, &bounds), (0.0, FilterStatus::InvalidInput));
        let (state, status) = f.step(reference, &bounds);
        assert_eq!(status, FilterStatus::InvalidInput);
        // Held: zero acceleration, velocity kept, position advanced by T·ẋ (ZOH with u = 0).
        assert_eq!(state.acceleration, 0.0);
        assert_eq!(state.velocity, before.velocity);
        assert_eq!(state.position, before.position + T * before.velocity);
        if reference.is_finite() {
            assert_eq!(f.previous_reference(), reference);
        } else {
            assert_eq!(f.previous_reference(), previous);
        }
    }
    // A reference jump whose backward difference overflows is invalid too.
    let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::BackwardDifference);
    assert_eq!(f.step(f64::MAX, &good).1, FilterStatus::InvalidInput);
    // Non-finite accelerations given to `apply` count as 0.
    let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::BackwardDifference);
    assert_eq!(f.apply(0.0, f64::NAN), FilterState::default());
}

// ---------------------------------------------------------------------------------------------------------
// Time-optimal exact arrival
// ---------------------------------------------------------------------------------------------------------

#[test]
fn paper_step_exact_arrival_and_return_to_zero() {
    for law in [FilterLaw::Asymmetric, FilterLaw::Symmetric] {
        for mode in [ReferenceDerivative::BackwardDifference, ReferenceDerivative::Zero] {
            let mut f = filter(law, mode);
            let bounds = FilterBounds::symmetric(10.0, 25.0);
            let trace = hold_reference(&mut f, 0.18, &bounds, 300);
            assert_exact_arrival(&trace, 0.18);
            // 2·√(r/U) = 0.16971 s = 84.85 samples; the discrete optimum is 85.
            assert_eq!(trace.arrival, Some(85));
            assert_eq!(discrete_min_steps(-0.18, 0.0, -25.0, 25.0, 0.0, 200), Some(85));
            // Step back to 0: θ̃ returns exactly to 0.0 (R̃ = R exactly, docs/sas.md, orientation synthesizer).
            let trace = hold_reference(&mut f, 0.0, &bounds, 300);
            assert_exact_arrival(&trace, 0.18);
            assert_eq!(trace.arrival, Some(85));
            assert_eq!(f.state(), FilterState { position: 0.0, velocity: 0.0, acceleration: 0.0 });
        }
    }
}

#[test]
fn asymmetric_rise_time() {
    let (a, d) = (40.0, 6.0);
    let bounds = FilterBounds::new(-1e3, 1e3, -d, a);
    for r in [0.01, 0.18, 1.0, 2.5] {
        let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::BackwardDifference);
        let trace = hold_reference(&mut f, r, &bounds, 3000);
        assert_exact_arrival(&trace, r);
        let samples = trace.arrival.unwrap() as f64;
        let continuous = (2.0 * r * (a + d) / (a * d)).sqrt() / T;
        assert!(samples >= continuous && samples <= continuous + 2.0, "r = {r}: {samples} vs {continuous}");
        let loose = discrete_min_steps(-r, 0.0, -d, a, 1e-9, 3000).unwrap();
        let strict = discrete_min_steps(-r, 0.0, -d, a, -1e-9, 3000).unwrap();
        assert!((loose..=strict).contains(&trace.arrival.unwrap()), "{loose} {strict} {trace:?}");
        // Downwards the roles of a and d swap.
        let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::BackwardDifference);
        let trace = hold_reference(&mut f, -r, &bounds, 3000);
        assert_exact_arrival(&trace, r);
        assert!((trace.arrival.unwrap() as f64) <= continuous + 2.0);
    }
}

#[test]
fn velocity_limited_rise_time_and_exact_switching() {
    for (v, a, d, r) in [(0.5, 25.0, 25.0, 0.18), (1.3, 25.0, 25.0, 0.9), (0.7, 60.0, 9.0, 0.4), (2.0, 5.0, 30.0, 3.0)]
    {
        let bounds = FilterBounds::new(-v, v, -d, a);
        let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::Zero);
        let trace = hold_reference(&mut f, r, &bounds, 5000);
        assert_exact_arrival(&trace, r);
        let samples = trace.arrival.unwrap() as f64;
        let continuous = (r / v + v / (2.0 * a) + v / (2.0 * d)) / T;
        assert!(samples >= continuous - 1e-9 && samples <= continuous + 2.0, "{samples} vs {continuous}");
        if a == d {
            // The brief's form r/V + V/U.
            assert!(samples <= (r / v + v / a) / T + 2.0);
        }
    }
}

#[test]
fn cruise_never_exceeds_velocity_bound() {
    let bounds = FilterBounds::new(-0.37, 0.37, -25.0, 25.0);
    let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::Zero);
    for _ in 0..2000 {
        let (state, status) = f.step(-0.5, &bounds);
        assert_eq!(status, FilterStatus::Tracking);
        assert!(state.velocity.abs() <= 0.37 * (1.0 + 1e-15));
    }
    assert_eq!(f.state().position, -0.5);
}

#[test]
fn tiny_steps_are_exact() {
    // Steps down to far below T²U = 1e-4 rad.
    for r in [1e-4, 3.3e-5, 1e-7, 1e-12, -2e-9] {
        let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::Zero);
        let bounds = FilterBounds::new(-10.0, 10.0, -25.0, 70.0);
        let trace = hold_reference(&mut f, r, &bounds, 100);
        assert_exact_arrival(&trace, r);
        let loose = discrete_min_steps(-r, 0.0, -25.0, 70.0, 1e-9, 100).unwrap();
        let strict = discrete_min_steps(-r, 0.0, -25.0, 70.0, -1e-9, 100).unwrap();
        assert!((loose..=strict).contains(&trace.arrival.unwrap()), "r = {r}: {loose} {strict} {trace:?}");
    }
}

#[test]
fn zero_slack_optima_cost_at_most_one_sample() {
    // r = n²·T²·U is reached by exactly n full-acceleration and n full-braking samples: an optimum without
    // any slack, which floating point cannot reproduce exactly. Arrival is still exact, within one sample.
    for n in [1_u32, 2, 3, 7, 50, 500] {
        for a in [1.0, 6.25, 25.0, 100.0] {
            let r = f64::from(n * n) * T * T * a;
            let bounds = FilterBounds::symmetric(1e3, a);
            let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::Zero);
            let trace = hold_reference(&mut f, r, &bounds, 1200);
            assert_exact_arrival(&trace, r);
            let arrival = trace.arrival.unwrap();
            assert!(arrival == 2 * n as usize || arrival == 2 * n as usize + 1, "n = {n}, a = {a}: {arrival}");
        }
    }
}

#[test]
fn backward_difference_spike_on_tiny_steps_still_arrives_exactly() {
    // A step smaller than T²A²/(2B) = 4e-3 rad: the one-sample ṙ spike (Δr/T) makes the first sample too
    // aggressive, so the filter overshoots; it still arrives exactly. With ṙ = 0 it does not overshoot.
    let bounds = FilterBounds::new(-10.0, 10.0, -5.0, 100.0);
    let r = 1e-4;
    let mut spike = filter(FilterLaw::Asymmetric, ReferenceDerivative::BackwardDifference);
    let trace = hold_reference(&mut spike, r, &bounds, 400);
    assert!(trace.arrival.is_some() && trace.overshoot > 0.0, "{trace:?}");
    assert!(trace.overshoot < 4e-3);
    assert_eq!(spike.state(), FilterState { position: r, velocity: 0.0, acceleration: 0.0 });
    let mut zero = filter(FilterLaw::Asymmetric, ReferenceDerivative::Zero);
    let trace_zero = hold_reference(&mut zero, r, &bounds, 400);
    assert_exact_arrival(&trace_zero, r);
    assert!(trace_zero.arrival < trace.arrival);
}

#[test]
fn ramp_is_tracked_exactly_with_backward_difference() {
    let bounds = FilterBounds::symmetric(10.0, 25.0);
    let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::BackwardDifference);
    let rate = 0.8;
    for k in 0..1000 {
        let reference = rate * T * f64::from(k);
        let (state, status) = f.step(reference, &bounds);
        assert_eq!(status, FilterStatus::Tracking);
        if k > 200 {
            // x_{k+1} follows r_{k+1} = r_k + T·ṙ.
            assert!((state.position - (reference + rate * T)).abs() < 1e-12, "k = {k}");
            assert!((state.velocity - rate).abs() < 1e-9);
            assert!(state.acceleration.abs() < 1e-6);
        }
    }
}

#[test]
fn arrival_from_moving_states() {
    // Overshoot is unavoidable here (ẋ = 3 rad/s, only 0.05 rad of room): brake, come back, arrive exactly.
    let bounds = FilterBounds::new(-10.0, 10.0, -25.0, 25.0);
    let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::Zero);
    f.reset(0.0, 3.0);
    for _ in 0..400 {
        let (state, status) = f.step(0.05, &bounds);
        assert_eq!(status, FilterStatus::Tracking);
        assert!(state.acceleration.abs() <= 25.0);
    }
    assert_eq!((f.state().position, f.state().velocity), (0.05, 0.0));
}

#[test]
fn braking_guard_without_braking_capacity() {
    // a⁻ = 0 (no braking towards −): the guard U_b ≥ 1e-9 keeps everything finite.
    for a_lo in [0.0, 1e-12, 2.0] {
        let bounds = FilterBounds::new(-10.0, 10.0, a_lo, 25.0);
        let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::BackwardDifference);
        for _ in 0..200 {
            let (state, status) = f.step(0.1, &bounds);
            assert!(state.acceleration.is_finite() && state.position.is_finite());
            assert!(state.acceleration >= a_lo && state.acceleration <= 25.0);
            assert_ne!(status, FilterStatus::InvalidInput);
        }
    }
}

#[test]
fn shrinking_bounds_give_priority_to_acceleration() {
    let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::Zero);
    f.reset(0.0, 2.0);
    // The velocity bound drops to 0.5 rad/s: unreachable in one sample with 25 rad/s².
    let bounds = FilterBounds::new(-0.5, 0.5, -25.0, 25.0);
    let (state, status) = f.step(1.0, &bounds);
    assert_eq!(status, FilterStatus::VelocityIntervalEmpty);
    assert_eq!(state.acceleration, -25.0);
    let mut samples = 1;
    while f.peek_acceleration(1.0, &bounds).1 == FilterStatus::VelocityIntervalEmpty {
        f.step(1.0, &bounds);
        samples += 1;
    }
    // 1.5 rad/s at 25 rad/s² takes 30 samples; the 30th is reachable, hence Tracking.
    assert_eq!(samples, 29);
}

#[test]
fn symmetric_law_is_conservative() {
    let bounds = FilterBounds::new(-0.4, 3.0, -6.0, 50.0);
    let mut f = filter(FilterLaw::Symmetric, ReferenceDerivative::Zero);
    for _ in 0..2000 {
        let (state, status) = f.step(0.3, &bounds);
        assert_eq!(status, FilterStatus::Tracking);
        assert!(state.acceleration.abs() <= 6.0);
        assert!(state.velocity.abs() <= 0.4 * (1.0 + 1e-15));
    }
    assert_eq!(f.state().position, 0.3);
    // With a velocity interval excluding 0 the sub-box is {0}; the true bounds are still honoured.
    let mut f = filter(FilterLaw::Symmetric, ReferenceDerivative::Zero);
    let bounds = FilterBounds::new(0.5, 2.0, -25.0, 25.0);
    for _ in 0..100 {
        f.step(0.0, &bounds);
    }
    assert!((f.state().velocity - 0.5).abs() < 1e-12);
}

// ---------------------------------------------------------------------------------------------------------
// Properties
// ---------------------------------------------------------------------------------------------------------

fn magnitude(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..hi.ln()).prop_map(f64::exp)
}

fn signed_magnitude(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (magnitude(lo, hi), any::<bool>()).prop_map(|(m, negative)| if negative { -m } else { m })
}

/// Non-empty bounds; the velocity interval contains 0, the acceleration interval contains 0.
fn bounds_containing_zero() -> impl Strategy<Value = FilterBounds> {
    (magnitude(0.01, 20.0), magnitude(0.01, 20.0), magnitude(0.1, 200.0), magnitude(0.1, 200.0))
        .prop_map(|(vn, vp, an, ap)| FilterBounds::new(-vn, vp, -an, ap))
}

/// Non-empty bounds whose intervals need not contain 0.
fn bounds_any_nonempty() -> impl Strategy<Value = FilterBounds> {
    (-20.0..20.0f64, 0.0..20.0f64, -200.0..200.0f64, 0.0..200.0f64)
        .prop_map(|(v, dv, a, da)| FilterBounds::new(v, v + dv, a, a + da))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    /// `step` = `peek_acceleration` + `apply`, for any input whatsoever (no panics either).
    #[test]
    fn step_equals_peek_then_apply(
        law in prop_oneof![Just(FilterLaw::Asymmetric), Just(FilterLaw::Symmetric)],
        x in prop_oneof![-10.0..10.0f64, any::<f64>()],
        xd in prop_oneof![-10.0..10.0f64, any::<f64>()],
        references in prop::collection::vec(prop_oneof![-5.0..5.0f64, any::<f64>()], 1..20),
        values in prop::collection::vec(prop_oneof![-50.0..50.0f64, any::<f64>()], 4),
    ) {
        let bounds = FilterBounds::new(values[0], values[1], values[2], values[3]);
        let mut f = filter(law, ReferenceDerivative::BackwardDifference);
        f.reset(x, xd);
        for r in references {
            let mut g = f;
            let (u, peek_status) = f.peek_acceleration(r, &bounds);
            let expected = g.apply(r, u);
            let (state, status) = f.step(r, &bounds);
            prop_assert_eq!(status, peek_status);
            prop_assert_eq!(state.position.to_bits(), expected.position.to_bits());
            prop_assert_eq!(state.velocity.to_bits(), expected.velocity.to_bits());
            prop_assert_eq!(state.acceleration.to_bits(), expected.acceleration.to_bits());
            prop_assert_eq!(f, g);
            if status != FilterStatus::InvalidInput {
                prop_assert!(u.is_finite());
            }
            if status == FilterStatus::InvalidInput {
                prop_assert_eq!(u, 0.0);
            }
        }
    }

    /// Random references and random time-varying bounds (non-empty, velocity interval containing 0):
    /// `u ∈ [a⁻, a⁺]` exactly, and `ẋ_{k+1} ∈ [v⁻, v⁺]` whenever reachable (then the status is Tracking).
    #[test]
    fn bounds_respected_with_time_varying_bounds(
        law in prop_oneof![Just(FilterLaw::Asymmetric), Just(FilterLaw::Symmetric)],
        mode in prop_oneof![Just(ReferenceDerivative::BackwardDifference), Just(ReferenceDerivative::Zero)],
        samples in prop::collection::vec((-1.0..1.0f64, 0..4u8, bounds_containing_zero(), bounds_any_nonempty()), 1..300),
    ) {
        let mut f = filter(law, mode);
        let mut reference = 0.0;
        for (value, kind, zero_bounds, any_bounds) in samples {
            // Steps, holds and small random walks.
            match kind {
                0 => reference = value,
                1 => reference += 0.001 * value,
                _ => {}
            }
            let bounds = if kind == 3 { any_bounds } else { zero_bounds };
            let xd = f.state().velocity;
            // Reachability of [v⁻, v⁺] from ẋ_k, with a margin either side so that rounding cannot matter.
            let need_lo = (bounds.velocity_min - xd) / T;
            let need_hi = (bounds.velocity_max - xd) / T;
            let margin = 1e-9 * (1.0 + need_lo.abs() + need_hi.abs());
            let clearly_reachable = need_lo + margin <= bounds.acceleration_max && need_hi - margin >= bounds.acceleration_min;
            let clearly_unreachable = need_lo - margin > bounds.acceleration_max || need_hi + margin < bounds.acceleration_min;
            let (state, status) = f.step(reference, &bounds);
            prop_assert!(state.acceleration >= bounds.acceleration_min);
            prop_assert!(state.acceleration <= bounds.acceleration_max);
            let slack = velocity_slack(&bounds, xd);
            if clearly_reachable {
                prop_assert_eq!(status, FilterStatus::Tracking);
            }
            if clearly_unreachable {
                prop_assert_eq!(status, FilterStatus::VelocityIntervalEmpty);
            }
            match status {
                FilterStatus::Tracking => {
                    prop_assert!(state.velocity >= bounds.velocity_min - slack, "{:?} {:?}", state, bounds);
                    prop_assert!(state.velocity <= bounds.velocity_max + slack, "{:?} {:?}", state, bounds);
                }
                FilterStatus::VelocityIntervalEmpty => {
                    // Full acceleration towards the velocity interval.
                    let towards = if need_hi < bounds.acceleration_min { bounds.acceleration_min } else { bounds.acceleration_max };
                    prop_assert_eq!(state.acceleration, towards);
                }
                other => prop_assert!(false, "unexpected status {:?}", other),
            }
        }
    }

    /// Random steps with random asymmetric constant bounds, no velocity limit: exact arrival in the
    /// discrete minimum number of samples (brute force), zero overshoot, `u ≡ 0` afterwards, rise time
    /// within two samples of √(2r(a+d)/(ad)).
    #[test]
    fn exact_time_optimal_arrival_on_steps(
        r in signed_magnitude(1e-6, 3.0),
        a_hi in magnitude(0.5, 200.0),
        a_lo in magnitude(0.5, 200.0).prop_map(|v| -v),
    ) {
        let bounds = FilterBounds::new(-1e3, 1e3, a_lo, a_hi);
        let (accel, decel) = if r > 0.0 { (a_hi, -a_lo) } else { (-a_lo, a_hi) };
        let continuous = (2.0 * r.abs() * (accel + decel) / (accel * decel)).sqrt() / T;
        let budget = continuous as usize + 20;
        let mut zero = filter(FilterLaw::Asymmetric, ReferenceDerivative::Zero);
        let trace = hold_reference(&mut zero, r, &bounds, budget);
        assert_exact_arrival(&trace, r);
        let arrival = trace.arrival.unwrap();
        prop_assert!(arrival as f64 >= continuous - 1e-9 && arrival as f64 <= continuous + 2.0,
            "{} vs {}", arrival, continuous);
        let loose = discrete_min_steps(-r, 0.0, a_lo, a_hi, 1e-9, budget).unwrap();
        let strict = discrete_min_steps(-r, 0.0, a_lo, a_hi, -1e-9, budget).unwrap_or(usize::MAX);
        prop_assert!(loose <= arrival && arrival <= strict, "{} not in [{}, {}]", arrival, loose, strict);

        // With the published backward difference the trajectory is the same whenever the first sample of the
        // ṙ = 0 law already saturates (every step but the tiniest).
        let first_saturates = {
            let f = filter(FilterLaw::Asymmetric, ReferenceDerivative::Zero);
            let u = f.peek_acceleration(r, &bounds).0;
            u == a_hi || u == a_lo
        };
        if first_saturates {
            let mut backward = filter(FilterLaw::Asymmetric, ReferenceDerivative::BackwardDifference);
            let trace_b = hold_reference(&mut backward, r, &bounds, budget);
            prop_assert_eq!(trace_b.arrival, Some(arrival));
            prop_assert_eq!(trace_b.overshoot, trace.overshoot);
        }
    }

    /// Random steps with random asymmetric bounds including a velocity limit: exact arrival, no overshoot,
    /// no chattering, rise time within two samples of r/V + V/(2a) + V/(2d) (or the unlimited formula).
    #[test]
    fn exact_arrival_velocity_limited(
        r in signed_magnitude(1e-4, 3.0),
        v_hi in magnitude(0.05, 10.0),
        v_lo in magnitude(0.05, 10.0).prop_map(|v| -v),
        a_hi in magnitude(0.5, 200.0),
        a_lo in magnitude(0.5, 200.0).prop_map(|v| -v),
    ) {
        let bounds = FilterBounds::new(v_lo, v_hi, a_lo, a_hi);
        let (accel, decel, v) = if r > 0.0 { (a_hi, -a_lo, v_hi) } else { (-a_lo, a_hi, -v_lo) };
        let d = r.abs();
        let continuous = if d >= v * v / (2.0 * accel) + v * v / (2.0 * decel) {
            d / v + v / (2.0 * accel) + v / (2.0 * decel)
        } else {
            (2.0 * d * (accel + decel) / (accel * decel)).sqrt()
        } / T;
        let budget = continuous as usize + 20;
        let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::Zero);
        let trace = hold_reference(&mut f, r, &bounds, budget);
        assert_exact_arrival(&trace, r);
        let arrival = trace.arrival.unwrap() as f64;
        prop_assert!(arrival >= continuous - 1e-6 && arrival <= continuous + 2.0, "{} vs {}", arrival, continuous);
    }

    /// From random moving states (constant bounds, no velocity limit) the filter is still discrete
    /// time-optimal, overshooting only when it must.
    #[test]
    fn time_optimal_from_moving_states(
        x0 in -0.5..0.5f64,
        v0 in -3.0..3.0f64,
        r in -0.5..0.5f64,
        a_hi in magnitude(1.0, 100.0),
        a_lo in magnitude(1.0, 100.0).prop_map(|v| -v),
    ) {
        let bounds = FilterBounds::new(-1e3, 1e3, a_lo, a_hi);
        let mut f = filter(FilterLaw::Asymmetric, ReferenceDerivative::Zero);
        f.reset(x0, v0);
        let budget = 20_000;
        let mut arrival = None;
        for k in 1..=budget {
            let (state, status) = f.step(r, &bounds);
            prop_assert_eq!(status, FilterStatus::Tracking);
            if state.position == r && state.velocity == 0.0 {
                arrival = Some(k);
                break;
            }
        }
        let arrival = arrival.expect("no exact arrival");
        let loose = discrete_min_steps(x0 - r, v0, a_lo, a_hi, 1e-9, budget).unwrap();
        let strict = discrete_min_steps(x0 - r, v0, a_lo, a_hi, -1e-9, budget).unwrap_or(usize::MAX);
        prop_assert!(loose <= arrival && arrival <= strict, "{} not in [{}, {}]", arrival, loose, strict);
        for _ in 0..20 {
            let (state, _) = f.step(r, &bounds);
            prop_assert_eq!((state.position, state.velocity, state.acceleration), (r, 0.0, 0.0));
        }
    }

    /// With symmetric bounds the two laws coincide bit for bit.
    #[test]
    fn symmetric_law_matches_asymmetric_on_symmetric_bounds(
        references in prop::collection::vec(-1.0..1.0f64, 1..10),
        v in magnitude(0.05, 10.0),
        a in magnitude(0.5, 100.0),
    ) {
        let bounds = FilterBounds::symmetric(v, a);
        let mut asym = filter(FilterLaw::Asymmetric, ReferenceDerivative::BackwardDifference);
        let mut sym = filter(FilterLaw::Symmetric, ReferenceDerivative::BackwardDifference);
        for r in references {
            for _ in 0..50 {
                prop_assert_eq!(asym.step(r, &bounds), sym.step(r, &bounds));
            }
        }
    }

    /// After arriving, a step back to 0 also ends exactly at rest on 0 (θ̃ = 0.0 exactly), for random
    /// bounds; with ṙ = 0 without overshoot, with the backward difference possibly overshooting tiny steps.
    #[test]
    fn step_back_to_zero_after_arriving(
        r in signed_magnitude(1e-3, 1.0),
        (vn, vp, an, ap) in (magnitude(0.05, 20.0), magnitude(0.05, 20.0), magnitude(0.1, 200.0), magnitude(0.1, 200.0)),
        mode in prop_oneof![Just(ReferenceDerivative::BackwardDifference), Just(ReferenceDerivative::Zero)],
    ) {
        let bounds = FilterBounds::new(-vn, vp, -an, ap);
        let mut f = filter(FilterLaw::Asymmetric, mode);
        for target in [r, 0.0] {
            let trace = hold_reference(&mut f, target, &bounds, 60_000);
            prop_assert!(trace.arrival.is_some(), "{:?}", trace);
            prop_assert_eq!(trace.u_after_arrival, 0.0);
            prop_assert!(!trace.left_after_arrival);
            if mode == ReferenceDerivative::Zero {
                prop_assert!(trace.overshoot <= 1e-12 * r.abs(), "{:?}", trace);
            }
        }
        prop_assert_eq!(f.state(), FilterState { position: 0.0, velocity: 0.0, acceleration: 0.0 });
    }
}
