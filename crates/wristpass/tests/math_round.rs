//! `math::round` (the solvers' fast rounding) equals `f64::round` bit for bit, on random values of every
//! magnitude and on the edge cases (halves, the largest double below ½, ±0, 2⁵² and beyond, inf, NaN).

use proptest::prelude::*;
use wristpass::math::round;

fn same(x: f64) -> bool {
    let (a, b) = (round(x), x.round());
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(20000))]

    #[test]
    fn equals_std_round(x in prop_oneof![-10.0f64..10.0, -1e6f64..1e6, -1e18f64..1e18, any::<f64>()]) {
        prop_assert!(same(x), "{x}: {} vs {}", round(x), x.round());
    }

    #[test]
    fn equals_std_round_near_halves(n in -1_000_000i64..1_000_000, ulps in -3i64..=3) {
        let half = n as f64 + 0.5;
        let x = f64::from_bits((half.to_bits() as i64 + ulps) as u64);
        prop_assert!(same(x), "{x}: {} vs {}", round(x), x.round());
    }
}

#[test]
fn edge_cases() {
    let below_half = f64::from_bits(0.5f64.to_bits() - 1);
    let two52 = 4_503_599_627_370_496.0f64;
    for x in [
        0.0,
        -0.0,
        0.5,
        -0.5,
        below_half,
        -below_half,
        1.5,
        -1.5,
        2.5,
        -2.5,
        two52,
        -two52,
        two52 - 0.5,
        -(two52 - 0.5),
        f64::from_bits(two52.to_bits() - 1),
        1e300,
        f64::MIN_POSITIVE,
        -f64::MIN_POSITIVE,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ] {
        assert!(same(x), "{x}: {} vs {}", round(x), x.round());
    }
}
