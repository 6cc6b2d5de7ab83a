//! The candidate corrections of the predictive look-ahead: every combination of γ, θ factor and d_a factor
//! of the [`LookaheadConfig`], duplicates removed, ordered by (θ, window) so that the first feasible one is
//! the best (least deviation, then the shortest window).

use super::super::config::SasConfig;
use super::super::detector::Singularity;
use super::super::orientation_modifier;
use super::{Candidate, LookaheadConfig, MAX_CANDIDATES};
use crate::kinematics::Robot;

/// One entry: the candidate, and the θ (rad) and d_a (m) of its plan.
pub(super) type Entry = (Candidate, f64, f64);

/// The candidate list.
pub(super) type List = heapless::Vec<Entry, MAX_CANDIDATES>;

/// The candidates for the first singular point `singularity` (no allocation, bounded by
/// [`MAX_CANDIDATES`]; planning time only). `alone`: it is the segment's only singular point, so that every
/// θ = 0 plan gives the nominal path (with a later point, a merged window keeps the first one's axis and
/// start, which depend on γ and d_a).
pub(super) fn list(
    robot: &Robot,
    singularity: &Singularity,
    config: &SasConfig,
    la: &LookaheadConfig,
    alone: bool,
) -> List {
    let mut candidates = List::new();
    // The factors apply to the capped θ: as a factor on eq. 24 that is ts · θ_paper / θ_law.
    let theta_law = config.theta_law.theta(singularity.q5_slope, singularity.speed);
    let theta_paper = theta_law.min(config.max_deviation);
    let to_law = if theta_law > 0.0 { theta_paper / theta_law } else { 1.0 };
    for &gamma in la.gammas.iter().filter(|g| !g.is_nan()) {
        for &ts in la.theta_scales.iter().filter(|v| !v.is_nan()) {
            for &ds in la.distance_scales.iter().filter(|v| !v.is_nan()) {
                let candidate = Candidate { gamma, theta_scale: ts * to_law, distance_scale: ds };
                let p = orientation_modifier::plan(robot, singularity, config, gamma, candidate.theta_scale, ds);
                // Factors that meet at the cap give the same plan: try it once. On a segment with one singular
                // point every θ = 0 plan gives the nominal path whatever its γ and window (eq. 24 reaches 0 at
                // high speed): one is enough.
                let same = |(c, t, d): &Entry| {
                    (c.gamma == gamma && *t == p.theta && *d == p.activation_distance)
                        || (alone && *t == 0.0 && p.theta == 0.0)
                };
                if candidates.iter().any(same) {
                    continue;
                }
                // Always room: at most MAX_CANDIDATES combinations.
                let _ = candidates.push((candidate, p.theta, p.activation_distance));
            }
        }
    }
    // Stable insertion sort (no allocation; n ≤ MAX_CANDIDATES, at planning time): smallest θ first, then
    // the shortest window, ties in generation order.
    for i in 1..candidates.len() {
        let mut j = i;
        while j > 0 && (candidates[j].1, candidates[j].2) < (candidates[j - 1].1, candidates[j - 1].2) {
            candidates.swap(j, j - 1);
            j -= 1;
        }
    }
    candidates
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{presets, Joints};
    use crate::sas::detector::detect;
    use crate::trajectory::{Line, Orientation, Path, Segment, TimeLaw};
    use nalgebra::Vector3;

    #[test]
    fn plans_without_a_tilt_are_tried_once() {
        let robot = presets::comau_smart_six();
        let q_sing = Joints::new(0.0, -core::f64::consts::FRAC_PI_4, 0.0, 0.0, 0.0, 0.0);
        let (centre, rotation) = robot.forward_matrix(&q_sing);
        let dir = Vector3::new(0.0, 1.0, 0.0);
        let line = Line::new(centre - dir * 0.29, centre + dir * 0.29).unwrap();
        let law = TimeLaw::constant_speed(0.58, 0.4).unwrap();
        let segment = Segment::new(Path::Line(line), Orientation::constant(rotation), law).unwrap();
        let (p0, r0) = segment.pose_at_s(0.0);
        let q0 = robot.inverse_near_matrix(&p0, r0.matrix(), &q_sing).unwrap();
        let config = SasConfig::default();
        let detected = *detect(&robot, &segment, &q0, &config.detector).unwrap().get(0).unwrap();
        let la = LookaheadConfig::predictive();
        let with_tilt = list(&robot, &detected, &config, &la, true);
        assert!(with_tilt.iter().all(|(_, theta, _)| *theta > 0.0) && with_tilt.len() > 1);
        // A small slope at a high speed: eq. 24 gives θ = 0, and so does every factor on it.
        let flat = Singularity { q5_slope: 0.05, speed: 1.5, ..detected };
        assert_eq!(config.theta_law.theta(flat.q5_slope, flat.speed).max(0.0), 0.0, "the law gives no tilt here");
        let untilted = list(&robot, &flat, &config, &la, true);
        assert_eq!(untilted.iter().filter(|(_, theta, _)| *theta == 0.0).count(), 1, "{untilted:?}");
        // With a later point they may differ (a merged window keeps the first one's axis and start).
        let untilted = list(&robot, &flat, &config, &la, false);
        assert!(untilted.iter().filter(|(_, theta, _)| *theta == 0.0).count() > 1, "{untilted:?}");
    }
}
