//! Every floating-point tolerance of the command-line tool, in one place, with its unit and its reason. The
//! core's tolerances are in `wristpass::tolerances`; the ones here only decide what the tool reports or
//! draws, never what the SAS computes.

/// `wristpass run` warns that a program ending in motion leaves its last part unsampled when the end lies
/// after the last sample by more than this fraction of the sample time (dimensionless). The program snaps a
/// sample to its end within [`wristpass::tolerances::SAMPLE_SNAP_RELATIVE`], so a gap this small is rounding
/// of the sample instants, not motion left out.
pub const END_LEFTOVER_RELATIVE: f64 = 1e-9;

/// `wristpass run` warns that a segment is too short to reach its speed when its peak speed is below the
/// requested one by more than this fraction of it (dimensionless): the time laws compute the peak in closed
/// form, so a smaller shortfall is rounding.
pub const PEAK_SPEED_SHORTFALL_RELATIVE: f64 = 1e-9;

/// Plots: the time axis of a run's plot spans at least this (s), so that a run of one sample still gives a
/// drawable axis (plotters needs a non-empty range).
pub const MIN_TIME_SPAN_S: f64 = 1e-9;

/// Plots: an axis range narrower than this fraction of its magnitude (dimensionless) is widened, because
/// plotters' tick search does not finish on a span near the f64 resolution of its ends.
pub const MIN_AXIS_SPAN_RELATIVE: f64 = 1e-9;

/// Plots: an axis range narrower than this (in the axis' unit) counts as empty and is widened; it only keeps
/// the relative tests of [`MIN_AXIS_SPAN_RELATIVE`] meaningful for ranges at zero.
pub const MIN_AXIS_SPAN: f64 = 1e-300;
