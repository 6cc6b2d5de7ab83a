//! Segments, fixed-capacity programs of segments, and the per-sample evaluation.

use nalgebra::{Rotation3, Vector3};

use super::orientation::check_rotation;
use super::{
    check_positive, Orientation, Path, TimeLaw, TrajectoryError, JUNCTION_ORIENTATION_RAD, JUNCTION_POSITION_M,
    JUNCTION_SPEED_RELATIVE, LENGTH_AGREEMENT_RELATIVE, SAMPLE_SNAP_RELATIVE,
};
use crate::math;
use crate::tolerances::GRID_OFFSET_SNAP_RELATIVE;

/// One trajectory sample, base frame, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time (s): program time for [`Program::sample`], local time for [`Segment::sample_at`].
    pub t: f64,
    /// Arc length `s` along the current segment (m).
    pub s: f64,
    /// Path speed `ṡ` (m/s).
    pub speed: f64,
    /// Path acceleration `s̈` (m/s²).
    pub path_acceleration: f64,
    /// Position `p(s)` (m).
    pub position: Vector3<f64>,
    /// Velocity `v = p′ ṡ` (m/s).
    pub velocity: Vector3<f64>,
    /// Acceleration `a = p′ s̈ + p″ ṡ²` (m/s²).
    pub acceleration: Vector3<f64>,
    /// Orientation `R(s)`.
    pub rotation: Rotation3<f64>,
    /// Angular velocity `ω = w ṡ` (rad/s).
    pub angular_velocity: Vector3<f64>,
    /// Angular acceleration `α = w s̈ + w′ ṡ²` (rad/s²).
    pub angular_acceleration: Vector3<f64>,
    /// Index of the segment this sample belongs to (0 for [`Segment::sample_at`]).
    pub segment_index: usize,
}

impl Default for Sample {
    /// All zeros, identity rotation: a cheap value to create before the sampling loop.
    fn default() -> Self {
        Self {
            t: 0.0,
            s: 0.0,
            speed: 0.0,
            path_acceleration: 0.0,
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            rotation: Rotation3::identity(),
            angular_velocity: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
            segment_index: 0,
        }
    }
}

/// A path, the orientation along it and the time law that runs along it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Geometric path `p(s)`.
    pub path: Path,
    /// Orientation `R(s)`.
    pub orientation: Orientation,
    /// Time law `s(t)`.
    pub time_law: TimeLaw,
}

impl Segment {
    /// A segment; checks that the lengths of the path, of the time law and (for SLERP) of the orientation
    /// agree within [`LENGTH_AGREEMENT_RELATIVE`](super::LENGTH_AGREEMENT_RELATIVE).
    ///
    /// # Errors
    /// [`TrajectoryError::LengthMismatch`] naming `"segment.time_law"` or `"segment.orientation"`;
    /// [`TrajectoryError::NonFinite`] / [`TrajectoryError::NotOrthonormal`] naming
    /// `"segment.orientation"` when a constant orientation is not a proper rotation.
    pub fn new(path: Path, orientation: Orientation, time_law: TimeLaw) -> Result<Self, TrajectoryError> {
        let segment = Self { path, orientation, time_law };
        segment.check()?;
        Ok(segment)
    }

    fn check(&self) -> Result<(), TrajectoryError> {
        let expected = self.path.length();
        let tolerance = LENGTH_AGREEMENT_RELATIVE * expected;
        let found = self.time_law.length();
        if math::abs(found - expected) > tolerance {
            return Err(TrajectoryError::LengthMismatch { field: "segment.time_law", expected, found });
        }
        if let Orientation::Constant(rotation) = &self.orientation {
            check_rotation("segment.orientation", rotation)?;
        }
        if let Some(found) = self.orientation.path_length() {
            if math::abs(found - expected) > tolerance {
                return Err(TrajectoryError::LengthMismatch { field: "segment.orientation", expected, found });
            }
        }
        Ok(())
    }

    /// Duration of the time law (s).
    pub fn duration(&self) -> f64 {
        self.time_law.duration()
    }

    /// Writes the sample at local time `t` (s, clamped to `[0, T]`) into `out` (`out.t = t`,
    /// `out.segment_index = 0`). No allocation, no panic.
    #[inline]
    pub fn sample_at(&self, t: f64, out: &mut Sample) {
        let state = self.time_law.at(t);
        let point = self.path.point(state.s);
        let pose = self.orientation.at(state.s);
        let speed_squared = state.speed * state.speed;
        out.t = t;
        out.s = state.s;
        out.speed = state.speed;
        out.path_acceleration = state.acceleration;
        out.position = point.position;
        out.velocity = point.tangent * state.speed;
        out.acceleration = point.tangent * state.acceleration + point.curvature_vector * speed_squared;
        out.rotation = pose.rotation;
        out.angular_velocity = pose.angular_rate * state.speed;
        out.angular_acceleration =
            pose.angular_rate * state.acceleration + pose.angular_rate_derivative * speed_squared;
        out.segment_index = 0;
    }

    /// Position (m) and orientation at arc length `s` (m, clamped to `[0, L]`).
    pub fn pose_at_s(&self, s: f64) -> (Vector3<f64>, Rotation3<f64>) {
        (self.path.point(s).position, self.orientation.at(s).rotation)
    }
}

/// A fixed-capacity program of up to `N` segments run one after the other (no allocation).
///
/// Sampling: every sample lies on the controller's grid, `t_k = k·Ts`, for `k = 0..=m`, `m = ⌊T/Ts⌋`
/// (when `T − m·Ts` is within [`SAMPLE_SNAP_RELATIVE`](super::SAMPLE_SNAP_RELATIVE)`·Ts`, sample `m` is
/// evaluated at exactly `T`). When the remainder is larger:
/// * a program that ends **at rest** gets one more sample at `t = (m + 1)·Ts`, holding the end pose, so the
///   last sample is the end of the program and the robot is at rest there: its speed, velocity, path and
///   Cartesian accelerations, angular velocity and angular acceleration are zero (not the left limit of the
///   law's last ramp at `T`);
/// * a program that ends **in motion** (e.g. a constant-speed segment entered and left at speed) stops at
///   `t_m`: holding the end pose for a shortened period would be a fake stop that the backward differences
///   of a drive see as a deceleration spike. The last `< Ts` of motion belongs to whatever follows.
///
/// A sample whose time lies in `[start_j, start_j + T_j)` belongs to segment `j` (the last segment also owns
/// its end instant) and is evaluated at local time `t − start_j`.
#[derive(Clone, Debug)]
pub struct Program<const N: usize> {
    segments: heapless::Vec<Segment, N>,
    /// Program time at which each segment starts (one per segment).
    starts: heapless::Vec<f64, N>,
    sample_time: f64,
    duration: f64,
    sample_count: usize,
}

impl<const N: usize> Program<N> {
    /// An empty program sampled every `sample_time` (s).
    ///
    /// # Errors
    /// [`TrajectoryError::NonFinite`] / [`TrajectoryError::NonPositive`] naming `"sample_time"`.
    pub fn new(sample_time: f64) -> Result<Self, TrajectoryError> {
        check_positive("sample_time", sample_time)?;
        Ok(Self {
            segments: heapless::Vec::new(),
            starts: heapless::Vec::new(),
            sample_time,
            duration: 0.0,
            sample_count: 0,
        })
    }

    /// Appends a segment.
    ///
    /// # Errors
    /// [`TrajectoryError::ProgramFull`] when `N` segments are already there;
    /// [`TrajectoryError::LengthMismatch`] as in [`Segment::new`];
    /// [`TrajectoryError::Discontinuity`] naming the new segment's index and `"position"`
    /// (gap > [`JUNCTION_POSITION_M`](super::JUNCTION_POSITION_M)), `"orientation"`
    /// (> [`JUNCTION_ORIENTATION_RAD`](super::JUNCTION_ORIENTATION_RAD)) or `"speed"` (`ṡ` jump >
    /// [`JUNCTION_SPEED_RELATIVE`](super::JUNCTION_SPEED_RELATIVE) of the larger speed) when it does not continue
    /// the previous segment.
    pub fn push(&mut self, segment: Segment) -> Result<(), TrajectoryError> {
        let index = self.segments.len();
        if self.segments.is_full() {
            return Err(TrajectoryError::ProgramFull { capacity: N });
        }
        segment.check()?;
        if let Some(previous) = self.segments().last() {
            let gap = (segment.path.start() - previous.path.end()).norm();
            if gap.is_nan() || gap > JUNCTION_POSITION_M {
                return Err(discontinuity(index, "position", gap, JUNCTION_POSITION_M));
            }
            let gap = math::rotation_angle_between(&previous.orientation.end(), &segment.orientation.start());
            if gap.is_nan() || gap > JUNCTION_ORIENTATION_RAD {
                return Err(discontinuity(index, "orientation", gap, JUNCTION_ORIENTATION_RAD));
            }
            let (before, after) = (previous.time_law.end_speed(), segment.time_law.start_speed());
            let (gap, tolerance) = (math::abs(after - before), JUNCTION_SPEED_RELATIVE * before.max(after));
            if gap.is_nan() || gap > tolerance {
                return Err(discontinuity(index, "speed", gap, tolerance));
            }
        }
        // Both have room: they always hold as many entries, and `segments` is not full.
        if self.segments.push(segment).is_err() || self.starts.push(self.duration).is_err() {
            return Err(TrajectoryError::ProgramFull { capacity: N });
        }
        self.duration += segment.duration();
        self.sample_count = self.count_samples();
        Ok(())
    }

    fn count_samples(&self) -> usize {
        if self.segments.is_empty() {
            return 0;
        }
        let (m, snapped) = self.grid();
        let ends_at_rest = self.segments().last().is_some_and(|s| s.time_law.end_speed() == 0.0);
        if !snapped && ends_at_rest {
            m.saturating_add(2)
        } else {
            m.saturating_add(1)
        }
    }

    /// `(m, snapped)`: the last grid index `m` with `m·Ts ≤ T`, and whether `T` is a whole number of periods
    /// up to [`SAMPLE_SNAP_RELATIVE`] (on either side, so that rounding of `T/Ts` does not lose a period).
    fn grid(&self) -> (usize, bool) {
        let ratio = self.duration / self.sample_time;
        let nearest = math::round(ratio);
        // `as` saturates: an absurdly small Ts gives usize::MAX samples, not a panic.
        if math::abs(ratio - nearest) <= SAMPLE_SNAP_RELATIVE {
            (nearest as usize, true)
        } else {
            (math::floor(ratio) as usize, false)
        }
    }

    /// True when the last sample is evaluated at exactly `T` (the remainder `T − m·Ts` is negligible).
    fn last_sample_snapped(&self) -> bool {
        self.grid().1
    }

    /// The segments pushed so far.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// True when the first segment's time law starts at speed 0: the robot stands at the start pose.
    pub fn starts_at_rest(&self) -> bool {
        self.segments().first().is_some_and(|s| s.time_law.start_speed() == 0.0)
    }

    /// Sample time `Ts` (s).
    pub fn sample_time(&self) -> f64 {
        self.sample_time
    }

    /// Total duration `T` (s), the sum of the segment durations.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Program time (s) at which segment `index` starts, `None` past the last segment.
    pub fn segment_start_time(&self, index: usize) -> Option<f64> {
        self.starts.get(index).copied()
    }

    /// Time (s) from the start of segment `index` to its first sample on the program's grid, in `[0, Ts)`:
    /// the look-ahead of a later segment must simulate the samples the controller will feed it. 0 when the
    /// first sample lies within [`GRID_OFFSET_SNAP_RELATIVE`]`·Ts` of the start. `None` past the last
    /// segment.
    pub fn first_sample_offset(&self, index: usize) -> Option<f64> {
        let start = self.segment_start_time(index)?;
        let ts = self.sample_time;
        // The first k with k·Ts ≥ start: sample k belongs to the last segment starting at or before k·Ts
        // (`sample_at_time`); the steps correct the rounding of start / Ts.
        let mut k = math::floor(start / ts);
        for _ in 0..3 {
            if k * ts < start {
                k += 1.0;
            }
        }
        if k >= 1.0 && (k - 1.0) * ts >= start {
            k -= 1.0;
        }
        let offset = k * ts - start;
        Some(if offset < GRID_OFFSET_SNAP_RELATIVE * ts { 0.0 } else { offset.min(ts * (1.0 - f64::EPSILON)) })
    }

    /// Number of samples (0 for an empty program); see the type documentation.
    pub fn sample_count(&self) -> usize {
        self.sample_count
    }

    /// Program time (s) of sample `k` (meaningful for `k < sample_count()`): `k·Ts`, except a snapped last
    /// sample, which is at exactly `T`.
    pub fn sample_instant(&self, k: usize) -> f64 {
        instant(k, self.sample_count, self.last_sample_snapped(), self.duration, self.sample_time)
    }

    /// Where segment `index`'s samples fall on this program's grid, for simulating exactly the samples
    /// [`Program::sample`] gives it (the look-ahead of a later segment, [`crate::sas::Sas::begin_segment_on`]).
    /// `None` past the last segment.
    pub fn segment_grid(&self, index: usize) -> Option<SegmentGrid> {
        let start = self.segment_start_time(index)?;
        let snapped = self.last_sample_snapped();
        // The first sample at or after the start (`sample_at_time` gives it to this segment or a later one).
        let mut first = math::floor(start / self.sample_time).max(0.0) as usize;
        while first < self.sample_count && self.sample_instant(first) < start {
            first += 1;
        }
        while first > 0 && self.sample_instant(first - 1) >= start {
            first -= 1;
        }
        Some(SegmentGrid {
            index,
            first_sample: first,
            start,
            next_start: self.segment_start_time(index + 1),
            sample_time: self.sample_time,
            duration: self.duration,
            sample_count: self.sample_count,
            snapped,
        })
    }

    /// Writes sample `k` into `out`; returns `false` (leaving `out` untouched) when `k ≥ sample_count()`.
    /// No allocation, no panic.
    #[inline]
    pub fn sample(&self, k: usize, out: &mut Sample) -> bool {
        if k >= self.sample_count {
            return false;
        }
        let t = self.sample_instant(k);
        // The extra sample of a program ending at rest lies past T and holds the end pose, at rest.
        let ok = self.sample_at_time(t, out);
        out.t = t;
        ok
    }

    /// Writes the sample at program time `t` (s, clamped to `[0, T]`) into `out`; returns `false` (leaving
    /// `out` untouched) for an empty program. Past `T`, a program that ends at rest holds its end pose at
    /// rest (every rate and acceleration zero); one that ends in motion gives its state at `T`. No
    /// allocation, no panic.
    pub fn sample_at_time(&self, t: f64, out: &mut Sample) -> bool {
        let segments = self.segments();
        let starts = &self.starts[..];
        let Some(last) = segments.len().checked_sub(1) else {
            return false;
        };
        let past_end = t > self.duration;
        let t = t.clamp(0.0, self.duration);
        // First segment starting after t, minus one; the last segment owns the final instant.
        let index = starts.partition_point(|&start| start <= t).saturating_sub(1).min(last);
        let (Some(segment), Some(&start)) = (segments.get(index), starts.get(index)) else {
            return false;
        };
        segment.sample_at(local_time(t, start, self.duration, segment), out);
        if past_end {
            hold_if_at_rest(segment, out);
        }
        out.t = t;
        out.segment_index = index;
        true
    }

    /// An iterator-like sampler over all samples, from `k = 0`.
    pub fn sampler(&self) -> Sampler<'_, N> {
        Sampler { program: self, next: 0 }
    }
}

/// Program time of sample `k`: `k·Ts`, or exactly `T` for a snapped last sample ([`Program::sample_instant`]).
fn instant(k: usize, sample_count: usize, snapped: bool, duration: f64, sample_time: f64) -> f64 {
    if k.saturating_add(1) >= sample_count && snapped {
        duration
    } else {
        k as f64 * sample_time
    }
}

/// Time on `segment` (starting at program time `start`) of program time `t` in `[0, T]`: the last segment
/// owns the final instant, evaluated at its own end.
fn local_time(t: f64, start: f64, duration: f64, segment: &Segment) -> f64 {
    if t >= duration {
        segment.duration()
    } else {
        t - start
    }
}

/// Where one segment's samples fall on its program's grid ([`Program::segment_grid`]): enough to give
/// sample `j` of the segment exactly as [`Program::sample`] gives program sample `first_sample + j`, bit
/// for bit, without the program.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentGrid {
    index: usize,
    first_sample: usize,
    start: f64,
    next_start: Option<f64>,
    sample_time: f64,
    duration: f64,
    sample_count: usize,
    snapped: bool,
}

impl SegmentGrid {
    /// Program sample index of the segment's first sample (the program's sample count when it has none).
    pub fn first_sample(&self) -> usize {
        self.first_sample
    }

    /// The program's sample time (s).
    pub fn sample_time(&self) -> f64 {
        self.sample_time
    }

    /// Writes the segment's sample `j` (program sample `first_sample() + j`) of `segment`, the segment
    /// this grid was made for, into `out`, as [`Program::sample`] does; `false` once the samples belong to
    /// the next segment or the program is over.
    pub fn sample(&self, segment: &Segment, j: usize, out: &mut Sample) -> bool {
        let Some(k) = self.first_sample.checked_add(j) else {
            return false;
        };
        if k >= self.sample_count {
            return false;
        }
        let t = instant(k, self.sample_count, self.snapped, self.duration, self.sample_time);
        let clamped = t.clamp(0.0, self.duration);
        if clamped < self.start || self.next_start.is_some_and(|next| clamped >= next) {
            return false;
        }
        segment.sample_at(local_time(clamped, self.start, self.duration, segment), out);
        if t > self.duration {
            hold_if_at_rest(segment, out);
        }
        out.t = t;
        out.segment_index = self.index;
        true
    }
}

/// A sample past the end of a program whose last segment ends at rest holds the end pose: zero speed,
/// velocity and accelerations (the law's `s̈` at `T` is the left limit of its last ramp, not the hold).
/// A program that ends in motion keeps its state at `T`.
fn hold_if_at_rest(last: &Segment, out: &mut Sample) {
    if last.time_law.end_speed() == 0.0 {
        out.speed = 0.0;
        out.path_acceleration = 0.0;
        out.velocity = Vector3::zeros();
        out.acceleration = Vector3::zeros();
        out.angular_velocity = Vector3::zeros();
        out.angular_acceleration = Vector3::zeros();
    }
}

/// Walks through a [`Program`]'s samples in order (also an [`Iterator`] of [`Sample`]s).
#[derive(Clone, Debug)]
pub struct Sampler<'a, const N: usize> {
    program: &'a Program<N>,
    next: usize,
}

impl<const N: usize> Sampler<'_, N> {
    /// Writes the next sample into `out`; `false` (leaving `out` untouched) past the end.
    #[inline]
    pub fn next_sample(&mut self, out: &mut Sample) -> bool {
        let produced = self.program.sample(self.next, out);
        if produced {
            self.next += 1;
        }
        produced
    }

    /// Index of the next sample.
    pub fn position(&self) -> usize {
        self.next
    }
}

impl<const N: usize> Iterator for Sampler<'_, N> {
    type Item = Sample;

    fn next(&mut self) -> Option<Sample> {
        let mut out = Sample::default();
        self.next_sample(&mut out).then_some(out)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let remaining = self.program.sample_count().saturating_sub(self.next);
        (remaining, Some(remaining))
    }
}

fn discontinuity(segment: usize, field: &'static str, gap: f64, tolerance: f64) -> TrajectoryError {
    TrajectoryError::Discontinuity { segment, field, gap, tolerance }
}
