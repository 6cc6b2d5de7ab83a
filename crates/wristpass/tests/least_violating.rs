//! The closed-form minimiser of the worst bound ratio (`RatioLines::minimize`, the least-violating filter
//! acceleration of the discrete enforcement) against the golden-section search it replaced
//! (`minimize_convex`) and against a dense grid: it is never worse, stays in the interval, and on a flat
//! minimum picks the point nearest the preferred value.

use proptest::prelude::*;
use wristpass::kinematics::Joints;
use wristpass::sas::bound_evaluator::{minimize_convex, RatioLines};

fn lines_from(base: &[f64; 6], slope: &[f64; 6], lo: &[f64; 6], hi: &[f64; 6]) -> RatioLines {
    let mut l = RatioLines::new();
    l.push_bounds(&Joints::from_row_slice(base), &Joints::from_row_slice(slope), lo, hi);
    l
}

/// Tolerance on w: the two methods evaluate the lines with different roundings.
fn tol(w: f64) -> f64 {
    1e-12 * (1.0 + w.abs())
}

fn slope() -> impl Strategy<Value = f64> {
    // Exactly zero (arm joints, which a pure orientation change does not move), tiny, and ordinary.
    prop_oneof![Just(0.0), -1e-15f64..1e-15, -5.0f64..5.0, -5.0f64..5.0]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn never_worse_than_golden_section_or_a_grid(
        base in prop::array::uniform6(-30.0f64..30.0),
        slope in prop::array::uniform6(slope()),
        base_a in prop::array::uniform6(-80.0f64..80.0),
        slope_a in prop::array::uniform6(slope()),
        hi in prop::array::uniform6(0.5f64..30.0),
        lo in prop::array::uniform6(-30.0f64..-0.5),
        use_acc in any::<bool>(),
        cap in (-50.0f64..50.0, 0.0f64..60.0),
        prefer in -80.0f64..80.0,
    ) {
        let mut lines = lines_from(&base, &slope, &lo, &hi);
        if use_acc {
            lines.push_bounds(&Joints::from_row_slice(&base_a), &Joints::from_row_slice(&slope_a), &lo, &hi);
        }
        let (a, b) = (cap.0, cap.0 + cap.1);
        let x = lines.minimize(a, b, prefer);
        prop_assert!(a <= x && x <= b, "{x} outside [{a}, {b}]");
        let w = lines.value(x);
        let golden = minimize_convex(|t| lines.value(t), a, b);
        prop_assert!(w <= lines.value(golden) + tol(w), "closed form {w} > golden {}", lines.value(golden));
        for k in 0..=200 {
            let t = a + (b - a) * f64::from(k) / 200.0;
            prop_assert!(w <= lines.value(t) + tol(w), "closed form {w} > w({t}) = {}", lines.value(t));
        }
    }

    #[test]
    fn flat_minimum_gives_the_point_nearest_the_preference(level in -3.0f64..3.0, prefer in -20.0f64..20.0, a in -10.0f64..0.0, b in 0.0f64..10.0) {
        // Joint 1 is constant and on top: w is flat on the whole interval.
        let mut base = [0.0; 6];
        base[0] = level * 10.0;
        let mut slope = [0.0; 6];
        slope[4] = 0.01;
        let lines = lines_from(&base, &slope, &[-1e3; 6], &[10.0; 6]);
        let expected = prefer.clamp(a, b);
        if level > 0.1 {
            prop_assert_eq!(lines.minimize(a, b, prefer), expected);
        }
    }
}

#[test]
fn kink_and_edges() {
    // w = max(x − 1, 1 − x) / 1: minimum exactly at 1.
    let lines = lines_from(&[-1.0, 0.0, 0.0, 0.0, 0.0, 0.0], &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0], &[-1.0; 6], &[1.0; 6]);
    assert_eq!(lines.minimize(-5.0, 5.0, 0.0), 1.0);
    // Descending on the whole interval: the right end; ascending: the left end.
    assert_eq!(lines.minimize(-5.0, 0.5, 0.0), 0.5);
    assert_eq!(lines.minimize(2.0, 5.0, 0.0), 2.0);
    // Empty interval or no line: the lower end, never a panic.
    assert_eq!(lines.minimize(1.0, -1.0, 0.0), 1.0);
    assert_eq!(RatioLines::new().minimize(-1.0, 1.0, 0.0), -1.0);
    // w = max(5, |x − 1|) (joint 1 constant at 5, joint 2 a V): flat on [−4, 6].
    let flat = lines_from(&[5.0, -1.0, 0.0, 0.0, 0.0, 0.0], &[0.0, 1.0, 0.0, 0.0, 0.0, 0.0], &[-1.0; 6], &[1.0; 6]);
    assert_eq!(flat.minimize(-10.0, 10.0, 0.0), 0.0);
    assert_eq!(flat.minimize(-10.0, 10.0, 100.0), 6.0);
    assert_eq!(flat.minimize(-10.0, 10.0, -100.0), -4.0);
    assert_eq!(flat.minimize(-10.0, 10.0, f64::NAN), -4.0);
}
