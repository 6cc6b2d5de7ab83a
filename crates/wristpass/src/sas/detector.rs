//! Singularity detector (paper Fig. 4; `docs/sas.md`): once per segment, at planning time, find where the
//! path comes close to the wrist singularity (local minima of |q5(s)| on the branch-continuous IK), and
//! give s*, |q5′(s*)|, the planned speed there and q(s*).

use crate::kinematics::{IkError, Joints, Robot};
use crate::math::{abs, sqrt};
use crate::tolerances::NEED_TEST_RESOLVED_STEPS;
use crate::trajectory::{Orientation, Path, Segment};

use super::config::{DetectorConfig, JointBounds, SlopeMeasure, StarDistance};

/// Most singular points handled per segment (further ones are counted and reported, not managed).
pub const MAX_SINGULARITIES: usize = 4;

/// Samples kept behind the march to restart the IK near s* without re-marching from the start.
const RING: usize = 64;

/// One wrist-singular point ahead on the path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Singularity {
    /// s_sing: arc length of the minimum of |q5| (m).
    pub s_singular: f64,
    /// |q5| at the minimum (rad): 0 for a crossing, > 0 for a near miss.
    pub min_abs_q5: f64,
    /// s* (m): s_sing − δ, the distance δ scaled by `DetectorConfig::star_distance` (with
    /// [`super::StarDistance::WidthScaled`], δ + F·w for a minimum of
    /// half-width w) and capped by `max_star_distance`, clipped at 0 (`docs/sas.md`, detector step 4).
    pub s_star: f64,
    /// |q5′(s*)| (rad/m).
    pub q5_slope: f64,
    /// Planned tool speed ‖v_T‖ at s* (m/s).
    pub speed: f64,
    /// Nominal joints at s* (branch-continuous from the segment start).
    pub q_star: Joints,
    /// Nominal joints at s_sing.
    pub q_singular: Joints,
    /// The minimum lies at the end of the segment (the singularity may continue into the next one).
    pub at_segment_end: bool,
    /// Half-width w of the |q5| minimum (m): |q5| at the minimum over the slope of the hyperbola's
    /// asymptote through |q5(s*)| (`docs/sas.md`, detector); 0 for a crossing, and when no slope is found.
    pub half_width: f64,
}

/// What the detector found on one segment.
#[derive(Clone, Debug, PartialEq)]
pub struct Detection {
    items: heapless::Vec<Singularity, MAX_SINGULARITIES>,
    /// Minima below the threshold, including any beyond [`MAX_SINGULARITIES`].
    pub minima_found: usize,
    /// Smallest |q5| met on the whole segment (rad).
    pub min_abs_q5: f64,
    /// The nominal path's joint motion per metre, from the same march (the need test of
    /// [`Activation::WhenNeeded`](super::Activation::WhenNeeded)).
    pub nominal: NominalMotion,
}

/// How fast the nominal joints move along the segment per unit arc length, measured on the detector's
/// march (steps of Δs = [`DetectorConfig::step`]): enough to bound the nominal joint rates at any speed
/// law without simulating, q̇ = q′ṡ and q̈ = q″ṡ² + q′s̈ (`docs/sas.md`, the need test).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NominalMotion {
    /// max over the march of |qᵢ′(s)| (rad/m), by first differences.
    pub max_rate: [f64; 6],
    /// max over the march of |qᵢ″(s)| (rad/m²), by second differences.
    pub max_curvature: [f64; 6],
    /// max over the march of |qᵢ‴(s)| (rad/m³), by third differences: how far q″ may rise between samples.
    pub max_jerk: [f64; 6],
    /// Every joint of every march sample lies within the robot's position limits.
    pub within_limits: bool,
    /// The march's step Δs (m).
    pub step: f64,
}

impl Detection {
    /// The need test of [`Activation::WhenNeeded`](super::Activation::WhenNeeded): true when the SAS must
    /// plan this segment's singular points. It must when the march cannot resolve one of them, a minimum
    /// whose half-width w is below [`NEED_TEST_RESOLVED_STEPS`] march steps (the wrist rates peak over
    /// about w, between the march's samples; an exact crossing has w = 0, and there the IK even splits
    /// q4 + q6 arbitrarily at a sample on the singular pose), and when the nominal path may come within
    /// `margin` of a joint bound ([`NominalMotion::may_exceed`]). A minimum for which `left_to_ik` is true
    /// (the paper's plan leaves it to the IK, [`ClippedWindow::SkipNarrow`](super::ClippedWindow::SkipNarrow))
    /// does not force one. The SAS passes
    /// [`orientation_modifier::left_to_ik`](super::orientation_modifier::left_to_ik), never true unless
    /// `SasConfig::clipped_window` is `SkipNarrow`; `|_| false` gives preset `v5`'s need test (`v1`–`v4`
    /// plan every segment).
    pub fn needs_avoidance(
        &self,
        segment: &Segment,
        bounds: &JointBounds,
        margin: f64,
        left_to_ik: impl Fn(&Singularity) -> bool,
    ) -> bool {
        let resolved = NEED_TEST_RESOLVED_STEPS * self.nominal.step;
        self.items.iter().any(|s| !(s.half_width >= resolved) && !left_to_ik(s))
            || self.nominal.may_exceed(segment, bounds, margin)
    }
}

impl NominalMotion {
    /// True when the nominal path may come within `margin` of a joint bound somewhere on `segment`, or
    /// leave the position limits: |q̇ᵢ| ≤ |qᵢ′|·ṡ_max and |q̈ᵢ| ≤ |qᵢ″|·ṡ_max² + |qᵢ′|·|s̈|_max, compared with
    /// `margin` × the smaller of the two bounds of each joint. The march's differences are values between
    /// its samples, so each derivative is bounded by its largest difference plus one step of the next
    /// derivative: |q′| ≤ max Δq/Δs + Δs·max|q″|, |q″| ≤ max Δ²q/Δs² + Δs·max|q‴|. False only when every
    /// such bound stays below.
    pub fn may_exceed(&self, segment: &Segment, bounds: &JointBounds, margin: f64) -> bool {
        if !self.within_limits {
            return true;
        }
        let speed = segment.time_law.peak_speed();
        let acceleration = abs(segment.time_law.peak_acceleration());
        (0..6).any(|i| {
            let curvature = self.max_curvature[i] + self.step * self.max_jerk[i];
            let rate = self.max_rate[i] + self.step * curvature;
            let velocity = rate * speed;
            let accel = curvature * speed * speed + rate * acceleration;
            let v_bound = bounds.velocity_max[i].min(-bounds.velocity_min[i]);
            let a_bound = bounds.acceleration_max[i].min(-bounds.acceleration_min[i]);
            // NaN-safe: a non-finite estimate counts as "may exceed".
            !(velocity <= margin * v_bound && accel <= margin * a_bound)
        })
    }

    /// Adds march sample `q` with the one, two and three before it (when there are as many).
    fn note(&mut self, robot: &Robot, q: &Joints, before: (&Joints, Option<&Joints>, Option<&Joints>), ds: f64) {
        self.within_limits &= robot.limits().check(q).is_ok();
        let (q1, q2, q3) = before;
        for i in 0..6 {
            self.max_rate[i] = self.max_rate[i].max(abs(q[i] - q1[i]) / ds);
            if let Some(q2) = q2 {
                let second = q[i] - 2.0 * q1[i] + q2[i];
                self.max_curvature[i] = self.max_curvature[i].max(abs(second) / (ds * ds));
                if let Some(q3) = q3 {
                    let third = second - (q1[i] - 2.0 * q2[i] + q3[i]);
                    self.max_jerk[i] = self.max_jerk[i].max(abs(third) / (ds * ds * ds));
                }
            }
        }
    }
}

impl Detection {
    /// The managed singular points, in path order.
    pub fn iter(&self) -> impl Iterator<Item = &Singularity> {
        self.items.iter()
    }
    /// Number of managed singular points.
    pub fn len(&self) -> usize {
        self.items.len()
    }
    /// True when the segment stays clear of the wrist singularity.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
    /// Singular point `i`.
    pub fn get(&self, i: usize) -> Option<&Singularity> {
        self.items.get(i)
    }
}

#[cfg(test)]
impl Detection {
    /// This detection with its points replaced by `points` (unit tests of the planner).
    pub(crate) fn with_points(&self, points: &[Singularity]) -> Self {
        let mut detection = self.clone();
        detection.items = points.iter().copied().collect();
        detection.minima_found = points.len();
        detection
    }
}

/// A [`Detection`] kept with everything it was computed from, so that it can be reused on another segment
/// with the same geometry, e.g. the same line run at another speed (a campaign runs every line at several
/// speeds). The march is in s and depends only on the robot, the path, the orientation law, the start
/// joints and the [`DetectorConfig`]; of the time law only the planned speed enters, through
/// [`Singularity::speed`] (re-evaluated by [`SharedDetection::for_segment`]) and
/// [`StarDistance::SpeedScaled`] (never shared). Built only by [`SharedDetection::detect`], so it always
/// holds a real detection.
#[derive(Clone, Debug, PartialEq)]
pub struct SharedDetection {
    robot: Robot,
    path: Path,
    orientation: Orientation,
    q_start: Joints,
    config: DetectorConfig,
    detection: Detection,
}

impl SharedDetection {
    /// [`detect`] on `segment` from `q_start`, kept for reuse.
    ///
    /// # Errors
    /// As [`detect`].
    pub fn detect(
        robot: &Robot,
        segment: &Segment,
        q_start: &Joints,
        config: &DetectorConfig,
    ) -> Result<Self, DetectorError> {
        let detection = detect(robot, segment, q_start, config)?;
        Ok(Self {
            robot: *robot,
            path: segment.path,
            orientation: segment.orientation,
            q_start: *q_start,
            config: *config,
            detection,
        })
    }

    /// False when the detection depends on the speed beyond [`Singularity::speed`]
    /// ([`StarDistance::SpeedScaled`]): then no detection made with `config` applies to another segment.
    pub fn shareable(config: &DetectorConfig) -> bool {
        !matches!(config.star_distance, StarDistance::SpeedScaled { .. })
    }

    /// The detection on the segment it was computed for.
    pub fn detection(&self) -> &Detection {
        &self.detection
    }

    /// True when [`for_segment`](Self::for_segment) gives the detection of these inputs: the same (`==`)
    /// robot, path, orientation law, start joints and detector settings, and a star distance that does not
    /// depend on the speed.
    pub fn applies_to(&self, robot: &Robot, segment: &Segment, q_start: &Joints, config: &DetectorConfig) -> bool {
        Self::shareable(config)
            && self.config == *config
            && self.q_start == *q_start
            && self.path == segment.path
            && self.orientation == segment.orientation
            && self.robot == *robot
    }

    /// `detect(robot, segment, q_start, config)` without marching again, when
    /// [`applies_to`](Self::applies_to): the stored detection with each [`Singularity::speed`] taken from
    /// `segment`'s time law at s*, exactly as [`detect`] computes it. `None` when it does not apply.
    pub fn for_segment(
        &self,
        robot: &Robot,
        segment: &Segment,
        q_start: &Joints,
        config: &DetectorConfig,
    ) -> Option<Detection> {
        if !self.applies_to(robot, segment, q_start, config) {
            return None;
        }
        let mut detection = self.detection.clone();
        for item in detection.items.iter_mut() {
            item.speed = segment.time_law.speed_at_s(item.s_star);
        }
        Some(detection)
    }
}

/// Why the detector could not scan the segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DetectorError {
    /// Arc length at which the nominal IK failed (m).
    pub s: f64,
    /// The IK error there.
    pub error: IkError,
}

struct Tracker<'a> {
    robot: &'a Robot,
    segment: &'a Segment,
}

impl Tracker<'_> {
    fn ik(&self, s: f64, near: &Joints) -> Result<Joints, DetectorError> {
        let (p, r) = self.segment.pose_at_s(s);
        self.robot.inverse_near_matrix(&p, r.matrix(), near).map_err(|error| DetectorError { s, error })
    }

    /// Branch-continuous IK marched from (s0, q0) to `s` in steps of at most `step`.
    fn march(&self, s0: f64, q0: &Joints, s: f64, step: f64) -> Result<Joints, DetectorError> {
        let n = (abs(s - s0) / step) as usize + 1;
        let mut q = *q0;
        for i in 1..=n {
            q = self.ik(s0 + (s - s0) * (i as f64) / (n as f64), &q)?;
        }
        Ok(q)
    }
}

/// The most steps of the detector's march on one segment: planning work stays bounded (the march, the
/// star's fallback march and the clearance marches of the γ sign each take at most about this many IKs).
/// `Sas::begin_segment` refuses a segment longer than this many `DetectorConfig::step`s.
pub const MAX_MARCH_STEPS: f64 = 1e6;

/// Scans `segment` from joints `q_start` (near the pose at s = 0).
///
/// # Errors
/// [`DetectorError`] when the nominal path leaves the workspace (IK fails) somewhere.
pub fn detect(
    robot: &Robot,
    segment: &Segment,
    q_start: &Joints,
    config: &DetectorConfig,
) -> Result<Detection, DetectorError> {
    let tracker = Tracker { robot, segment };
    let length = segment.path.length();
    let n = ((length / config.step) as usize).max(1);
    let ds = length / n as f64;
    let mut ring_s = [0.0f64; RING];
    let mut ring_q = [Joints::zeros(); RING];
    let mut q = tracker.ik(0.0, q_start)?;
    let mut detection = Detection {
        items: heapless::Vec::new(),
        minima_found: 0,
        min_abs_q5: f64::INFINITY,
        nominal: NominalMotion {
            max_rate: [0.0; 6],
            max_curvature: [0.0; 6],
            max_jerk: [0.0; 6],
            within_limits: robot.limits().check(&q).is_ok(),
            step: ds,
        },
    };
    let (mut mu_prev2, mut mu_prev) = (f64::INFINITY, abs(q[4]));
    let mut q_prev2 = q;
    let mut q_prev3 = q;
    let mut q_prev = q;
    ring_s[0] = 0.0;
    ring_q[0] = q;
    detection.min_abs_q5 = mu_prev;
    for i in 1..=n + 1 {
        // One sample past the end (mu = +inf) closes a minimum lying at s = length.
        let mu = if i <= n {
            q = tracker.ik(ds * i as f64, &q_prev)?;
            let before = (&q_prev, (i >= 2).then_some(&q_prev2), (i >= 3).then_some(&q_prev3));
            detection.nominal.note(robot, &q, before, ds);
            ring_s[i % RING] = ds * i as f64;
            ring_q[i % RING] = q;
            abs(q[4])
        } else {
            f64::INFINITY
        };
        detection.min_abs_q5 = detection.min_abs_q5.min(mu);
        // A minimum at s = 0 means the path starts near the singularity and moves away from it: there is
        // nothing ahead to avoid (and no room for a window), so it is not managed.
        if i >= 2 && mu_prev < config.threshold && mu_prev <= mu_prev2 && mu_prev < mu {
            detection.minima_found += 1;
            if !detection.items.is_full() {
                let centre = ds * (i - 1) as f64;
                let lo = (centre - ds).max(0.0);
                let hi = (centre + ds).min(length);
                let item =
                    characterise(&tracker, config, lo, hi, &q_prev2, i == n + 1, (&ring_s, &ring_q, i - 1), q_start)?;
                // Not full (checked above): the push cannot fail.
                let _ = detection.items.push(item);
            }
        }
        mu_prev2 = mu_prev;
        mu_prev = mu;
        q_prev3 = q_prev2;
        q_prev2 = q_prev;
        q_prev = q;
    }
    Ok(detection)
}

#[allow(clippy::too_many_arguments)]
fn characterise(
    tracker: &Tracker<'_>,
    config: &DetectorConfig,
    lo: f64,
    hi: f64,
    q_lo: &Joints,
    at_end: bool,
    ring: (&[f64; RING], &[Joints; RING], usize),
    q_start: &Joints,
) -> Result<Singularity, DetectorError> {
    // Golden-section search of |q5(s)| on [lo, hi] (`docs/sas.md`, detector step 3).
    const G: f64 = 0.618_033_988_749_894_8; // (√5 − 1)/2
    let g = G;
    let (mut a, mut b) = (lo, hi);
    let mu = |s: f64| -> Result<(f64, Joints), DetectorError> {
        let q = tracker.ik(s, q_lo)?;
        Ok((abs(q[4]), q))
    };
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, _) = mu(c)?;
    let (mut fd, _) = mu(d)?;
    for _ in 0..200 {
        if b - a <= config.refine_tolerance {
            break;
        }
        if fc <= fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = mu(c)?.0;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = mu(d)?.0;
        }
    }
    let s_singular = 0.5 * (a + b);
    let (min_abs_q5, q_singular) = mu(s_singular)?;
    let (ring_s, ring_q, newest) = ring;
    let at =
        |s: f64| -> Result<Joints, DetectorError> { joints_at(tracker, config, (ring_s, ring_q, newest), q_start, s) };
    let speed_singular = tracker.segment.time_law.speed_at_s(s_singular);
    let (s_star, q_star) = locate_star(config, s_singular, min_abs_q5, speed_singular, at)?;
    let q5_slope = measure_slope(tracker, config, s_singular, min_abs_q5, s_star, &q_star)?;
    let speed = tracker.segment.time_law.speed_at_s(s_star);
    let asymptote = asymptote_slope(abs(q_star[4]), min_abs_q5, s_singular - s_star);
    // A minimum at the segment's end is where |q5| was still falling: its width is unknown, and a hyperbola
    // through the end is no measure of it. 0 plans it as a crossing is planned (need test, A27).
    let half_width = if asymptote > 0.0 && !at_end { min_abs_q5 / asymptote } else { 0.0 };
    Ok(Singularity {
        s_singular,
        min_abs_q5,
        s_star,
        q5_slope,
        speed,
        q_star,
        q_singular,
        at_segment_end: at_end,
        half_width,
    })
}

/// Nominal joints at `s` on the branch of the march: restart from the newest ring sample at or before `s`,
/// else from the segment start.
fn joints_at(
    tracker: &Tracker<'_>,
    config: &DetectorConfig,
    ring: (&[f64; RING], &[Joints; RING], usize),
    q_start: &Joints,
    s: f64,
) -> Result<Joints, DetectorError> {
    let (ring_s, ring_q, newest) = ring;
    for back in 0..RING.min(newest + 1) {
        let idx = (newest - back) % RING;
        if ring_s[idx] <= s {
            return tracker.march(ring_s[idx], &ring_q[idx], s, config.step);
        }
    }
    let q0 = tracker.ik(0.0, q_start)?;
    tracker.march(0.0, &q0, s, config.step)
}

/// s* and q(s*) by the configured [`StarDistance`] rule.
fn locate_star(
    config: &DetectorConfig,
    s_singular: f64,
    min_abs_q5: f64,
    speed_singular: f64,
    at: impl Fn(f64) -> Result<Joints, DetectorError>,
) -> Result<(f64, Joints), DetectorError> {
    let base = (s_singular - config.delta).max(0.0);
    let distance = match config.star_distance {
        StarDistance::Fixed => config.delta,
        StarDistance::SpeedScaled { reference_speed } => config.delta * abs(speed_singular) / reference_speed,
        StarDistance::WidthScaled { factor } => {
            let q_base = at(base)?;
            let slope = asymptote_slope(abs(q_base[4]), min_abs_q5, s_singular - base);
            let width = if slope > 0.0 { min_abs_q5 / slope } else { 0.0 };
            // A flat |q5| (no asymptote found) gives no width information: keep δ.
            if !width.is_finite() || factor * width <= 0.0 {
                return Ok((base, q_base));
            }
            config.delta + factor * width
        }
    };
    let distance = config.max_star_distance.map_or(distance, |m| distance.min(m));
    let s_star = (s_singular - distance).max(0.0);
    Ok((s_star, at(s_star)?))
}

/// m = √(q5(s*)² − q5²_min)/(s_sing − s*): the asymptote slope of the hyperbola through both points, 0 when
/// the two points coincide.
fn asymptote_slope(abs_q5_star: f64, min_abs_q5: f64, distance: f64) -> f64 {
    if distance <= 0.0 {
        return 0.0;
    }
    let rise = abs_q5_star * abs_q5_star - min_abs_q5 * min_abs_q5;
    if rise > 0.0 {
        sqrt(rise) / distance
    } else {
        0.0
    }
}

/// |q5′(s*)| by the configured [`SlopeMeasure`].
fn measure_slope(
    tracker: &Tracker<'_>,
    config: &DetectorConfig,
    s_singular: f64,
    min_abs_q5: f64,
    s_star: f64,
    q_star: &Joints,
) -> Result<f64, DetectorError> {
    let h = config.slope_step;
    let central = || -> Result<f64, DetectorError> {
        let (s_minus, s_plus) = ((s_star - h).max(0.0), s_star + h);
        let q_minus = tracker.ik(s_minus, q_star)?;
        let q_plus = tracker.ik(s_plus, q_star)?;
        Ok(abs(q_plus[4] - q_minus[4]) / (s_plus - s_minus))
    };
    match config.slope {
        SlopeMeasure::CentralDifference => central(),
        // With s* at s_sing (δ = 0, or clipped at the segment start there) there is no secant: fall back.
        SlopeMeasure::Asymptote if s_singular - s_star <= h => central(),
        SlopeMeasure::Asymptote => Ok(asymptote_slope(abs(q_star[4]), min_abs_q5, s_singular - s_star)),
    }
}
