//! sin and cos for the IK's verification only (`docs/kinematics.md`, IK step 9): the forward kinematics
//! that checks a solution needs the sine and cosine of joint values the solver has just computed, and the
//! library call is most of that check's cost.
//!
//! [`sin_cos`] is accurate to a unit in the last place (tested against the library below: at most
//! `MAX_ERROR` = 2.2·10⁻¹⁶ absolute), which is eight orders of magnitude below the verification tolerances
//! (`tolerances::IK_VERIFY_POSITION_M`, `IK_VERIFY_ORIENTATION_RAD`), but it is not the library's
//! correctly rounded value. So it is never used for a value the IK returns or for the forward kinematics
//! of the public API, which keep `math::sin_cos` bit for bit.

/// Bound of |[`sin_cos`] − `math::sin_cos`| on every input (both components), checked by the tests: one
/// unit in the last place of 1, 2.2·10⁻¹⁶ (the largest difference the tests find is half of it).
#[cfg(test)]
const MAX_ERROR: f64 = f64::EPSILON;

/// Beyond this |x| (rad) the library's reduction is used (the two-part reduction below is exact only for
/// small multiples of π/2; joint values the IK verifies are within ±`IK_HINT_MAX_RAD` ± 2π).
const REDUCTION_LIMIT: f64 = 1e5;

/// π/2 in two parts: the first has 33 significant bits, so k·`PIO2_HI` is exact for |k| < 2²⁰.
const PIO2_HI: f64 = 1.5707963267341256; // 0x3FF921FB_54400000
const PIO2_LO: f64 = 6.077100506506192e-11; // π/2 − PIO2_HI
/// Adding and subtracting 1.5·2⁵² rounds to the nearest integer (|x| < 2⁵¹) without a library call.
const ROUND_SHIFT: f64 = 6_755_399_441_055_744.0;

// Minimax polynomials of sin and cos on [−π/4, π/4]: the coefficients of fdlibm's kernels (also those of the
// `libm` crate this crate uses without `std`).
const S1: f64 = -0.16666666666666632;
const S2: f64 = 0.00833333333332249;
const S3: f64 = -0.0001984126982985795;
const S4: f64 = 2.7557313707070068e-06;
const S5: f64 = -2.5050760253406863e-08;
const S6: f64 = 1.58969099521155e-10;
const C1: f64 = 0.0416666666666666;
const C2: f64 = -0.001388888888887411;
const C3: f64 = 2.480158728947673e-05;
const C4: f64 = -2.7557314351390663e-07;
const C5: f64 = 2.087572321298175e-09;
const C6: f64 = -1.1359647557788195e-11;

/// (sin x, cos x) to within 2.2·10⁻¹⁶ (`MAX_ERROR`); NaN for non-finite x. Inline, no library call for
/// |x| ≤ 10⁵ rad.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    let [r] = sin_cos_n([x]);
    r
}

/// [`sin_cos`] of N values at once (each lane gives what [`sin_cos`] gives), written without branches so
/// that the compiler can evaluate the lanes side by side (SIMD).
#[inline]
pub(crate) fn sin_cos_n<const N: usize>(x: [f64; N]) -> [(f64, f64); N] {
    let reduced = |v: f64| crate::math::abs(v) <= REDUCTION_LIMIT;
    if x.iter().all(|v| reduced(*v)) {
        reduce_and_evaluate(x)
    } else {
        // NaN for a non-finite x
        x.map(|v| if reduced(v) { reduce_and_evaluate([v])[0] } else { crate::math::sin_cos(v) })
    }
}

/// The reduction and the polynomials of [`sin_cos_n`], for |x| ≤ [`REDUCTION_LIMIT`].
#[inline]
fn reduce_and_evaluate<const N: usize>(x: [f64; N]) -> [(f64, f64); N] {
    // Step by step over all lanes (structure of arrays), selects on the bits, so that the compiler can
    // evaluate the lanes side by side.
    let k: [f64; N] = core::array::from_fn(|i| (x[i] * core::f64::consts::FRAC_2_PI + ROUND_SHIFT) - ROUND_SHIFT);
    // x − k·PIO2_HI is exact (k·PIO2_HI is, and Sterbenz's lemma holds for k ≠ 0).
    let r: [f64; N] = core::array::from_fn(|i| (x[i] - k[i] * PIO2_HI) - k[i] * PIO2_LO);
    let z: [f64; N] = core::array::from_fn(|i| r[i] * r[i]);
    let s: [f64; N] = core::array::from_fn(|i| {
        let (z, w) = (z[i], z[i] * z[i]);
        let ps = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
        r[i] + z * r[i] * (S1 + z * ps)
    });
    let c: [f64; N] = core::array::from_fn(|i| {
        let (z, w) = (z[i], z[i] * z[i]);
        let pc = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
        let hz = 0.5 * z;
        let one_minus_hz = 1.0 - hz;
        one_minus_hz + (((1.0 - one_minus_hz) - hz) + z * pc)
    });
    // Quadrant k mod 4: (s, c), (c, −s), (−s, −c), (−c, s).
    core::array::from_fn(|i| {
        let q = k[i] as i64 as u64;
        let swap = (q & 1).wrapping_neg();
        let (sb, cb) = (s[i].to_bits(), c[i].to_bits());
        let sin = (sb & !swap) | (cb & swap);
        let cos = (cb & !swap) | (sb & swap);
        let flip = |quadrant: u64| (quadrant & 2) << 62; // the sign bit when bit 1 is set
        (f64::from_bits(sin ^ flip(q)), f64::from_bits(cos ^ flip(q.wrapping_add(1))))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error(x: f64) -> f64 {
        let (s, c) = sin_cos(x);
        let (ls, lc) = crate::math::sin_cos(x);
        (s - ls).abs().max((c - lc).abs())
    }

    #[test]
    fn matches_the_library_within_the_bound() {
        let mut worst = (0.0, 0.0);
        let mut check = |x: f64| {
            let e = error(x);
            if e > worst.0 {
                worst = (e, x);
            }
        };
        // A dense sweep of the joint range, every multiple of π/4 and its neighbours, and far values.
        for i in -2_000_000..=2_000_000 {
            check(f64::from(i) * 1e-5 * core::f64::consts::PI);
        }
        for k in -4000..=4000 {
            let x = f64::from(k) * core::f64::consts::FRAC_PI_4;
            for d in [0.0, 1e-300, 1e-16, 1e-12, 1e-8, 1e-4] {
                check(x + d);
                check(x - d);
            }
        }
        let mut seed = 0x1234_5678_9ABC_DEF0u64;
        for _ in 0..1_000_000 {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
            check((u - 0.5) * 2.5e5); // also beyond the reduction limit
        }
        assert!(worst.0 <= MAX_ERROR, "error {:e} at x = {}", worst.0, worst.1);
    }

    #[test]
    fn lanes_equal_the_single_value() {
        let x = [0.3, -2.9, 1e6, 4.0e2];
        let all = sin_cos_n(x);
        let some = sin_cos_n([x[0], x[1], x[3], 1.0]);
        for (i, v) in x.iter().enumerate() {
            assert_eq!(all[i], sin_cos(*v));
        }
        assert_eq!([some[0], some[1], some[2]], [all[0], all[1], all[3]]);
    }

    #[test]
    fn special_values() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan(), "{x}");
        }
        assert_eq!(sin_cos(1e300), crate::math::sin_cos(1e300));
    }
}
