//! What a controller integrator copies: a fixed-rate 2 ms loop around [`Controller::update`].
//!
//! Two segments (a line past a wrist singularity, then its continuation), the predictive SAS with
//! its look-ahead spread over the cycles (at most 500 simulated samples per cycle), every status handled.
//! The loop sleeps until the next tick; a real controller would wait on its drive bus instead.
//!
//! Run it with `cargo run --release -p wristpass --example controller_loop`; `cargo test -p wristpass
//! --example controller_loop` runs the same loop without the sleeps.

use std::thread;
use std::time::{Duration, Instant};

use nalgebra::Vector3;
use wristpass::kinematics::{presets, Joints};
use wristpass::sas::JointBounds;
use wristpass::trajectory::{Line, Orientation, Path, Program, Segment, TimeLaw, TrajectoryError};
use wristpass::{Controller, ControllerConfig, ControllerError, ControllerOutput, InitialState, Mode, Status};

/// Control period T (s).
const PERIOD_S: f64 = 0.002;

/// What the loop saw.
#[derive(Debug, Default)]
struct LoopReport {
    cycles: usize,
    active: usize,
    degraded: usize,
    ik_failures: usize,
    /// Cycles whose work ended after the next tick (only counted when paced; a loaded desktop OS is not a
    /// real-time one).
    overruns: usize,
    /// Control cycles the look-ahead of each segment took.
    lookahead_cycles: [usize; 2],
    final_joints: Joints,
}

/// The program: a line that passes 0.1 mm from the singular pose 0.29 m after its start, split in two
/// segments (0.49 m, then 0.1 m on), at 0.4 m/s. The second segment starts between two samples.
fn program() -> Result<(Program<2>, Joints), TrajectoryError> {
    let robot = presets::comau_smart_six();
    let q_sing = Joints::new(0.0, -std::f64::consts::FRAC_PI_4, 0.0, 0.0, 0.0, 0.0);
    let (centre, rotation) = robot.forward_matrix(&q_sing);
    // 0.1 mm above the singular point: the nominal path's wrist flips there.
    let centre = centre + Vector3::new(0.0, 0.0, 1e-4);
    let (a, b, c) = (centre - Vector3::y() * 0.29, centre + Vector3::y() * 0.2, centre + Vector3::y() * 0.3);
    let mut program = Program::<2>::new(PERIOD_S)?;
    for (from, to) in [(a, b), (b, c)] {
        let length = (to - from).norm();
        program.push(Segment::new(
            Path::Line(Line::new(from, to)?),
            Orientation::constant(rotation),
            TimeLaw::constant_speed(length, 0.4)?,
        )?)?;
    }
    Ok((program, q_sing))
}

/// The control loop; `paced` sleeps until each next tick (false: as fast as possible, for the test).
fn run(paced: bool) -> Result<LoopReport, Box<dyn std::error::Error>> {
    let (program, hint) = program()?;
    // Everything is validated, and the first segment planned, before the loop starts.
    let config = ControllerConfig { samples_per_cycle: Some(500), ..ControllerConfig::new(Mode::Predictive) };
    let bounds = JointBounds::symmetric(10.0, 25.0);
    let robot = presets::comau_smart_six();
    let mut controller = Controller::new(robot, bounds, config, program, InitialState::AtStartNear(hint))?;

    let mut out = ControllerOutput::default();
    let mut report = LoopReport::default();
    let period = Duration::from_secs_f64(PERIOD_S);
    let mut next_tick = Instant::now() + period;
    loop {
        match controller.update(&mut out) {
            Ok(Status::Nominal) => send_to_drives(&out.command.q),
            Ok(Status::Active) => {
                report.active += 1;
                send_to_drives(&out.command.q);
            }
            Ok(Status::BoundsInfeasible) => {
                // Degraded: the joints are commanded, but a rate or acceleration bound may be exceeded.
                report.degraded += 1;
                send_to_drives(&out.command.q);
            }
            Ok(Status::Finished) => break,
            Err(ControllerError::IkFailed { .. } | ControllerError::InvalidSample { .. }) => {
                // The previous joints are held; a real cell would raise an alarm and stop here.
                report.ik_failures += 1;
                send_to_drives(&out.command.q);
            }
            // A segment that cannot be started: stop the program.
            Err(e) => return Err(e.into()),
        }
        report.cycles += 1;
        if paced {
            let now = Instant::now();
            if now < next_tick {
                thread::sleep(next_tick - now);
            } else {
                report.overruns += 1;
            }
            next_tick += period;
        }
    }
    for (i, cycles) in report.lookahead_cycles.iter_mut().enumerate() {
        *cycles = controller.prediction(i).map_or(0, |p| p.lookahead.cycles);
    }
    report.final_joints = *controller.joints();
    Ok(report)
}

/// Stands for the fieldbus write of a real controller.
fn send_to_drives(q: &Joints) {
    std::hint::black_box(q);
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let report = run(true)?;
    println!(
        "{} cycles ({} active, {} degraded, {} IK failures, {} overruns); look-ahead over {:?} cycles",
        report.cycles, report.active, report.degraded, report.ik_failures, report.overruns, report.lookahead_cycles
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_loop_runs_both_segments_with_the_lookahead_spread() {
        let report = run(false).unwrap();
        let (program, _) = program().unwrap();
        assert_eq!(report.cycles, program.sample_count());
        assert!(report.active > 0, "the SAS modified the orientation near the singularity");
        assert_eq!((report.ik_failures, report.degraded), (0, 0));
        assert!(program.first_sample_offset(1).is_some_and(|offset| offset > 0.0), "off the grid");
        assert!(report.lookahead_cycles[0] > 1, "spread: {:?}", report.lookahead_cycles);
        assert!(report.lookahead_cycles[1] >= 1, "the second segment was planned: {:?}", report.lookahead_cycles);
    }
}
