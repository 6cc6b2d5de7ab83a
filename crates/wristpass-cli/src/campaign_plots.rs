//! The campaign's and the tuning's PNG plots, drawn with the CLI's plotting helpers ([`crate::plots`]:
//! plotters' bitmap backend, DejaVu Sans from the `dejavu` crate, no system fonts).

use std::path::Path;

use plotters::style::RGBColor;

use wristpass::sas::{ActivationLaw, ThetaLaw};
use wristpass_campaign::run::Record;
use wristpass_campaign::tables::{paper, Cell};
use wristpass_campaign::tune::TuneResult;

use crate::plots::{panels_png, Panel, Series, Style, PALETTE};

/// A series to draw: legend, points, palette index, style.
type Drawn = (String, Vec<(f64, f64)>, usize, Style);

/// Points, fitted curve, paper curve.
type Cloud = (Vec<(f64, f64)>, Vec<(f64, f64)>, Vec<(f64, f64)>);

/// Success rate vs speed, one colour per offset: ours (solid, the paper SAS; dotted, the predictive SAS when
/// run) and the paper's published NTP (dashed). `limit_lines`: the subsample's lines per offset, said in the
/// title.
///
/// # Errors
/// A message naming `path` when drawing fails.
pub fn rates_png(path: &Path, cells: &[Cell], limit_lines: Option<usize>) -> Result<(), String> {
    let mut offsets: Vec<f64> = Vec::new();
    for c in cells {
        if !offsets.contains(&c.offset_mm) {
            offsets.push(c.offset_mm);
        }
    }
    let mut data: Vec<Drawn> = Vec::new();
    for (i, d) in offsets.iter().enumerate() {
        let of: Vec<&Cell> = cells.iter().filter(|c| c.offset_mm == *d).collect();
        let ours: Vec<(f64, f64)> =
            of.iter().filter_map(|c| c.get("paper").map(|s| (c.speed, 100.0 * s.rate))).collect();
        data.push((format!("ours, d = {d} mm"), ours, i, Style::Line(2)));
        let pred: Vec<(f64, f64)> =
            of.iter().filter_map(|c| c.get("predictive").map(|s| (c.speed, 100.0 * s.rate))).collect();
        if !pred.is_empty() {
            data.push((format!("ours predictive, d = {d} mm"), pred, i, Style::Dotted));
        }
        let theirs: Vec<(f64, f64)> =
            paper::SPEEDS.iter().filter_map(|v| paper::table2(*d, *v).map(|(ntp, _)| (*v, ntp))).collect();
        if !theirs.is_empty() {
            data.push((format!("paper NTP, d = {d} mm"), theirs, i, Style::Dashed(2)));
        }
    }
    let series = data
        .iter()
        .map(|(label, points, i, style)| Series {
            label: Some(label.clone()),
            points,
            color: PALETTE[*i % PALETTE.len()],
            style: *style,
        })
        .collect();
    let panel = Panel {
        x_label: "tool speed (m/s)".into(),
        y_label: "success rate (%)".into(),
        series,
        y_range: Some((0.0, 105.0)),
        legend_lower_left: true,
        ..Panel::default()
    };
    let title = match limit_lines {
        Some(n) => format!("Table II, a subsample of at most {n} lines per offset (ours solid, paper NTP dashed)"),
        None => "Table II: success rate vs speed (ours solid, paper NTP dashed)".to_string(),
    };
    panels_png(path, &title, (1100, 750), &[panel])
}

/// Histogram of log10 of the peak ratios max|q̇|/q̇⁺ and max|q̈|/q̈⁺ (top), and their scatter coloured by
/// success (bottom), for the paper SAS.
///
/// # Errors
/// A message naming `path` when drawing fails.
pub fn peak_ratios_png(path: &Path, records: &[&Record]) -> Result<(), String> {
    let (lo, hi, bins) = (-1.5f64, 4.0f64, 110usize);
    let width = (hi - lo) / bins as f64;
    let histogram = |f: &dyn Fn(&Record) -> f64| -> Vec<(f64, f64)> {
        let mut counts = vec![0usize; bins];
        for r in records {
            let v = f(r).max(1e-300).log10();
            let i = (((v - lo) / width).floor().max(0.0) as usize).min(bins - 1);
            counts[i] += 1;
        }
        let mut out = Vec::with_capacity(2 * bins);
        for (i, c) in counts.iter().enumerate() {
            let x0 = lo + width * i as f64;
            out.push((x0, *c as f64));
            out.push((x0 + width, *c as f64));
        }
        out
    };
    let hv = histogram(&|r| r.peak_velocity_ratio);
    let ha = histogram(&|r| r.peak_acceleration_ratio);
    let ymax = hv.iter().chain(&ha).map(|p| p.1).fold(1.0, f64::max);
    let limit = [(0.0, 0.0), (0.0, ymax)];
    let log = |v: f64| v.max(1e-300).log10().clamp(lo, hi);
    let ok: Vec<(f64, f64)> = records
        .iter()
        .filter(|r| r.success)
        .map(|r| (log(r.peak_velocity_ratio), log(r.peak_acceleration_ratio)))
        .collect();
    let bad: Vec<(f64, f64)> = records
        .iter()
        .filter(|r| !r.success)
        .map(|r| (log(r.peak_velocity_ratio), log(r.peak_acceleration_ratio)))
        .collect();
    let frame = [(0.0, lo), (0.0, hi)];
    let frame2 = [(lo, 0.0), (hi, 0.0)];
    let top = Panel {
        caption: Some(format!("{} trajectories (paper SAS): histogram of the peak ratios", records.len())),
        x_label: "log10(peak ratio)  (0 = at the bound)".into(),
        y_label: "trajectories per bin".into(),
        series: vec![
            Series { label: Some("max |qd| / qd_max".into()), points: &hv, color: PALETTE[0], style: Style::Line(2) },
            Series { label: Some("max |qdd| / qdd_max".into()), points: &ha, color: PALETTE[1], style: Style::Line(2) },
            Series { label: Some("bound".into()), points: &limit, color: PALETTE[7], style: Style::Dashed(1) },
        ],
        x_range: Some((lo, hi)),
        ..Panel::default()
    };
    let bottom = Panel {
        caption: Some("peak acceleration vs peak velocity ratio".into()),
        x_label: "log10(max |qd| / qd_max)".into(),
        y_label: "log10(max |qdd| / qdd_max)".into(),
        series: vec![
            Series { label: Some("success".into()), points: &ok, color: PALETTE[2], style: Style::Points(2) },
            Series { label: Some("failure".into()), points: &bad, color: PALETTE[1], style: Style::Points(2) },
            Series { label: None, points: &frame, color: PALETTE[7], style: Style::Dashed(1) },
            Series { label: None, points: &frame2, color: PALETTE[7], style: Style::Dashed(1) },
        ],
        x_range: Some((lo, hi)),
        y_range: Some((lo, hi)),
        ..Panel::default()
    };
    panels_png(path, "Peak joint-rate ratios (strict checker)", (1100, 1300), &[top, bottom])
}

fn curve(xmax: f64, f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    (0..=200).map(|i| xmax * f64::from(i) / 200.0).map(|x| (x, f(x))).collect()
}

/// One Fig. 7 panel: θ̄ per line, our fitted line and the paper's, for equation `eq`.
fn theta_panel(caption: String, cloud: &Cloud, color: RGBColor, eq: u8, xmax: f64) -> Panel<'_> {
    let (points, fitted, paper) = cloud;
    Panel {
        caption: Some(caption),
        x_label: "|dq5/ds| at s* (rad/m)".into(),
        y_label: "theta_bar (rad)".into(),
        series: vec![
            Series { label: Some("theta_bar per line".into()), points, color, style: Style::Points(2) },
            Series { label: Some(format!("fitted ({eq})")), points: fitted, color: PALETTE[1], style: Style::Line(2) },
            Series { label: Some(format!("paper ({eq})")), points: paper, color: PALETTE[7], style: Style::Dashed(2) },
        ],
        x_range: Some((0.0, xmax)),
        ..Panel::default()
    }
}

/// Fig. 7: θ̄ vs |q5′(s*)| at the reference speed (top) and at the low speed (bottom), with the fitted and
/// the paper's lines (eqs. 23–24).
///
/// # Errors
/// A message naming `path` when drawing fails.
pub fn fig7_png(path: &Path, r: &TuneResult, low_speed: f64, cap: f64) -> Result<(), String> {
    let gi = r.gammas.iter().position(|g| *g == r.gamma).unwrap_or(0);
    let v_ref = r.theta_law.reference_speed;
    let high: Vec<(f64, f64)> =
        r.theta_points.iter().filter_map(|p| p.theta_bar[gi].map(|t| (p.q5_slope, t))).collect();
    let low: Vec<(f64, f64)> = r.theta_points.iter().filter_map(|p| p.theta_bar_low.map(|t| (p.q5_slope, t))).collect();
    let xmax = high.iter().chain(&low).map(|p| p.0).fold(2.0, f64::max);
    let ours = r.theta_law;
    let theirs = ThetaLaw::default();
    let cloud = |points: &[(f64, f64)], speed: f64| -> Cloud {
        (
            points.to_vec(),
            curve(xmax, |x| ours.theta(x, speed).min(cap)),
            curve(xmax, |x| theirs.theta(x, speed).min(cap)),
        )
    };
    let high_cloud = cloud(&high, v_ref);
    let low_cloud = cloud(&low, low_speed);
    let below = |i: usize| r.theta_below.get(i).map_or((0.0, 0.0), |b| (b.fitted_percent, b.paper_percent));
    let (b1, b2) = (below(0), below(1));
    let top = theta_panel(
        format!(
            "{v_ref} m/s, gamma = {:.3} rad: {:.1} % below fitted, {:.1} % below paper (paper: 91.0 %)",
            r.gamma, b1.0, b1.1
        ),
        &high_cloud,
        PALETTE[0],
        23,
        xmax,
    );
    let bottom = theta_panel(
        format!("{low_speed} m/s: {:.1} % below fitted (24), {:.1} % below paper (paper: 96.8 %)", b2.0, b2.1),
        &low_cloud,
        PALETTE[2],
        24,
        xmax,
    );
    panels_png(path, &format!("Fig. 7 ({}): static constant-theta tuning", r.robot), (1100, 1300), &[top, bottom])
}

/// Fig. 8: d_a,min vs |q5′(s*)| per speed, with the fitted (solid) and the paper's (dashed) curves (eqs. 25–26).
///
/// # Errors
/// A message naming `path` when drawing fails.
pub fn fig8_png(path: &Path, r: &TuneResult) -> Result<(), String> {
    let mut speeds: Vec<f64> = Vec::new();
    for p in &r.activation_points {
        if !speeds.contains(&p.speed) {
            speeds.push(p.speed);
        }
    }
    speeds.sort_by(f64::total_cmp);
    let xmax = r.activation_points.iter().map(|p| p.q5_slope).fold(2.0, f64::max);
    let ours: ActivationLaw = r.activation_law;
    let theirs = ActivationLaw::default();
    let mut data: Vec<Drawn> = Vec::new();
    for (i, v) in speeds.iter().enumerate() {
        let pts: Vec<(f64, f64)> = r
            .activation_points
            .iter()
            .filter(|p| p.speed == *v)
            .filter_map(|p| p.activation_min.map(|d| (p.q5_slope, d)))
            .collect();
        let b = r.activation_below.iter().find(|b| b.speed == *v);
        let label = b.map_or(format!("{v} m/s"), |b| {
            format!(
                "{v} m/s ({} feasible, {} not; {:.0} % / {:.0} % of feasible below fit / paper)",
                b.points, b.infeasible, b.fitted_percent_of_feasible, b.paper_percent_of_feasible
            )
        });
        data.push((label, pts, i, Style::Points(2)));
        data.push((format!("fitted {v} m/s"), curve(xmax, |x| ours.activation_distance(x, *v)), i, Style::Line(2)));
        data.push((format!("paper {v} m/s"), curve(xmax, |x| theirs.activation_distance(x, *v)), i, Style::Dashed(1)));
    }
    let series = data
        .iter()
        .map(|(label, points, i, style)| Series {
            label: Some(label.clone()),
            points,
            color: PALETTE[*i % PALETTE.len()],
            style: *style,
        })
        .collect();
    let panel = Panel {
        caption: Some(format!(
            "fitted k = {:.3}, d0 = {:.3}, d1 = {:.3}, q_bar = {:.3}; paper 0.1, −0.027, 0.147, −0.8",
            ours.k, ours.d0, ours.d1, ours.q_bar
        )),
        x_label: "|dq5/ds| at s* (rad/m)".into(),
        y_label: "minimum activation distance d_a,min (m)".into(),
        series,
        x_range: Some((0.0, xmax)),
        ..Panel::default()
    };
    panels_png(path, &format!("Fig. 8 ({}): minimum activation distance", r.robot), (1100, 800), &[panel])
}
