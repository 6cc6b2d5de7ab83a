//! A singular point just after a junction the robot passes at speed (docs/sas.md, A27 and the detector's
//! minimum at a segment's end): the Fig. 10 line split in two, the junction a few millimetres to 20 mm
//! before the singular point, at 0.3 and 0.4 m/s, with the default settings. The first segment ends where
//! |q5| is still falling (its "minimum" at the end is planned as a crossing is), and the second one's
//! window, clipped at the junction, is planned: the clipped-window rule is about the path's start, where
//! no window can open earlier. Before, both were left to the IK, which flipped the wrist (q4 at 40× its
//! velocity bound).

use nalgebra::Vector3;
use wristpass::kinematics::presets;
use wristpass::sas::{JointBounds, StrictChecker};
use wristpass::trajectory::{Line, Orientation, Path, Program, Segment, TimeLaw};
use wristpass::{Controller, ControllerConfig, ControllerOutput, InitialState, Mode, Status};

#[allow(dead_code)] // the shared helpers: this test splits the line itself
#[path = "common/fig10.rs"]
mod fig10;

fn split_fig10(junction_before_singular_m: f64, speed: f64) -> Program<2> {
    let (centre, rotation) = presets::comau_smart_six().forward_matrix(&fig10::q_sing());
    let centre = centre + Vector3::new(0.0, 0.0, 1e-4); // 0.1 mm above, as examples/fig10.toml
    let d = Vector3::new(0.0, 1.0, 0.0);
    let (a, b, c) = (centre - d * 0.29, centre - d * junction_before_singular_m, centre + d * 0.29);
    let segment = |from: Vector3<f64>, to: Vector3<f64>| {
        let line = Line::new(from, to).unwrap();
        let law = TimeLaw::constant_speed(line.length(), speed).unwrap();
        Segment::new(Path::Line(line), Orientation::constant(rotation), law).unwrap()
    };
    let mut program = Program::<2>::new(0.002).unwrap();
    program.push(segment(a, b)).unwrap();
    program.push(segment(b, c)).unwrap();
    program
}

#[test]
fn a_singular_point_just_after_a_junction_is_managed() {
    let robot = presets::comau_smart_six();
    let bounds = JointBounds::symmetric(10.0, 25.0);
    let q_sing = fig10::q_sing();
    for junction in [0.02, 0.01, 0.005] {
        for speed in [0.3, 0.4] {
            let program = split_fig10(junction, speed);
            let config = ControllerConfig::new(Mode::Paper);
            let mut controller =
                Controller::new(robot, bounds, config, program, InitialState::AtStartNear(q_sing)).unwrap();
            let mut checker = StrictChecker::new(&robot, bounds, 0.002);
            let mut out = ControllerOutput::default();
            let mut active = false;
            loop {
                let status = controller.update(&mut out).unwrap();
                if status == Status::Finished {
                    break;
                }
                active |= out.command.active;
                checker.push(&out.command.q);
            }
            let what = format!("junction {junction} m before the singular point, {speed} m/s");
            // The second segment's window, clipped at the junction, is planned (not left to the IK).
            let second = controller.prediction(1).and_then(|p| p.plan);
            assert!(second.is_some_and(|p| p.clipped && p.s_activate == 0.0), "{what}: {second:?}");
            assert!(active, "{what}: the SAS never acted");
            assert!(checker.feasible(), "{what}: {:?}", checker.first_violation);
        }
    }
}
