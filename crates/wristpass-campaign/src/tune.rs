//! The tuning procedure of `docs/campaign.md` (paper Sec. IV, Figs. 7–8): θ̄ per crossing line by static
//! constant-θ runs, the γ sweep, the fit of (a, b, c, θ̄0), the minimum activation distance per line by
//! bisection with [`Sas::override_plan`], and the fit of (k, d0, d1, q̄).
//!
//! Fits (our choices, the paper only shows the result):
//! * θ law: `min(a + b·x, θ_max)` with `c = (θ_max − a)/b`, fitted as the τ-quantile regression of θ̄ on
//!   x = |q5′(s*)| (pinball loss, grid search), τ = 0.91 by default — the paper's line bounds 91.0 % of its
//!   points. θ̄0 is the τ-quantile fit of the eq. 24-scaled line to the θ̄ cloud at the low speed.
//! * activation law: `d_a = d̄ + k/(x − q̄)`, τ-quantile fit at the reference speed (for fixed k, q̄ the best
//!   d̄ is the τ-quantile of the residuals; (k, q̄) on a grid). The split d̄(v) = d0 + d1·v/v_ref with
//!   d0 + d1 = d̄(v_ref): the per-speed τ-quantile d̄(v) (k, q̄ fixed), then least squares for d1 under the
//!   constraint, with d1 capped so that d̄(v) ≥ 0 at every tuned speed (positive windows). (Maximising the count of points below the curves over all speeds, the protocol's words,
//!   is degenerate — it always prefers d1 → 0, the longest windows at low speed — so the counts are
//!   reported instead.)

use std::time::Instant;
use wristpass::math::Shown;

use rayon::prelude::*;
use serde::Serialize;
use wristpass::kinematics::Robot;
use wristpass::sas::detector::{self, Singularity};
use wristpass::sas::orientation_modifier::{plan, rotation_axis_with, window};
use wristpass::sas::{ActivationLaw, JointBounds, LookaheadConfig, Sas, SasConfig, ThetaLaw};

use crate::campaign::{build_lines, pool, CampaignConfig, Progress, MAX_SPEED, MIN_SPEED};
use crate::judge::Judge;
use crate::run::{simulate, static_run, RunnerConfig};
use crate::testset::{subsample, TestLine, TestSetConfig};

/// Settings of the tuning.
#[derive(Clone, Debug)]
pub struct TuneConfig {
    /// The robot.
    pub robot: Robot,
    /// Joint bounds. Paper: ±10 rad/s, ±25 rad/s².
    pub bounds: JointBounds,
    /// SAS settings (detector, margins, filter; the laws being tuned are replaced).
    pub sas: SasConfig,
    /// The test set (d = 0 lines are used).
    pub testset: TestSetConfig,
    /// Poses (1-based; empty: all).
    pub poses: Vec<usize>,
    /// At most this many lines (deterministic stride subsample).
    pub limit_lines: Option<usize>,
    /// The reference speed of the fits (m/s). Paper: 0.4.
    pub reference_speed: f64,
    /// The low speed of the θ̄0 fit and of the second Fig. 7 statistic (m/s). Paper: 0.1.
    pub low_speed: f64,
    /// Speeds of the activation-distance tuning (m/s). Paper: 0.1, 0.2, 0.3, 0.4.
    pub activation_speeds: Vec<f64>,
    /// γ values of the sweep (rad).
    pub gammas: Vec<f64>,
    /// θ step of the static search (rad). Protocol: 0.005.
    pub theta_step: f64,
    /// Largest θ of the static search (rad). Brief: 0.5.
    pub theta_max: f64,
    /// Quantile τ of the fits. Default 0.91.
    pub quantile: f64,
    /// Largest d_a of the bisection (m). Default 0.29 (the half-length).
    pub activation_max: f64,
    /// Resolution of the d_a bisection (m). Default 1 mm.
    pub activation_tolerance: f64,
    /// γ of the activation-distance tuning (rad); None: the γ chosen by the static sweep (the protocol's
    /// literal step 3). Default: the default SAS's γ (the static sweep prefers π/2, with which the dynamic
    /// SAS is mostly infeasible).
    pub activation_gamma: Option<f64>,
    /// Worker threads (0: one per core).
    pub threads: usize,
}

impl TuneConfig {
    /// The protocol's settings for `robot`.
    pub fn paper(robot: Robot) -> Self {
        Self {
            robot,
            bounds: JointBounds::symmetric(10.0, 25.0),
            sas: SasConfig::default(),
            testset: TestSetConfig::default(),
            poses: Vec::new(),
            limit_lines: None,
            reference_speed: 0.4,
            low_speed: 0.1,
            activation_speeds: vec![0.1, 0.2, 0.3, 0.4],
            gammas: vec![0.5, 0.85, 1.2, std::f64::consts::FRAC_PI_2],
            theta_step: 0.005,
            theta_max: 0.5,
            quantile: 0.91,
            activation_max: 0.29,
            activation_tolerance: 1e-3,
            activation_gamma: Some(SasConfig::default().gamma),
            threads: 0,
        }
    }

    /// Checks the settings.
    ///
    /// # Errors
    /// A message naming the bad setting.
    pub fn validate(&self) -> Result<(), String> {
        self.testset.validate()?;
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{name}: must be > 0, got {}", Shown(v)))
            }
        };
        let speed = |name: &str, v: f64| {
            if v.is_finite() && (MIN_SPEED..=MAX_SPEED).contains(&v) {
                Ok(())
            } else {
                Err(format!("{name}: {} m/s must lie in [{MIN_SPEED}, {MAX_SPEED}] m/s", Shown(v)))
            }
        };
        speed("reference_speed", self.reference_speed)?;
        speed("low_speed", self.low_speed)?;
        pos("theta_step", self.theta_step)?;
        if self.theta_step < 1e-4 {
            return Err(format!("theta_step: {} rad is below the smallest step 1e-4 rad", self.theta_step));
        }
        if self.activation_tolerance < 1e-5 {
            return Err(format!("activation_tolerance: {} m is below 1e-5 m", self.activation_tolerance));
        }
        pos("theta_max", self.theta_max)?;
        pos("activation_max", self.activation_max)?;
        pos("activation_tolerance", self.activation_tolerance)?;
        for v in &self.activation_speeds {
            speed("activation_speeds", *v)?;
        }
        if self.gammas.is_empty() {
            return Err("gammas: at least one value is needed".into());
        }
        if let Some(g) = self.gammas.iter().find(|g| !g.is_finite()) {
            return Err(format!("gammas: {g} is not finite"));
        }
        if !(self.quantile > 0.0 && self.quantile < 1.0) {
            return Err(format!("quantile: must lie in (0, 1), got {}", self.quantile));
        }
        if self.theta_step > self.theta_max {
            return Err(format!("theta_step {} exceeds theta_max {}", self.theta_step, self.theta_max));
        }
        let n = self.testset.pose_count();
        if let Some(p) = self.poses.iter().find(|p| **p == 0 || **p > n) {
            return Err(format!("poses: {p} is not a pose index in 1..={n}"));
        }
        if self.limit_lines == Some(0) {
            return Err("limit_lines: must be >= 1".into());
        }
        if let Some(g) = self.activation_gamma.filter(|g| !g.is_finite()) {
            return Err(format!("activation_gamma: {g} is not finite"));
        }
        // Step 5 fits at the reference speed: without it there every fit is "too few points".
        if !self.activation_speeds.contains(&self.reference_speed) {
            return Err(format!(
                "activation_speeds: must include the reference speed {} m/s (the activation law is fitted there)",
                Shown(self.reference_speed)
            ));
        }
        // A repeated value would run its lines twice and weigh them twice in the quantile fits.
        let repeated = |v: &[f64]| v.iter().enumerate().find(|(i, x)| v[..*i].contains(x)).map(|(_, x)| *x);
        if let Some(v) = repeated(&self.activation_speeds) {
            return Err(format!("activation_speeds: {} m/s is given twice", Shown(v)));
        }
        if let Some(g) = repeated(&self.gammas) {
            return Err(format!("gammas: {} is given twice", Shown(g)));
        }
        if let Some(p) = self.poses.iter().enumerate().find(|(i, p)| self.poses[..*i].contains(p)).map(|(_, p)| p) {
            return Err(format!("poses: pose {p} is given twice"));
        }
        if self.testset.sample_time != self.sas.sample_time {
            return Err(format!(
                "sample_time: the test set's {} s differs from the SAS's {} s",
                Shown(self.testset.sample_time),
                Shown(self.sas.sample_time)
            ));
        }
        self.sas.validate().map_err(|e| format!("SAS settings: {e}"))
    }
}

/// One point of the Fig. 7 cloud.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ThetaPoint {
    /// Line id.
    pub id: String,
    /// Pose (1-based).
    pub pose: usize,
    /// Direction index.
    pub direction: usize,
    /// |q5′(s*)| at the reference speed's detection (rad/m).
    pub q5_slope: f64,
    /// θ̄ per γ of the sweep at the reference speed (None: infeasible up to θ_max).
    pub theta_bar: Vec<Option<f64>>,
    /// θ̄ at the low speed with the chosen γ.
    pub theta_bar_low: Option<f64>,
}

/// One point of the Fig. 8 cloud.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ActivationPoint {
    /// Line id.
    pub id: String,
    /// Speed (m/s).
    pub speed: f64,
    /// |q5′(s*)| (rad/m).
    pub q5_slope: f64,
    /// θ used (fitted eqs. 23–24) (rad).
    pub theta: f64,
    /// The smallest feasible d_a (m) (None: infeasible at `activation_max`).
    pub activation_min: Option<f64>,
}

/// Fraction of points below a curve.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Below {
    /// Speed (m/s).
    pub speed: f64,
    /// Points (feasible ones; the infeasible ones count as above).
    pub points: usize,
    /// Infeasible points (counted as above).
    pub infeasible: usize,
    /// Percentage of all points below the fitted curve (infeasible points count as above).
    pub fitted_percent: f64,
    /// Percentage of all points below the paper's curve.
    pub paper_percent: f64,
    /// Percentage of the feasible points below the fitted curve.
    pub fitted_percent_of_feasible: f64,
    /// Percentage of the feasible points below the paper's curve.
    pub paper_percent_of_feasible: f64,
}

/// The tuning's result.
#[derive(Clone, Debug, Serialize)]
pub struct TuneResult {
    /// Robot name.
    pub robot: String,
    /// Crossing lines used (with a detected singularity).
    pub lines: usize,
    /// d = 0 lines inside the workspace (before any limit).
    pub workspace_count: usize,
    /// γ values of the sweep.
    pub gammas: Vec<f64>,
    /// Mean θ̄ per γ (infeasible lines counted as θ_max).
    pub mean_theta_bar: Vec<f64>,
    /// Infeasible lines per γ.
    pub infeasible_per_gamma: Vec<usize>,
    /// The chosen γ (minimum mean θ̄).
    pub gamma: f64,
    /// γ used for the activation-distance tuning.
    pub activation_gamma: f64,
    /// True when too few points (< [`MIN_FIT_POINTS`]) made a fit impossible and the paper's law was kept.
    pub theta_law_is_paper: bool,
    /// As `theta_law_is_paper`, for the activation law.
    pub activation_law_is_paper: bool,
    /// Fitted θ law (eqs. 23–24).
    #[serde(serialize_with = "ser_theta_law")]
    pub theta_law: ThetaLaw,
    /// Fitted activation law (eqs. 25–26).
    #[serde(serialize_with = "ser_activation_law")]
    pub activation_law: ActivationLaw,
    /// d̄(v) per activation speed (per-speed quantile).
    pub d_bar_per_speed: Vec<(f64, f64)>,
    /// Fig. 7 statistics: reference speed, then low speed.
    pub theta_below: Vec<Below>,
    /// Fig. 8 statistics per speed.
    pub activation_below: Vec<Below>,
    /// The Fig. 7 cloud.
    pub theta_points: Vec<ThetaPoint>,
    /// The Fig. 8 cloud.
    pub activation_points: Vec<ActivationPoint>,
    /// Wall time (s).
    pub seconds: f64,
}

fn ser_theta_law<S: serde::Serializer>(t: &ThetaLaw, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeStruct;
    let mut st = s.serialize_struct("ThetaLaw", 5)?;
    st.serialize_field("a", &t.a)?;
    st.serialize_field("b", &t.b)?;
    st.serialize_field("c", &t.c)?;
    st.serialize_field("theta0", &t.theta0)?;
    st.serialize_field("reference_speed", &t.reference_speed)?;
    st.end()
}

fn ser_activation_law<S: serde::Serializer>(a: &ActivationLaw, s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeStruct;
    let mut st = s.serialize_struct("ActivationLaw", 5)?;
    st.serialize_field("k", &a.k)?;
    st.serialize_field("d0", &a.d0)?;
    st.serialize_field("d1", &a.d1)?;
    st.serialize_field("q_bar", &a.q_bar)?;
    st.serialize_field("reference_speed", &a.reference_speed)?;
    st.end()
}

/// Fewest points a fit needs; with fewer the paper's law is kept (and flagged).
pub const MIN_FIT_POINTS: usize = 5;

struct Crossing {
    line: TestLine,
    singularity: Singularity,
}

fn static_feasible(
    cfg: &TuneConfig,
    line: &TestLine,
    speed: f64,
    gamma: f64,
    singularity: &Singularity,
) -> Option<f64> {
    let (_, program) = line.program(speed, cfg.sas.sample_time).ok()?;
    let axis = rotation_axis_with(&cfg.robot, singularity, gamma, cfg.sas.axis);
    let steps = (cfg.theta_max / cfg.theta_step + 1e-9).floor() as usize;
    for i in 1..=steps {
        let theta = cfg.theta_step * i as f64;
        let judge = Judge::new(cfg.robot, cfg.bounds, cfg.sas.sample_time, theta);
        let judge = static_run(&cfg.robot, judge, &line.q_start, &program, &axis, theta, true);
        if judge.success() {
            return Some(theta);
        }
    }
    None
}

/// Detection of the first singular point of `line` at `speed`.
fn crossing(cfg: &TuneConfig, line: &TestLine, speed: f64) -> Option<Singularity> {
    let segment = line.segment(speed, cfg.sas.sample_time).ok()?;
    detector::detect(&cfg.robot, &segment, &line.q_start, &cfg.sas.detector).ok()?.get(0).copied()
}

/// Pinball (quantile) loss of residual `u`.
fn pinball(u: f64, tau: f64) -> f64 {
    if u >= 0.0 {
        tau * u
    } else {
        (tau - 1.0) * u
    }
}

/// The `tau`-quantile of `v` (nearest rank), NaN when empty.
pub fn quantile(v: &mut [f64], tau: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let i = ((tau * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    v[i]
}

/// Fits `min(a + b·x, cap)` to `(x, y)` by τ-quantile regression (grid search, then a refinement).
/// Returns (a, b).
pub fn fit_theta_line(points: &[(f64, f64)], tau: f64, cap: f64) -> (f64, f64) {
    let loss = |a: f64, b: f64| -> f64 { points.iter().map(|(x, y)| pinball(y - (a + b * x).min(cap), tau)).sum() };
    let (mut best, mut ba, mut bb) = (f64::INFINITY, 0.0, 0.0);
    let (mut a_lo, mut a_hi, mut b_lo, mut b_hi) = (0.0, cap, 0.0, 1.0);
    for _ in 0..4 {
        let n = 60;
        for i in 0..=n {
            let a = a_lo + (a_hi - a_lo) * f64::from(i) / f64::from(n);
            for j in 0..=n {
                let b = b_lo + (b_hi - b_lo) * f64::from(j) / f64::from(n);
                let l = loss(a, b);
                if l < best {
                    (best, ba, bb) = (l, a, b);
                }
            }
        }
        let (da, db) = ((a_hi - a_lo) / 10.0, (b_hi - b_lo) / 10.0);
        (a_lo, a_hi, b_lo, b_hi) = ((ba - da).max(0.0), (ba + da).min(cap), (bb - db).max(0.0), bb + db);
    }
    (ba, bb)
}

/// Fits θ̄0 so that `θ0 + (line(x) − θ0)·v/v_ref` is the τ-quantile regression of the low-speed cloud.
pub fn fit_theta0(points: &[(f64, f64)], law: &ThetaLaw, speed: f64, tau: f64, cap: f64) -> f64 {
    let loss = |t0: f64| -> f64 {
        let l = ThetaLaw { theta0: t0, ..*law };
        points.iter().map(|(x, y)| pinball(y - l.theta(*x, speed).min(cap), tau)).sum()
    };
    let (mut best, mut bt) = (f64::INFINITY, 0.0);
    let n = 1800;
    for i in 0..=n {
        let t0 = cap * f64::from(i) / f64::from(n);
        let l = loss(t0);
        if l < best {
            (best, bt) = (l, t0);
        }
    }
    bt
}

/// Fits `d̄ + k/(x − q̄)` by τ-quantile regression: (k, q̄) on a grid, d̄ the τ-quantile of the residuals.
/// Returns (k, d̄, q̄).
pub fn fit_hyperbola(points: &[(f64, f64)], tau: f64) -> (f64, f64, f64) {
    let eval = |k: f64, qb: f64| -> (f64, f64) {
        let mut res: Vec<f64> = points.iter().map(|(x, y)| y - k / (x - qb)).collect();
        let d = quantile(&mut res, tau);
        let l = points.iter().map(|(x, y)| pinball(y - d - k / (x - qb), tau)).sum();
        (l, d)
    };
    let (mut best, mut bk, mut bd, mut bq) = (f64::INFINITY, 0.0, 0.0, -1.0);
    let (mut k_lo, mut k_hi, mut q_lo, mut q_hi) = (0.0, 0.6, -4.0, -0.02);
    for _ in 0..3 {
        let n = 40;
        for i in 0..=n {
            let k = k_lo + (k_hi - k_lo) * f64::from(i) / f64::from(n);
            for j in 0..=n {
                let qb = q_lo + (q_hi - q_lo) * f64::from(j) / f64::from(n);
                let (l, d) = eval(k, qb);
                if l < best {
                    (best, bk, bd, bq) = (l, k, d, qb);
                }
            }
        }
        let (dk, dq) = ((k_hi - k_lo) / 8.0, (q_hi - q_lo) / 8.0);
        (k_lo, k_hi, q_lo, q_hi) = ((bk - dk).max(0.0), bk + dk, bq - dq, (bq + dq).min(-1e-3));
    }
    (bk, bd, bq)
}

/// d1 of d̄(v) = d̄_ref + d1·(v/v_ref − 1) (eq. 26 with d0 = d̄_ref − d1): the least-squares slope through
/// the per-speed d̄ `per_speed` (speed, d̄), capped so that d̄ stays ≥ 0 at every speed of `speeds` (so that
/// the windows stay positive for large |q5′|): below v_ref a large d1, above it a negative one, would take
/// it under 0.
pub fn fit_d1(d_bar_ref: f64, per_speed: &[(f64, f64)], v_ref: f64, speeds: &[f64]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (v, d) in per_speed {
        let u = v / v_ref - 1.0;
        num += (d - d_bar_ref) * u;
        den += u * u;
    }
    let mut d1 = if den > 0.0 { num / den } else { 0.0 };
    let v_min = speeds.iter().copied().fold(v_ref, f64::min);
    let v_max = speeds.iter().copied().fold(v_ref, f64::max);
    if d_bar_ref > 0.0 && v_min < v_ref {
        d1 = d1.min(d_bar_ref / (1.0 - v_min / v_ref));
    }
    if d_bar_ref > 0.0 && v_max > v_ref {
        d1 = d1.max(-d_bar_ref / (v_max / v_ref - 1.0));
    }
    d1
}

fn percent(n: usize, total: usize) -> f64 {
    if total == 0 {
        0.0
    } else {
        100.0 * n as f64 / total as f64
    }
}

/// The smallest feasible d_a of `line` at `speed` by bisection, with θ from `config`'s θ law and γ
/// (feasibility is assumed monotone in d_a between the bracketing values; it is not always).
fn activation_min(
    cfg: &TuneConfig,
    sas: &Sas,
    config: &SasConfig,
    line: &TestLine,
    speed: f64,
) -> Option<(f64, f64, Option<f64>)> {
    let (segment, program) = line.program(speed, config.sample_time).ok()?;
    let mut base = sas.clone();
    base.reset(&line.q_start).ok()?;
    let prediction = base.begin_segment(&segment).ok()?;
    let singularity = *prediction.detection.get(0)?;
    let mut paper_plan = plan(&cfg.robot, &singularity, config, config.gamma, 1.0, 1.0);
    // The tilt the SAS itself runs on this point: γ signed by the preset's rule (`SasConfig::gamma_sign`),
    // which `plan` alone does not apply. A point the SAS left unplanned keeps the unsigned γ.
    if let Some(own) = base.current_plans().iter().find(|p| p.s_star == singularity.s_star) {
        paper_plan.axis_tool = own.axis_tool;
    }
    let feasible = |d: f64| -> bool {
        let mut p = paper_plan;
        // The window of `d` as the SAS places it (eq. 25 with the preset's lead, trail and end anchor).
        p.activation_distance = d;
        (p.s_activate, p.s_deactivate, p.clipped) = window(&singularity, config, d);
        let mut sim = base.clone();
        if !sim.override_first_point_plan(p) {
            return false;
        }
        let mut judge = Judge::new(cfg.robot, cfg.bounds, config.sample_time, config.max_deviation);
        let mut k = 0;
        simulate(&mut sim, &program, &mut k, &mut judge, None, true);
        judge.success()
    };
    // Start from the law's own d_a (eq. 25 with the configured coefficients) and decrease it by bisection
    // until feasibility is lost; when the law's d_a is infeasible, step up (by 5 % of the maximum) to the
    // first feasible d_a and bisect below it.
    let start = paper_plan.activation_distance.clamp(cfg.activation_tolerance, cfg.activation_max);
    let (mut lo, mut hi) = (0.0, start);
    if !feasible(start) {
        let step = 0.05 * cfg.activation_max;
        let mut d = start;
        loop {
            lo = d;
            if d >= cfg.activation_max {
                return Some((singularity.q5_slope, paper_plan.theta, None));
            }
            d = (d + step).min(cfg.activation_max);
            if feasible(d) {
                hi = d;
                break;
            }
        }
    }
    while hi - lo > cfg.activation_tolerance {
        let mid = 0.5 * (lo + hi);
        if feasible(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some((singularity.q5_slope, paper_plan.theta, Some(hi)))
}

/// Runs the tuning.
///
/// # Errors
/// A message naming the bad setting, or saying that no crossing line is inside the workspace.
pub fn run_tune(cfg: &TuneConfig, robot_name: &str, progress: &dyn Progress) -> Result<TuneResult, String> {
    cfg.validate()?;
    let t0 = Instant::now();
    let pool = pool(cfg.threads)?;
    let mut campaign = CampaignConfig::paper(cfg.robot, Vec::new());
    campaign.testset = cfg.testset.clone();
    campaign.offsets_mm = vec![0.0];
    campaign.poses = cfg.poses.clone();
    campaign.runner = RunnerConfig { bounds: cfg.bounds, sas: cfg.sas, ..campaign.runner };
    progress.start("test set", 1);
    let (lines, counts) = pool.install(|| build_lines(&campaign));
    progress.inc(1);
    progress.finish();
    let all = lines.into_iter().next().unwrap_or_default();
    let workspace_count = counts.first().map_or(0, |c| c.inside);
    let chosen = subsample(&all, cfg.limit_lines);
    let v_ref = cfg.reference_speed;

    // 1. Crossing lines and θ̄ per γ at the reference speed.
    progress.start("theta sweep", chosen.len() as u64);
    let swept: Vec<Option<(Crossing, Vec<Option<f64>>)>> = pool.install(|| {
        chosen
            .par_iter()
            .with_max_len(4)
            .map(|line| {
                let r = crossing(cfg, line, v_ref).map(|s| {
                    let tb = cfg.gammas.iter().map(|g| static_feasible(cfg, line, v_ref, *g, &s)).collect();
                    (Crossing { line: *line, singularity: s }, tb)
                });
                progress.inc(1);
                r
            })
            .collect()
    });
    progress.finish();
    let swept: Vec<(Crossing, Vec<Option<f64>>)> = swept.into_iter().flatten().collect();
    if swept.is_empty() {
        return Err(format!(
            "robot {robot_name}: no crossing line inside the workspace ({workspace_count} d = 0 lines inside; try --half-length or --poses)"
        ));
    }
    let mut mean_theta_bar = Vec::new();
    let mut infeasible_per_gamma = Vec::new();
    for gi in 0..cfg.gammas.len() {
        let vals: Vec<f64> = swept.iter().map(|(_, tb)| tb[gi].unwrap_or(cfg.theta_max)).collect();
        mean_theta_bar.push(vals.iter().sum::<f64>() / vals.len() as f64);
        infeasible_per_gamma.push(swept.iter().filter(|(_, tb)| tb[gi].is_none()).count());
    }
    let gi = (0..cfg.gammas.len()).min_by(|a, b| mean_theta_bar[*a].total_cmp(&mean_theta_bar[*b])).unwrap_or(0);
    let gamma = cfg.gammas[gi];

    // 2. θ̄ at the low speed with the chosen γ.
    progress.start("theta at low speed", swept.len() as u64);
    let low: Vec<Option<f64>> = pool.install(|| {
        swept
            .par_iter()
            .with_max_len(4)
            .map(|(c, _)| {
                let r = static_feasible(cfg, &c.line, cfg.low_speed, gamma, &c.singularity);
                progress.inc(1);
                r
            })
            .collect()
    });
    progress.finish();

    // 3. Fit of (a, b, c) and θ̄0.
    let cap = cfg.sas.max_deviation;
    let cloud: Vec<(f64, f64)> =
        swept.iter().filter_map(|(c, tb)| tb[gi].map(|t| (c.singularity.q5_slope, t))).collect();
    let low_cloud: Vec<(f64, f64)> =
        swept.iter().zip(&low).filter_map(|((c, _), t)| t.map(|t| (c.singularity.q5_slope, t))).collect();
    let theta_law_is_paper = cloud.len() < MIN_FIT_POINTS || low_cloud.len() < MIN_FIT_POINTS;
    let theta_law = if theta_law_is_paper {
        ThetaLaw { reference_speed: v_ref, ..ThetaLaw::default() }
    } else {
        let (a, b) = fit_theta_line(&cloud, cfg.quantile, cap);
        let c = if b > 1e-9 { ((cap - a) / b).max(1e-6) } else { 1e6 };
        let mut law = ThetaLaw { a, b, c, theta0: 0.0, reference_speed: v_ref };
        law.theta0 = fit_theta0(&low_cloud, &law, cfg.low_speed, cfg.quantile, cap);
        law
    };
    let paper_theta = ThetaLaw::default();
    let below_theta = |speed: f64, pts: &[(f64, Option<f64>)]| -> Below {
        let n = pts.len();
        let infeasible = pts.iter().filter(|(_, t)| t.is_none()).count();
        let count = |law: &ThetaLaw| {
            pts.iter().filter(|(x, t)| t.is_some_and(|t| t <= law.theta(*x, speed).min(cap) + 1e-12)).count()
        };
        let (fitted, theirs) = (count(&theta_law), count(&paper_theta));
        Below {
            speed,
            points: n - infeasible,
            infeasible,
            fitted_percent: percent(fitted, n),
            paper_percent: percent(theirs, n),
            fitted_percent_of_feasible: percent(fitted, n - infeasible),
            paper_percent_of_feasible: percent(theirs, n - infeasible),
        }
    };
    let ref_pts: Vec<(f64, Option<f64>)> = swept.iter().map(|(c, tb)| (c.singularity.q5_slope, tb[gi])).collect();
    let low_pts: Vec<(f64, Option<f64>)> =
        swept.iter().zip(&low).map(|((c, _), t)| (c.singularity.q5_slope, *t)).collect();
    let theta_below = vec![below_theta(v_ref, &ref_pts), below_theta(cfg.low_speed, &low_pts)];

    // 4. d_a,min per line and speed, with θ from the fitted law and the chosen γ.
    let activation_gamma = cfg.activation_gamma.unwrap_or(gamma);
    let tuned = SasConfig { theta_law, gamma: activation_gamma, ..cfg.sas };
    let sas = Sas::new(cfg.robot, cfg.bounds, tuned)
        .and_then(|s| s.with_lookahead(LookaheadConfig { enabled: false, ..LookaheadConfig::default() }))
        .map_err(|e| format!("SAS settings: {e}"))?;
    let jobs: Vec<(usize, f64)> =
        cfg.activation_speeds.iter().flat_map(|v| (0..swept.len()).map(move |i| (i, *v))).collect();
    progress.start("activation distance", jobs.len() as u64);
    let da: Vec<Option<ActivationPoint>> = pool.install(|| {
        jobs.par_iter()
            .with_max_len(4)
            .map(|(i, v)| {
                let line = &swept[*i].0.line;
                let r = activation_min(cfg, &sas, &tuned, line, *v).map(|(x, theta, d)| ActivationPoint {
                    id: line.id(),
                    speed: *v,
                    q5_slope: x,
                    theta,
                    activation_min: d,
                });
                progress.inc(1);
                r
            })
            .collect()
    });
    progress.finish();
    let activation_points: Vec<ActivationPoint> = da.into_iter().flatten().collect();

    // 5. Fit of (k, d̄, q̄) at the reference speed, then the split of d̄.
    let at = |v: f64| -> Vec<(f64, f64)> {
        activation_points
            .iter()
            .filter(|p| (p.speed - v).abs() < 1e-12)
            .filter_map(|p| p.activation_min.map(|d| (p.q5_slope, d)))
            .collect()
    };
    let activation_law_is_paper = at(v_ref).len() < MIN_FIT_POINTS;
    let (k, d_bar_ref, q_bar) = if activation_law_is_paper {
        let p = ActivationLaw::default();
        (p.k, p.d_bar(p.reference_speed), p.q_bar)
    } else {
        fit_hyperbola(&at(v_ref), cfg.quantile)
    };
    let mut d_bar_per_speed = Vec::new();
    for &v in &cfg.activation_speeds {
        let mut res: Vec<f64> = at(v).iter().map(|(x, y)| y - k / (x - q_bar)).collect();
        let d = if (v - v_ref).abs() < 1e-12 { d_bar_ref } else { quantile(&mut res, cfg.quantile) };
        if d.is_finite() {
            d_bar_per_speed.push((v, d));
        }
    }
    let activation_law = if activation_law_is_paper {
        ActivationLaw { reference_speed: v_ref, ..ActivationLaw::default() }
    } else {
        let d1 = fit_d1(d_bar_ref, &d_bar_per_speed, v_ref, &cfg.activation_speeds);
        ActivationLaw { k, d0: d_bar_ref - d1, d1, q_bar, reference_speed: v_ref }
    };
    let paper_activation = ActivationLaw::default();
    let activation_below = cfg
        .activation_speeds
        .iter()
        .map(|&v| {
            let pts: Vec<&ActivationPoint> = activation_points.iter().filter(|p| (p.speed - v).abs() < 1e-12).collect();
            let n = pts.len();
            let infeasible = pts.iter().filter(|p| p.activation_min.is_none()).count();
            let count = |law: &ActivationLaw| {
                pts.iter()
                    .filter(|p| p.activation_min.is_some_and(|d| d <= law.activation_distance(p.q5_slope, v) + 1e-12))
                    .count()
            };
            let (fitted, theirs) = (count(&activation_law), count(&paper_activation));
            Below {
                speed: v,
                points: n - infeasible,
                infeasible,
                fitted_percent: percent(fitted, n),
                paper_percent: percent(theirs, n),
                fitted_percent_of_feasible: percent(fitted, n - infeasible),
                paper_percent_of_feasible: percent(theirs, n - infeasible),
            }
        })
        .collect();

    let theta_points = swept
        .iter()
        .zip(&low)
        .map(|((c, tb), tl)| ThetaPoint {
            id: c.line.id(),
            pose: c.line.pose,
            direction: c.line.direction.index,
            q5_slope: c.singularity.q5_slope,
            theta_bar: tb.clone(),
            theta_bar_low: *tl,
        })
        .collect();
    Ok(TuneResult {
        robot: robot_name.to_string(),
        lines: swept.len(),
        workspace_count,
        gammas: cfg.gammas.clone(),
        mean_theta_bar,
        infeasible_per_gamma,
        gamma,
        activation_gamma,
        theta_law_is_paper,
        activation_law_is_paper,
        theta_law,
        activation_law,
        d_bar_per_speed,
        theta_below,
        activation_below,
        theta_points,
        activation_points,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// `coefficients.toml`: `[theta_law]` and `[activation_law]` tables (the run file's format), with the
/// tuning's context as comments.
pub fn coefficients_toml(r: &TuneResult) -> String {
    let t = &r.theta_law;
    let a = &r.activation_law;
    format!(
        "# Coefficients fitted by `wristpass tune` (paper Sec. IV, docs/campaign.md) for robot {robot}\n\
         # {lines} crossing lines; gamma = {gamma} rad (minimum mean theta_bar of the sweep); activation tuned at gamma = {ag} rad\n\
         # theta_law {tl}; activation_law {al}\n\
         # paper: a = 0.0147, b = 0.1033, c = 1.6, theta0 = 0.009; k = 0.1, d0 = -0.027, d1 = 0.147, q_bar = -0.8\n\
         \n\
         [theta_law]\n\
         a = {ta:?}\n\
         b = {tb:?}\n\
         c = {tc:?}\n\
         theta0 = {t0:?}\n\
         reference_speed = {tv:?}\n\
         \n\
         [activation_law]\n\
         k = {ak:?}\n\
         d0 = {ad0:?}\n\
         d1 = {ad1:?}\n\
         q_bar = {aq:?}\n\
         reference_speed = {av:?}\n",
        robot = r.robot,
        lines = r.lines,
        gamma = r.gamma,
        ag = r.activation_gamma,
        tl = if r.theta_law_is_paper { "NOT fitted (too few feasible points): the paper's" } else { "fitted" },
        al = if r.activation_law_is_paper { "NOT fitted (too few feasible points): the paper's" } else { "fitted" },
        ta = t.a,
        tb = t.b,
        tc = t.c,
        t0 = t.theta0,
        tv = t.reference_speed,
        ak = a.k,
        ad0 = a.d0,
        ad1 = a.d1,
        aq = a.q_bar,
        av = a.reference_speed,
    )
}
