//! The SAS choices the fidelity study varies (docs/sas.md, "Fidelity study"), as flags shared by
//! `wristpass campaign` and `wristpass tune`, and the parsers the trajectory file's `[sas]` table reuses.

use clap::Args;
use wristpass::math::Shown;
use wristpass::sas::{
    Activation, AxisRule, ClippedWindow, DeviationCap, GammaSign, LeastViolation, RestEnd, SasConfig, SlopeMeasure,
    StarDistance, WindowEnd, WindowShape, PRESETS,
};

use crate::numbers::parse_list;

/// SAS options of `campaign` and `tune`. Unset flags keep the preset's value.
#[derive(Args, Debug, Default, Clone)]
pub struct SasFlags {
    /// Start from a named set of SAS choices: `v1` (the reconstruction's first choices: δ = 10 mm fixed,
    /// local slope, wrist-ellipse axis, γ = 0.85, the paper's coefficients), `v2` (v1 with s* moved out of
    /// a near miss's rounded minimum, γ = 1.15, a = 0.04, θ̄0 = 0.08), `v3` (v2 with s* 4 half-widths back,
    /// the window's end anchored at s_sing − δ, the window cut at a stop), `v4` (v3 with the deviation
    /// bounded by the maximum deviation, not the plan's θ), `v5` (v4 with two near-miss choices,
    /// `--gamma-sign clearance --activation needed:0.9`) or `v6` (the default: v5 with
    /// `--clipped-window skip-narrow`; docs/sas.md).
    #[arg(long, value_name = "NAME")]
    pub preset: Option<String>,
    /// δ of the detector (mm): s* lies δ before the singular point (scaled by --star-distance).
    #[arg(long = "delta-mm", value_name = "MM")]
    pub delta_mm: Option<f64>,
    /// How δ is scaled: `fixed`, `speed:V_REF` (δ·v/V_REF) or `width:F` (δ + F × half-width of the
    /// |q5| minimum).
    #[arg(long = "star-distance", value_name = "RULE")]
    pub star_distance: Option<String>,
    /// Cap on the distance s_sing − s* that --star-distance may give (mm), ≥ δ.
    #[arg(long = "star-distance-max-mm", value_name = "MM")]
    pub star_distance_max_mm: Option<f64>,
    /// How |q5′(s*)| is measured: `central` (local slope at s*) or `asymptote` (slope of the hyperbola's
    /// asymptote through |q5(s*)| and the minimum).
    #[arg(long, value_name = "RULE")]
    pub slope: Option<String>,
    /// Rotation axis before the turn by γ: `wrist` (ᵀẑ5, the wrist ellipse) or `arm-jacobian` (the angular
    /// manipulability ellipsoid of the whole arm with the TCP held).
    #[arg(long, value_name = "RULE")]
    pub axis: Option<String>,
    /// Sign of γ: `away` (per singular point, the side whose tilt gives the larger |q5| at it; presets
    /// v1–v4), `clearance` (the side whose tilted path keeps the larger smallest |q5| up to the end of the
    /// window's return; v5, v6), `turn` (the side whose same tilted path turns the wrist less per step) or
    /// `fixed`.
    #[arg(long = "gamma-sign", value_name = "RULE")]
    pub gamma_sign: Option<String>,
    /// Margin μ ∈ (0, 1] on the joint bounds in the continuous bound evaluator.
    #[arg(long, value_name = "MU")]
    pub margin: Option<f64>,
    /// Eqs. 23–24 coefficients `a,b,c,theta0` (rad, rad per rad/m, rad/m, rad), as `tune` fits them.
    #[arg(long = "theta-law", value_name = "A,B,C,THETA0", allow_hyphen_values = true)]
    pub theta_law: Option<String>,
    /// Eqs. 25–26 coefficients `k,d0,d1,q_bar` (m·rad/m, m, m, rad/m), as `tune` fits them.
    #[arg(long = "activation-law", value_name = "K,D0,D1,QBAR", allow_hyphen_values = true)]
    pub activation_law: Option<String>,
    /// How the least-violating filter acceleration is found when no u meets every joint bound: `exact`
    /// (the envelope's minimum, presets v2–v6) or `golden` (80-step golden-section search, preset v1).
    #[arg(long = "least-violation", value_name = "RULE")]
    pub least_violation: Option<String>,
    /// Shape of the activation window `LEAD,TRAIL,END`: s_a = s* − LEAD·d_a, s_d = anchor + TRAIL·d_a, the
    /// anchor s* (`star`, eq. 25) or the fixed-δ star s_sing − δ (`singular`). Eq. 25: `1,1,star`.
    #[arg(long, value_name = "LEAD,TRAIL,END")]
    pub window: Option<String>,
    /// On a segment that ends at rest: `cut` (when the chosen plan ends tilted, the look-ahead tries its
    /// last window's end moved back towards the singular point; presets v3–v6) or `ignore` (v1, v2).
    #[arg(long = "rest-end", value_name = "RULE")]
    pub rest_end: Option<String>,
    /// What bounds θ̃ during a transient: `plan` (the plan's θ; presets v1–v3) or `max` (the maximum
    /// deviation; v4–v6).
    #[arg(long = "deviation-cap", value_name = "RULE")]
    pub deviation_cap: Option<String>,
    /// Which segments with a detected singular point get a plan: `always` (presets v1–v4) or
    /// `needed:MARGIN` (only where the nominal path may use more than MARGIN ∈ (0, 1] of a joint bound,
    /// bounded from the detector's march; docs/sas.md, the need test; v5, v6: `needed:0.9`).
    #[arg(long, value_name = "RULE")]
    pub activation: Option<String>,
    /// A singular point whose window would open before the segment starts: `plan` (presets v1–v5) or
    /// `skip-narrow` (v6; no plan when its |q5| minimum is narrower than one sample's travel, w < v·T: the
    /// continuity IK steps over it as over a crossing; the paper's plan only, the predictive search's
    /// candidates plan it; docs/sas.md, "Fifth round").
    #[arg(long = "clipped-window", value_name = "RULE")]
    pub clipped_window: Option<String>,
}

/// The preset called `name`, or an error listing the names.
///
/// # Errors
/// An unknown name.
pub fn preset(name: &str) -> Result<SasConfig, String> {
    SasConfig::preset(name).ok_or_else(|| format!("unknown preset `{name}` (expected one of {})", PRESETS.join(", ")))
}

/// Parses a [`StarDistance`] rule: `fixed`, `speed:V_REF`, `width:F`.
///
/// # Errors
/// A malformed rule or a non-finite number.
pub fn star_distance(text: &str) -> Result<StarDistance, String> {
    let (name, arg) = name_and_argument(text);
    let value = |what: &str| -> Result<f64, String> {
        let a = arg.ok_or_else(|| format!("`{text}`: `{name}` needs `:{what}`"))?;
        finite_argument(text, a)
    };
    match name {
        "fixed" if arg.is_none() => Ok(StarDistance::Fixed),
        "speed" => Ok(StarDistance::SpeedScaled { reference_speed: value("V_REF")? }),
        "width" => Ok(StarDistance::WidthScaled { factor: value("F")? }),
        _ => Err(format!("`{text}` is not a rule (expected fixed, speed:V_REF or width:F)")),
    }
}

/// A rule `NAME` or `NAME:ARG` (trimmed): the name and the argument, if any.
fn name_and_argument(text: &str) -> (&str, Option<&str>) {
    let text = text.trim();
    text.split_once(':').map_or((text, None), |(n, a)| (n, Some(a)))
}

/// The rule `text`'s argument `arg` as a finite number, or "`text`: `arg` is not a finite number".
fn finite_argument(text: &str, arg: &str) -> Result<f64, String> {
    match arg.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("`{text}`: `{arg}` is not a finite number")),
    }
}

/// The value named `text` (trimmed) among `names`, or "`text` is not WHAT (expected A or B)".
fn one_of<T: Copy, const N: usize>(text: &str, what: &str, names: [(&str, T); N]) -> Result<T, String> {
    let text = text.trim();
    names.iter().find(|(name, _)| *name == text).map(|(_, value)| *value).ok_or_else(|| {
        let listed: Vec<&str> = names.iter().map(|(name, _)| *name).collect();
        let expected = match listed.split_last() {
            Some((last, [])) => (*last).to_string(),
            Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
            None => String::new(),
        };
        format!("`{text}` is not {what} (expected {expected})")
    })
}

/// Parses a [`SlopeMeasure`]: `central` or `asymptote`.
///
/// # Errors
/// Any other name.
pub fn slope(text: &str) -> Result<SlopeMeasure, String> {
    one_of(
        text,
        "a slope measure",
        [("central", SlopeMeasure::CentralDifference), ("asymptote", SlopeMeasure::Asymptote)],
    )
}

/// Parses an [`AxisRule`]: `wrist` or `arm-jacobian`.
///
/// # Errors
/// Any other name.
pub fn axis(text: &str) -> Result<AxisRule, String> {
    one_of(text, "an axis rule", [("wrist", AxisRule::WristEllipsoid), ("arm-jacobian", AxisRule::ArmJacobian)])
}

/// Parses a [`GammaSign`]: `away`, `fixed`, `clearance` or `turn`.
///
/// # Errors
/// Any other name.
pub fn gamma_sign(text: &str) -> Result<GammaSign, String> {
    one_of(
        text,
        "a γ sign rule",
        [
            ("away", GammaSign::AwayFromSingularity),
            ("fixed", GammaSign::Fixed),
            ("clearance", GammaSign::Clearance),
            ("turn", GammaSign::WristTurn),
        ],
    )
}

/// Parses a [`LeastViolation`] rule: `exact` or `golden`.
///
/// # Errors
/// Any other name.
pub fn least_violation(text: &str) -> Result<LeastViolation, String> {
    one_of(
        text,
        "a least-violation rule",
        [("exact", LeastViolation::Exact), ("golden", LeastViolation::GoldenSection)],
    )
}

/// Parses a [`RestEnd`] rule: `cut` or `ignore`.
///
/// # Errors
/// Any other name.
pub fn rest_end(text: &str) -> Result<RestEnd, String> {
    one_of(text, "a rest-end rule", [("cut", RestEnd::CutWindow), ("ignore", RestEnd::Ignore)])
}

/// Parses a [`DeviationCap`]: `plan` or `max`.
///
/// # Errors
/// Any other name.
pub fn deviation_cap(text: &str) -> Result<DeviationCap, String> {
    one_of(text, "a deviation cap", [("plan", DeviationCap::Plan), ("max", DeviationCap::MaxDeviation)])
}

/// Parses an [`Activation`]: `always` or `needed:MARGIN`.
///
/// # Errors
/// Any other rule, or a margin that is not a number in (0, 1].
pub fn activation(text: &str) -> Result<Activation, String> {
    let t = text.trim();
    match name_and_argument(t) {
        ("always", None) => Ok(Activation::Always),
        ("needed", Some(m)) => match finite_argument(t, m)? {
            margin if margin > 0.0 && margin <= 1.0 => Ok(Activation::WhenNeeded { margin }),
            margin => Err(format!("`{t}`: the margin {} is not in (0, 1]", Shown(margin))),
        },
        _ => Err(format!("`{t}` is not an activation rule (expected always or needed:MARGIN)")),
    }
}

/// Parses a [`ClippedWindow`] rule: `plan` or `skip-narrow`.
///
/// # Errors
/// Any other name.
pub fn clipped_window(text: &str) -> Result<ClippedWindow, String> {
    one_of(text, "a clipped-window rule", [("plan", ClippedWindow::Plan), ("skip-narrow", ClippedWindow::SkipNarrow)])
}

/// Parses a [`WindowShape`]: `LEAD,TRAIL,END` with END `star` or `singular`.
///
/// # Errors
/// A malformed list, a non-finite number or an unknown anchor.
pub fn window(text: &str) -> Result<WindowShape, String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [lead, trail, end] = parts[..] else {
        return Err(format!("`{text}` is not LEAD,TRAIL,END (e.g. 1,1,star)"));
    };
    let number = |t: &str| -> Result<f64, String> {
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(format!("`{text}`: `{t}` is not a finite number")),
        }
    };
    let end = match end {
        "star" => WindowEnd::Star,
        "singular" => WindowEnd::Singular,
        other => return Err(format!("`{text}`: `{other}` is not a window end (expected star or singular)")),
    };
    Ok(WindowShape { lead: number(lead)?, trail: number(trail)?, end })
}

fn four(flag: &str, text: &str) -> Result<[f64; 4], String> {
    parse_list::<4>(flag, text).map_err(|e| e.message)
}

/// The four numbers of `text` ([`four`]), each within ±its limit, or a message naming the flag, the
/// value's name and the value.
fn four_within(flag: &str, text: &str, limits: [(&str, f64); 4]) -> Result<[f64; 4], String> {
    let values = four(flag, text)?;
    for (v, (name, max)) in values.iter().zip(limits) {
        if v.is_nan() || v.abs() > max {
            return Err(format!(
                "{flag}: {name} = {} must be at most {} in magnitude (in `{text}`)",
                Shown(*v),
                Shown(max)
            ));
        }
    }
    Ok(values)
}

impl SasFlags {
    /// The configuration these flags select: the preset (or [`SasConfig::default`]) with each given flag
    /// applied, validated.
    ///
    /// # Errors
    /// A one-line message naming the flag and value.
    pub fn config(&self) -> Result<SasConfig, String> {
        let mut c = match &self.preset {
            Some(name) => preset(name).map_err(|e| format!("--preset: {e}"))?,
            None => SasConfig::default(),
        };
        if let Some(d) = self.delta_mm {
            if !(d.is_finite() && (0.1..=500.0).contains(&d)) {
                return Err(format!("--delta-mm: {} must lie in [0.1, 500] mm", Shown(d)));
            }
            c.detector.delta = d * 1e-3;
        }
        if let Some(t) = &self.star_distance {
            c.detector.star_distance = star_distance(t).map_err(|e| format!("--star-distance: {e}"))?;
        }
        if let Some(m) = self.star_distance_max_mm {
            if !(m.is_finite() && (0.0..=1000.0).contains(&m)) {
                return Err(format!("--star-distance-max-mm: {} must lie in [0, 1000] mm", Shown(m)));
            }
            c.detector.max_star_distance = Some(m * 1e-3);
        }
        if let Some(t) = &self.slope {
            c.detector.slope = slope(t).map_err(|e| format!("--slope: {e}"))?;
        }
        if let Some(t) = &self.axis {
            c.axis = axis(t).map_err(|e| format!("--axis: {e}"))?;
        }
        if let Some(t) = &self.gamma_sign {
            c.gamma_sign = gamma_sign(t).map_err(|e| format!("--gamma-sign: {e}"))?;
        }
        if let Some(m) = self.margin {
            c.margin = m;
        }
        if let Some(t) = &self.least_violation {
            c.least_violation = least_violation(t).map_err(|e| format!("--least-violation: {e}"))?;
        }
        if let Some(t) = &self.window {
            c.window = window(t).map_err(|e| format!("--window: {e}"))?;
        }
        if let Some(t) = &self.rest_end {
            c.rest_end = rest_end(t).map_err(|e| format!("--rest-end: {e}"))?;
        }
        if let Some(t) = &self.deviation_cap {
            c.deviation_cap = deviation_cap(t).map_err(|e| format!("--deviation-cap: {e}"))?;
        }
        if let Some(t) = &self.activation {
            c.activation = activation(t).map_err(|e| format!("--activation: {e}"))?;
        }
        if let Some(t) = &self.clipped_window {
            c.clipped_window = clipped_window(t).map_err(|e| format!("--clipped-window: {e}"))?;
        }
        // The coefficients' physical ranges, as in trajectory files (the core checks their signs).
        use crate::spec::ranges::{ACTIVATION_GAIN, COORDINATE, SLOPE, THETA_COEFFICIENT};
        if let Some(t) = &self.theta_law {
            let limits =
                [("A", THETA_COEFFICIENT), ("B", THETA_COEFFICIENT), ("C", SLOPE), ("THETA0", THETA_COEFFICIENT)];
            let [a, b, cc, theta0] = four_within("--theta-law", t, limits)?;
            c.theta_law = wristpass::sas::ThetaLaw { a, b, c: cc, theta0, ..c.theta_law };
        }
        if let Some(t) = &self.activation_law {
            let limits = [("K", ACTIVATION_GAIN), ("D0", COORDINATE), ("D1", COORDINATE), ("QBAR", SLOPE)];
            let [k, d0, d1, q_bar] = four_within("--activation-law", t, limits)?;
            c.activation_law = wristpass::sas::ActivationLaw { k, d0, d1, q_bar, ..c.activation_law };
        }
        c.validate().map_err(|e| {
            let flag = match &e {
                wristpass::sas::ConfigError::NonFinite { field, .. }
                | wristpass::sas::ConfigError::OutOfRange { field, .. }
                | wristpass::sas::ConfigError::InconsistentBounds { field, .. } => *field,
            };
            format!("SAS option `{flag}`: {e}")
        })?;
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_parse_and_bad_ones_name_the_value() {
        assert_eq!(star_distance("fixed"), Ok(StarDistance::Fixed));
        assert_eq!(star_distance("width:2"), Ok(StarDistance::WidthScaled { factor: 2.0 }));
        assert_eq!(star_distance("speed:0.4"), Ok(StarDistance::SpeedScaled { reference_speed: 0.4 }));
        assert!(star_distance("width").unwrap_err().contains("needs"));
        assert!(star_distance("width:nan").unwrap_err().contains("nan"));
        assert!(slope("steep").unwrap_err().contains("steep"));
        assert!(axis("z").unwrap_err().contains("`z`"));
        assert!(gamma_sign("up").unwrap_err().contains("up"));
        assert!(gamma_sign("up").unwrap_err().contains("away, fixed, clearance or turn"));
        assert_eq!(gamma_sign("clearance"), Ok(GammaSign::Clearance));
        assert_eq!(gamma_sign("turn"), Ok(GammaSign::WristTurn));
        assert_eq!(least_violation("golden"), Ok(LeastViolation::GoldenSection));
        assert!(least_violation("fast").unwrap_err().contains("fast"));
        assert_eq!(rest_end("ignore"), Ok(RestEnd::Ignore));
        assert_eq!(rest_end(" cut "), Ok(RestEnd::CutWindow));
        assert!(rest_end("brake").unwrap_err().contains("brake"));
        assert_eq!(deviation_cap("max"), Ok(DeviationCap::MaxDeviation));
        assert_eq!(deviation_cap("plan"), Ok(DeviationCap::Plan));
        assert!(deviation_cap("0.1").unwrap_err().contains("0.1"));
        assert_eq!(activation("always"), Ok(Activation::Always));
        assert_eq!(activation(" needed:0.8 "), Ok(Activation::WhenNeeded { margin: 0.8 }));
        assert!(activation("needed:nan").unwrap_err().contains("nan"));
        assert!(activation("needed:1.5").unwrap_err().contains("(0, 1]"));
        assert!(activation("never").unwrap_err().contains("never"));
        assert_eq!(clipped_window("skip-narrow"), Ok(ClippedWindow::SkipNarrow));
        assert_eq!(clipped_window(" plan"), Ok(ClippedWindow::Plan));
        assert!(clipped_window("skip").unwrap_err().contains("`skip`"));
        assert!(clipped_window("skip").unwrap_err().contains("plan or skip-narrow"));
        assert_eq!(window("1.5, 1,singular"), Ok(WindowShape { lead: 1.5, trail: 1.0, end: WindowEnd::Singular }));
        assert!(window("1,1").unwrap_err().contains("LEAD,TRAIL,END"));
        assert!(window("1,x,star").unwrap_err().contains("`x`"));
        assert!(window("1,1,centre").unwrap_err().contains("centre"));
    }

    #[test]
    fn flags_apply_over_the_preset_and_are_validated() {
        let f = SasFlags { preset: Some("v1".into()), ..SasFlags::default() };
        assert_eq!(f.config().unwrap(), SasConfig::reconstruction_v1());
        let f = SasFlags { delta_mm: Some(30.0), slope: Some("asymptote".into()), ..f };
        let c = f.config().unwrap();
        assert_eq!(c.detector.delta, 0.03);
        assert_eq!(c.detector.slope, SlopeMeasure::Asymptote);
        assert!(SasFlags { preset: Some("v9".into()), ..SasFlags::default() }.config().unwrap_err().contains("v9"));
        assert!(SasFlags { margin: Some(1.5), ..SasFlags::default() }.config().unwrap_err().contains("margin"));
        assert!(SasFlags { delta_mm: Some(-1.0), ..SasFlags::default() }.config().unwrap_err().contains("--delta-mm"));
        assert!(SasFlags { delta_mm: Some(0.0), ..SasFlags::default() }.config().unwrap_err().contains("[0.1, 500]"));
        let bad = SasFlags { star_distance: Some("width:-1".into()), ..SasFlags::default() };
        assert!(bad.config().unwrap_err().contains("factor"));
        let capped = SasFlags { star_distance_max_mm: Some(50.0), ..SasFlags::default() }.config().unwrap();
        assert_eq!(capped.detector.max_star_distance, Some(0.05));
        let bad = SasFlags { star_distance_max_mm: Some(5.0), ..SasFlags::default() };
        assert!(bad.config().unwrap_err().contains("detector.max_star_distance"));
        let bad = SasFlags { window: Some("0,1,star".into()), ..SasFlags::default() };
        assert!(bad.config().unwrap_err().contains("window.lead"));
        let bad = SasFlags { theta_law: Some("1,2".into()), ..SasFlags::default() };
        assert!(bad.config().unwrap_err().contains("--theta-law"));
    }
}
