//! Orientation modifier (paper Fig. 4, eqs. 22–26; `docs/sas.md`): the rotation axis ᵀk̂, the target
//! angle θ and the activation window [s_a, s_d] of one singular point.

use nalgebra::{Matrix3, Unit, Vector3};

use super::config::{AxisRule, ClippedWindow, GammaSign, SasConfig, WindowEnd};
use super::detector::{Detection, Singularity, MAX_SINGULARITIES};
use super::Plans;
use crate::kinematics::{JointLimits, Joints, Robot};
use crate::math::{abs, atan2, axis_angle, ceil, hypot, sin_cos};
use crate::tolerances::ISOTROPIC_COST_RELATIVE;
use crate::trajectory::Segment;

/// The planned orientation change for one singular point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActivationPlan {
    /// ᵀk̂: rotation axis in the TCP frame (lies in frame 6's xy-plane).
    pub axis_tool: Unit<Vector3<f64>>,
    /// θ (rad), eq. 24, capped to the configured maximum deviation.
    pub theta: f64,
    /// d_a (m), eq. 25.
    pub activation_distance: f64,
    /// s_a = s* − lead·d_a, clipped at 0 (m; `SasConfig::window`; eq. 25: s* − d_a).
    pub s_activate: f64,
    /// s_d = anchor + trail·d_a (m; `SasConfig::window`; eq. 25: s* + d_a).
    pub s_deactivate: f64,
    /// s* (m).
    pub s_star: f64,
    /// s_sing (m): the singular point (closest approach for a near miss) of this window; the last one
    /// when windows were merged. A segment that ends at rest may end the window early, never before it
    /// ([`crate::sas::RestEnd`]).
    pub s_singular: f64,
    /// True when s_a < 0 and the window was clipped to start at s = 0 (the singular point is too close
    /// to the segment start for the law's window).
    pub clipped: bool,
}

impl ActivationPlan {
    /// True when `s` lies in the window [s_a, s_d].
    pub fn contains(&self, s: f64) -> bool {
        s >= self.s_activate && s <= self.s_deactivate
    }
}

/// The rotation axis in the TCP frame: ᵀk̂ = Rz(γ)·sgn(q5*)·ᵀẑ5(q*), i.e.
/// sgn(q5*)·[−sin(q6 − γ), −cos(q6 − γ), 0] in frame 6 (docs/sas.md, rotation axis), turned into the TCP frame.
///
/// The factor sgn(q5(s*)) makes the axis independent of the wrist branch (the other branch has
/// (q4 + π, −q5, q6 + π) and hence −ᵀẑ5): a positive rotation about sgn(q5)·ᵀẑ5 increases |q5|, i.e. its
/// component along the ellipsoid axis tilts the tool *away* from the singularity. See `docs/sas.md`.
pub fn rotation_axis(robot: &Robot, singularity: &Singularity, gamma: f64) -> Unit<Vector3<f64>> {
    let branch = if singularity.q_star[4] < 0.0 { -1.0 } else { 1.0 };
    let (s, c) = sin_cos(singularity.q_star[5] - gamma);
    let in_frame6 = Vector3::new(-s, -c, 0.0) * branch;
    Unit::new_normalize(robot.six_to_tcp().rotation.inverse() * in_frame6)
}

/// The rotation axis in the TCP frame by `rule` (see [`AxisRule`]): the rule's axis in frame 6's
/// xy-plane, oriented so that a positive rotation increases |q5|, turned by γ about ᵀẑ6.
pub fn rotation_axis_with(robot: &Robot, singularity: &Singularity, gamma: f64, rule: AxisRule) -> Unit<Vector3<f64>> {
    match rule {
        AxisRule::WristEllipsoid => rotation_axis(robot, singularity, gamma),
        AxisRule::ArmJacobian => match arm_ellipsoid_axis_frame6(robot, singularity) {
            Some(base) => {
                let (s, c) = sin_cos(gamma);
                let in_frame6 = Vector3::new(c * base.x - s * base.y, s * base.x + c * base.y, 0.0);
                Unit::new_normalize(robot.six_to_tcp().rotation.inverse() * in_frame6)
            }
            // Exactly singular Jacobian or a round ellipse: no preferred direction, keep the wrist's.
            None => rotation_axis(robot, singularity, gamma),
        },
    }
}

/// Major axis, in frame 6's xy-plane, of the angular manipulability ellipsoid at q(s*) with the TCP
/// position held: minimises ‖J⁻¹[0; ω]‖ over unit ω in that plane (the smaller eigenvalue of the 2×2
/// restriction of BᵀB, B = J⁻¹'s angular columns). Oriented along sgn(q5*)·ẑ5 (increasing |q5|).
fn arm_ellipsoid_axis_frame6(robot: &Robot, singularity: &Singularity) -> Option<Vector3<f64>> {
    let q = &singularity.q_star;
    let j_inv = robot.jacobian(q).try_inverse()?;
    let b = j_inv.fixed_view::<6, 3>(0, 3).into_owned();
    let m = b.transpose() * b;
    // Frame 6 in the world: R_tcp = R_6·R_6tcp.
    let r6 =
        robot.forward(q).rotation.to_rotation_matrix() * robot.six_to_tcp().rotation.to_rotation_matrix().inverse();
    let (ex, ey) = (r6 * Vector3::x(), r6 * Vector3::y());
    let (p11, p12, p22) = ((ex.transpose() * m * ex)[0], (ex.transpose() * m * ey)[0], (ey.transpose() * m * ey)[0]);
    let spread = hypot(p11 - p22, 2.0 * p12);
    if !spread.is_finite() || spread <= ISOTROPIC_COST_RELATIVE * (abs(p11) + abs(p22)) {
        return None;
    }
    // Eigenvector of the larger eigenvalue at angle φ; the cheapest direction is φ + π/2.
    let phi = 0.5 * atan2(2.0 * p12, p11 - p22) + core::f64::consts::FRAC_PI_2;
    let (s, c) = sin_cos(phi);
    let mut axis = Vector3::new(c, s, 0.0);
    let branch = if q[4] < 0.0 { -1.0 } else { 1.0 };
    let (s6, c6) = sin_cos(q[5]);
    if axis.dot(&Vector3::new(-s6, -c6, 0.0)) * branch < 0.0 {
        axis = -axis;
    }
    Some(axis)
}

/// The sign of γ that tilts the tool away from the singularity: the one whose constant tilt by `theta`
/// about ᵀk̂(±γ) (built by `config.axis`) gives the larger |q5| at s_sing (the paper leaves the sign
/// open; see `docs/sas.md`). Returns `gamma` unchanged if neither tilted pose can be solved.
pub fn gamma_away_from_singularity(
    robot: &Robot,
    segment: &Segment,
    singularity: &Singularity,
    config: &SasConfig,
    gamma: f64,
    theta: f64,
) -> f64 {
    let (p, r) = segment.pose_at_s(singularity.s_singular);
    let miss = |g: f64| -> f64 {
        let axis = rotation_axis_with(robot, singularity, g, config.axis);
        let tilted = r.matrix() * axis_angle(&axis, theta).matrix();
        robot.inverse_near_matrix(&p, &tilted, &singularity.q_singular).map_or(-1.0, |q| abs(q[4]))
    };
    if miss(-gamma) > miss(gamma) {
        -gamma
    } else {
        gamma
    }
}

/// Steps of the return from θ to 0 in [`gamma_with_clearance`]'s limit check (the continuity IK follows a
/// change of the tilt of θ/8 ≤ 0.023 rad per step).
pub const CLEARANCE_RETURN_STEPS: usize = 8;

/// The sign of γ by [`GammaSign::Clearance`]: the one whose constant tilt by the plan's θ keeps the
/// larger smallest |q5| on [s*, s_d + trail·d_a] (clipped to the segment), marched with the continuity IK
/// in the detector's steps from q(s*). With [`GammaSign::WristTurn`], the one whose largest wrist turn per
/// step of that march, max(|Δq4|, |Δq6|), is the smaller; the rest as with `Clearance`. A sign whose
/// tilted path leaves the workspace has no clearance. So does one that leaves the robot's joint position limits: the wrist turn can take q4 or q6 past them.
/// As the return after the window decides on which turn of the wrist the robot goes on, a robot with
/// limits also follows each tilted path back to the nominal orientation at its end (θ to 0 in
/// [`CLEARANCE_RETURN_STEPS`] steps) and then the nominal path to the segment's end, checking the limits
/// there too. When neither sign has any clearance, the choice falls back to
/// [`gamma_away_from_singularity`].
pub fn gamma_with_clearance(
    robot: &Robot,
    segment: &Segment,
    singularity: &Singularity,
    config: &SasConfig,
    gamma: f64,
    plan: &ActivationPlan,
) -> f64 {
    let length = segment.path.length();
    let end = (plan.s_deactivate + config.window.trail * plan.activation_distance).min(length);
    let limited = *robot.limits() != JointLimits::unlimited();
    let start = singularity.s_star.min(end);
    let steps = ceil((end - start) / config.detector.step).max(1.0) as usize;
    // One continuity-IK step; None when the pose is out of reach or the joints leave the limits.
    let follow = |p: &Vector3<f64>, r: &Matrix3<f64>, near: &Joints| -> Option<Joints> {
        robot.inverse_near_matrix(p, r, near).ok().filter(|q| robot.limits().check(q).is_ok())
    };
    let by_turn = config.gamma_sign == GammaSign::WristTurn;
    // The tilted path from q(s*) to `end`: its score (the larger the better: the smallest |q5|, or minus
    // the largest wrist turn per step), the joints and the axis at its end.
    let window = |g: f64| -> Option<(f64, Joints, Unit<Vector3<f64>>)> {
        let axis = rotation_axis_with(robot, singularity, g, config.axis);
        let tilt = axis_angle(&axis, plan.theta);
        let mut q = singularity.q_star;
        let (mut smallest, mut turn) = (f64::INFINITY, 0.0f64);
        for i in 0..=steps {
            let (p, r) = segment.pose_at_s(start + (end - start) * (i as f64) / (steps as f64));
            let before = q;
            q = follow(&p, &(r.matrix() * tilt.matrix()), &q)?;
            smallest = smallest.min(abs(q[4]));
            // From the first tilted pose on (the step from the nominal q(s*) to it is the tilt, not a turn).
            if i > 0 {
                turn = turn.max(abs(q[3] - before[3])).max(abs(q[5] - before[5]));
            }
        }
        Some((if by_turn { -turn } else { smallest }, q, axis))
    };
    // On a robot with limits: the return to the nominal orientation at `end`, then the nominal path to
    // the segment's end, within the limits.
    let continues = |(_, q_end, axis): &(f64, Joints, Unit<Vector3<f64>>)| -> Option<()> {
        if !limited {
            return Some(());
        }
        let mut q = *q_end;
        let (p, r) = segment.pose_at_s(end);
        for i in 1..=CLEARANCE_RETURN_STEPS {
            let back = axis_angle(axis, plan.theta * (1.0 - i as f64 / CLEARANCE_RETURN_STEPS as f64));
            q = follow(&p, &(r.matrix() * back.matrix()), &q)?;
        }
        let rest = ceil((length - end) / config.detector.step) as usize;
        for i in 1..=rest {
            let (p, r) = segment.pose_at_s(end + (length - end) * (i as f64) / (rest as f64));
            q = follow(&p, r.matrix(), &q)?;
        }
        Some(())
    };
    // A side has clearance when its tilted path and its continuation both hold. The continuation (most of
    // the work on a robot with limits) is followed for the side with the better score first (+γ on a tie,
    // as the comparison below), and for the other only when that one fails: the choice is the same as with
    // both computed.
    let (minus, plus) = (window(-gamma), window(gamma));
    let minus_first = match (&minus, &plus) {
        (Some(m), Some(p)) => m.0 > p.0,
        (Some(_), None) => true,
        _ => false,
    };
    let (first, second, first_gamma, second_gamma) =
        if minus_first { (minus, plus, -gamma, gamma) } else { (plus, minus, gamma, -gamma) };
    let holds = |side: &Option<(f64, Joints, Unit<Vector3<f64>>)>| side.as_ref().and_then(continues).is_some();
    if holds(&first) {
        first_gamma
    } else if holds(&second) {
        second_gamma
    } else {
        gamma_away_from_singularity(robot, segment, singularity, config, gamma, plan.theta)
    }
}

/// Plans the orientation change for `singularity` with the laws and settings of `config`, scaled by
/// `theta_scale` and `distance_scale` (1, 1 for the paper's SAS) and with rotation `gamma` (rad).
pub fn plan(
    robot: &Robot,
    singularity: &Singularity,
    config: &SasConfig,
    gamma: f64,
    theta_scale: f64,
    distance_scale: f64,
) -> ActivationPlan {
    // Eq. 24 goes negative for θ̄ < θ̄0 at speeds above v_ref: no tilt then, not an inverted one (and a
    // deviation cap of θ < 0 would be an empty interval).
    let theta = (config.theta_law.theta(singularity.q5_slope, singularity.speed) * theta_scale)
        .min(config.max_deviation)
        .max(0.0);
    // Eq. 25 can go negative for coefficient sets with d̄ < 0 at low speed: no window then, not an inverted one.
    let activation_distance =
        (config.activation_law.activation_distance(singularity.q5_slope, singularity.speed) * distance_scale).max(0.0);
    let (s_activate, s_deactivate, clipped) = window(singularity, config, activation_distance);
    ActivationPlan {
        axis_tool: rotation_axis_with(robot, singularity, gamma, config.axis),
        theta,
        activation_distance,
        s_activate,
        s_deactivate,
        s_star: singularity.s_star,
        s_singular: singularity.s_singular,
        clipped,
    }
}

/// The window [s_a, s_d] of a plan with activation distance `activation_distance` for `singularity`, and
/// whether it was clipped at s = 0: s_a = s* − lead·d_a, s_d = anchor + trail·d_a (eq. 25 with
/// `config.window`; the anchor is s*, or max(s*, s_sing − δ) for [`WindowEnd::Singular`]).
pub fn window(singularity: &Singularity, config: &SasConfig, activation_distance: f64) -> (f64, f64, bool) {
    let window = &config.window;
    let start = singularity.s_star - window.lead * activation_distance;
    let anchor = match window.end {
        WindowEnd::Star => singularity.s_star,
        WindowEnd::Singular => singularity.s_star.max(singularity.s_singular - config.detector.delta),
    };
    (start.max(0.0), anchor + window.trail * activation_distance, start < 0.0)
}

/// The signed γ of each singular point of `detection` after the first (index i holds point i's; index 0
/// is unused), as [`plan_all`] chooses them: they depend on neither the first point's γ nor its scales, so
/// `begin_segment` computes them once per segment, for the paper's plan and every look-ahead candidate
/// (with [`GammaSign::Clearance`] each costs two marches of the tilted path).
pub(crate) type LaterGammas = heapless::Vec<f64, MAX_SINGULARITIES>;

/// [`LaterGammas`] of `detection` on `segment`.
pub(crate) fn later_gammas(robot: &Robot, segment: &Segment, detection: &Detection, config: &SasConfig) -> LaterGammas {
    let mut gammas = LaterGammas::new();
    let stops = config.rest_end.applies_to(segment);
    for (i, singularity) in detection.iter().enumerate() {
        let g = if i == 0 || (stops && singularity.at_segment_end) {
            config.gamma
        } else {
            let p = plan(robot, singularity, config, config.gamma, 1.0, 1.0);
            signed_gamma(robot, segment, singularity, config, config.gamma, &p).unwrap_or(config.gamma)
        };
        // At most MAX_SINGULARITIES points, the capacity.
        let _ = gammas.push(g);
    }
    gammas
}

/// γ with the sign chosen by `config.gamma_sign` for `plan` of `singularity`; None for [`GammaSign::Fixed`].
fn signed_gamma(
    robot: &Robot,
    segment: &Segment,
    singularity: &Singularity,
    config: &SasConfig,
    gamma: f64,
    plan: &ActivationPlan,
) -> Option<f64> {
    match config.gamma_sign {
        GammaSign::Fixed => None,
        GammaSign::AwayFromSingularity => {
            Some(gamma_away_from_singularity(robot, segment, singularity, config, gamma, plan.theta))
        }
        GammaSign::Clearance | GammaSign::WristTurn => {
            Some(gamma_with_clearance(robot, segment, singularity, config, gamma, plan))
        }
    }
}

/// True when `config` leaves clipped narrow minima to the IK ([`ClippedWindow::SkipNarrow`]) and the |q5|
/// minimum of `singularity` is narrower than the path's travel in one sample at s*, w < v(s*)·T.
fn skips_narrow(singularity: &Singularity, config: &SasConfig) -> bool {
    config.clipped_window == ClippedWindow::SkipNarrow
        && singularity.half_width < singularity.speed * config.sample_time
}

/// True when the paper's plan gives `singularity` no window by [`ClippedWindow::SkipNarrow`] (with the
/// paper's scales, 1 and 1): a minimum narrower than one sample's travel whose window would open before the
/// segment starts. The need test does not plan a segment for such a minimum: the SAS's own need test is
/// `detection.needs_avoidance(segment, bounds, margin, |s| left_to_ik(robot, s, config))`
/// ([`Detection::needs_avoidance`]). Always false unless `config.clipped_window` is `SkipNarrow`.
pub fn left_to_ik(robot: &Robot, singularity: &Singularity, config: &SasConfig) -> bool {
    skips_narrow(singularity, config) && plan(robot, singularity, config, config.gamma, 1.0, 1.0).clipped
}

/// Plans every singular point of `detection` (first one with the given γ and scales, the others with the
/// configured γ), merging windows that would overlap or leave no room for the filter to return in between:
/// one activation then spans both singular points, with the larger θ and the first axis. With
/// [`RestEnd::CutWindow`](super::RestEnd::CutWindow), a minimum at the end of a segment that ends at rest gets no plan (A20): the robot
/// stops there before any wrist turn, and a window would only leave it tilted. `later`: the signed γ of
/// the points after the first, when already known ([`later_gammas`]; the same values). With
/// [`ClippedWindow::SkipNarrow`], a minimum narrower than one sample's travel whose window is clipped gets
/// no plan either, unless a kept window would be under way there (the one before it still returning, or
/// the next one opening before the path is one sample past it). `paper_plan`: the
/// paper's plan (the first point's γ signed by `config.gamma_sign`, `config.clipped_window` applied), or
/// a look-ahead candidate (γ as given, every point planned: the search keeps the whole family and tries
/// the paper's plan first).
#[allow(clippy::too_many_arguments)]
pub(crate) fn plan_all(
    robot: &Robot,
    segment: &Segment,
    detection: &Detection,
    config: &SasConfig,
    gamma: f64,
    theta_scale: f64,
    distance_scale: f64,
    paper_plan: bool,
    later: Option<&LaterGammas>,
) -> Plans {
    let mut plans = Plans::new();
    let stops = config.rest_end.applies_to(segment);
    // The side of the tilt, not chosen for a point left to the IK (with `Clearance` it costs two marches).
    let signed = |i: usize, singularity: &Singularity, g: f64, mut p: ActivationPlan| -> ActivationPlan {
        let known = if i > 0 { later.and_then(|l| l.get(i).copied()) } else { None };
        let chosen = match known {
            Some(g) => Some(g),
            None if paper_plan || i > 0 => signed_gamma(robot, segment, singularity, config, g, &p),
            None => None,
        };
        if let Some(g) = chosen {
            p.axis_tool = rotation_axis_with(robot, singularity, g, config.axis);
        }
        p
    };
    // Clipped narrow minima left to the IK (`ClippedWindow::SkipNarrow`), held until the next kept window is
    // known. One is planned after all when a kept window would be under way there: the window before it
    // still returning (its end plus a window half-width, as in `merge_or_push`), or the next one opening
    // before the path is one sample past it. The tilt would then turn the crossing into a near miss.
    let mut held: heapless::Vec<(usize, &Singularity, f64, ActivationPlan), MAX_SINGULARITIES> = heapless::Vec::new();
    let travel = |s: &Singularity| s.speed * config.sample_time;
    for (i, singularity) in detection.iter().enumerate() {
        if stops && singularity.at_segment_end {
            continue;
        }
        let (g, ts, ds) = if i == 0 { (gamma, theta_scale, distance_scale) } else { (config.gamma, 1.0, 1.0) };
        let p = plan(robot, singularity, config, g, ts, ds);
        let returning = plans.last().is_some_and(|prev| {
            prev.s_deactivate + prev.activation_distance >= singularity.s_singular - travel(singularity)
        });
        if paper_plan && p.clipped && skips_narrow(singularity, config) && !returning {
            // At most MAX_SINGULARITIES points, the capacity.
            let _ = held.push((i, singularity, g, p));
            continue;
        }
        for &(hi, hs, hg, hp) in held.iter() {
            if p.s_activate < hs.s_singular + travel(hs) {
                merge_or_push(&mut plans, signed(hi, hs, hg, hp));
            }
        }
        held.clear();
        merge_or_push(&mut plans, signed(i, singularity, g, p));
    }
    plans
}

/// Appends `p` to `plans`, or merges it into the last plan when the two windows would overlap or leave no
/// room for the filter to return in between.
fn merge_or_push(plans: &mut Plans, p: ActivationPlan) {
    // At most one plan per singular point: there is room.
    let _ = plans.push(p);
    // The return transient of the previous window needs about a window half-width. A merged window may
    // open earlier than the last one did (the later point's lead can reach further back: a small slope,
    // s* moved back by its width), so it is checked against the one before it again.
    while plans.len() >= 2 {
        let (last, prev) = (plans[plans.len() - 1], plans[plans.len() - 2]);
        if last.s_activate > prev.s_deactivate + prev.activation_distance {
            break;
        }
        let _ = plans.pop();
        if let Some(prev) = plans.last_mut() {
            prev.s_activate = prev.s_activate.min(last.s_activate);
            prev.clipped |= last.clipped;
            prev.s_deactivate = prev.s_deactivate.max(last.s_deactivate);
            prev.s_singular = prev.s_singular.max(last.s_singular);
            prev.theta = prev.theta.max(last.theta);
        }
    }
}

#[cfg(test)]
mod tests {
    //! [`plan_all`]'s chain of held points (`ClippedWindow::SkipNarrow`) on made-up singular points: two
    //! narrow minima whose windows would open before the segment starts, then a wide one.

    use super::*;
    use crate::kinematics::presets;
    use crate::sas::config::DetectorConfig;
    use crate::sas::detector::detect;
    use crate::trajectory::{Line, Orientation, Path, Segment, TimeLaw};

    const SPEED: f64 = 0.2;

    /// A real line through the Smart SiX's wrist singularity and its detected point, the template of the
    /// made-up ones.
    fn setup() -> (Robot, Segment, Detection, Singularity) {
        let robot = presets::comau_smart_six();
        let q_sing = Joints::new(0.0, -core::f64::consts::FRAC_PI_4, 0.0, 0.0, 0.0, 0.0);
        let (centre, rotation) = robot.forward_matrix(&q_sing);
        let dir = Vector3::new(0.0, 1.0, 0.0);
        let line = Line::new(centre - dir * 0.29, centre + dir * 0.29).unwrap();
        let segment = Segment::new(
            Path::Line(line),
            Orientation::constant(rotation),
            TimeLaw::constant_speed(0.58, SPEED).unwrap(),
        )
        .unwrap();
        let (p0, r0) = segment.pose_at_s(0.0);
        let q0 = robot.inverse_near_matrix(&p0, r0.matrix(), &q_sing).unwrap();
        let detection = detect(&robot, &segment, &q0, &DetectorConfig::default()).unwrap();
        let template = *detection.get(0).expect("the line crosses the singularity");
        (robot, segment, detection, template)
    }

    /// A point at s_sing with its s* one millimetre before and the given half-width.
    fn point(template: &Singularity, s_singular: f64, half_width: f64) -> Singularity {
        Singularity { s_singular, s_star: s_singular - 0.001, half_width, at_segment_end: false, ..*template }
    }

    /// The s* of each plan of [`plan_all`] (the paper's plan) for narrow points at 4 and 8 mm (s* at 3 and
    /// 7 mm) and a wide one whose window opens at `wide_opens`, with the three points' s*.
    fn plan_stars(config: &SasConfig, wide_opens: f64) -> (heapless::Vec<f64, MAX_SINGULARITIES>, [f64; 3]) {
        let (robot, segment, detection, template) = setup();
        let narrow = 0.25 * SPEED * config.sample_time;
        let (first, second) = (point(&template, 0.004, narrow), point(&template, 0.008, narrow));
        let skip = config.clipped_window == ClippedWindow::SkipNarrow;
        for p in [&first, &second] {
            assert!(plan(&robot, p, config, config.gamma, 1.0, 1.0).clipped, "the narrow points' windows are clipped");
            assert_eq!(left_to_ik(&robot, p, config), skip);
        }
        // The wide point's s* puts its window's start at `wide_opens`.
        let mut wide = point(&template, 0.3, 0.01);
        let lead = config.window.lead * plan(&robot, &wide, config, config.gamma, 1.0, 1.0).activation_distance;
        wide.s_star = wide_opens + lead;
        wide.s_singular = wide.s_star + 0.001;
        assert!(wide.s_singular > second.s_singular, "the points are in path order");
        let wide_plan = plan(&robot, &wide, config, config.gamma, 1.0, 1.0);
        assert!(!wide_plan.clipped && (wide_plan.s_activate - wide_opens).abs() < 1e-12);
        assert!(!left_to_ik(&robot, &wide, config));
        let detection = detection.with_points(&[first, second, wide]);
        let plans = plan_all(&robot, &segment, &detection, config, config.gamma, 1.0, 1.0, true, None);
        (plans.iter().map(|p| p.s_star).collect(), [first.s_star, second.s_star, wide.s_star])
    }

    #[test]
    fn held_narrow_points_are_planned_only_under_a_kept_window() {
        let config = SasConfig::default();
        assert_eq!(config.clipped_window, ClippedWindow::SkipNarrow);
        // One sample's travel is 0.4 mm: the narrow points are one until 4.4 mm, the other until 8.4 mm.
        // The wide window opens after both: both are left to the IK.
        let (stars, [_, _, wide]) = plan_stars(&config, 0.1);
        assert_eq!(stars.as_slice(), &[wide]);
        // It opens between them: the second is planned (and the wide window merged into its plan).
        let (stars, [_, second, _]) = plan_stars(&config, 0.006);
        assert_eq!(stars.as_slice(), &[second]);
        // It opens before the path is past the first: the first is planned too, and its window leads (the
        // later windows merge into it).
        let (stars, [first, _, _]) = plan_stars(&config, 0.002);
        assert_eq!(stars.first(), Some(&first));
        // With clipped windows planned, the first point's window leads even when the wide one opens late.
        let plan_clipped = SasConfig { clipped_window: ClippedWindow::Plan, ..config };
        let (stars, [first, _, _]) = plan_stars(&plan_clipped, 0.1);
        assert_eq!(stars.first(), Some(&first));
    }

    #[test]
    fn a_merged_window_opens_where_the_earlier_of_the_two_opens() {
        let plan = |s_activate: f64, s_star: f64, s_deactivate: f64, clipped: bool| ActivationPlan {
            axis_tool: Vector3::z_axis(),
            theta: 0.1,
            activation_distance: 0.05,
            s_activate,
            s_deactivate,
            s_star,
            s_singular: s_star + 0.01,
            clipped,
        };
        // The second point's window (a small slope: a long lead) opens before the first one's and overlaps it.
        let mut plans = Plans::new();
        merge_or_push(&mut plans, plan(0.20, 0.25, 0.30, false));
        merge_or_push(&mut plans, plan(0.0, 0.28, 0.40, true));
        assert_eq!(plans.len(), 1, "merged");
        let merged = plans[0];
        assert_eq!((merged.s_activate, merged.s_deactivate), (0.0, 0.40), "{merged:?}");
        assert!(merged.clipped, "the merged window starts at the clipped one's start");
        assert_eq!(merged.s_star, 0.25, "the first point's s* and axis are kept");
        // A third point whose lead reaches back into the first window's return: all three become one.
        let mut plans = Plans::new();
        merge_or_push(&mut plans, plan(0.05, 0.08, 0.10, false));
        merge_or_push(&mut plans, plan(0.30, 0.35, 0.40, false));
        assert_eq!(plans.len(), 2, "apart");
        merge_or_push(&mut plans, plan(0.12, 0.38, 0.50, false));
        assert_eq!(plans.len(), 1, "the merged second window reached the first one's return: {plans:?}");
        assert_eq!((plans[0].s_activate, plans[0].s_deactivate, plans[0].s_star), (0.05, 0.50, 0.08));
    }
}
