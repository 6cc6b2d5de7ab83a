//! Aggregation of the records into Table II cells, the paper's reference numbers, and the text / markdown /
//! JSON renderings.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Serialize;
use serde_json::{json, Map, Value};

use crate::run::Record;
use crate::testset::WorkspaceCount;

/// The paper's numbers (Guarino Lo Bianco & Raineri, Sec. IV–V, Tables II–III). **These are the
/// paper's published values, not ours.**
pub mod paper {
    /// Table II / III speeds (m/s).
    pub const SPEEDS: [f64; 4] = [0.1, 0.2, 0.3, 0.4];
    /// Table II / III offsets d (mm).
    pub const OFFSETS_MM: [f64; 5] = [0.0, 1.0, 2.0, 5.0, 10.0];
    /// The paper's Table II, simulation, NTP (= the paper's SAS), success rate in percent, `[offset][speed]`.
    pub const TABLE2_NTP_PERCENT: [[f64; 4]; 5] = [
        [97.7, 96.8, 95.1, 92.3],
        [91.1, 87.8, 85.4, 82.7],
        [94.2, 91.0, 88.2, 85.9],
        [96.2, 94.7, 92.7, 90.7],
        [96.8, 95.3, 94.0, 91.9],
    ];
    /// The paper's Table II, simulation, OTP (= the paper's ref. \[30\]), success rate in percent.
    pub const TABLE2_OTP_PERCENT: [[f64; 4]; 5] = [
        [96.2, 90.3, 84.5, 76.2],
        [72.7, 68.4, 66.0, 63.1],
        [68.8, 66.5, 58.7, 53.1],
        [69.7, 65.3, 53.3, 48.4],
        [70.9, 63.2, 53.8, 43.8],
    ];
    /// The paper's Table III, real Comau, poses 1, 2, 5, 9, success rate in percent.
    pub const TABLE3_REAL_PERCENT: [[f64; 4]; 5] = [
        [96.6, 94.9, 94.7, 93.2],
        [95.1, 93.9, 92.9, 91.1],
        [96.3, 95.0, 93.9, 92.5],
        [97.3, 96.5, 95.4, 94.2],
        [97.9, 97.0, 96.5, 95.2],
    ];
    /// The paper's count of d = 0 lines inside the workspace.
    pub const WORKSPACE_COUNT_D0: usize = 3110;
    /// Our count of lines inside the workspace (h = 0.29 m) and per-pose counts (`docs/campaign.md`, workspace filter).
    pub const PROTOTYPE_WORKSPACE_COUNT_D0: usize = 3108;
    /// Per-pose counts (`docs/campaign.md`, workspace filter).
    pub const PROTOTYPE_PER_POSE_D0: [usize; 12] = [70, 95, 94, 55, 359, 360, 356, 257, 370, 370, 370, 352];
    /// Fig. 7: percentage of θ̄ points below the eq. 23 line at 0.4 m/s.
    pub const FIG7_BELOW_PERCENT_04: f64 = 91.0;
    /// Fig. 7: percentage below the eq. 24-scaled line at 0.1 m/s.
    pub const FIG7_BELOW_PERCENT_01: f64 = 96.8;

    fn index(values: &[f64], x: f64) -> Option<usize> {
        values.iter().position(|v| (v - x).abs() < 1e-9)
    }

    /// (NTP, OTP) percent of the paper's Table II for a cell, if the paper has it.
    pub fn table2(offset_mm: f64, speed: f64) -> Option<(f64, f64)> {
        let (o, s) = (index(&OFFSETS_MM, offset_mm)?, index(&SPEEDS, speed)?);
        Some((TABLE2_NTP_PERCENT[o][s], TABLE2_OTP_PERCENT[o][s]))
    }
}

/// A record counts as a near miss when it violated a joint bound with both peak ratios at most this.
pub const NEAR_MISS_RATIO: f64 = 1.05;

/// Statistics of one method in one cell.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MethodStats {
    /// Successes (`docs/campaign.md`, success criterion).
    pub successes: usize,
    /// Trajectories (lines inside the workspace).
    pub total: usize,
    /// successes / total.
    pub rate: f64,
    /// Joint bounds respected everywhere (ignoring the path).
    pub bounds_respected: usize,
    /// Path kept (position ≤ 1e-9 m, deviation ≤ max) everywhere (ignoring the bounds).
    pub path_kept: usize,
    /// Position within 1 mm and deviation within the maximum everywhere (for DLS).
    pub path_within_1mm: usize,
    /// Records with a prediction.
    pub predicted: usize,
    /// Predicted manageable, then failed.
    pub false_positives: usize,
    /// Predicted unmanageable, then succeeded.
    pub false_negatives: usize,
    /// Joint-bound violations that were near misses (both peak ratios ≤ [`NEAR_MISS_RATIO`]).
    pub near_misses: usize,
    /// Failures by reason.
    pub failures: BTreeMap<String, usize>,
    /// Largest position error over the cell (m).
    pub max_position_error: f64,
    /// Largest orientation deviation over the cell (rad).
    pub max_deviation: f64,
    /// Median of the per-trajectory peak velocity ratios.
    pub median_peak_velocity_ratio: f64,
    /// Median of the per-trajectory peak acceleration ratios.
    pub median_peak_acceleration_ratio: f64,
    /// Look-ahead samples simulated, in all.
    pub lookahead_samples: usize,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

impl MethodStats {
    /// Aggregates `records` (all of one method and one cell).
    pub fn of(records: &[&Record]) -> Self {
        let mut s = Self { total: records.len(), ..Self::default() };
        let mut pv = Vec::with_capacity(records.len());
        let mut pa = Vec::with_capacity(records.len());
        for r in records {
            s.successes += usize::from(r.success);
            s.bounds_respected += usize::from(r.bounds_respected);
            s.path_kept += usize::from(r.path_kept);
            s.path_within_1mm += usize::from(r.path_within_1mm);
            if let Some(p) = r.predicted_manageable {
                s.predicted += 1;
                s.false_positives += usize::from(p && !r.success);
                s.false_negatives += usize::from(!p && r.success);
            }
            if let Some(f) = r.failure {
                *s.failures.entry(f.name().to_string()).or_insert(0) += 1;
            }
            // A run stopped by the IK or at a position limit is no near miss of the rate bounds, nor is one
            // whose bounds failed by a joint position limit only (its peak ratios within 1).
            let stopped = matches!(r.failure, Some(crate::judge::Failure::Ik | crate::judge::Failure::Limits));
            if !r.bounds_respected
                && !stopped
                && r.peak_velocity_ratio.max(r.peak_acceleration_ratio) > 1.0
                && r.peak_velocity_ratio <= NEAR_MISS_RATIO
                && r.peak_acceleration_ratio <= NEAR_MISS_RATIO
            {
                s.near_misses += 1;
            }
            s.max_position_error = s.max_position_error.max(r.max_position_error);
            s.max_deviation = s.max_deviation.max(r.max_deviation);
            pv.push(r.peak_velocity_ratio);
            pa.push(r.peak_acceleration_ratio);
            s.lookahead_samples += r.lookahead_samples;
        }
        s.rate = if s.total > 0 { s.successes as f64 / s.total as f64 } else { 0.0 };
        s.median_peak_velocity_ratio = median(pv);
        s.median_peak_acceleration_ratio = median(pa);
        s
    }
}

/// One Table II cell: every method's statistics.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// Offset d (mm).
    pub offset_mm: f64,
    /// Speed (m/s).
    pub speed: f64,
    /// Statistics per method name, in method order (`paper` first, `ceiling` last).
    pub methods: Vec<(String, MethodStats)>,
}

impl Cell {
    /// The statistics of `method`.
    pub fn get(&self, method: &str) -> Option<&MethodStats> {
        self.methods.iter().find(|(m, _)| m == method).map(|(_, s)| s)
    }
}

/// Groups `records` into cells (offset, speed) in first-seen order, methods in first-seen order.
pub fn cells(records: &[Record]) -> Vec<Cell> {
    let mut keys: Vec<(f64, f64)> = Vec::new();
    let mut methods: Vec<&'static str> = Vec::new();
    for r in records {
        if !keys.iter().any(|k| k.0 == r.offset_mm && k.1 == r.speed) {
            keys.push((r.offset_mm, r.speed));
        }
        if !methods.contains(&r.method) {
            methods.push(r.method);
        }
    }
    keys.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    keys.iter()
        .map(|&(offset_mm, speed)| {
            let stats = methods
                .iter()
                .map(|m| {
                    let of: Vec<&Record> = records
                        .iter()
                        .filter(|r| r.method == *m && r.offset_mm == offset_mm && r.speed == speed)
                        .collect();
                    (m.to_string(), MethodStats::of(&of))
                })
                .collect();
            Cell { offset_mm, speed, methods: stats }
        })
        .collect()
}

fn stats_value(s: &MethodStats) -> Value {
    serde_json::to_value(s).unwrap_or(Value::Null)
}

/// `table2.json`: `{"cells": [{"offset_mm", "speed", "successes", "total", "rate", ...paper SAS...,
/// "paper_ntp_percent", "paper_otp_percent", "<method>": {...}}], "workspace_count", ...}`.
pub fn table2_json(cells: &[Cell], workspace: &[WorkspaceCount], robot: &str, extra: Value) -> Value {
    let mut out = Map::new();
    let json_cells: Vec<Value> = cells
        .iter()
        .map(|c| {
            let mut m = Map::new();
            m.insert("offset_mm".into(), json!(c.offset_mm));
            m.insert("speed".into(), json!(c.speed));
            if let Some(p) = c.get("paper") {
                if let Value::Object(fields) = stats_value(p) {
                    for (k, v) in fields {
                        m.insert(k, v);
                    }
                }
            }
            let (ntp, otp) =
                paper::table2(c.offset_mm, c.speed).map_or((Value::Null, Value::Null), |(n, o)| (json!(n), json!(o)));
            m.insert("paper_ntp_percent".into(), ntp);
            m.insert("paper_otp_percent".into(), otp);
            for (name, s) in &c.methods {
                if name != "paper" {
                    m.insert(name.clone(), stats_value(s));
                }
            }
            Value::Object(m)
        })
        .collect();
    out.insert("robot".into(), json!(robot));
    out.insert(
        "note".into(),
        json!(
            "Top-level cell keys are the paper SAS (SasConfig::default()); rate = successes / total. \
               paper_ntp_percent / paper_otp_percent are the PAPER's published Table II values (percent), not ours."
        ),
    );
    out.insert("cells".into(), Value::Array(json_cells));
    let d0 = workspace.iter().find(|w| w.offset_mm == 0.0);
    out.insert("workspace_count".into(), d0.map_or(Value::Null, |w| json!(w.inside)));
    out.insert("workspace_per_pose_d0".into(), d0.map_or(Value::Null, |w| json!(w.per_pose)));
    out.insert("paper_workspace_count".into(), json!(paper::WORKSPACE_COUNT_D0));
    out.insert("prototype_workspace_count".into(), json!(paper::PROTOTYPE_WORKSPACE_COUNT_D0));
    out.insert("workspace".into(), serde_json::to_value(workspace).unwrap_or(Value::Null));
    if let Value::Object(extra) = extra {
        for (k, v) in extra {
            out.insert(k, v);
        }
    }
    Value::Object(out)
}

fn pct(x: f64) -> String {
    format!("{:5.1}", 100.0 * x)
}

/// The line that every table of a subsample starts with (`--limit-lines N`), or `None` for all lines.
pub fn subsample_note(limit_lines: Option<usize>) -> Option<String> {
    limit_lines.map(|n| format!("A subsample: at most {n} lines per offset (--limit-lines {n})."))
}

/// Table II as text: per cell our rate for each method beside the paper's NTP and OTP.
pub fn table2_text(cells: &[Cell]) -> String {
    let mut methods: Vec<&str> = Vec::new();
    for c in cells {
        for (m, _) in &c.methods {
            if !methods.contains(&m.as_str())
                && matches!(m.as_str(), "paper" | "predictive" | "predictive-spread" | "ceiling")
            {
                methods.push(m);
            }
        }
    }
    // Methods whose prediction was recorded: their false positives / negatives get a column each.
    let predicting: Vec<&str> =
        methods.iter().copied().filter(|m| cells.iter().any(|c| c.get(m).is_some_and(|x| x.predicted > 0))).collect();
    let mut s = String::new();
    let _ =
        writeln!(s, "Table II (success rate, %): ours vs the paper's published NTP (its SAS) and OTP (its ref. [30])");
    if !predicting.is_empty() {
        let _ = writeln!(
            s,
            "FP/FN <method>: predicted manageable then failed / predicted unmanageable then succeeded (counts)"
        );
    }
    let mut header = format!("{:>6} {:>6} {:>13}", "d(mm)", "v(m/s)", "ok/total");
    for m in &methods {
        let _ = write!(header, " {:>10}", m);
    }
    let _ = write!(header, " {:>9} {:>9}", "paperNTP", "paperOTP");
    for m in &predicting {
        let _ = write!(header, " {:>10}", format!("FP/FN {m}"));
    }
    let _ = writeln!(s, "{header}");
    for c in cells {
        let p = c.get("paper");
        let ok = p.map_or(String::from("-"), |p| format!("{}/{}", p.successes, p.total));
        let mut line = format!("{:>6} {:>6} {:>13}", c.offset_mm, c.speed, ok);
        for m in &methods {
            let v = c.get(m).map_or(String::from("-"), |x| pct(x.rate));
            let _ = write!(line, " {:>10}", v);
        }
        let (ntp, otp) = paper::table2(c.offset_mm, c.speed)
            .map_or(("-".to_string(), "-".to_string()), |(n, o)| (format!("{n:.1}"), format!("{o:.1}")));
        let _ = write!(line, " {:>9} {:>9}", ntp, otp);
        for m in &predicting {
            let v = c.get(m).map_or(String::from("-"), |x| format!("{}/{}", x.false_positives, x.false_negatives));
            let _ = write!(line, " {:>w$}", v, w = 10.max(6 + m.len()));
        }
        let _ = writeln!(s, "{line}");
    }
    s
}

/// The baseline comparison as markdown: success rate per method and cell, then the bound / path split.
pub fn baselines_markdown(cells: &[Cell]) -> String {
    let mut methods: Vec<String> = Vec::new();
    for c in cells {
        for (m, _) in &c.methods {
            if !methods.contains(m) {
                methods.push(m.clone());
            }
        }
    }
    let mut s = String::new();
    let _ = writeln!(s, "## Success rate per method (strict criterion, docs/campaign.md)\n");
    let _ = write!(s, "| d (mm) | v (m/s) | lines |");
    for m in &methods {
        let _ = write!(s, " {m} |");
    }
    let _ = write!(s, " paper NTP | paper OTP |\n|---|---|---|");
    for _ in &methods {
        let _ = write!(s, "---|");
    }
    let _ = writeln!(s, "---|---|");
    for c in cells {
        let total = c.methods.first().map_or(0, |(_, st)| st.total);
        let _ = write!(s, "| {} | {} | {} |", c.offset_mm, c.speed, total);
        for m in &methods {
            let v = c.get(m).map_or("–".to_string(), |x| format!("{:.1} %", 100.0 * x.rate));
            let _ = write!(s, " {v} |");
        }
        let (ntp, otp) = paper::table2(c.offset_mm, c.speed)
            .map_or(("–".into(), "–".into()), |(n, o)| (format!("{n:.1} %"), format!("{o:.1} %")));
        let _ = writeln!(s, " {ntp} | {otp} |");
    }
    let _ = writeln!(
        s,
        "\nThe paper's NTP / OTP columns are the paper's published values (its SAS and its ref. [30]), not runs of ours.\n"
    );
    let _ = writeln!(s, "## Bounds respected vs path kept, per method\n");
    let _ = writeln!(
        s,
        "| d (mm) | v (m/s) | method | success | bounds respected | path kept (1e-9 m, ≤ max dev.) | path within 1 mm | max pos. error (m) | max orient. dev. (rad) | near misses |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for c in cells {
        for (m, st) in &c.methods {
            let f = |n: usize| {
                if st.total > 0 {
                    format!("{:.1} %", 100.0 * n as f64 / st.total as f64)
                } else {
                    "–".into()
                }
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {:.3e} | {:.4} | {} |",
                c.offset_mm,
                c.speed,
                m,
                f(st.successes),
                f(st.bounds_respected),
                f(st.path_kept),
                f(st.path_within_1mm),
                st.max_position_error,
                st.max_deviation,
                st.near_misses
            );
        }
    }
    s
}
