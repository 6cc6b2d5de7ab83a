//! `wristpass campaign` (the paper's Section IV test campaign, Table II) and `wristpass tune` (the
//! coefficient tuning of the paper's Sec. IV, Figs. 7–8). See `docs/campaign.md`.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use wristpass::math::Shown;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use wristpass::kinematics::{presets, Robot};
use wristpass::sas::DEFAULT_PRESET;
use wristpass_campaign::campaign::{
    run_campaign_streaming, CampaignConfig, CampaignResult, Progress, MAX_SPEED, MIN_SPEED,
};
use wristpass_campaign::run::{CeilingConfig, Method, Record, DEFAULT_SPREAD_SAMPLES_PER_CYCLE};
use wristpass_campaign::tables::{self, paper};
use wristpass_campaign::tune::{coefficients_toml, run_tune, TuneConfig, TuneResult};

use crate::campaign_plots;
use crate::error::CliError;
use crate::outdir::{self, OutputDir, Outputs};
use crate::sas_flags::SasFlags;

/// Arguments of `wristpass campaign`.
/// `--search-order` names and the `LookaheadConfig::paper_first` each one sets (the parser's list and the
/// conversion of arguments built without the parser, e.g. by the Python binding).
const SEARCH_ORDERS: [(&str, bool); 2] = [("nominal", false), ("paper", true)];

#[derive(Args, Debug)]
pub struct CampaignArgs {
    /// Output directory (created): records.csv, table2.json, timing.json, baselines.md, PNG plots.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Robot preset (`wristpass robots` lists them).
    #[arg(long, value_name = "NAME", default_value = "comau-smart-six")]
    pub robot: String,
    /// Tool speeds (m/s), comma-separated.
    #[arg(long, value_name = "LIST", default_value = "0.1,0.2,0.3,0.4")]
    pub speeds: String,
    /// Offsets d of the star centres from the singular points (mm), comma-separated.
    #[arg(long = "offsets-mm", value_name = "LIST", default_value = "0,1,2,5,10")]
    pub offsets_mm: String,
    /// Singular poses (1-based, the protocol's numbering), comma-separated; default all.
    #[arg(long, value_name = "LIST")]
    pub poses: Option<String>,
    /// Worker threads (default: one per core). Results do not depend on it. `--threads` is an alias.
    #[arg(long = "jobs", short = 'j', visible_alias = "threads", value_name = "N")]
    pub threads: Option<usize>,
    /// Methods: paper (always run), predictive, predictive-spread, bypass, dls, static; comma-separated.
    /// `predictive-spread` is the predictive SAS with its look-ahead spread over the control cycles
    /// (`--samples-per-cycle`).
    #[arg(long, value_name = "LIST", default_value = "paper")]
    pub methods: String,
    /// `predictive`, `predictive-spread`: the look-ahead's total sample budget (default: the library's,
    /// `LookaheadConfig::predictive().max_samples`).
    #[arg(long = "lookahead-samples", value_name = "N")]
    pub lookahead_samples: Option<usize>,
    /// `predictive`, `predictive-spread`: once a plan is feasible, go on for the least-deviation one
    /// (`LookaheadConfig::least_deviation`; the default commits the first feasible plan).
    #[arg(long = "least-deviation")]
    pub least_deviation: bool,
    /// `predictive`, `predictive-spread`: which run the search judges first, `nominal` (no modification)
    /// or `paper` (the paper's plan); `LookaheadConfig::paper_first`. Default: the library's.
    #[arg(long = "search-order", value_name = "FIRST", value_parser = SEARCH_ORDERS.map(|(name, _)| name))]
    pub search_order: Option<String>,
    /// `predictive-spread`: most look-ahead samples simulated per 2 ms control cycle.
    #[arg(long = "samples-per-cycle", value_name = "N", default_value_t = DEFAULT_SPREAD_SAMPLES_PER_CYCLE)]
    pub samples_per_cycle: usize,
    /// Also run the offline ceiling search (γ × θ × d_a grid) on every trajectory the paper SAS fails. Slow:
    /// combine with --limit-lines.
    #[arg(long)]
    pub ceiling: bool,
    /// Run at most N lines per offset (deterministic stride subsample over all poses).
    #[arg(long = "limit-lines", value_name = "N")]
    pub limit_lines: Option<usize>,
    /// Also run the paper SAS's look-ahead (`begin_segment`'s prediction: the predicted_manageable column and
    /// the false positives / negatives of the paper SAS). Off by default: it simulates the segment a second
    /// time (about +65 % run time). The predictive method always predicts.
    #[arg(long)]
    pub prediction: bool,
    /// Half-length h of every line (m).
    #[arg(long = "half-length", value_name = "M", default_value_t = 0.29)]
    pub half_length: f64,
    /// The arc test set (issue #7): circular arcs of this radius (m) through the same star centres, with
    /// the star directions as tangents, instead of straight lines (docs/campaign.md).
    #[arg(long = "arc-radius", value_name = "M")]
    pub arc_radius: Option<f64>,
    /// γ of the SAS (rad): the ellipsoid axis turned by γ about the tool z axis (default: the preset's).
    #[arg(long, value_name = "RAD")]
    pub gamma: Option<f64>,
    /// The SAS choices of the fidelity study (docs/sas.md).
    #[command(flatten)]
    pub sas: SasFlags,
    /// The wrist-start variant (docs/campaign.md): q4 and q6 of every singular pose (deg), e.g. `200,0`
    /// to start q4 near its +210° limit. The protocol's poses have q4 = q6 = 0.
    #[arg(long = "wrist-start-deg", value_name = "Q4,Q6", allow_hyphen_values = true)]
    pub wrist_start_deg: Option<String>,
    /// Judge as the paper does: joint velocity and acceleration bounds only, the joint position limits not
    /// enforced (by the SAS, the look-ahead or the judge). For comparisons with the paper's Table II.
    #[arg(long = "ignore-position-limits")]
    pub ignore_position_limits: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Arguments of `wristpass tune`.
#[derive(Args, Debug)]
pub struct TuneArgs {
    /// Output directory (created): coefficients.toml, tune.json, theta_bar.csv, activation_min.csv,
    /// fig7.png, fig8.png.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Robot preset (`wristpass robots` lists them).
    #[arg(long, value_name = "NAME", default_value = "comau-smart-six")]
    pub robot: String,
    /// Reference speed of the fits (m/s).
    #[arg(long, value_name = "M/S", default_value_t = 0.4)]
    pub speed: f64,
    /// Low speed of the θ̄0 fit and of the second Fig. 7 statistic (m/s).
    #[arg(long = "low-speed", value_name = "M/S", default_value_t = 0.1)]
    pub low_speed: f64,
    /// Speeds of the activation-distance tuning (m/s), comma-separated.
    #[arg(long = "activation-speeds", value_name = "LIST", default_value = "0.1,0.2,0.3,0.4")]
    pub activation_speeds: String,
    /// γ values of the sweep (rad), comma-separated; the one minimising the mean θ̄ is kept.
    #[arg(long, value_name = "LIST", default_value = "0.5,0.85,1.2,1.5707963267948966", allow_hyphen_values = true)]
    pub gammas: String,
    /// γ of the activation-distance tuning (rad), or `sweep` for the γ chosen by the static sweep (the
    /// protocol's literal step 3). Default: the SAS's γ (the paper's 0.85 in preset v1), because the static sweep prefers π/2, with which
    /// the dynamic SAS is mostly infeasible (docs/campaign.md).
    #[arg(long = "activation-gamma", value_name = "RAD|sweep")]
    pub activation_gamma: Option<String>,
    /// θ step of the static search (rad).
    #[arg(long = "theta-step", value_name = "RAD", default_value_t = 0.005)]
    pub theta_step: f64,
    /// Largest θ of the static search (rad).
    #[arg(long = "theta-max", value_name = "RAD", default_value_t = 0.5)]
    pub theta_max: f64,
    /// Quantile τ of the bound fits (the paper's θ line bounds 91 % of its points).
    #[arg(long, value_name = "TAU", default_value_t = 0.91)]
    pub quantile: f64,
    /// Singular poses (1-based), comma-separated; default all.
    #[arg(long, value_name = "LIST")]
    pub poses: Option<String>,
    /// Use at most N crossing lines (deterministic stride subsample); 0 = all.
    #[arg(long = "limit-lines", value_name = "N", default_value_t = 1200)]
    pub limit_lines: usize,
    /// Half-length h of every line (m).
    #[arg(long = "half-length", value_name = "M", default_value_t = 0.29)]
    pub half_length: f64,
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// The SAS choices of the fidelity study (docs/sas.md); the laws being tuned are replaced.
    #[command(flatten)]
    pub sas: SasFlags,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// A progress bar on stderr (hidden when stderr is not a terminal or with --quiet).
struct Bar {
    bar: Mutex<ProgressBar>,
    quiet: bool,
}

impl Bar {
    fn new(quiet: bool) -> Self {
        Self { bar: Mutex::new(ProgressBar::hidden()), quiet }
    }
}

impl Progress for Bar {
    fn start(&self, phase: &str, total: u64) {
        if self.quiet {
            return;
        }
        let bar = ProgressBar::new(total);
        if let Ok(style) =
            ProgressStyle::with_template("{msg:>20} [{elapsed_precise}] {wide_bar} {pos}/{len} (eta {eta})")
        {
            bar.set_style(style);
        }
        bar.set_message(phase.to_string());
        if let Ok(mut b) = self.bar.lock() {
            *b = bar;
        }
    }
    fn inc(&self, n: u64) {
        if let Ok(b) = self.bar.lock() {
            b.inc(n);
        }
    }
    fn finish(&self) {
        if let Ok(b) = self.bar.lock() {
            b.finish_and_clear();
        }
    }
}

/// Largest |γ| of `--gamma`, `--gammas`, `--activation-gamma` (rad): an angle about the tool z axis.
const MAX_GAMMA: f64 = std::f64::consts::PI;
/// Largest `--theta-max` (rad): the SAS's deviation is capped at 1.5 rad too (`sas.max_deviation_rad`).
const MAX_THETA: f64 = 1.5;
/// Largest `--arc-radius` (m): a bigger arc is a straight line for every purpose.
const MAX_ARC_RADIUS: f64 = 1000.0;
/// Largest `--lookahead-samples`: 100 times the library's default budget.
const MAX_LOOKAHEAD_SAMPLES: usize = 10_000_000;
/// Longest value list (`--speeds`, `--gammas`, ...).
const MAX_LIST: usize = 64;

/// Parses a comma-separated list of finite numbers given to `flag`. Repeated values are dropped (the
/// first one kept), as `--poses` does: `--speeds 0.4,0.4` runs each line once.
fn numbers(flag: &str, text: &str) -> Result<Vec<f64>, String> {
    let mut out = Vec::new();
    for piece in text.split(',').map(str::trim) {
        let v: f64 = piece.parse().map_err(|_| format!("{flag}: `{piece}` is not a number (in `{text}`)"))?;
        if !v.is_finite() {
            return Err(format!("{flag}: `{piece}` must be finite (in `{text}`)"));
        }
        if !out.contains(&v) {
            out.push(v);
        }
        if out.len() > MAX_LIST {
            return Err(format!("{flag}: more than {MAX_LIST} values"));
        }
    }
    if out.is_empty() {
        return Err(format!("{flag}: the list `{text}` is empty"));
    }
    Ok(out)
}

fn positive(flag: &str, text: &str) -> Result<Vec<f64>, String> {
    let v = numbers(flag, text)?;
    match v.iter().find(|x| **x <= 0.0) {
        Some(x) => Err(format!("{flag}: {} must be > 0 (in `{text}`)", Shown(*x))),
        None => Ok(v),
    }
}

/// `v` if |v| <= [`MAX_GAMMA`].
fn gamma(flag: &str, v: f64) -> Result<f64, String> {
    if v.is_finite() && v.abs() <= MAX_GAMMA {
        Ok(v)
    } else {
        Err(format!("{flag}: {} rad must lie in [-π, π]", Shown(v)))
    }
}

fn pose_list(flag: &str, text: Option<&str>, count: usize) -> Result<Vec<usize>, String> {
    let Some(text) = text else { return Ok(Vec::new()) };
    let mut out = Vec::new();
    for piece in text.split(',').map(str::trim) {
        let p: usize = piece.parse().map_err(|_| format!("{flag}: `{piece}` is not a pose index (in `{text}`)"))?;
        if p == 0 || p > count {
            return Err(format!("{flag}: pose {p} is not in 1..={count} (in `{text}`)"));
        }
        if !out.contains(&p) {
            out.push(p);
        }
    }
    // In pose order whatever the order given: the records are sorted by pose, and `--limit-lines` strides
    // over the lines in that order, so `2,1` runs the same subsample as `1,2`.
    out.sort_unstable();
    Ok(out)
}

fn robot(flag: &str, name: &str) -> Result<Robot, String> {
    presets::by_name(name).ok_or_else(|| {
        let names: Vec<&str> = presets::PRESETS.iter().map(|p| p.name).collect();
        format!("{flag}: unknown robot `{name}` (expected one of {})", names.join(", "))
    })
}

fn threads(flag: &str, n: Option<usize>) -> Result<usize, String> {
    match n {
        Some(0) => Err(format!("{flag}: 0 is not a thread count (omit it for one per core)")),
        Some(n) if n > 1024 => Err(format!("{flag}: {n} threads is too many (at most 1024)")),
        Some(n) => Ok(n),
        None => Ok(0),
    }
}

/// `Q4,Q6` (deg) → the test set's `[q1, q4, q6]`, each within ±720° (two turns either way).
fn wrist_start(flag: &str, text: &str, q1_deg: f64) -> Result<[f64; 3], String> {
    match numbers(flag, text)?.as_slice() {
        &[q4, q6] => match [q4, q6].into_iter().find(|v| v.abs() > 720.0) {
            Some(v) => Err(format!("{flag}: {}° must lie in [-720, 720]° (in `{text}`)", Shown(v))),
            None => Ok([q1_deg, q4, q6]),
        },
        other => Err(format!("{flag}: expected two values Q4,Q6 (deg), got {} in `{text}`", other.len())),
    }
}

fn half_length(flag: &str, h: f64) -> Result<f64, String> {
    if h.is_finite() && h > 0.0 && h <= 5.0 {
        Ok(h)
    } else {
        Err(format!("{flag}: {} must lie in (0, 5] m", Shown(h)))
    }
}

/// What `campaign` writes (all-or-nothing, `outdir.rs`).
pub const CAMPAIGN_OUTPUTS: Outputs = Outputs {
    command: "campaign",
    files: &["records.csv", "table2.json", "timing.json", "baselines.md", "rates.png", "peak_ratios.png"],
};

/// What `tune` writes (all-or-nothing, `outdir.rs`).
pub const TUNE_OUTPUTS: Outputs = Outputs {
    command: "tune",
    files: &["coefficients.toml", "tune.json", "theta_bar.csv", "activation_min.csv", "fig7.png", "fig8.png"],
};

fn write(path: &Path, text: &str) -> Result<(), String> {
    fs::write(path, text).map_err(|e| format!("cannot write `{}`: {e}", path.display()))
}

fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), String> {
    let text =
        serde_json::to_string_pretty(value).map_err(|e| format!("cannot serialise `{}`: {e}", path.display()))?;
    write(path, &(text + "\n"))
}

fn write_csv<T: serde::Serialize>(path: &Path, rows: &[T]) -> Result<(), String> {
    let fail = |e: String| format!("cannot write `{}`: {e}", path.display());
    let mut w = csv::Writer::from_path(path).map_err(|e| fail(e.to_string()))?;
    for r in rows {
        w.serialize(r).map_err(|e| fail(e.to_string()))?;
    }
    w.flush().map_err(|e| fail(e.to_string()))
}

/// The campaign configuration and the methods (`paper` first) of `args`, validated; `args.out` is not
/// touched. The Python package builds its campaigns with it too.
///
/// # Errors
/// A one-line message naming the bad flag and value.
pub fn campaign_config(args: &CampaignArgs) -> Result<(CampaignConfig, Vec<Method>), String> {
    let robot = robot("--robot", &args.robot)?;
    let mut methods = vec![Method::Paper];
    for name in args.methods.split(',') {
        let m = Method::parse(name).map_err(|e| format!("--methods: {e}"))?;
        if !methods.contains(&m) {
            methods.push(m);
        }
    }
    let mut config = CampaignConfig::paper(robot, methods.clone());
    config.speeds = positive("--speeds", &args.speeds)?;
    if let Some(v) = config.speeds.iter().find(|v| !(MIN_SPEED..=MAX_SPEED).contains(*v)) {
        return Err(format!("--speeds: {} m/s must lie in [{MIN_SPEED}, {MAX_SPEED}] m/s", Shown(*v)));
    }
    config.offsets_mm = numbers("--offsets-mm", &args.offsets_mm)?;
    if let Some(d) = config.offsets_mm.iter().find(|d| **d < 0.0 || **d > 1000.0) {
        return Err(format!("--offsets-mm: {} must lie in [0, 1000] mm", Shown(*d)));
    }
    config.testset.half_length = half_length("--half-length", args.half_length)?;
    if let Some(r) = args.arc_radius.filter(|r| !(r.is_finite() && *r <= MAX_ARC_RADIUS)) {
        return Err(format!("--arc-radius: {} m must be at most {MAX_ARC_RADIUS} m", Shown(r)));
    }
    config.testset.arc_radius = args.arc_radius;
    if let Some(text) = &args.wrist_start_deg {
        config.testset.q1_q4_q6_deg = wrist_start("--wrist-start-deg", text, config.testset.q1_q4_q6_deg[0])?;
    }
    config.testset.validate().map_err(|e| format!("--arc-radius / --half-length: {e}"))?;
    config.runner.position_limits = !args.ignore_position_limits;
    config.poses = pose_list("--poses", args.poses.as_deref(), config.testset.pose_count())?;
    config.threads = threads("--jobs", args.threads)?;
    config.limit_lines = match args.limit_lines {
        Some(0) => return Err("--limit-lines: 0 is not a line count".into()),
        other => other,
    };
    config.runner.sas = args.sas.config()?;
    if let Some(g) = args.gamma {
        config.runner.sas.gamma = gamma("--gamma", g)?;
    }
    config.runner.paper_lookahead.enabled = args.prediction;
    if args.samples_per_cycle == 0 {
        return Err("--samples-per-cycle: 0 would never finish the look-ahead (expected >= 1)".into());
    }
    config.runner.spread_samples_per_cycle = args.samples_per_cycle;
    match args.lookahead_samples {
        Some(0) => return Err("--lookahead-samples: 0 would check nothing (expected >= 1)".into()),
        Some(n) if n > MAX_LOOKAHEAD_SAMPLES => {
            return Err(format!("--lookahead-samples: {n} is more than {MAX_LOOKAHEAD_SAMPLES}"))
        }
        Some(n) => config.runner.predictive_lookahead.max_samples = n,
        None => {}
    }
    config.runner.predictive_lookahead.least_deviation = args.least_deviation;
    if let Some(first) = &args.search_order {
        // Checked here too: the Python binding builds these arguments without the CLI's parser.
        let Some(&(_, paper_first)) = SEARCH_ORDERS.iter().find(|(name, _)| name == first) else {
            let names = SEARCH_ORDERS.map(|(name, _)| name).join(" or ");
            return Err(format!("--search-order: unknown order `{first}` (expected {names})"));
        };
        config.runner.predictive_lookahead.paper_first = paper_first;
    }
    if args.ceiling {
        config.runner.ceiling = Some(CeilingConfig::default());
    }
    config.validate()?;
    Ok((config, methods))
}

/// The content of `table2.json` for a campaign run with `args` (`config` and `methods` from
/// [`campaign_config`]); of `result.timing` only the trajectory count is used.
pub fn table2_value(
    args: &CampaignArgs,
    config: &CampaignConfig,
    methods: &[Method],
    cells: &[tables::Cell],
    result: &CampaignResult,
) -> serde_json::Value {
    let t = &result.timing;
    let extra = json!({
        "methods": methods.iter().map(|m| m.name()).collect::<Vec<_>>(),
        "ceiling": args.ceiling,
        "prediction": args.prediction,
        "speeds": config.speeds,
        "offsets_mm": config.offsets_mm,
        "poses": if config.poses.is_empty() { (1..=config.testset.pose_count()).collect() } else { config.poses.clone() },
        "limit_lines": config.limit_lines,
        "lines_run": result.lines_run,
        "trajectories": t.trajectories,
        "half_length": config.testset.half_length,
        "arc_radius": config.testset.arc_radius,
        "wrist_start_deg": [config.testset.q1_q4_q6_deg[1], config.testset.q1_q4_q6_deg[2]],
        "position_limits_enforced": config.runner.position_limits,
        "gamma": config.runner.sas.gamma,
        "settings": settings_value(args, config),
    });
    tables::table2_json(cells, &result.workspace, &args.robot, extra)
}

/// Every setting the runs used, so that a `table2.json` says how it was made: the SAS preset the flags
/// started from and the resolved configurations, written with Rust's `Debug` format (complete by
/// construction, and exact: an f64 prints as the shortest text that reads back to the same value).
fn settings_value(args: &CampaignArgs, config: &CampaignConfig) -> serde_json::Value {
    let r = &config.runner;
    json!({
        "wristpass_version": env!("CARGO_PKG_VERSION"),
        "preset": args.sas.preset.as_deref().unwrap_or(DEFAULT_PRESET),
        "joint_velocity_bound": r.bounds.velocity_max,
        "joint_acceleration_bound": r.bounds.acceleration_max,
        "sas": format!("{:?}", r.sas),
        "paper_lookahead": format!("{:?}", r.paper_lookahead),
        "predictive_lookahead": format!("{:?}", r.predictive_lookahead),
        "spread_samples_per_cycle": r.spread_samples_per_cycle,
        "dls": format!("{:?}", r.dls),
        "ceiling": r.ceiling.as_ref().map(|c| format!("{c:?}")),
    })
}

/// `wristpass campaign`.
///
/// # Errors
/// A one-line input error (exit 2) naming the bad flag and value, or an I/O error (exit 1) naming the file
/// that could not be written (the previous result in `--out` is then kept).
pub fn campaign(args: &CampaignArgs) -> Result<(), CliError> {
    let (config, methods) = campaign_config(args)?;
    outdir::check("--out", &args.out, CAMPAIGN_OUTPUTS)?;

    // records.csv is written while the runs go on, into the temporary output directory.
    let out = OutputDir::begin("--out", &args.out, CAMPAIGN_OUTPUTS)?;
    let csv_path = out.file("records.csv");
    let fail = |e: String| format!("cannot write `{}`: {e}", csv_path.display());
    let mut csv = csv::Writer::from_path(&csv_path).map_err(|e| out.failure(fail(e.to_string())))?;
    let (mut records, mut write_error) = (Vec::new(), None);
    let bar = Bar::new(args.quiet);
    let result = run_campaign_streaming(&config, &bar, &mut |r: Record| {
        if let Err(e) = csv.serialize(&r) {
            write_error = Some(fail(e.to_string()));
            return Err("records.csv could not be written".into());
        }
        records.push(r);
        Ok(())
    });
    if let Some(e) = write_error {
        return Err(out.failure(e));
    }
    let result = result?;
    csv.flush().map_err(|e| out.failure(fail(e.to_string())))?;
    drop(csv);
    let records = &records;
    let cells = tables::cells(records);

    // Every table and plot of a subsample says so (`--limit-lines`).
    let subsample = tables::subsample_note(config.limit_lines);
    let baselines = methods.len() > 1;
    let md = match &subsample {
        Some(note) => format!("{note}\n\n{}", tables::baselines_markdown(&cells)),
        None => tables::baselines_markdown(&cells),
    };
    let t = &result.timing;
    let io = |e: String| out.failure(e);
    write_json(&out.file("table2.json"), &table2_value(args, &config, &methods, &cells, &result)).map_err(io)?;
    write_json(&out.file("timing.json"), &serde_json::to_value(t).unwrap_or(serde_json::Value::Null)).map_err(io)?;
    if baselines {
        write(&out.file("baselines.md"), &format!("# Baselines ({})\n\n{md}", args.robot)).map_err(io)?;
    }
    let paper_records: Vec<&Record> = records.iter().filter(|r| r.method == "paper").collect();
    campaign_plots::rates_png(&out.file("rates.png"), &cells, config.limit_lines).map_err(io)?;
    campaign_plots::peak_ratios_png(&out.file("peak_ratios.png"), &paper_records).map_err(io)?;
    out.commit()?;
    // Printed after the commit: a stdout that cannot be written (a full disk) loses no result.
    crate::say!("robot {}: lines inside the workspace per offset (workspace filter, docs/campaign.md):", args.robot);
    for w in &result.workspace {
        crate::say!(
            "  d = {:>4} mm: {:>6} of {:>6} candidates (per pose {:?})",
            w.offset_mm,
            w.inside,
            w.candidates,
            w.per_pose
        );
    }
    if let Some(w) = result.workspace.iter().find(|w| w.offset_mm == 0.0) {
        if config.poses.is_empty() && args.robot == "comau-smart-six" {
            crate::say!(
                "  d = 0: ours {} vs the paper's {} and the reference count {} {:?}",
                w.inside,
                paper::WORKSPACE_COUNT_D0,
                paper::PROTOTYPE_WORKSPACE_COUNT_D0,
                paper::PROTOTYPE_PER_POSE_D0
            );
        }
    }
    for (d, n) in &result.lines_run {
        if config.limit_lines.is_some() {
            crate::say!("  d = {d} mm: {n} lines run (--limit-lines)");
        }
    }
    crate::say!();
    if let Some(note) = &subsample {
        crate::say!("{note}");
    }
    crate::say!("{}", tables::table2_text(&cells).trim_end_matches('\n'));
    if baselines {
        crate::say!();
        crate::say!("{}", md.trim_end_matches('\n'));
    }
    crate::say!(
        "\n{} trajectories, {} threads: test set {:.1} s, runs {:.1} s ({:.2} ms per trajectory and thread)",
        t.trajectories,
        t.threads,
        t.testset_s,
        t.runs_s,
        t.per_trajectory_ms
    );

    crate::say!("wrote {}", args.out.display());
    Ok(())
}

/// `wristpass tune`.
///
/// # Errors
/// A one-line input error (exit 2) naming the bad flag and value, or an I/O error (exit 1) naming the file
/// that could not be written (the previous result in `--out` is then kept).
pub fn tune(args: &TuneArgs) -> Result<(), CliError> {
    let robot = robot("--robot", &args.robot)?;
    let mut config = TuneConfig::paper(robot);
    config.sas = args.sas.config()?;
    let one = |flag: &str, v: f64| -> Result<f64, String> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(format!("{flag}: {} must be > 0", Shown(v)))
        }
    };
    let speed = |flag: &str, v: f64| -> Result<f64, String> {
        if v.is_finite() && (MIN_SPEED..=MAX_SPEED).contains(&v) {
            Ok(v)
        } else {
            Err(format!("{flag}: {} m/s must lie in [{MIN_SPEED}, {MAX_SPEED}] m/s", Shown(v)))
        }
    };
    config.reference_speed = speed("--speed", args.speed)?;
    config.low_speed = speed("--low-speed", args.low_speed)?;
    config.activation_speeds = Vec::new();
    for v in positive("--activation-speeds", &args.activation_speeds)? {
        config.activation_speeds.push(speed("--activation-speeds", v)?);
    }
    // Exactly, as `TuneConfig::validate` requires.
    if !config.activation_speeds.contains(&config.reference_speed) {
        config.activation_speeds.push(config.reference_speed);
    }
    config.gammas = numbers("--gammas", &args.gammas)?;
    for g in &config.gammas {
        gamma("--gammas", *g)?;
    }
    config.activation_gamma = match args.activation_gamma.as_deref().map(str::trim).unwrap_or("") {
        "" => Some(config.sas.gamma),
        "sweep" => None,
        text => {
            let g: f64 =
                text.parse().map_err(|_| format!("--activation-gamma: `{text}` is neither a number nor `sweep`"))?;
            Some(gamma("--activation-gamma", g)?)
        }
    };
    config.theta_step = one("--theta-step", args.theta_step)?;
    if config.theta_step < 1e-4 {
        return Err(
            format!("--theta-step: {} rad is below the smallest step 1e-4 rad", Shown(config.theta_step)).into()
        );
    }
    config.theta_max = one("--theta-max", args.theta_max)?;
    if config.theta_max > MAX_THETA {
        return Err(format!("--theta-max: {} rad is above {MAX_THETA} rad", Shown(config.theta_max)).into());
    }
    if config.theta_step > config.theta_max {
        return Err(format!(
            "--theta-step: {} exceeds --theta-max {}",
            Shown(config.theta_step),
            Shown(config.theta_max)
        )
        .into());
    }
    if !(args.quantile > 0.0 && args.quantile < 1.0) {
        return Err(format!("--quantile: {} must lie in (0, 1)", Shown(args.quantile)).into());
    }
    config.quantile = args.quantile;
    config.testset.half_length = half_length("--half-length", args.half_length)?;
    config.activation_max = config.testset.half_length;
    config.poses = pose_list("--poses", args.poses.as_deref(), config.testset.pose_count())?;
    config.limit_lines = (args.limit_lines > 0).then_some(args.limit_lines);
    config.threads = threads("--threads", args.threads)?;
    config.validate()?;
    outdir::check("--out", &args.out, TUNE_OUTPUTS)?;

    let bar = Bar::new(args.quiet);
    let r = run_tune(&config, &args.robot, &bar)?;
    let out = OutputDir::begin("--out", &args.out, TUNE_OUTPUTS)?;
    let io = |e: String| out.failure(e);
    write(&out.file("coefficients.toml"), &coefficients_toml(&r)).map_err(io)?;
    let mut summary = serde_json::to_value(&r).unwrap_or(serde_json::Value::Null);
    if let serde_json::Value::Object(m) = &mut summary {
        m.remove("theta_points");
        m.remove("activation_points");
        m.insert(
            "paper".into(),
            json!({"a": 0.0147, "b": 0.1033, "c": 1.6, "theta0": 0.009, "k": 0.1, "d0": -0.027, "d1": 0.147, "q_bar": -0.8,
                   "fig7_below_percent_04": paper::FIG7_BELOW_PERCENT_04, "fig7_below_percent_01": paper::FIG7_BELOW_PERCENT_01}),
        );
    }
    write_json(&out.file("tune.json"), &summary).map_err(io)?;
    let theta_rows: Vec<ThetaRow> = r
        .theta_points
        .iter()
        .flat_map(|p| {
            r.gammas.iter().zip(&p.theta_bar).map(move |(g, t)| ThetaRow {
                id: p.id.clone(),
                pose: p.pose,
                direction: p.direction,
                q5_slope: p.q5_slope,
                gamma: *g,
                speed: r.theta_law.reference_speed,
                theta_bar: *t,
            })
        })
        .chain(r.theta_points.iter().map(|p| ThetaRow {
            id: p.id.clone(),
            pose: p.pose,
            direction: p.direction,
            q5_slope: p.q5_slope,
            gamma: r.gamma,
            speed: config.low_speed,
            theta_bar: p.theta_bar_low,
        }))
        .collect();
    write_csv(&out.file("theta_bar.csv"), &theta_rows).map_err(io)?;
    write_csv(&out.file("activation_min.csv"), &r.activation_points).map_err(io)?;
    campaign_plots::fig7_png(&out.file("fig7.png"), &r, config.low_speed, config.sas.max_deviation).map_err(io)?;
    campaign_plots::fig8_png(&out.file("fig8.png"), &r).map_err(io)?;
    out.commit()?;
    // Printed after the commit: a stdout that cannot be written loses no result.
    print_tune(&r)?;
    crate::say!("wrote {}", args.out.display());
    Ok(())
}

/// A row of `theta_bar.csv`.
#[derive(serde::Serialize)]
struct ThetaRow {
    id: String,
    pose: usize,
    direction: usize,
    q5_slope: f64,
    gamma: f64,
    speed: f64,
    theta_bar: Option<f64>,
}

fn print_tune(r: &TuneResult) -> Result<(), CliError> {
    crate::say!(
        "robot {}: {} crossing lines (of {} d = 0 lines inside the workspace)",
        r.robot,
        r.lines,
        r.workspace_count
    );
    crate::say!("gamma sweep (static constant-theta runs at {} m/s):", r.theta_law.reference_speed);
    for ((g, m), n) in r.gammas.iter().zip(&r.mean_theta_bar).zip(&r.infeasible_per_gamma) {
        crate::say!("  gamma = {g:>7.4} rad: mean theta_bar = {m:.4} rad ({n} lines infeasible up to theta_max)");
    }
    crate::say!(
        "chosen gamma = {:.4} rad (paper: 0.8-0.9); activation distances tuned at gamma = {:.4} rad",
        r.gamma,
        r.activation_gamma
    );
    if r.theta_law_is_paper {
        crate::say!(
            "WARNING: too few feasible theta_bar points: the theta law was NOT fitted (the paper's is written)"
        );
    }
    if r.activation_law_is_paper {
        crate::say!("WARNING: too few feasible d_a,min points at the reference speed: the activation law was NOT fitted (the paper's is written)");
    }
    let t = &r.theta_law;
    let a = &r.activation_law;
    crate::say!("\n{:>16} {:>12} {:>12}", "coefficient", "fitted", "paper");
    for (name, ours, theirs) in [
        ("a (rad)", t.a, 0.0147),
        ("b", t.b, 0.1033),
        ("c (rad/m)", t.c, 1.6),
        ("theta0 (rad)", t.theta0, 0.009),
        ("k", a.k, 0.1),
        ("d0 (m)", a.d0, -0.027),
        ("d1 (m)", a.d1, 0.147),
        ("q_bar (rad/m)", a.q_bar, -0.8),
    ] {
        crate::say!("{name:>16} {ours:>12.4} {theirs:>12.4}");
    }
    crate::say!("\nFig. 7: theta_bar points below the line (paper: 91.0 % at 0.4 m/s, 96.8 % at 0.1 m/s):");
    for b in &r.theta_below {
        crate::say!(
            "  {} m/s: fitted {:.1} %, paper's line {:.1} % of all; {:.1} % / {:.1} % of the {} feasible ({} infeasible up to theta_max)",
            b.speed, b.fitted_percent, b.paper_percent, b.fitted_percent_of_feasible, b.paper_percent_of_feasible, b.points, b.infeasible
        );
    }
    crate::say!("Fig. 8: d_a,min points below the activation curve:");
    for b in &r.activation_below {
        crate::say!(
            "  {} m/s: fitted {:.1} %, paper's curve {:.1} % of all; {:.1} % / {:.1} % of the {} feasible ({} infeasible at any d_a)",
            b.speed, b.fitted_percent, b.paper_percent, b.fitted_percent_of_feasible, b.paper_percent_of_feasible, b.points, b.infeasible
        );
    }
    crate::say!("tuning took {:.1} s", r.seconds);
    Ok(())
}

#[cfg(test)]
mod tests {
    use clap::Parser;
    use wristpass::sas::SasConfig;

    use super::*;

    #[derive(Parser)]
    struct Campaign {
        #[command(flatten)]
        args: CampaignArgs,
    }

    #[derive(Parser)]
    struct Tune {
        #[command(flatten)]
        args: TuneArgs,
    }

    #[test]
    fn lists_are_parsed_and_bad_values_named() {
        assert_eq!(numbers("--speeds", "0.1, 0.4").unwrap(), vec![0.1, 0.4]);
        for bad in ["", "0.1,,0.2", "x", "inf", "nan"] {
            assert!(numbers("--speeds", bad).unwrap_err().starts_with("--speeds: "), "{bad}");
        }
        assert!(positive("--speeds", "0.1,0").unwrap_err().contains("must be > 0"));
        assert_eq!(numbers("--speeds", "0.4,0.4, 0.1,0.4").unwrap(), vec![0.4, 0.1], "deduplicated");
        assert!(gamma("--gamma", 4.0).unwrap_err().starts_with("--gamma: 4"));
        assert_eq!(pose_list("--poses", Some("9, 1,9"), 12).unwrap(), vec![1, 9]);
        assert!(pose_list("--poses", Some("13"), 12).unwrap_err().contains("13"));
        assert!(robot("--robot", "nope").unwrap_err().contains("comau-smart-six"));
        assert!(threads("--threads", Some(0)).is_err());
    }

    #[test]
    fn a_tiny_campaign_writes_its_files() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("c");
        let out_s = out.to_str().unwrap();
        let argv = ["x", "--out", out_s, "--poses", "9", "--offsets-mm", "0", "--speeds", "0.4", "--limit-lines", "3"];
        let c =
            Campaign::try_parse_from(argv.iter().chain(&["--methods", "paper,bypass", "-q", "--prediction"])).unwrap();
        campaign(&c.args).unwrap();
        for f in ["records.csv", "table2.json", "timing.json", "baselines.md", "rates.png", "peak_ratios.png"] {
            assert!(out.join(f).exists(), "{f}");
        }
        let json: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(out.join("table2.json")).unwrap()).unwrap();
        let cell = &json["cells"][0];
        assert_eq!(
            (cell["offset_mm"].as_f64(), cell["speed"].as_f64(), cell["total"].as_u64()),
            (Some(0.0), Some(0.4), Some(3))
        );
        assert!(cell["rate"].is_number() && cell["successes"].is_u64() && cell["bypass"]["total"] == 3);
        let bad = Campaign::try_parse_from(["x", "--out", out_s, "--speeds", "0.4,fast"]).unwrap();
        assert!(campaign(&bad.args).unwrap_err().message.starts_with("--speeds"));
    }

    #[test]
    fn jobs_has_a_short_form_and_the_threads_alias() {
        for flag in ["-j", "--jobs", "--threads"] {
            let c = Campaign::try_parse_from(["x", "--out", "o", flag, "3"]).unwrap();
            assert_eq!(c.args.threads, Some(3), "{flag}");
        }
        let zero = Campaign::try_parse_from(["x", "--out", "o", "-j", "0"]).unwrap();
        assert!(campaign_config(&zero.args).unwrap_err().starts_with("--jobs: 0"));
    }

    #[test]
    fn table2_records_every_setting() {
        let settings = |extra: &[&str]| {
            let c = Campaign::try_parse_from(["x", "--out", "o"].iter().chain(extra)).unwrap();
            let (config, _) = campaign_config(&c.args).unwrap();
            settings_value(&c.args, &config)
        };
        let default = settings(&[]);
        assert_eq!(default["preset"], DEFAULT_PRESET);
        assert_eq!(default["sas"], format!("{:?}", SasConfig::default()));
        assert!(default["predictive_lookahead"].as_str().unwrap().contains("paper_first: false"), "{default}");
        let v5 = settings(&["--preset", "v5", "--gamma", "1.0", "--search-order", "paper"]);
        assert_eq!(v5["preset"], "v5");
        let expected = SasConfig { gamma: 1.0, ..SasConfig::preset("v5").unwrap() };
        assert_eq!(v5["sas"], format!("{expected:?}"));
        assert!(v5["predictive_lookahead"].as_str().unwrap().contains("paper_first: true"), "{v5}");
        assert_eq!(v5["joint_velocity_bound"][0], 10.0);
        assert_eq!(v5["spread_samples_per_cycle"], DEFAULT_SPREAD_SAMPLES_PER_CYCLE);
        assert!(v5["dls"].as_str().unwrap().starts_with("DlsConfig {"), "{v5}");
        assert!(v5["ceiling"].is_null(), "{v5}");
        let ceiling = settings(&["--ceiling", "--samples-per-cycle", "60"]);
        assert!(ceiling["ceiling"].as_str().unwrap().starts_with("CeilingConfig {"), "{ceiling}");
        assert_eq!(ceiling["spread_samples_per_cycle"], 60);
    }

    #[test]
    fn search_order_sets_paper_first() {
        let order = |extra: &[&str]| {
            let c = Campaign::try_parse_from(["x", "--out", "o"].iter().chain(extra)).unwrap();
            campaign_config(&c.args).unwrap().0.runner.predictive_lookahead.paper_first
        };
        assert!(!order(&[]), "the library's default: nominal first");
        assert!(order(&["--search-order", "paper"]));
        assert!(!order(&["--search-order", "nominal"]));
        let bad = Campaign::try_parse_from(["x", "--out", "o", "--search-order", "candidates"]).err().unwrap();
        assert!(bad.to_string().contains("candidates"), "{bad}");
        let mut unparsed = Campaign::try_parse_from(["x", "--out", "o"]).unwrap().args;
        unparsed.search_order = Some("candidates".into());
        let e = campaign_config(&unparsed).unwrap_err();
        assert!(e.starts_with("--search-order: unknown order `candidates`"), "{e}");
    }

    #[test]
    fn bad_tune_flags_are_rejected() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("t");
        for (flag, value) in [
            ("--quantile", "1.5"),
            ("--gammas", "a"),
            ("--gammas", "0.85,1e308"),
            ("--activation-gamma", "x"),
            ("--activation-gamma", "7"),
            ("--speed", "0"),
            ("--speed", "1e308"),
            ("--theta-max", "1e308"),
        ] {
            let t = Tune::try_parse_from(["x", "--out", out.to_str().unwrap(), flag, value]).unwrap();
            assert!(tune(&t.args).unwrap_err().message.starts_with(flag), "{flag}");
        }
    }
}
