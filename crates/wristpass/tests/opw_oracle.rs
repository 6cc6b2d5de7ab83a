//! Independent oracles for the OPW presets and the OPW → Table I mapping of `presets::from_opw`.
//!
//! * `rs-opw-kinematics` 3.0.0 (an independent OPW implementation, built from its own parameter presets):
//!   forward kinematics, every IK solution (both ways, modulo 2π), the continuity solver and the Jacobian.
//! * The ROS-Industrial URDF joint chains (numbers copied from the `*_macro.xacro` files named in the
//!   preset docs) and, for the Stäubli TX2-140, a second published modified-DH model.
//! * Hand-derived manufacturer poses (zero / home / tool-down / A1 direction) that test the mapping
//!   formula of the `presets` module docs directly.
//!
//! Joint values go in as the manufacturer's; ours are `robot.parameters().convention.to_table(&q_maker)`.

use core::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Isometry3, Matrix3, Quaternion, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};
use rs_opw_kinematics::glam::{DQuat, DVec3};
use rs_opw_kinematics::jacobian::Jacobian;
use rs_opw_kinematics::kinematic_traits::{Kinematics, Pose};
use rs_opw_kinematics::kinematics_impl::OPWKinematics;
use rs_opw_kinematics::parameters::opw_kinematics::Parameters;
use wristpass::kinematics::presets::{self, OpwError, OpwParameters};
use wristpass::kinematics::{IkSolutions, Joints, Robot};
use wristpass::math::{rotation_angle_between, wrap_to_pi};

/// Flange position agreement between two FK implementations (m).
const FK_POSITION_TOL_M: f64 = 1e-9;
/// Flange orientation agreement between two FK implementations (rad).
const FK_ROTATION_TOL_RAD: f64 = 1e-9;
/// Joint agreement of two IK solutions, modulo 2π, away from singularities (rad).
const IK_JOINT_TOL_RAD: f64 = 1e-8;
/// Finite-difference step of rs-opw's numerical Jacobian (rad).
const JACOBIAN_STEP_RAD: f64 = 1e-7;
/// Agreement of our analytic Jacobian with rs-opw's forward-difference one, relative to the column norm.
const JACOBIAN_TOL: f64 = 1e-5;
/// Random configurations per robot and test.
const SAMPLES: usize = 1500;
/// IK comparisons are made only where every solution has |sin q5| at least this (wrist singularity).
const MIN_SIN_Q5: f64 = 0.05;
/// ... where the wrist centre is at least this far from the base axis (shoulder singularity, m).
const MIN_WRIST_RADIUS_M: f64 = 0.05;
/// ... and where, for both shoulder branches, the elbow cosine D is at least this far from ±1.
const REACH_MARGIN: f64 = 0.01;
/// Continuity test: size of the random step from the previous joints (rad).
const CONTINUITY_STEP_RAD: f64 = 0.01;

/// SplitMix64: a small deterministic generator, so that every run tests the same configurations.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// A joint of a URDF chain: `origin xyz`, `origin rpy` and `axis` of the `<joint>` element.
#[derive(Clone, Copy)]
struct UrdfJoint {
    xyz: [f64; 3],
    axis: [f64; 3],
}

/// A revolute 6-joint URDF chain from `base_link` to `tool0` (all joint origins have rpy = 0 in the
/// files used here; `tool0_rpy` is the fixed link_6/flange → tool0 rotation).
#[derive(Clone, Copy)]
struct UrdfChain {
    file: &'static str,
    joints: [UrdfJoint; 6],
    tool0_rpy: [f64; 3],
}

impl UrdfChain {
    fn forward(&self, q: &[f64; 6]) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        for (j, qi) in self.joints.iter().zip(q) {
            let axis = Unit::new_normalize(Vector3::from(j.axis));
            t *= Isometry3::from_parts(
                Translation3::from(Vector3::from(j.xyz)),
                UnitQuaternion::from_axis_angle(&axis, *qi),
            );
        }
        let [r, p, y] = self.tool0_rpy;
        t * Isometry3::from_parts(Translation3::identity(), UnitQuaternion::from_euler_angles(r, p, y))
    }
}

const fn uj(xyz: [f64; 3], axis: [f64; 3]) -> UrdfJoint {
    UrdfJoint { xyz, axis }
}
const Z: [f64; 3] = [0.0, 0.0, 1.0];
const NZ: [f64; 3] = [0.0, 0.0, -1.0];
const Y: [f64; 3] = [0.0, 1.0, 0.0];
const NY: [f64; 3] = [0.0, -1.0, 0.0];
const X: [f64; 3] = [1.0, 0.0, 0.0];
const NX: [f64; 3] = [-1.0, 0.0, 0.0];

/// Modified-DH rows `(α_{i−1}, a_{i−1}, d_i, θ offset)` of a second published model, with the base height.
struct MdhModel {
    source: &'static str,
    base_height_m: f64,
    rows: [(f64, f64, f64, f64); 6],
}

impl MdhModel {
    fn forward(&self, q: &[f64; 6]) -> Isometry3<f64> {
        let mut t = Isometry3::translation(0.0, 0.0, self.base_height_m);
        for ((alpha, a, d, offset), qi) in self.rows.iter().zip(q) {
            t =
                t * Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), *alpha),
                ) * Isometry3::translation(*a, 0.0, 0.0)
                    * Isometry3::from_parts(
                        Translation3::identity(),
                        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), qi + offset),
                    )
                    * Isometry3::translation(0.0, 0.0, *d);
        }
        t
    }
}

/// The second source of a preset's geometry.
enum SecondSource {
    Urdf(UrdfChain),
    Mdh(MdhModel),
}

impl SecondSource {
    fn forward(&self, q: &[f64; 6]) -> Isometry3<f64> {
        match self {
            Self::Urdf(c) => c.forward(q),
            Self::Mdh(m) => m.forward(q),
        }
    }
    fn name(&self) -> &'static str {
        match self {
            Self::Urdf(c) => c.file,
            Self::Mdh(m) => m.source,
        }
    }
}

/// Whose joint conventions a preset follows (decides the zero / home pose used by the mapping tests).
#[derive(Clone, Copy, PartialEq, Debug)]
enum Maker {
    /// ABB: all joints 0 is the upper arm vertical, forearm horizontal; tool0 z forward, x down.
    Abb,
    /// KUKA: home A2 = −90°, A3 = +90° is the upper arm vertical, forearm horizontal; tool0 z forward, x down.
    Kuka,
    /// FANUC (ROS-I joints): all joints 0 is upper arm vertical, forearm horizontal; tool0 z forward, x up.
    Fanuc,
    /// Stäubli: all joints 0 is the arm straight up; tool0 = base orientation.
    Staubli,
}

/// One preset with its oracles.
struct Case {
    preset: &'static str,
    rs_opw_name: &'static str,
    theirs: Parameters,
    second: SecondSource,
    maker: Maker,
    /// Manufacturer limits (degrees) as written in the preset's source, to check the limit conversion.
    limits_deg: ([f64; 6], [f64; 6]),
}

fn cases() -> Vec<Case> {
    let deg = |a: [f64; 6]| a.map(f64::to_degrees);
    vec![
        Case {
            preset: "abb-irb2400-10",
            rs_opw_name: "irb2400_10",
            theirs: Parameters::irb2400_10(),
            // ros-industrial/abb abb_irb2400_support/urdf/irb2400_macro.xacro. Its tool0 equals link_6 (x along the
            // approach axis); the OPW flange is link_6 · Ry(90°), which is `tool0` in every newer ROS-I ABB macro.
            second: SecondSource::Urdf(UrdfChain {
                file: "abb_irb2400_support/urdf/irb2400_macro.xacro (+ Ry(90°) to the ROS-I tool0 convention)",
                joints: [
                    uj([0.0, 0.0, 0.0], Z),
                    uj([0.1, 0.0, 0.615], Y),
                    uj([0.0, 0.0, 0.705], Y),
                    uj([0.258, 0.0, 0.135], X),
                    uj([0.497, 0.0, 0.0], Y),
                    uj([0.085, 0.0, 0.0], X),
                ],
                tool0_rpy: [0.0, FRAC_PI_2, 0.0],
            }),
            maker: Maker::Abb,
            limits_deg: ([-180.0, -100.0, -60.0, -200.0, -120.0, -400.0], [180.0, 110.0, 65.0, 200.0, 120.0, 400.0]),
        },
        Case {
            preset: "abb-irb1600-10-145",
            rs_opw_name: "abb_1600",
            theirs: Parameters::abb_1600(),
            second: SecondSource::Urdf(UrdfChain {
                file: "abb_irb1600_support/urdf/irb1600_10_145_macro.xacro",
                joints: [
                    uj([0.0, 0.0, 0.0], Z),
                    uj([0.15, 0.0, 0.4865], Y),
                    uj([0.0, 0.0, 0.700], Y),
                    uj([0.300, 0.0, 0.0], X),
                    uj([0.300, 0.0, 0.0], Y),
                    uj([0.065, 0.0, 0.0], X),
                ],
                tool0_rpy: [0.0, FRAC_PI_2, 0.0],
            }),
            maker: Maker::Abb,
            limits_deg: ([-180.0, -90.0, -245.0, -200.0, -115.0, -400.0], [180.0, 120.0, 65.0, 200.0, 115.0, 400.0]),
        },
        Case {
            preset: "kuka-kr6-r700-sixx",
            rs_opw_name: "kuka_kr6_r700_sixx",
            theirs: Parameters::kuka_kr6_r700_sixx(),
            second: SecondSource::Urdf(UrdfChain {
                file: "kuka_experimental kuka_kr6_support/urdf/kr6r700sixx_macro.xacro",
                joints: [
                    uj([0.0, 0.0, 0.4], NZ),
                    uj([0.025, 0.0, 0.0], Y),
                    uj([0.315, 0.0, 0.0], Y),
                    uj([0.0, 0.0, 0.035], NX),
                    uj([0.365, 0.0, 0.0], Y),
                    uj([0.080, 0.0, 0.0], NX),
                ],
                tool0_rpy: [0.0, FRAC_PI_2, 0.0],
            }),
            maker: Maker::Kuka,
            limits_deg: ([-170.0, -190.0, -120.0, -185.0, -120.0, -350.0], [170.0, 45.0, 156.0, 185.0, 120.0, 350.0]),
        },
        Case {
            preset: "kuka-kr6-r900-2",
            rs_opw_name: "kuka_kr6_r900_2",
            theirs: Parameters::kuka_kr6_r900_2(),
            second: SecondSource::Urdf(UrdfChain {
                file: "kuka_experimental kuka_kr6_support/urdf/kr6r900_2_macro.xacro",
                joints: [
                    uj([0.0, 0.0, 0.400], NZ),
                    uj([0.025, 0.0, 0.0], Y),
                    uj([0.455, 0.0, 0.0], Y),
                    uj([0.0, 0.0, 0.025], NX),
                    uj([0.420, 0.0, 0.0], Y),
                    uj([0.090, 0.0, 0.0], NX),
                ],
                tool0_rpy: [0.0, FRAC_PI_2, 0.0],
            }),
            maker: Maker::Kuka,
            limits_deg: ([-170.0, -190.0, -120.0, -185.0, -120.0, -350.0], [170.0, 45.0, 156.0, 185.0, 120.0, 350.0]),
        },
        Case {
            preset: "kuka-kr10-r1420",
            rs_opw_name: "kuka_kr10_r1420",
            theirs: Parameters::kuka_kr10_r1420(),
            second: SecondSource::Urdf(UrdfChain {
                file: "kuka_experimental kuka_kr10_support/urdf/kr10r1420_macro.xacro",
                joints: [
                    uj([0.0, 0.0, 0.450], NZ),
                    uj([0.150, 0.0, 0.0], Y),
                    uj([0.610, 0.0, 0.0], Y),
                    uj([0.0, 0.0, 0.02], NX),
                    uj([0.660, 0.0, 0.0], Y),
                    uj([0.080, 0.0, 0.0], NX),
                ],
                tool0_rpy: [0.0, FRAC_PI_2, 0.0],
            }),
            maker: Maker::Kuka,
            limits_deg: ([-170.0, -185.0, -137.0, -185.0, -120.0, -350.0], [170.0, 65.0, 163.0, 185.0, 120.0, 350.0]),
        },
        Case {
            preset: "fanuc-m20ia",
            rs_opw_name: "fanuc_m20ia",
            theirs: Parameters::fanuc_m20ia(),
            second: SecondSource::Urdf(UrdfChain {
                file: "ros-industrial/fanuc fanuc_m20ia_support/urdf/m20ia_macro.xacro",
                joints: [
                    uj([0.0, 0.0, 0.525], Z),
                    uj([0.150, 0.0, 0.0], Y),
                    uj([0.0, 0.0, 0.790], NY),
                    uj([0.0, 0.0, 0.250], NX),
                    uj([0.835, 0.0, 0.0], NY),
                    uj([0.100, 0.0, 0.0], NX),
                ],
                tool0_rpy: [PI, -FRAC_PI_2, 0.0],
            }),
            maker: Maker::Fanuc,
            limits_deg: (
                deg([-2.967060, -1.745329, -3.228859, -3.490658, -2.443461, -4.712389]),
                deg([2.967060, 2.792527, 4.766843, 3.490658, 2.443461, 4.712389]),
            ),
        },
        Case {
            preset: "staubli-tx2-140",
            rs_opw_name: "staubli_tx2_140",
            theirs: Parameters::staubli_tx2_140(),
            // robotkinematicscatalogue 1.1.2 (PyPI) Staubli_TX2_140.py: modified DH, d1 = 550 − 550 (frame 0 at
            // the shoulder), so the 0.550 m base height is added here.
            second: SecondSource::Mdh(MdhModel {
                source: "robotkinematicscatalogue 1.1.2 Staubli_TX2_140.py (modified DH)",
                base_height_m: 0.550,
                rows: [
                    (0.0, 0.0, 0.0, 0.0),
                    (-FRAC_PI_2, 0.150, 0.0, -FRAC_PI_2),
                    (0.0, 0.625, 0.0, -FRAC_PI_2),
                    (-FRAC_PI_2, 0.0, 0.625, 0.0),
                    (FRAC_PI_2, 0.0, 0.0, 0.0),
                    (-FRAC_PI_2, 0.0, 0.110, PI),
                ],
            }),
            maker: Maker::Staubli,
            limits_deg: ([-180.0, -130.0, -145.0, -270.0, -115.0, -270.0], [180.0, 147.5, 145.0, 270.0, 140.0, 270.0]),
        },
    ]
}

fn preset_robot(name: &str) -> Robot {
    presets::by_name(name).unwrap_or_else(|| panic!("no preset {name}"))
}

fn preset_opw(name: &str) -> OpwParameters {
    presets::PRESETS
        .iter()
        .find(|p| p.name == name)
        .and_then(|p| p.opw)
        .unwrap_or_else(|| panic!("{name} has no OPW set"))
}

fn to_glam(pose: &Isometry3<f64>) -> Pose {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    Pose::from_parts(DVec3::new(t.x, t.y, t.z), DQuat::from_xyzw(q.i, q.j, q.k, q.w))
}

fn from_glam(pose: &Pose) -> Isometry3<f64> {
    let (t, r) = (pose.translation, pose.rotation);
    Isometry3::from_parts(
        Translation3::new(t.x, t.y, t.z),
        UnitQuaternion::from_quaternion(Quaternion::new(r.w, r.x, r.y, r.z)),
    )
}

fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let pe = (a.translation.vector - b.translation.vector).norm();
    let re = rotation_angle_between(&a.rotation.to_rotation_matrix(), &b.rotation.to_rotation_matrix());
    (pe, re)
}

/// Uniformly random manufacturer joints within the robot's limits.
fn random_maker_joints(robot: &Robot, rng: &mut Rng) -> [f64; 6] {
    let l = robot.limits();
    let q_table = Joints::from_fn(|i, _| rng.uniform(l.lower[i], l.upper[i]));
    let m = robot.parameters().convention.to_maker(&q_table);
    [m[0], m[1], m[2], m[3], m[4], m[5]]
}

fn table(robot: &Robot, q_maker: &[f64; 6]) -> Joints {
    robot.parameters().convention.to_table(&Joints::from_row_slice(q_maker))
}

/// Largest per-joint difference modulo 2π (rad).
fn joint_distance_mod_2pi(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    (0..6).map(|i| wrap_to_pi(a[i] - b[i]).abs()).fold(0.0, f64::max)
}

/// True when a pose is well away from the wrist, shoulder and elbow singularities for every IK branch.
fn regular_pose(robot: &Robot, pose: &Isometry3<f64>, ours: &IkSolutions) -> bool {
    let p = robot.parameters();
    // Wrist centre in Table-I frame 0.
    let arm = p.base.inverse() * pose * robot.six_to_tcp().inverse();
    let wc = arm.translation.vector - arm.rotation * Vector3::z() * p.l5;
    let radius = wc.x.hypot(wc.y);
    let rho2 = p.l3 * p.l3 + p.l4 * p.l4;
    let reach_ok = [radius, -radius].iter().all(|r| {
        let x = r - p.l1;
        let d = (x * x + wc.z * wc.z - p.l2 * p.l2 - rho2) / (2.0 * p.l2 * rho2.sqrt());
        (d.abs() - 1.0).abs() >= REACH_MARGIN
    });
    radius >= MIN_WRIST_RADIUS_M && reach_ok && ours.iter().all(|s| s[4].sin().abs() >= MIN_SIN_Q5)
}

#[test]
fn every_opw_preset_has_an_oracle_case() {
    let covered: Vec<&str> = cases().iter().map(|c| c.preset).collect();
    for p in presets::PRESETS.iter().filter(|p| p.opw.is_some()) {
        assert!(covered.contains(&p.name), "OPW preset {} has no oracle case in tests/opw_oracle.rs", p.name);
    }
}

#[test]
fn preset_opw_sets_equal_rs_opw_presets() {
    for c in cases() {
        let ours = preset_opw(c.preset);
        let t = &c.theirs;
        let geometry = [
            (ours.a1, t.a1),
            (ours.a2, t.a2),
            (ours.b, t.b),
            (ours.c1, t.c1),
            (ours.c2, t.c2),
            (ours.c3, t.c3),
            (ours.c4, t.c4),
        ];
        for (k, (a, b)) in geometry.iter().enumerate() {
            assert_eq!(a, b, "{}: geometry field {k} differs from rs-opw {}", c.preset, c.rs_opw_name);
        }
        assert_eq!(ours.offsets, t.offsets, "{}: offsets", c.preset);
        assert_eq!(ours.sign_corrections, t.sign_corrections.map(f64::from), "{}: signs", c.preset);
        assert_eq!(t.dof, 6);
    }
}

#[test]
fn forward_kinematics_matches_rs_opw() {
    let mut rng = Rng(0x0F0F_2024);
    for c in cases() {
        let robot = preset_robot(c.preset);
        let theirs = OPWKinematics::new(c.theirs);
        let mut worst = (0.0f64, 0.0f64);
        for _ in 0..SAMPLES {
            let q = random_maker_joints(&robot, &mut rng);
            let (pe, re) = pose_error(&robot.forward(&table(&robot, &q)), &from_glam(&theirs.forward(&q)));
            worst = (worst.0.max(pe), worst.1.max(re));
        }
        eprintln!("{}: worst FK difference to rs-opw {:.1e} m, {:.1e} rad", c.preset, worst.0, worst.1);
        assert!(
            worst.0 <= FK_POSITION_TOL_M && worst.1 <= FK_ROTATION_TOL_RAD,
            "{}: worst FK error {worst:?}",
            c.preset
        );
    }
}

#[test]
fn forward_kinematics_matches_the_second_source() {
    let mut rng = Rng(0x005E_C04D);
    for c in cases() {
        let robot = preset_robot(c.preset);
        let mut worst = (0.0f64, 0.0f64);
        for _ in 0..SAMPLES {
            let q = random_maker_joints(&robot, &mut rng);
            let (pe, re) = pose_error(&robot.forward(&table(&robot, &q)), &c.second.forward(&q));
            worst = (worst.0.max(pe), worst.1.max(re));
        }
        eprintln!("{} vs {}: worst FK difference {:.1e} m, {:.1e} rad", c.preset, c.second.name(), worst.0, worst.1);
        assert!(
            worst.0 <= FK_POSITION_TOL_M && worst.1 <= FK_ROTATION_TOL_RAD,
            "{} vs {}: worst FK error {worst:?}",
            c.preset,
            c.second.name()
        );
    }
}

#[test]
fn ik_solution_sets_match_rs_opw() {
    let mut rng = Rng(0x0001_C5E7);
    for c in cases() {
        let robot = preset_robot(c.preset);
        let conv = robot.parameters().convention;
        let theirs = OPWKinematics::new(c.theirs);
        let mut ours = IkSolutions::new();
        let (mut compared, mut solutions) = (0usize, 0usize);
        for _ in 0..SAMPLES {
            let q = random_maker_joints(&robot, &mut rng);
            let pose = robot.forward(&table(&robot, &q));
            robot
                .inverse(&pose, &mut ours)
                .unwrap_or_else(|e| panic!("{}: our IK failed on an FK pose: {e}", c.preset));
            if !regular_pose(&robot, &pose, &ours) {
                continue;
            }
            compared += 1;
            let ours_m: Vec<[f64; 6]> = ours
                .iter()
                .map(|s| {
                    let m = conv.to_maker(s);
                    [m[0], m[1], m[2], m[3], m[4], m[5]]
                })
                .collect();
            let theirs_m = theirs.inverse(&to_glam(&pose));
            assert_eq!(ours_m.len(), theirs_m.len(), "{}: q {q:?}: ours {ours_m:?} theirs {theirs_m:?}", c.preset);
            solutions += ours_m.len();
            for t in &theirs_m {
                assert!(
                    ours_m.iter().any(|o| joint_distance_mod_2pi(o, t) <= IK_JOINT_TOL_RAD),
                    "{}: rs-opw solution {t:?} is not among ours {ours_m:?}",
                    c.preset
                );
            }
            for o in &ours_m {
                assert!(
                    theirs_m.iter().any(|t| joint_distance_mod_2pi(o, t) <= IK_JOINT_TOL_RAD),
                    "{}: our solution {o:?} is not among rs-opw's {theirs_m:?}",
                    c.preset
                );
            }
            // The generating configuration is among them.
            assert!(
                ours_m.iter().any(|o| joint_distance_mod_2pi(o, &q) <= IK_JOINT_TOL_RAD),
                "{}: source q lost",
                c.preset
            );
        }
        eprintln!("{}: {compared} regular poses of {SAMPLES}, {solutions} IK solutions matched both ways", c.preset);
        assert!(compared >= SAMPLES / 2, "{}: only {compared} of {SAMPLES} poses were regular", c.preset);
        assert!(
            solutions >= 4 * compared,
            "{}: suspiciously few solutions ({solutions} for {compared} poses)",
            c.preset
        );
    }
}

#[test]
fn continuity_solver_matches_rs_opw_inverse_continuing() {
    let mut rng = Rng(0x000C_0417);
    for c in cases() {
        let robot = preset_robot(c.preset);
        let conv = robot.parameters().convention;
        let theirs = OPWKinematics::new(c.theirs);
        let mut ours_all = IkSolutions::new();
        let mut compared = 0usize;
        for _ in 0..SAMPLES {
            let q = random_maker_joints(&robot, &mut rng);
            let pose = robot.forward(&table(&robot, &q));
            robot.inverse(&pose, &mut ours_all).unwrap();
            if !regular_pose(&robot, &pose, &ours_all) {
                continue;
            }
            compared += 1;
            let prev: [f64; 6] =
                core::array::from_fn(|i| q[i] + rng.uniform(-CONTINUITY_STEP_RAD, CONTINUITY_STEP_RAD));
            let ours = conv.to_maker(&robot.inverse_near(&pose, &table(&robot, &prev)).unwrap());
            let theirs = theirs.inverse_continuing(&to_glam(&pose), &prev);
            let first = theirs.first().unwrap_or_else(|| panic!("{}: rs-opw found no continuing solution", c.preset));
            for i in 0..6 {
                // No modulo 2π here: both solvers restore the turns of the previous joints.
                assert!((ours[i] - first[i]).abs() <= IK_JOINT_TOL_RAD, "{}: ours {ours:?} rs-opw {first:?}", c.preset);
                assert!((ours[i] - q[i]).abs() <= IK_JOINT_TOL_RAD, "{}: ours {ours:?} source {q:?}", c.preset);
            }
        }
        assert!(compared >= SAMPLES / 2, "{}: only {compared} regular poses", c.preset);
    }
}

#[test]
fn analytic_jacobian_matches_rs_opw_numerical_jacobian() {
    let mut rng = Rng(0x7AC0);
    for c in cases() {
        let robot = preset_robot(c.preset);
        let sign = robot.parameters().convention.sign;
        let theirs = OPWKinematics::new(c.theirs);
        for _ in 0..SAMPLES / 10 {
            let q = random_maker_joints(&robot, &mut rng);
            // d pose / d q_maker = J_table · diag(sign).
            let ours = robot.jacobian(&table(&robot, &q));
            let j = Jacobian::new(&theirs, &q, JACOBIAN_STEP_RAD);
            let m = j.matrix();
            for col in 0..6 {
                let ours_col = ours.column(col) * sign[col];
                let theirs_col = nalgebra::Vector6::from_fn(|row, _| m[(row, col)]);
                let err = (ours_col - theirs_col).norm() / ours_col.norm().max(1.0);
                assert!(err <= JACOBIAN_TOL, "{}: column {col} ours {ours_col:?} rs-opw {theirs_col:?}", c.preset);
            }
        }
    }
}

/// Rotation whose columns are the tool axes x̂, ŷ, ẑ in world coordinates.
fn axes(x: [f64; 3], y: [f64; 3], z: [f64; 3]) -> Rotation3<f64> {
    Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[Vector3::from(x), Vector3::from(y), Vector3::from(z)]))
}

#[test]
fn mapping_formula_of_the_module_docs() {
    // q_table = sign ⊙ q_maker − offsets_OPW − [0, π/2, π/2, 0, 0, 0], for every OPW preset.
    let mut rng = Rng(42);
    for p in presets::PRESETS.iter().filter(|p| p.opw.is_some()) {
        let opw = p.opw.unwrap_or_else(|| unreachable!());
        let robot = (p.build)();
        for _ in 0..100 {
            let q = random_maker_joints(&robot, &mut rng);
            let got = table(&robot, &q);
            for i in 0..6 {
                let shift = if i == 1 || i == 2 { FRAC_PI_2 } else { 0.0 };
                let want = opw.sign_corrections[i] * q[i] - opw.offsets[i] - shift;
                assert!((got[i] - want).abs() <= 1e-15 * (1.0 + want.abs()), "{}: joint {i}", p.name);
            }
        }
        let prm = robot.parameters();
        assert_eq!((prm.l1, prm.l2, prm.l3, prm.l4, prm.l5), (opw.a1, opw.c2, -opw.a2, opw.c3, opw.c4), "{}", p.name);
        assert_eq!(prm.base, Isometry3::translation(0.0, 0.0, opw.c1), "{}", p.name);
    }
}

#[test]
fn manufacturer_home_poses_follow_from_the_mapping() {
    // Hand-derived from the OPW picture (docs/robots.md, OPW → Table I mapping): at the manufacturer's zero/home the
    // upper arm is vertical and the forearm horizontal and forward (Table I q = [0, −π/2, 0, 0, 0, 0]), except Stäubli,
    // whose zero is the arm straight up (Table I q = [0, −π/2, −π/2, 0, 0, 0]).
    for c in cases() {
        let robot = preset_robot(c.preset);
        let o = preset_opw(c.preset);
        let (q_home, q_table, position, rotation) = match c.maker {
            Maker::Abb | Maker::Kuka | Maker::Fanuc => {
                let q_home =
                    if c.maker == Maker::Kuka { [0.0, -FRAC_PI_2, FRAC_PI_2, 0.0, 0.0, 0.0] } else { [0.0; 6] };
                let position = Vector3::new(o.a1 + o.c3 + o.c4, 0.0, o.c1 + o.c2 - o.a2);
                let rotation = if c.maker == Maker::Fanuc {
                    axes([0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0])
                } else {
                    axes([0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0])
                };
                // FANUC's OPW offset π on J6 puts Table-I q6 at −π (tool0 x up instead of down).
                let q6 = if c.maker == Maker::Fanuc { -PI } else { 0.0 };
                (q_home, Joints::new(0.0, -FRAC_PI_2, 0.0, 0.0, 0.0, q6), position, rotation)
            }
            Maker::Staubli => (
                [0.0; 6],
                Joints::new(0.0, -FRAC_PI_2, -FRAC_PI_2, 0.0, 0.0, 0.0),
                Vector3::new(o.a1, 0.0, o.c1 + o.c2 + o.c3 + o.c4),
                Rotation3::identity(),
            ),
        };
        let q = table(&robot, &q_home);
        for i in 0..6 {
            assert!(wrap_to_pi(q[i] - q_table[i]).abs() < 1e-15, "{}: home in Table I {q:?}", c.preset);
        }
        let pose = robot.forward(&q);
        assert!(
            (pose.translation.vector - position).norm() < 1e-12,
            "{}: home position {:?}",
            c.preset,
            pose.translation
        );
        let re = rotation_angle_between(&pose.rotation.to_rotation_matrix(), &rotation);
        assert!(re < 1e-12, "{}: home orientation off by {re} rad", c.preset);
    }
}

#[test]
fn manufacturer_joint_directions_follow_from_the_mapping() {
    for c in cases() {
        let robot = preset_robot(c.preset);
        let o = preset_opw(c.preset);
        let home = if c.maker == Maker::Kuka { [0.0, -FRAC_PI_2, FRAC_PI_2, 0.0, 0.0, 0.0] } else { [0.0; 6] };
        // Axis 1: KUKA's A1 is positive clockwise seen from above (TCP to −y); ABB, FANUC, Stäubli counter-clockwise.
        let mut q = home;
        q[0] = 30f64.to_radians();
        let y = robot.forward(&table(&robot, &q)).translation.y;
        assert!(if c.maker == Maker::Kuka { y < -0.05 } else { y > 0.05 }, "{}: axis-1 direction (y = {y})", c.preset);
        if c.maker == Maker::Staubli {
            continue;
        }
        // Tool pointing down: ABB and KUKA axis 5 = +90°, FANUC J5 = −90° (each maker's usual tool-down pose).
        let mut q = home;
        q[4] = if c.maker == Maker::Fanuc { -FRAC_PI_2 } else { FRAC_PI_2 };
        let pose = robot.forward(&table(&robot, &q));
        let approach = pose.rotation * Vector3::z();
        assert!(
            (approach - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12,
            "{}: tool-down approach {approach:?}",
            c.preset
        );
        let want = Vector3::new(o.a1 + o.c3, 0.0, o.c1 + o.c2 - o.a2 - o.c4);
        assert!((pose.translation.vector - want).norm() < 1e-12, "{}: tool-down position", c.preset);
    }
}

#[test]
fn joint_limits_convert_from_the_manufacturer_convention() {
    for c in cases() {
        let robot = preset_robot(c.preset);
        let conv = robot.parameters().convention;
        let l = robot.limits();
        let a = conv.to_maker(&Joints::from_row_slice(&l.lower));
        let b = conv.to_maker(&Joints::from_row_slice(&l.upper));
        for i in 0..6 {
            let (lo, hi) = (a[i].min(b[i]).to_degrees(), a[i].max(b[i]).to_degrees());
            assert!((lo - c.limits_deg.0[i]).abs() < 1e-9, "{}: joint {} lower {lo}", c.preset, i + 1);
            assert!((hi - c.limits_deg.1[i]).abs() < 1e-9, "{}: joint {} upper {hi}", c.preset, i + 1);
        }
    }
}

#[test]
fn from_opw_rejects_sets_outside_table_one() {
    // Stäubli TX40 has a lateral offset b = 0.035 m (rs-opw-kinematics `staubli_tx40`).
    let t = Parameters::staubli_tx40();
    let tx40 = OpwParameters {
        a1: t.a1,
        a2: t.a2,
        b: t.b,
        c1: t.c1,
        c2: t.c2,
        c3: t.c3,
        c4: t.c4,
        offsets: t.offsets,
        sign_corrections: t.sign_corrections.map(f64::from),
    };
    assert_eq!(presets::from_opw(&tx40, [-180.0; 6], [180.0; 6]).err(), Some(OpwError::LateralOffset { b: 0.035 }));
    let positive = OpwParameters { a2: 0.1, ..presets::ABB_IRB2400_10_OPW };
    assert_eq!(
        presets::from_opw(&positive, [-180.0; 6], [180.0; 6]).err(),
        Some(OpwError::PositiveElbowOffset { a2: 0.1 })
    );
    assert!(matches!(presets::from_opw(&presets::ABB_IRB2400_10_OPW, [10.0; 6], [10.0; 6]), Err(OpwError::Robot(_))));
}

#[test]
fn from_opw_names_the_opw_field_not_the_table_one_field() {
    let abb = presets::ABB_IRB2400_10_OPW;
    let field = |opw: &OpwParameters, lower: [f64; 6]| match presets::from_opw(opw, lower, [180.0; 6]) {
        Err(OpwError::InvalidField { field, .. }) => field,
        other => panic!("expected an InvalidField error, got {other:?}"),
    };
    // NaN passes `a2 > 0` and reached Table I as `l3`.
    assert_eq!(field(&OpwParameters { a2: f64::NAN, ..abb }, [-180.0; 6]), "a2");
    assert_eq!(field(&OpwParameters { c2: 0.0, ..abb }, [-180.0; 6]), "c2");
    assert_eq!(field(&OpwParameters { c4: -0.1, ..abb }, [-180.0; 6]), "c4");
    assert_eq!(field(&OpwParameters { c1: f64::INFINITY, ..abb }, [-180.0; 6]), "c1");
    let mut signs = abb.sign_corrections;
    signs[3] = 0.0;
    assert_eq!(field(&OpwParameters { sign_corrections: signs, ..abb }, [-180.0; 6]), "sign_corrections[4]");
    let mut offsets = abb.offsets;
    offsets[5] = f64::NAN;
    assert_eq!(field(&OpwParameters { offsets, ..abb }, [-180.0; 6]), "offsets[6]");
    let mut lower = [-180.0; 6];
    lower[1] = f64::NEG_INFINITY;
    assert_eq!(field(&abb, lower), "lower_maker_deg[2]");
    let message =
        presets::from_opw(&OpwParameters { c3: -0.5, ..abb }, [-180.0; 6], [180.0; 6]).unwrap_err().to_string();
    assert_eq!(message, "OPW field `c3` must be a positive length (m), got -0.5");
}
