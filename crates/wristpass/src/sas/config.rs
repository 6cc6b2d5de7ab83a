//! Configuration of the SAS: every coefficient of the paper's laws (eqs. 23–26) and every choice the
//! paper leaves open (`docs/sas.md`, register of assumptions), with the paper's values as defaults.

use crate::math::Shown;
use core::fmt;

use super::filter::FilterLaw;
use crate::math::abs;
use crate::trajectory::Segment;

/// Rotation-angle law, paper eqs. (23)–(24):
/// `θ̄ = a + b·min(|q5′(s*)|, c)`, `θ = θ̄0 + (θ̄ − θ̄0)·‖v_T‖ / v_ref`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThetaLaw {
    /// a (rad), eq. 23. Paper: 0.0147.
    pub a: f64,
    /// b (rad per rad/m), eq. 23. Paper: 0.1033.
    pub b: f64,
    /// c (rad/m), saturation of |q5′|, eq. 23. Paper: 1.6.
    pub c: f64,
    /// θ̄0 (rad), the angle at zero speed, eq. 24. Paper: 0.009.
    pub theta0: f64,
    /// v_ref (m/s), the tuning speed, eq. 24. Paper: 0.4.
    pub reference_speed: f64,
}

impl Default for ThetaLaw {
    fn default() -> Self {
        Self { a: 0.0147, b: 0.1033, c: 1.6, theta0: 0.009, reference_speed: 0.4 }
    }
}

impl ThetaLaw {
    /// θ̄(|q5′|) of eq. 23 (rad); `q5_slope` = |q5′(s*)| (rad/m).
    pub fn theta_bar(&self, q5_slope: f64) -> f64 {
        self.a + self.b * abs(q5_slope).min(self.c)
    }

    /// θ of eq. 24 (rad) at tool speed `speed` (m/s).
    pub fn theta(&self, q5_slope: f64, speed: f64) -> f64 {
        self.theta0 + (self.theta_bar(q5_slope) - self.theta0) * abs(speed) / self.reference_speed
    }
}

/// Activation-distance law, paper eqs. (25)–(26):
/// `d̄ = d0 + d1·‖v_T‖ / v_ref`, `d_a = (d̄|q5′| + k − q̄ d̄) / (|q5′| − q̄)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActivationLaw {
    /// k (m·rad/m), the hyperbola's shape, eq. 25. Paper: 0.1.
    pub k: f64,
    /// d0 (m), eq. 26. Paper: −0.027.
    pub d0: f64,
    /// d1 (m), eq. 26. Paper: 0.147.
    pub d1: f64,
    /// q̄ (rad/m), horizontal shift, eq. 25; must be negative. Paper: −0.8.
    pub q_bar: f64,
    /// v_ref (m/s), eq. 26. Paper: 0.4.
    pub reference_speed: f64,
}

impl Default for ActivationLaw {
    fn default() -> Self {
        Self { k: 0.1, d0: -0.027, d1: 0.147, q_bar: -0.8, reference_speed: 0.4 }
    }
}

impl ActivationLaw {
    /// d̄ of eq. 26 (m).
    pub fn d_bar(&self, speed: f64) -> f64 {
        self.d0 + self.d1 * abs(speed) / self.reference_speed
    }

    /// d_a of eq. 25 (m), the half-width of the activation window.
    pub fn activation_distance(&self, q5_slope: f64, speed: f64) -> f64 {
        let d_bar = self.d_bar(speed);
        let x = abs(q5_slope);
        (d_bar * x + self.k - self.q_bar * d_bar) / (x - self.q_bar)
    }
}

/// Where the activation window [s_a, s_d] ends, relative to eq. 25's [s* − d_a, s* + d_a] (`docs/sas.md`,
/// activation distance). The paper centres the window on s*; when the star-distance rule moves s* back
/// from the singular point (a near miss, [`StarDistance::WidthScaled`]), the symmetric window's end moves
/// back with it, towards the wrist turn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum WindowEnd {
    /// s_d = s* + trail·d_a (eq. 25; presets v1 and v2).
    #[default]
    Star,
    /// s_d = max(s*, s_sing − δ) + trail·d_a: the end is measured from the fixed-δ star s_sing − δ, so
    /// moving s* back lengthens the lead before the singular point without shortening the return after it.
    /// Identical to `Star` on crossings (w = 0) and with [`StarDistance::Fixed`].
    Singular,
}

/// What the SAS does when a segment ends at rest (its time law's end speed is 0: a stop between two lines,
/// the end of a program) and the return to θ̃ = 0 after the window would not be over by the stop
/// (`docs/sas.md`, activation distance, "A segment that ends at rest"). Eq. 25 places the window in arc
/// length; the return takes time, and the deceleration to the stop covers little arc length.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RestEnd {
    /// The window ends at s_d whatever the time left (presets v1 and v2): the segment may end with θ̃ ≠ 0.
    Ignore,
    /// At planning time the look-ahead takes a run that stays within the bounds but ends with θ̃ ≠ 0 as a
    /// fallback only: the predictive SAS searches on for a plan that ends at rest (after a tilted paper's
    /// plan, through the smaller candidates only); then, in both modes, the fallback's last window end is
    /// moved back towards its singular point, s_d' = s_sing + λ·(s_d − s_sing) for λ = 0.75, 0.5, 0.25, 0
    /// in turn, and the first cut that stays within the bounds and ends exactly at rest is committed; if
    /// none does, the fallback stays (`LookaheadReport::ended_tilted`). Never before the singular point:
    /// on a line that crosses it, that would be worse than ending tilted. Needs the look-ahead
    /// (`LookaheadConfig::enabled`, the default). Presets v3–v6.
    #[default]
    CutWindow,
}

impl RestEnd {
    /// True when this rule acts on `segment`: [`RestEnd::CutWindow`] and a time law that ends at speed 0.
    pub fn applies_to(self, segment: &Segment) -> bool {
        self == Self::CutWindow && segment.time_law.end_speed() == 0.0
    }
}

/// What bounds the deviation θ̃ of a transient (`docs/sas.md`, discrete enforcement, "The deviation bound
/// comes first"): the filter's acceleration is clamped so that |θ̃_{k+1}| stays within it, even where the
/// joint bounds cannot then be met.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DeviationCap {
    /// The plan's θ (presets v1–v3): θ̃ never passes its reference. A filter that cannot brake in time
    /// (the equivalent bounds tighten while θ̃ rises) is stopped at θ abruptly, beyond the joint bounds.
    Plan,
    /// [`SasConfig::max_deviation`], the deviation the user allows (presets v4–v6; v6 is the default): the
    /// filter may overshoot θ while it brakes within the joint bounds, then returns to θ.
    #[default]
    MaxDeviation,
}

/// Which detected singular points get a plan (`docs/sas.md`, the need test).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Activation {
    /// Every minimum of |q5| below the detector's threshold (presets v1–v4; Fig. 4: the orientation
    /// modifier acts whenever the detector finds the tool moving towards a singularity).
    #[default]
    Always,
    /// Only on a segment whose nominal path may come within `margin` of a joint bound (or leave the
    /// position limits), bounded from the detector's march, or that has a minimum too narrow for the march
    /// ([`Detection::needs_avoidance`](super::detector::Detection::needs_avoidance); not one that the paper's
    /// plan leaves to the IK, [`ClippedWindow::SkipNarrow`]). Elsewhere the segment
    /// runs nominal: a singularity passed slowly enough needs no deviation. `margin` ∈ (0, 1]. Presets v5
    /// and v6 (the default configuration) use 0.9 (this enum's own `Default` stays `Always`).
    WhenNeeded {
        /// Share of each joint bound the nominal may use without a plan (dimensionless, ∈ (0, 1]).
        margin: f64,
    },
}

/// What the orientation modifier does with a singular point whose window is clipped: s* − lead·d_a < 0, so
/// the window would open before the segment starts, and the filter, starting at s = 0, cannot reach θ by
/// s* (`docs/sas.md`, "Fifth round").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ClippedWindow {
    /// Plan it as any other (presets v1–v5; this enum's own `Default`).
    #[default]
    Plan,
    /// No plan for a minimum narrower than one sample's travel, half-width w < v(s*)·T (an exact crossing
    /// has w = 0): the sampled continuity IK steps over such a minimum as it steps over a crossing, which it
    /// passes (the campaign's plain-IK records show it); a partly ramped tilt would turn it
    /// into a near miss the filter has no time for. Wider minima with a clipped window are still planned,
    /// and so are the segment's other singular points; if the next window would open before the path is
    /// one sample past the minimum, or the window before it is still returning there, the minimum is
    /// planned after all (the tilt would be under way there). It applies to the paper's plan: the
    /// predictive look-ahead's candidates plan every point, so its search keeps the whole family. Preset
    /// v6, the default configuration.
    SkipNarrow,
}

/// Shape of the activation window around s*: s_a = s* − lead·d_a, s_d = anchor + trail·d_a, the anchor
/// given by [`WindowEnd`]. `lead = trail = 1`, `end = Star` is eq. 25's symmetric window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowShape {
    /// Multiple of d_a before s* (dimensionless, > 0). Eq. 25: 1.
    pub lead: f64,
    /// Multiple of d_a after the anchor (dimensionless, > 0). Eq. 25: 1.
    pub trail: f64,
    /// Anchor of the window's end.
    pub end: WindowEnd,
}

impl Default for WindowShape {
    fn default() -> Self {
        Self { lead: 1.0, trail: 1.0, end: WindowEnd::Star }
    }
}

/// How the detector places s* before the singular point (the paper: "a position along the path located
/// just before the singular configuration"; the distance is not given). See `docs/sas.md`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum StarDistance {
    /// s* = s_sing − δ (reconstruction v1).
    #[default]
    Fixed,
    /// s* = s_sing − δ·‖v_T‖/`reference_speed`, with ‖v_T‖ the planned speed at s_sing: the same lead
    /// time at every speed.
    SpeedScaled {
        /// Speed at which the distance is δ (m/s).
        reference_speed: f64,
    },
    /// s* = s_sing − (δ + `factor`·w), with w = |q5|_min / m the half-width of the rounded minimum of |q5(s)|
    /// of a near miss (m the asymptote slope measured at s_sing − δ; w = 0 for a crossing). s* then lies
    /// on the straight flank of the minimum for any offset.
    WidthScaled {
        /// Multiple of the half-width w added to δ (dimensionless).
        factor: f64,
    },
}

/// How the detector measures |q5′(s*)|, the abscissa of eqs. 23 and 25.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SlopeMeasure {
    /// The local slope at s*, by central differences with step `slope_step` (reconstruction v1).
    #[default]
    CentralDifference,
    /// The slope of the asymptote of |q5(s)| near the singular point. Near the minimum |q5(s)| is close to
    /// the hyperbola √(m²(s − s_sing)² + |q5|²_min); from |q5(s*)| and |q5|_min,
    /// m = √(q5(s*)² − q5²_min) / (s_sing − s*). For a crossing (q5_min = 0) this is the secant slope
    /// |q5(s*)|/(s_sing − s*); for a near miss it is the slope of the crossing line the near miss
    /// perturbs, where the local slope collapses on the rounded minimum.
    Asymptote,
}

/// Singularity detector settings (`docs/sas.md`, singularity detector; A3, A4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DetectorConfig {
    /// Sampling step Δs along the path (m). Default 1 mm (A4).
    pub step: f64,
    /// Only minima of |q5| below this are singularities to manage (rad). Default 0.2 (A4).
    pub threshold: f64,
    /// δ: s* = s_sing − δ (m), scaled by `star_distance`. Reconstruction v1: 10 mm.
    pub delta: f64,
    /// How δ is scaled.
    pub star_distance: StarDistance,
    /// Largest distance s_sing − s* the [`StarDistance`] rule may give (m); `None`: no cap (presets v1,
    /// v2). A flat |q5| minimum (a line running along the singular set) has a tiny asymptote slope and
    /// hence a huge half-width w, which would put s* at the segment start.
    pub max_star_distance: Option<f64>,
    /// How |q5′(s*)| is measured.
    pub slope: SlopeMeasure,
    /// h of the central difference for q5′(s*) (m). Default 1e-4.
    pub slope_step: f64,
    /// Golden-section refinement tolerance on s_sing (m). Default 1e-7.
    pub refine_tolerance: f64,
}

impl DetectorConfig {
    /// The reconstruction's first choices: δ = 10 mm, fixed; the local slope at s*.
    pub fn reconstruction_v1() -> Self {
        Self {
            step: 1e-3,
            threshold: 0.2,
            delta: 0.010,
            star_distance: StarDistance::Fixed,
            max_star_distance: None,
            slope: SlopeMeasure::CentralDifference,
            slope_step: 1e-4,
            refine_tolerance: 1e-7,
        }
    }
}

impl Default for DetectorConfig {
    fn default() -> Self {
        Self::reconstruction_v1()
    }
}

/// Which equivalent bound evaluator feeds the filter (`docs/sas.md`, equivalent bound evaluator).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BoundEvaluation {
    /// The continuous-time evaluator only (instantaneous J⁻¹, margin μ).
    Continuous,
    /// The continuous evaluator for the filter, then the filter's acceleration clamped to the interval that
    /// keeps the *sampled* joint positions' backward differences inside the bounds (what a drive and the
    /// strict checker see). See `docs/sas.md`.
    #[default]
    ContinuousThenDiscrete,
}

/// How the sign of γ is chosen (the tilt side; the paper leaves it open: `docs/sas.md`, A6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum GammaSign {
    /// Use `gamma` as given.
    Fixed,
    /// Per singular point, the sign whose constant tilt gives the larger |q5| at the singular point
    /// (the tool is tilted away from the singularity, as the ellipsoid's escape direction of the paper's
    /// Fig. 5a suggests). One IK per sign at planning time.
    #[default]
    AwayFromSingularity,
    /// Per singular point, the sign whose constant tilt keeps the larger smallest |q5| along the path
    /// from s* to the end of the window's return, s_d + trail·d_a (within the segment): on a wide near
    /// miss a tilt can lift |q5| at the singular point and still bring the tilted path to q5 = 0 further
    /// on, where the return then turns the wrist (`docs/sas.md`, rotation axis, item 5). A side that
    /// leaves the workspace or, on a robot with limits, the joint position limits (also on its return and
    /// the nominal path after it) has no clearance ([`gamma_with_clearance`]). Presets v5 and v6, the default
    /// configuration (this enum's own `Default` stays the older rule).
    ///
    /// [`gamma_with_clearance`]: crate::sas::orientation_modifier::gamma_with_clearance
    Clearance,
    /// As [`Clearance`](Self::Clearance), with the other measure of the same tilted path: the side whose
    /// largest wrist turn per march step, max(|Δq4|, |Δq6|), is the smaller (the wrist's rates, where
    /// `Clearance` takes the distance to q5 = 0 as their proxy). The same limits, continuation and
    /// fallback. Measured against `Clearance` in `docs/sas.md` ("After `v6`"); no preset uses it.
    WristTurn,
}

/// How the rotation axis ᵀk̂ is built before it is turned by γ (the paper refers to its ref. \[30\]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AxisRule {
    /// The major axis of the wrist-only angular ellipse in the tool xy-plane, ᵀẑ5(s*) (reconstruction v1).
    #[default]
    WristEllipsoid,
    /// The major axis, in the tool xy-plane, of the angular manipulability ellipsoid of the whole arm at
    /// q(s*) with the TCP position held: the ω of unit norm that needs the smallest ‖q̇‖ = ‖J⁻¹[0; ω]‖.
    /// Unlike ᵀẑ5 it accounts for the arm motion that keeps the TCP still while the tool turns about it.
    ArmJacobian,
}

/// What the SAS does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SasMode {
    /// The paper's SAS: fitted laws, one axis, one angle, one window.
    #[default]
    Paper,
    /// Plain IK with continuity (no orientation change): the baseline.
    Bypass,
}

/// Every setting of the SAS. `Default` gives the paper's values and our choices (`docs/sas.md`, A1–A21).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SasConfig {
    /// Sample time T (s). Paper: 2 ms.
    pub sample_time: f64,
    /// Largest allowed orientation deviation θ (rad); θ from eq. 24 is capped to it. Paper: 0.18.
    pub max_deviation: f64,
    /// Eqs. 23–24.
    pub theta_law: ThetaLaw,
    /// Eqs. 25–26.
    pub activation_law: ActivationLaw,
    /// Where the window of eq. 25 starts and ends around s*.
    pub window: WindowShape,
    /// Whether the last window's end is moved back so that the return is over when a segment ends at rest.
    pub rest_end: RestEnd,
    /// What bounds θ̃ during a transient: the plan's θ or the maximum deviation.
    pub deviation_cap: DeviationCap,
    /// Which segments with a detected singular point get a plan: all, or only those whose nominal path
    /// may reach the joint bounds.
    pub activation: Activation,
    /// Whether a minimum narrower than one sample's travel gets a plan when its window is clipped.
    pub clipped_window: ClippedWindow,
    /// γ (rad): the rotation axis is the ellipsoid axis ᵀẑ5(s*) turned by γ about ᵀẑ6 (`docs/sas.md`, rotation axis).
    /// Paper: 0.8–0.9; preset v1: 0.85; v2–v6 (the default v6): 1.15.
    pub gamma: f64,
    /// How the sign of γ is chosen.
    pub gamma_sign: GammaSign,
    /// How the axis ᵀk̂ is built before the turn by γ.
    pub axis: AxisRule,
    /// Safety margin μ ∈ (0, 1] on the joint bounds in the continuous evaluator (`docs/sas.md`, A10). Default 0.97.
    pub margin: f64,
    /// Margin on the joint bounds used by the discrete clamp (dimensionless, ∈ (0, 1]). Default 0.999.
    pub discrete_margin: f64,
    /// Detector settings.
    pub detector: DetectorConfig,
    /// Filter law (`docs/filter.md`; `docs/sas.md`, A9).
    pub filter_law: FilterLaw,
    /// Bound evaluator.
    pub bound_evaluation: BoundEvaluation,
    /// How the discrete enforcement finds the least-violating u when no u meets every bound.
    pub least_violation: LeastViolation,
    /// Mode.
    pub mode: SasMode,
}

/// How the discrete enforcement finds the least-violating filter acceleration u when no u meets every
/// joint bound (`docs/sas.md`, least-violating acceleration). Both minimise the same convex worst ratio;
/// they differ only on the last digits, and only on samples that violate a bound anyway.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LeastViolation {
    /// An 80-step golden-section search (preset `v1`, the records before issue #14).
    GoldenSection,
    /// The exact minimum of the upper envelope of the ratio lines (`bound_evaluator::RatioLines`).
    #[default]
    Exact,
}

impl Default for SasConfig {
    /// [`SasConfig::clipped_v6`].
    fn default() -> Self {
        Self::clipped_v6()
    }
}

/// Names accepted by [`SasConfig::preset`].
pub const PRESETS: [&str; 6] = ["v1", "v2", "v3", "v4", "v5", "v6"];

/// The preset that [`SasConfig::default`] is.
pub const DEFAULT_PRESET: &str = "v6";

impl SasConfig {
    /// The reconstruction's first set of choices (`preset = "v1"`): δ = 10 mm fixed, local slope, the
    /// wrist ellipse axis, γ = 0.85, the paper's coefficients. Kept so that results of that version stay
    /// reproducible after the defaults change.
    pub fn reconstruction_v1() -> Self {
        Self {
            sample_time: 0.002,
            max_deviation: 0.18,
            theta_law: ThetaLaw::default(),
            activation_law: ActivationLaw::default(),
            window: WindowShape::default(),
            rest_end: RestEnd::Ignore,
            deviation_cap: DeviationCap::Plan,
            activation: Activation::Always,
            clipped_window: ClippedWindow::Plan,
            gamma: 0.85,
            gamma_sign: GammaSign::AwayFromSingularity,
            axis: AxisRule::WristEllipsoid,
            margin: 0.97,
            discrete_margin: 0.999,
            detector: DetectorConfig::reconstruction_v1(),
            filter_law: FilterLaw::default(),
            bound_evaluation: BoundEvaluation::default(),
            least_violation: LeastViolation::GoldenSection,
            mode: SasMode::default(),
        }
    }

    /// The first choices of the fidelity study (`preset = "v2"`; docs/sas.md, "Fidelity study"):
    /// [`reconstruction_v1`](Self::reconstruction_v1) with s* moved out of the rounded minimum of a near
    /// miss, s* = s_sing − (δ + 2w) ([`StarDistance::WidthScaled`]), γ = 1.15 rad, and in eqs. 23–24
    /// a = 0.04 rad and θ̄0 = 0.08 rad (b, c and the activation law are the paper's). γ, a and θ̄0 were
    /// chosen by the dynamic SAS's success on the d = 0 lines only (the paper's tuning set); the fits of
    /// `wristpass tune` gave lower rates.
    pub fn fidelity_v2() -> Self {
        let mut c = Self::reconstruction_v1();
        c.detector.star_distance = StarDistance::WidthScaled { factor: 2.0 };
        c.gamma = 1.15;
        c.theta_law.a = 0.04;
        c.theta_law.theta0 = 0.08;
        c.least_violation = LeastViolation::Exact;
        c
    }

    /// `preset = "v3"` (docs/sas.md, "Fidelity study", near misses; the default before v4):
    /// [`fidelity_v2`](Self::fidelity_v2) with s* = s_sing − (δ + 4w) and the window's end anchored at the
    /// fixed-δ star ([`WindowEnd::Singular`]): s_d = s_sing − δ + d_a. Both act on near misses only (w > 0);
    /// on crossings, the paper's tuning set, v3 is v2. So the coefficients stay those chosen on the d = 0
    /// lines, and the two near-miss choices could only be measured on the offsets d > 0.
    ///
    /// On a segment that ends at rest, the window also ends in time for the return ([`RestEnd::CutWindow`],
    /// added after v3's campaign: the campaign's lines run at constant speed and never end at rest, so its
    /// records are unchanged; programs that stop differ).
    pub fn fidelity_v3() -> Self {
        let mut c = Self::fidelity_v2();
        c.detector.star_distance = StarDistance::WidthScaled { factor: 4.0 };
        c.window.end = WindowEnd::Singular;
        c.rest_end = RestEnd::CutWindow;
        c
    }

    /// `preset = "v4"` (docs/sas.md, "Fidelity study", third round; the default before v5):
    /// [`fidelity_v3`](Self::fidelity_v3) with the deviation of a transient bounded by the maximum deviation
    /// instead of the plan's θ ([`DeviationCap::MaxDeviation`]): a filter that cannot brake in time
    /// overshoots θ within the joint bounds instead of being stopped at θ beyond them. It raises the d = 0
    /// lines (the tuning set) as well as the others; no coefficient changes.
    pub fn fidelity_v4() -> Self {
        let mut c = Self::fidelity_v3();
        c.deviation_cap = DeviationCap::MaxDeviation;
        c
    }

    /// `preset = "v5"` (docs/sas.md, "Fourth round"; the default before v6): [`fidelity_v4`](Self::fidelity_v4) with
    /// two choices that act on near misses: the sign of γ by the tilted path's clearance
    /// ([`GammaSign::Clearance`]), and no plan where the nominal path stays within 0.9 of every joint bound
    /// ([`Activation::WhenNeeded`]). They were chosen on the d = 1 and 10 mm lines (the need test's margin
    /// on every offset), and the sign rule was checked on the held-out d = 2 and 5 mm ones; no coefficient
    /// changes. On the d = 0 lines, the paper's tuning set, they are neutral (a few lines per cell either
    /// way), so, like v3's near-miss choices, the paper's procedure alone could not have selected them.
    pub fn near_miss_v5() -> Self {
        let mut c = Self::fidelity_v4();
        c.gamma_sign = GammaSign::Clearance;
        c.activation = Activation::WhenNeeded { margin: 0.9 };
        c
    }

    /// The default (`preset = "v6"`; docs/sas.md, "Fifth round"): [`near_miss_v5`](Self::near_miss_v5) with
    /// no plan for a |q5| minimum narrower than one sample's travel whose window would open before the
    /// segment starts ([`ClippedWindow::SkipNarrow`]): the continuity IK steps over it as over a crossing.
    /// Its threshold, w < v·T, is the sample grid's, not a fitted value; it raises every cell of the
    /// campaign, the d = 0 lines (the paper's tuning set) included.
    pub fn clipped_v6() -> Self {
        let mut c = Self::near_miss_v5();
        c.clipped_window = ClippedWindow::SkipNarrow;
        c
    }

    /// The preset called `name` (one of [`PRESETS`]), or `None`.
    pub fn preset(name: &str) -> Option<Self> {
        match name {
            "v1" => Some(Self::reconstruction_v1()),
            "v2" => Some(Self::fidelity_v2()),
            "v3" => Some(Self::fidelity_v3()),
            "v4" => Some(Self::fidelity_v4()),
            "v5" => Some(Self::near_miss_v5()),
            "v6" => Some(Self::clipped_v6()),
            _ => None,
        }
    }
}

/// A configuration or bound that cannot be used, naming the field and value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConfigError {
    /// Not a finite number.
    NonFinite {
        /// Field, e.g. `"theta_law.b"`.
        field: &'static str,
        /// Value given.
        value: f64,
    },
    /// Outside its valid range.
    OutOfRange {
        /// Field.
        field: &'static str,
        /// Value given.
        value: f64,
        /// The valid range, in words.
        expected: &'static str,
    },
    /// A joint's lower bound is not below its upper bound (velocity or acceleration).
    InconsistentBounds {
        /// `"joint_velocity"` or `"joint_acceleration"`.
        field: &'static str,
        /// Joint, 1..=6.
        joint: usize,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NonFinite { field, value } => write!(f, "`{field}` must be finite, got {}", Shown(value)),
            Self::OutOfRange { field, value, expected } => {
                write!(f, "`{field}` must be {expected}, got {}", Shown(value))
            }
            Self::InconsistentBounds { field, joint, lower, upper } => {
                write!(
                    f,
                    "`{field}` of joint {joint}: lower bound {} must be < 0 < upper bound {}",
                    Shown(lower),
                    Shown(upper)
                )
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ConfigError {}

fn finite(field: &'static str, value: f64) -> Result<f64, ConfigError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ConfigError::NonFinite { field, value })
    }
}

fn range(field: &'static str, value: f64, ok: bool, expected: &'static str) -> Result<(), ConfigError> {
    finite(field, value)?;
    if ok {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange { field, value, expected })
    }
}

impl SasConfig {
    /// Checks every field.
    ///
    /// # Errors
    /// [`ConfigError`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let c = self;
        // From 1 µs: the filter works with T² (a subnormal square would be refused later, misnamed).
        range("sample_time", c.sample_time, (1e-6..=1.0).contains(&c.sample_time), "in [1e-6, 1] s")?;
        // Lower ends here and below: physical minimums, below which the SAS silently never acts (a
        // max_deviation of 1e-300 rad, a window of 1e-300 d_a) or its laws overflow (a reference speed of
        // 1e-300 m/s scales θ and d̄ by 1e300).
        range("max_deviation", c.max_deviation, (1e-4..=1.5).contains(&c.max_deviation), "in [1e-4, 1.5] rad")?;
        if let Activation::WhenNeeded { margin } = c.activation {
            range("activation.margin", margin, margin > 0.0 && margin <= 1.0, "in (0, 1]")?;
        }
        let t = &c.theta_law;
        range("theta_law.a", t.a, t.a >= 0.0, ">= 0 rad")?;
        range("theta_law.b", t.b, t.b >= 0.0, ">= 0")?;
        range("theta_law.c", t.c, t.c > 0.0, "> 0 rad/m")?;
        range("theta_law.theta0", t.theta0, t.theta0 >= 0.0, ">= 0 rad")?;
        range(
            "theta_law.reference_speed",
            t.reference_speed,
            (1e-4..=10.0).contains(&t.reference_speed),
            "in [1e-4, 10] m/s",
        )?;
        let a = &c.activation_law;
        range("activation_law.k", a.k, a.k >= 0.0, ">= 0")?;
        finite("activation_law.d0", a.d0)?;
        finite("activation_law.d1", a.d1)?;
        range("activation_law.q_bar", a.q_bar, a.q_bar < 0.0, "< 0 rad/m")?;
        range(
            "activation_law.reference_speed",
            a.reference_speed,
            (1e-4..=10.0).contains(&a.reference_speed),
            "in [1e-4, 10] m/s",
        )?;
        let w = &c.window;
        range("window.lead", w.lead, (1e-3..=10.0).contains(&w.lead), "in [1e-3, 10]")?;
        range("window.trail", w.trail, (1e-3..=10.0).contains(&w.trail), "in [1e-3, 10]")?;
        finite("gamma", c.gamma)?;
        range("margin", c.margin, c.margin > 0.0 && c.margin <= 1.0, "in (0, 1]")?;
        range("discrete_margin", c.discrete_margin, c.discrete_margin > 0.0 && c.discrete_margin <= 1.0, "in (0, 1]")?;
        let d = &c.detector;
        range("detector.step", d.step, (1e-6..=0.1).contains(&d.step), "in [1e-6, 0.1] m")?;
        range("detector.threshold", d.threshold, d.threshold > 0.0 && d.threshold < 1.5, "in (0, 1.5) rad")?;
        // δ = 0 puts s* on the singular point, where the axis is undefined (docs/sas.md, detector step 4).
        range("detector.delta", d.delta, (1e-4..=0.5).contains(&d.delta), "in [1e-4, 0.5] m")?;
        match d.star_distance {
            StarDistance::Fixed => {}
            StarDistance::SpeedScaled { reference_speed } => range(
                "detector.star_distance.reference_speed",
                reference_speed,
                (1e-4..=10.0).contains(&reference_speed),
                "in [1e-4, 10] m/s",
            )?,
            StarDistance::WidthScaled { factor } => {
                range("detector.star_distance.factor", factor, (0.0..=100.0).contains(&factor), "in [0, 100]")?
            }
        }
        if let Some(m) = d.max_star_distance {
            range("detector.max_star_distance", m, m >= d.delta && m <= 1.0, "in [detector.delta, 1] m")?;
        }
        range(
            "detector.slope_step",
            d.slope_step,
            d.slope_step > 0.0 && d.slope_step < d.step,
            "in (0, detector.step) m",
        )?;
        range(
            "detector.refine_tolerance",
            d.refine_tolerance,
            d.refine_tolerance > 0.0 && d.refine_tolerance < d.step,
            "in (0, detector.step) m",
        )?;
        Ok(())
    }
}

/// Joint velocity and acceleration bounds q̇⁻ ≤ q̇ ≤ q̇⁺, q̈⁻ ≤ q̈ ≤ q̈⁺ (paper eqs. 18–19), rad/s and rad/s².
/// Lower bounds must be negative and upper bounds positive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointBounds {
    /// q̇⁻ (rad/s).
    pub velocity_min: [f64; 6],
    /// q̇⁺ (rad/s).
    pub velocity_max: [f64; 6],
    /// q̈⁻ (rad/s²).
    pub acceleration_min: [f64; 6],
    /// q̈⁺ (rad/s²).
    pub acceleration_max: [f64; 6],
}

impl JointBounds {
    /// `|q̇ᵢ| ≤ velocity`, `|q̈ᵢ| ≤ acceleration` for every joint. Paper: 10 rad/s, 25 rad/s².
    pub fn symmetric(velocity: f64, acceleration: f64) -> Self {
        Self::per_joint([velocity; 6], [acceleration; 6])
    }

    /// Symmetric per-joint bounds.
    pub fn per_joint(velocity: [f64; 6], acceleration: [f64; 6]) -> Self {
        Self {
            velocity_min: velocity.map(|v| -v),
            velocity_max: velocity,
            acceleration_min: acceleration.map(|a| -a),
            acceleration_max: acceleration,
        }
    }

    /// Checks that every bound is finite, lower < 0 < upper.
    ///
    /// # Errors
    /// [`ConfigError::NonFinite`] or [`ConfigError::InconsistentBounds`].
    pub fn validate(&self) -> Result<(), ConfigError> {
        for i in 0..6 {
            for (field, lo, hi) in [
                ("joint_velocity", self.velocity_min[i], self.velocity_max[i]),
                ("joint_acceleration", self.acceleration_min[i], self.acceleration_max[i]),
            ] {
                finite(field, lo)?;
                finite(field, hi)?;
                if !(lo < 0.0 && hi > 0.0) {
                    return Err(ConfigError::InconsistentBounds { field, joint: i + 1, lower: lo, upper: hi });
                }
            }
        }
        Ok(())
    }
}
