//! PNG charts with `plotters` (bitmap backend, DejaVu Sans embedded through `ab_glyph`: no system fonts).
//!
//! [`panels_png`] draws one or more stacked panels, each with line / dashed / dotted / point series and
//! shaded x intervals; `run` and the campaign's plots (`campaign_plots.rs`) both use it. It calls
//! [`register_fonts`] itself.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

use crate::run::summary::{sas_mode, verdict, violation_json};
use crate::run::{Record, RunResult};
use crate::spec::RunSpec;
use crate::tolerances::{MIN_AXIS_SPAN, MIN_AXIS_SPAN_RELATIVE, MIN_TIME_SPAN_S};

/// Font family name every chart uses.
pub const FONT: &str = "sans-serif";

/// Registers DejaVu Sans (regular, bold, oblique) as [`FONT`] with plotters. Idempotent.
pub fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are valid TrueType fonts shipped by the `dejavu` crate; a failure would only mean
        // unreadable labels, never a crash, so it is ignored.
        let _ = register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let _ = register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
        let _ = register_font(FONT, FontStyle::Oblique, dejavu::sans::oblique());
        let _ = register_font(FONT, FontStyle::Italic, dejavu::sans::oblique());
    });
}

/// Colour-blind-friendly palette (Okabe–Ito, then greys), used in order by the helpers.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(120, 120, 120), // grey
    RGBColor(0, 0, 0),       // black
];

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Style {
    /// Solid line of this width (px).
    Line(u32),
    /// Dashed line of this width (px).
    Dashed(u32),
    /// Dotted line.
    Dotted,
    /// Filled circles of this radius (px).
    Points(u32),
}

/// One data series.
#[derive(Clone, Debug)]
pub struct Series<'a> {
    /// Legend entry (`None`: not in the legend).
    pub label: Option<String>,
    /// The (x, y) points; non-finite points are skipped.
    pub points: &'a [(f64, f64)],
    /// Colour.
    pub color: RGBColor,
    /// Drawing style.
    pub style: Style,
}

/// One chart panel.
#[derive(Clone, Debug, Default)]
pub struct Panel<'a> {
    /// Panel caption (above the plot area), if any.
    pub caption: Option<String>,
    /// X axis description, with unit.
    pub x_label: String,
    /// Y axis description, with unit.
    pub y_label: String,
    /// The series, drawn in order.
    pub series: Vec<Series<'a>>,
    /// Shaded x intervals (drawn first), with one legend entry.
    pub bands: Vec<(f64, f64)>,
    /// Legend entry of the shaded intervals.
    pub band_label: Option<String>,
    /// Fixed x range (default: the data's).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range (default: the data's, padded).
    pub y_range: Option<(f64, f64)>,
    /// Width (px) of a legend column to the right of the plot area; 0: legend inside the plot area.
    pub legend_width: u32,
    /// With the legend inside: lower left instead of upper right.
    pub legend_lower_left: bool,
}

fn finite_points<'a>(points: &'a [(f64, f64)]) -> impl Iterator<Item = (f64, f64)> + Clone + 'a {
    points.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite())
}

/// `[lo, hi]` padded by 5 % (and widened when degenerate).
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(lo.abs()).max(MIN_AXIS_SPAN) {
        let half = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - half, hi + half);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

fn data_ranges(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for s in &panel.series {
        for (x, y) in finite_points(s.points) {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    for &(a, b) in &panel.bands {
        x0 = x0.min(a);
        x1 = x1.max(b);
    }
    let x = panel.x_range.unwrap_or_else(|| if x0 < x1 { (x0, x1) } else { padded(x0, x1) });
    let y = panel.y_range.unwrap_or_else(|| padded(y0, y1));
    (guarded(x), guarded(y))
}

/// Largest axis magnitude drawn. plotters' tick search loops for a very long time on ranges such as
/// ±1e308 (or on a span below the f64 resolution of its ends), so ranges are clamped to something it can
/// label; data beyond is clipped, which a plot of such values loses nothing by.
pub const AXIS_LIMIT: f64 = 1e12;

/// `range` clamped to ±[`AXIS_LIMIT`], with a span of more than [`MIN_AXIS_SPAN_RELATIVE`] of its magnitude.
fn guarded((lo, hi): (f64, f64)) -> (f64, f64) {
    let clamp = |v: f64| if v.is_nan() { 0.0 } else { v.clamp(-AXIS_LIMIT, AXIS_LIMIT) };
    let (lo, hi) = (clamp(lo), clamp(hi));
    let magnitude = lo.abs().max(hi.abs());
    if hi - lo > MIN_AXIS_SPAN_RELATIVE * magnitude && hi - lo > MIN_AXIS_SPAN {
        (lo, hi)
    } else {
        let half = if magnitude == 0.0 { 1.0 } else { 1e-6 * magnitude };
        (lo.min(hi) - half, lo.max(hi) + half)
    }
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, plotters::coord::Shift>, panel: &Panel) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let ((x0, x1), (y0, y1)) = data_ranges(panel);
    let mut builder = ChartBuilder::on(area);
    builder.margin(12).margin_right(24 + panel.legend_width).x_label_area_size(48).y_label_area_size(78);
    if let Some(caption) = &panel.caption {
        builder.caption(caption, (FONT, 18));
    }
    let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?;
    // plotters maps values to i32 pixels with an add that overflows for values far outside the axes:
    // points beyond one axis span outside the plot area are drawn at that distance (invisible anyway).
    let (wx, wy) = (x1 - x0, y1 - y0);
    let clip = move |(x, y): (f64, f64)| (x.clamp(x0 - wx, x1 + wx), y.clamp(y0 - wy, y1 + wy));
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .axis_desc_style((FONT, 16))
        .label_style((FONT, 14))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .x_labels(10)
        .y_labels(8)
        .draw()
        .map_err(err)?;
    let band_color = RGBColor(255, 200, 60);
    let mut entries: Vec<(&str, Option<Style>, RGBColor)> = Vec::new();
    if let (Some(label), false) = (&panel.band_label, panel.bands.is_empty()) {
        entries.push((label.as_str(), None, band_color));
    }
    for s in &panel.series {
        if let Some(label) = &s.label {
            entries.push((label.as_str(), Some(s.style), s.color));
        }
    }
    for (i, &(a, b)) in panel.bands.iter().enumerate() {
        let rect = Rectangle::new([clip((a, y0)), clip((b, y1))], band_color.mix(0.25).filled());
        let drawn = chart.draw_series(std::iter::once(rect)).map_err(err)?;
        if i == 0 {
            if let Some(label) = &panel.band_label {
                drawn
                    .label(label.as_str())
                    .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 22, y + 6)], band_color.mix(0.4).filled()));
            }
        }
    }
    let mut labelled = !panel.bands.is_empty() && panel.band_label.is_some();
    for s in &panel.series {
        let color = s.color;
        let points = finite_points(s.points).map(clip);
        // A line through one point draws nothing (a campaign at one speed): mark the point.
        if !matches!(s.style, Style::Points(_)) && finite_points(s.points).count() == 1 {
            let marks = finite_points(s.points).map(clip).map(|p| Circle::new(p, 4, color.filled()));
            chart.draw_series(marks).map_err(err)?;
        }
        let drawn = match s.style {
            Style::Line(width) => chart.draw_series(LineSeries::new(points, color.stroke_width(width))).map_err(err)?,
            Style::Dashed(width) => {
                chart.draw_series(DashedLineSeries::new(points, 10, 7, color.stroke_width(width))).map_err(err)?
            }
            Style::Dotted => {
                chart.draw_series(DashedLineSeries::new(points, 2, 5, color.stroke_width(2))).map_err(err)?
            }
            Style::Points(r) => {
                chart.draw_series(points.map(|p| Circle::new(p, r, color.mix(0.8).filled()))).map_err(err)?
            }
        };
        if let Some(label) = &s.label {
            labelled = true;
            let style = s.style;
            drawn.label(label.as_str()).legend(move |(x, y)| -> DynElement<'static, DB, (i32, i32)> {
                match style {
                    Style::Points(_) => Circle::new((x + 11, y), 4, color.filled()).into_dyn(),
                    Style::Dashed(w) => {
                        PathElement::new(vec![(x, y), (x + 8, y)], color.stroke_width(w.max(2))).into_dyn()
                    }
                    Style::Dotted => PathElement::new(vec![(x, y), (x + 3, y)], color.stroke_width(2)).into_dyn(),
                    Style::Line(w) => {
                        PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(w.max(2))).into_dyn()
                    }
                }
            });
        }
    }
    if labelled && panel.legend_width > 0 {
        let (width, _) = area.dim_in_pixel();
        let x = i32::try_from(width).unwrap_or(0) - i32::try_from(panel.legend_width).unwrap_or(0) - 4;
        draw_legend(area, &entries, (x, 44), band_color).map_err(err)?;
    } else if labelled {
        chart
            .configure_series_labels()
            .position(if panel.legend_lower_left {
                SeriesLabelPosition::LowerLeft
            } else {
                SeriesLabelPosition::UpperRight
            })
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .label_font((FONT, 14))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

/// A legend column drawn on `area` (outside the plot area) from its top-left corner `(x, y)` (px).
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    entries: &[(&str, Option<Style>, RGBColor)],
    (x, y): (i32, i32),
    band_color: RGBColor,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for (i, (label, style, color)) in entries.iter().enumerate() {
        let yy = y + 22 * i32::try_from(i).unwrap_or(0);
        match style {
            None => area.draw(&Rectangle::new([(x, yy - 6), (x + 24, yy + 6)], band_color.mix(0.4).filled()))?,
            Some(Style::Line(w)) => {
                area.draw(&PathElement::new(vec![(x, yy), (x + 24, yy)], color.stroke_width((*w).max(2))))?
            }
            Some(Style::Dashed(w)) => {
                let style = color.stroke_width((*w).max(2));
                area.draw(&PathElement::new(vec![(x, yy), (x + 9, yy)], style))?;
                area.draw(&PathElement::new(vec![(x + 15, yy), (x + 24, yy)], style))?;
            }
            Some(Style::Dotted) => {
                let style = color.stroke_width(2);
                for dx in [0, 7, 14, 21] {
                    area.draw(&PathElement::new(vec![(x + dx, yy), (x + dx + 3, yy)], style))?;
                }
            }
            Some(Style::Points(_)) => area.draw(&Circle::new((x + 12, yy), 4, color.filled()))?,
        }
        area.draw(&Text::new(label.to_string(), (x + 32, yy - 8), (FONT, 15).into_font()))?;
    }
    Ok(())
}

/// Draws `panels` stacked vertically under `title` into the PNG `path`, `size` = (width, height) px.
///
/// # Errors
/// A message naming `path` when drawing or writing fails.
pub fn panels_png(path: impl AsRef<Path>, title: &str, size: (u32, u32), panels: &[Panel]) -> Result<(), String> {
    register_fonts();
    let path = path.as_ref();
    let fail = |e: String| format!("cannot draw {}: {e}", path.display());
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
    let root = root.titled(title, (FONT, 22)).map_err(|e| fail(e.to_string()))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel).map_err(fail)?;
    }
    root.present().map_err(|e| fail(e.to_string()))?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------------------
// The plots of `wristpass run`: joints.png and deviation.png
// ---------------------------------------------------------------------------------------------------------

/// Intervals of `t` where `on(record)` holds.
fn intervals(records: &[Record], on: impl Fn(&Record) -> bool) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start: Option<f64> = None;
    let mut last_t = 0.0;
    for r in records {
        match (on(r), start) {
            (true, None) => start = Some(r.t),
            (false, Some(s)) => {
                out.push((s, r.t));
                start = None;
            }
            _ => {}
        }
        last_t = r.t;
    }
    if let Some(s) = start {
        out.push((s, last_t));
    }
    out
}

/// Bound lines: (points, joint whose colour to use — `None` when all joints share the bound —, legend label).
type BoundLines = Vec<(Vec<(f64, f64)>, Option<usize>, Option<String>)>;

/// The y axis of a `joints.png` panel is clipped at this multiple of the largest bound, so that the
/// bounds stay readable when a run without the SAS exceeds them by orders of magnitude.
const CLIP_BOUND_MULTIPLE: f64 = 3.0;

/// What one panel of `joints.png` shows.
struct JointPanel<'a> {
    /// Per joint (t, value), already clamped to ±`top`.
    data: Vec<Vec<(f64, f64)>>,
    bounds: BoundLines,
    top: f64,
    caption: String,
    y_label: &'a str,
    violation: Vec<(f64, f64)>,
}

impl<'a> JointPanel<'a> {
    fn new(
        raw: Vec<Vec<(f64, f64)>>,
        (lo, hi): ([f64; 6], [f64; 6]),
        x_range: (f64, f64),
        peak_ratio: f64,
        violation_t: Option<f64>,
        (name, y_label): (&str, &'a str),
    ) -> Self {
        let (t0, t1) = x_range;
        let uniform = lo.iter().all(|v| *v == lo[0]) && hi.iter().all(|v| *v == hi[0]);
        let bounds: BoundLines = if uniform {
            vec![
                (vec![(t0, hi[0]), (t1, hi[0])], None, Some("bound".to_string())),
                (vec![(t0, lo[0]), (t1, lo[0])], None, None),
            ]
        } else {
            // One pair of lines per distinct bound, coloured as its first joint, labelled with its joints.
            let mut lines = BoundLines::new();
            let mut done = [false; 6];
            for j in 0..6 {
                if done[j] {
                    continue;
                }
                let group: Vec<usize> = (j..6).filter(|&k| lo[k] == lo[j] && hi[k] == hi[j]).collect();
                let names: Vec<String> = group.iter().map(|k| format!("q{}", k + 1)).collect();
                for &k in &group {
                    done[k] = true;
                }
                lines.push((vec![(t0, hi[j]), (t1, hi[j])], Some(j), Some(format!("bound {}", names.join(", ")))));
                lines.push((vec![(t0, lo[j]), (t1, lo[j])], Some(j), None));
            }
            lines
        };
        let peak = raw.iter().flatten().map(|(_, v)| v.abs()).filter(|v| v.is_finite()).fold(0.0, f64::max);
        let bound = lo.iter().chain(&hi).map(|v| v.abs()).fold(0.0, f64::max);
        let clipped = peak > CLIP_BOUND_MULTIPLE * bound;
        let top = if clipped { CLIP_BOUND_MULTIPLE * bound } else { 1.12 * peak.max(bound) };
        let data = raw.into_iter().map(|d| d.into_iter().map(|(t, v)| (t, v.clamp(-top, top))).collect()).collect();
        let mut caption = format!("joint {name} (backward differences): peak {peak_ratio:.3}× bound");
        if clipped {
            caption += &format!(" — y axis clipped at {CLIP_BOUND_MULTIPLE}× bound");
        }
        let violation = violation_t.map_or_else(Vec::new, |t| vec![(t, -top), (t, top)]);
        Self { data, bounds, top, caption, y_label, violation }
    }

    fn panel(&self, active: &[(f64, f64)], x_range: (f64, f64)) -> Panel<'_> {
        let mut series = Vec::with_capacity(16);
        for (j, points) in self.data.iter().enumerate() {
            series.push(Series {
                label: Some(format!("q{}", j + 1)),
                points: points.as_slice(),
                color: PALETTE[j],
                style: Style::Line(2),
            });
        }
        for (points, joint, label) in &self.bounds {
            series.push(Series {
                label: label.clone(),
                points: points.as_slice(),
                color: joint.map_or(RGB_BLACK, |j| PALETTE[j]),
                style: Style::Dashed(2),
            });
        }
        if !self.violation.is_empty() {
            series.push(Series {
                label: Some("first violation".to_string()),
                points: &self.violation,
                color: RGB_RED,
                style: Style::Dashed(1),
            });
        }
        Panel {
            caption: Some(self.caption.clone()),
            x_label: "t [s]".to_string(),
            y_label: self.y_label.to_string(),
            series,
            bands: active.to_vec(),
            band_label: (!active.is_empty()).then(|| "SAS active".to_string()),
            x_range: Some(x_range),
            y_range: Some((-self.top, self.top)),
            legend_width: 170,
            legend_lower_left: false,
        }
    }
}

/// `joints.png`: joint velocities and accelerations against their bounds, the SAS windows shaded.
pub(crate) fn write_joint_plot(path: &Path, spec: &RunSpec, result: &RunResult) -> Result<(), String> {
    let records = &result.records;
    let (t0, t1) = (records.first().map_or(0.0, |r| r.t), records.last().map_or(1.0, |r| r.t));
    let x_range = (t0, t1.max(t0 + MIN_TIME_SPAN_S));
    let velocity = (0..6).map(|j| records.iter().map(|r| (r.t, r.out.qd[j])).collect()).collect();
    let acceleration = (0..6).map(|j| records.iter().map(|r| (r.t, r.out.qdd[j])).collect()).collect();
    let b = &spec.bounds;
    let c = &result.checker;
    let violation_t = |kind: &str| {
        c.first_violation.as_ref().map(|v| violation_json(spec, result, v)).filter(|v| v.kind == kind).map(|v| v.t_s)
    };
    let active = intervals(records, |r| r.out.active);
    let velocity = JointPanel::new(
        velocity,
        (b.velocity_min, b.velocity_max),
        x_range,
        c.peak_velocity_ratio,
        violation_t("velocity"),
        ("velocities", "dq/dt [rad/s]"),
    );
    let acceleration = JointPanel::new(
        acceleration,
        (b.acceleration_min, b.acceleration_max),
        x_range,
        c.peak_acceleration_ratio,
        violation_t("acceleration"),
        ("accelerations", "d²q/dt² [rad/s²]"),
    );
    let panels = [velocity.panel(&active, x_range), acceleration.panel(&active, x_range)];
    let title = format!("{} — {} — {}", spec.title, sas_mode(spec), verdict(spec, result));
    panels_png(path, &title, (1500, 1000), &panels)
}

const RGB_BLACK: plotters::style::RGBColor = plotters::style::RGBColor(40, 40, 40);
const RGB_RED: plotters::style::RGBColor = plotters::style::RGBColor(200, 0, 0);

/// `deviation.png`: the commanded θ̃, its reference and the measured FK deviation.
pub(crate) fn write_deviation_plot(path: &Path, spec: &RunSpec, result: &RunResult) -> Result<(), String> {
    let records = &result.records;
    let (t0, t1) = (records.first().map_or(0.0, |r| r.t), records.last().map_or(1.0, |r| r.t));
    let theta: Vec<(f64, f64)> = records.iter().map(|r| (r.t, r.out.theta)).collect();
    let reference: Vec<(f64, f64)> = records.iter().map(|r| (r.t, r.out.reference)).collect();
    let stride = (records.len() / 120).max(1);
    let measured: Vec<(f64, f64)> = records.iter().step_by(stride).map(|r| (r.t, r.deviation)).collect();
    let cap = spec.config.max_deviation;
    let cap_line = vec![(t0, cap), (t1, cap)];
    let windows = intervals(records, |r| r.out.reference != 0.0);
    let peak = theta.iter().chain(&reference).chain(&measured).map(|(_, v)| v.abs()).fold(0.0, f64::max);
    let top = 1.1 * peak.max(cap);
    let bottom = theta.iter().map(|(_, v)| *v).fold(0.0, f64::min).min(0.0) * 1.1 - 0.02 * top;
    let series = vec![
        Series {
            label: Some("θ~ commanded (filter output)".into()),
            points: &theta,
            color: PALETTE[0],
            style: Style::Line(3),
        },
        Series { label: Some("θ (reference)".into()), points: &reference, color: PALETTE[1], style: Style::Dashed(2) },
        Series {
            label: Some("measured: angle(Rᵀ R_FK(q))".into()),
            points: &measured,
            color: PALETTE[2],
            style: Style::Points(3),
        },
        Series { label: Some("max deviation".into()), points: &cap_line, color: RGB_BLACK, style: Style::Dashed(1) },
    ];
    let caption = if spec.sas_enabled {
        format!("orientation deviation, max {:.4} rad (allowed {cap} rad)", result.max_deviation())
    } else {
        "SAS off: the orientation is never modified".to_string()
    };
    let panel = Panel {
        caption: Some(caption),
        x_label: "t [s]".to_string(),
        y_label: "deviation angle [rad]".to_string(),
        series,
        bands: windows.clone(),
        band_label: (!windows.is_empty()).then(|| "activation window".to_string()),
        x_range: Some((t0, t1.max(t0 + MIN_TIME_SPAN_S))),
        y_range: Some((bottom, top)),
        legend_width: 270,
        legend_lower_left: false,
    };
    let title = format!("{} — {} — {}", spec.title, sas_mode(spec), verdict(spec, result));
    panels_png(path, &title, (1500, 650), &[panel])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A line series of one point (a campaign at one speed) is marked; it drew nothing.
    #[test]
    fn a_one_point_line_is_visible() {
        register_fonts();
        let (w, h) = (400u32, 300u32);
        let point = [(0.4, 50.0)];
        let other = [(0.1, 10.0), (0.4, 90.0)];
        let color = PALETTE[3];
        let count = |style| {
            let mut buffer = vec![0u8; (w * h * 3) as usize];
            {
                let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
                root.fill(&WHITE).unwrap();
                let series = vec![
                    Series { label: None, points: &point, color, style },
                    Series { label: None, points: &other, color: PALETTE[0], style: Style::Line(1) },
                ];
                draw_panel(&root, &Panel { series, ..Panel::default() }).unwrap();
                root.present().unwrap();
            }
            let rgb = color.rgb();
            buffer.chunks(3).filter(|p| (p[0], p[1], p[2]) == rgb).count()
        };
        for style in [Style::Line(2), Style::Dashed(2), Style::Dotted] {
            assert!(count(style) > 20, "{style:?}: {} pixels", count(style));
        }
    }

    #[test]
    fn helpers_write_non_trivial_pngs() {
        let dir = std::env::temp_dir().join(format!("wristpass-plots-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let a: Vec<(f64, f64)> = (0..50).map(|i| (i as f64, (i as f64 * 0.2).sin())).collect();
        let b: Vec<(f64, f64)> = vec![(0.0, 0.0), (49.0, 1.0), (f64::NAN, 2.0)];
        let series = |style| vec![Series { label: Some("a".into()), points: &a, color: PALETTE[0], style }];
        let scatter = dir.join("scatter.png");
        let mut fit = series(Style::Points(3));
        fit.push(Series { label: Some("fit".into()), points: &b, color: PALETTE[1], style: Style::Line(2) });
        let panel = Panel { x_label: "x [m]".into(), y_label: "y [rad]".into(), series: fit, ..Panel::default() };
        panels_png(&scatter, "scatter θ", (1000, 700), &[panel]).unwrap();
        let line = dir.join("line.png");
        let mut lines = series(Style::Dotted);
        lines.push(Series { label: None, points: &b, color: PALETTE[2], style: Style::Dashed(1) });
        let panel = Panel { series: lines, legend_lower_left: true, ..Panel::default() };
        panels_png(&line, "line", (1000, 700), &[panel]).unwrap();
        let empty = dir.join("empty.png");
        panels_png(&empty, "empty", (1000, 700), &[Panel::default()]).unwrap();
        for p in [scatter, line, empty] {
            assert!(std::fs::metadata(&p).unwrap().len() > 2000, "{}", p.display());
        }
        // Absurd values (a bound of 1e308 rad/s) do not hang the tick search: the axes are clamped.
        let huge: Vec<(f64, f64)> = vec![(0.0, -1e308), (1.0, 1e308), (1.0 + 1e-300, 5.0)];
        let start = std::time::Instant::now();
        for (x_range, y_range) in
            [(None, None), (Some((0.0, 1e300)), Some((-f64::MAX, f64::MAX))), (None, Some((1e9, 1e9)))]
        {
            let series = vec![Series { label: None, points: &huge, color: PALETTE[0], style: Style::Line(1) }];
            let panel = Panel { series, x_range, y_range, ..Panel::default() };
            panels_png(dir.join("huge.png"), "huge", (600, 400), &[panel]).unwrap();
        }
        assert!(start.elapsed().as_secs() < 10, "{:?}", start.elapsed());
        assert_eq!(guarded((f64::NEG_INFINITY, f64::NAN)), (-AXIS_LIMIT, 0.0));
        // Set WRISTPASS_KEEP_TEST_PLOTS to look at them.
        if std::env::var_os("WRISTPASS_KEEP_TEST_PLOTS").is_none() {
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }
}
