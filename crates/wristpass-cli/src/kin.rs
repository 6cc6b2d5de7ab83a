//! `wristpass robots`, `wristpass fk` and `wristpass ik`.
//!
//! Joint values are in the **Table-I convention** (radians, the paper's Table I; see `docs/cli.md`) unless
//! `--maker` (the manufacturer's convention, converted with the preset's `JointConvention`) or `--deg`
//! (degrees) is given.

use clap::Args;
use nalgebra::{Isometry3, Rotation3, UnitQuaternion, Vector3};
use serde::Serialize;
use wristpass::kinematics::{presets, IkError, IkSolutions, Joints, Robot};
use wristpass::math::{wrap_to_pi, Shown};
use wristpass::tolerances::{IK_HINT_MAX_RAD, UNIT_QUATERNION_NORM};

use crate::error::CliError;
use crate::numbers::parse_list;

/// Arguments of `wristpass robots`.
#[derive(Args, Debug)]
pub struct RobotsArgs {
    /// Print JSON (lengths in m, limits in rad) instead of the human table (limits in degrees).
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `wristpass fk`.
#[derive(Args, Debug)]
pub struct FkArgs {
    /// Robot preset (see `wristpass robots`).
    #[arg(long, value_name = "NAME")]
    pub robot: String,
    /// Six joint values q1,...,q6 (Table-I convention, rad unless --deg).
    #[arg(long, value_name = "Q1,..,Q6", allow_hyphen_values = true)]
    pub joints: String,
    /// Joint values are in degrees.
    #[arg(long)]
    pub deg: bool,
    /// Joint values are in the manufacturer's convention (converted to Table I with the preset's convention).
    #[arg(long)]
    pub maker: bool,
    /// Print `{"position":[..],"rotation":[[..],..],"quaternion":[w,x,y,z]}`.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `wristpass ik`.
#[derive(Args, Debug)]
pub struct IkArgs {
    /// Robot preset (see `wristpass robots`).
    #[arg(long, value_name = "NAME")]
    pub robot: String,
    /// TCP position x,y,z in the world frame (m).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub position: String,
    /// TCP orientation as a unit quaternion w,x,y,z (world frame).
    #[arg(long, value_name = "W,X,Y,Z", allow_hyphen_values = true)]
    pub quaternion: String,
    /// Put the solution nearest to these joints first (branch continuity, each joint unwrapped by 2π
    /// towards them).
    #[arg(long, value_name = "Q1,..,Q6", allow_hyphen_values = true)]
    pub near: Option<String>,
    /// Joint values (--near and the output) are in degrees.
    #[arg(long)]
    pub deg: bool,
    /// Joint values (--near and the output) are in the manufacturer's convention.
    #[arg(long)]
    pub maker: bool,
    /// Keep only the solutions within the robot's joint limits.
    #[arg(long)]
    pub within_limits: bool,
    /// Print `{"solutions":[[q1,..,q6],...]}`.
    #[arg(long)]
    pub json: bool,
}

/// The preset called `name`, or an input error listing the known names.
pub fn preset(option: &str, name: &str) -> Result<Robot, CliError> {
    presets::by_name(name).ok_or_else(|| {
        let known: Vec<&str> = presets::PRESETS.iter().map(|p| p.name).collect();
        CliError::input(format!("{option}: unknown robot `{name}` (known: {})", known.join(", ")))
    })
}

/// The rotation of the quaternion `w,x,y,z` given to `option`, which must be unit within
/// [`UNIT_QUATERNION_NORM`] (it is then normalised).
pub fn unit_quaternion(option: &str, text: &str, q: [f64; 4]) -> Result<Rotation3<f64>, CliError> {
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if (norm - 1.0).abs() > UNIT_QUATERNION_NORM {
        return Err(CliError::input(format!(
            "{option}: `{text}` has norm {norm}, expected a unit quaternion (|norm - 1| <= {UNIT_QUATERNION_NORM:e})"
        )));
    }
    let [w, x, y, z] = q.map(|v| v / norm);
    Ok(UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(w, x, y, z)).to_rotation_matrix())
}

/// `[w, x, y, z]` of a rotation, with `w ≥ 0`.
pub fn quaternion_wxyz(rotation: &Rotation3<f64>) -> [f64; 4] {
    let q = UnitQuaternion::from_rotation_matrix(rotation);
    let c = q.quaternion().coords; // [x, y, z, w]
    let s = if c[3] < 0.0 { -1.0 } else { 1.0 };
    [s * c[3], s * c[0], s * c[1], s * c[2]]
}

fn rows(rotation: &Rotation3<f64>) -> [[f64; 3]; 3] {
    let m = rotation.matrix();
    [[m[(0, 0)], m[(0, 1)], m[(0, 2)]], [m[(1, 0)], m[(1, 1)], m[(1, 2)]], [m[(2, 0)], m[(2, 1)], m[(2, 2)]]]
}

/// User joints (degrees? manufacturer convention?) → Table-I radians.
fn to_table(robot: &Robot, q: [f64; 6], deg: bool, maker: bool, flag: &str) -> Result<Joints, CliError> {
    let q = Joints::from_row_slice(&if deg { q.map(f64::to_radians) } else { q });
    let q = if maker { robot.parameters().convention.to_table(&q) } else { q };
    // The joints' physical range, as in trajectory files: beyond it a turn count is meaningless.
    match q.iter().position(|v| v.is_nan() || v.abs() > IK_HINT_MAX_RAD) {
        Some(i) => Err(CliError::input(format!(
            "{flag}: joint {} is {} rad, beyond the ±{} rad that joints may take",
            i + 1,
            Shown(q[i]),
            Shown(IK_HINT_MAX_RAD)
        ))),
        None => Ok(q),
    }
}

/// Table-I radians → user joints.
fn from_table(robot: &Robot, q: &Joints, deg: bool, maker: bool) -> [f64; 6] {
    let q = if maker { robot.parameters().convention.to_maker(q) } else { *q };
    let q: [f64; 6] = q.into();
    if deg {
        q.map(f64::to_degrees)
    } else {
        q
    }
}

fn to_json<T: Serialize>(value: &T) -> Result<String, CliError> {
    serde_json::to_string(value).map_err(|e| CliError::failure(format!("cannot serialise JSON: {e}")))
}

/// A rigid transform as JSON.
#[derive(Serialize)]
struct TransformJson {
    /// Translation (m).
    position: [f64; 3],
    /// Rotation as `[w, x, y, z]`, `w ≥ 0`.
    quaternion: [f64; 4],
}

impl TransformJson {
    fn new(iso: &Isometry3<f64>) -> Self {
        let t = iso.translation.vector;
        Self { position: [t.x, t.y, t.z], quaternion: quaternion_wxyz(&iso.rotation.to_rotation_matrix()) }
    }
}

#[derive(Serialize)]
struct LimitsJson {
    lower: [f64; 6],
    upper: [f64; 6],
}

#[derive(Serialize)]
struct ConventionJson {
    sign: [f64; 6],
    offset: [f64; 6],
}

#[derive(Serialize)]
struct OpwJson {
    a1: f64,
    a2: f64,
    b: f64,
    c1: f64,
    c2: f64,
    c3: f64,
    c4: f64,
    offsets: [f64; 6],
    sign_corrections: [f64; 6],
}

#[derive(Serialize)]
struct RobotJson {
    name: &'static str,
    model: &'static str,
    l1: f64,
    l2: f64,
    l3: f64,
    l4: f64,
    l5: f64,
    base: TransformJson,
    flange: TransformJson,
    tool: TransformJson,
    /// Joint position limits, Table-I convention (rad).
    limits: LimitsJson,
    /// `q_table = sign ⊙ q_maker + offset` (offset in rad).
    convention: ConventionJson,
    source: &'static str,
    status: &'static str,
    opw: Option<OpwJson>,
}

#[derive(Serialize)]
struct RobotsJson {
    robots: Vec<RobotJson>,
}

/// `wristpass robots [--json]`.
pub fn robots(args: &RobotsArgs) -> Result<(), CliError> {
    if args.json {
        let robots = presets::PRESETS
            .iter()
            .map(|preset| {
                let robot = (preset.build)();
                let p = robot.parameters();
                RobotJson {
                    name: preset.name,
                    model: preset.model,
                    l1: p.l1,
                    l2: p.l2,
                    l3: p.l3,
                    l4: p.l4,
                    l5: p.l5,
                    base: TransformJson::new(&p.base),
                    flange: TransformJson::new(&p.flange),
                    tool: TransformJson::new(&p.tool),
                    limits: LimitsJson { lower: p.limits.lower, upper: p.limits.upper },
                    convention: ConventionJson { sign: p.convention.sign, offset: p.convention.offset },
                    source: preset.source,
                    status: preset.status,
                    opw: preset.opw.map(|o| OpwJson {
                        a1: o.a1,
                        a2: o.a2,
                        b: o.b,
                        c1: o.c1,
                        c2: o.c2,
                        c3: o.c3,
                        c4: o.c4,
                        offsets: o.offsets,
                        sign_corrections: o.sign_corrections,
                    }),
                }
            })
            .collect();
        crate::say!("{}", to_json(&RobotsJson { robots })?);
        return Ok(());
    }
    crate::say!("Robot presets (lengths in m, Table I; joint limits in degrees, Table-I convention)");
    for preset in presets::PRESETS {
        let robot = (preset.build)();
        let p = robot.parameters();
        let t = p.base.translation.vector;
        let base_angle = p.base.rotation.angle().to_degrees();
        crate::say!();
        crate::say!("{}  —  {}", preset.name, preset.model);
        crate::say!(
            "  L1 {:<8} L2 {:<8} L3 {:<8} L4 {:<8} L5 {:<8}",
            fmt_len(p.l1),
            fmt_len(p.l2),
            fmt_len(p.l3),
            fmt_len(p.l4),
            fmt_len(p.l5)
        );
        crate::say!(
            "  base: translation [{}, {}, {}] m, rotation {:.1}°",
            fmt_len(t.x),
            fmt_len(t.y),
            fmt_len(t.z),
            base_angle
        );
        let limits: Vec<String> = (0..6)
            .map(|i| format!("q{} {:.1}…{:.1}", i + 1, p.limits.lower[i].to_degrees(), p.limits.upper[i].to_degrees()))
            .collect();
        crate::say!("  limits: {}", limits.join("  "));
        crate::say!("  source: {}", preset.source);
        crate::say!("  status: {}", preset.status);
    }
    Ok(())
}

fn fmt_len(v: f64) -> String {
    let s = format!("{v:.5}");
    let s = s.trim_end_matches('0');
    let s = s.strip_suffix('.').map_or_else(|| s.to_string(), |t| format!("{t}.0"));
    if s == "-0.0" {
        "0.0".to_string()
    } else {
        s
    }
}

/// `fk --json` output: exactly these three keys, in this order.
#[derive(Serialize)]
struct FkJson {
    /// TCP position (m), world frame.
    position: [f64; 3],
    /// Rotation matrix, row-major.
    rotation: [[f64; 3]; 3],
    /// `[w, x, y, z]`, `w ≥ 0`.
    quaternion: [f64; 4],
}

/// `wristpass fk`.
pub fn fk(args: &FkArgs) -> Result<(), CliError> {
    let robot = preset("--robot", &args.robot)?;
    let q_user = parse_list::<6>("--joints", &args.joints)?;
    let q = to_table(&robot, q_user, args.deg, args.maker, "--joints")?;
    let (position, rotation) = robot.forward_matrix(&q);
    let out = FkJson { position: position.into(), rotation: rows(&rotation), quaternion: quaternion_wxyz(&rotation) };
    if args.json {
        crate::say!("{}", to_json(&out)?);
        return Ok(());
    }
    let (roll, pitch, yaw) = rotation.euler_angles();
    crate::say!("robot       {}", args.robot);
    crate::say!("joints      {} rad (Table-I convention)", fmt_vec(q.as_slice(), 6));
    crate::say!("position    {} m", fmt_vec(&out.position, 9));
    crate::say!("rotation    {}", fmt_vec(&out.rotation[0], 9));
    crate::say!("            {}", fmt_vec(&out.rotation[1], 9));
    crate::say!("            {}", fmt_vec(&out.rotation[2], 9));
    crate::say!("quaternion  {} (w, x, y, z)", fmt_vec(&out.quaternion, 9));
    crate::say!(
        "rpy         {} deg (R = Rz(yaw) Ry(pitch) Rx(roll))",
        fmt_vec(&[roll.to_degrees(), pitch.to_degrees(), yaw.to_degrees()], 6)
    );
    if let Err(IkError::OutOfLimits { joint, value, lower, upper }) = robot.limits().check(&q) {
        crate::say!(
            "note        q{joint} = {:.3}° is outside its limits [{:.1}°, {:.1}°]",
            value.to_degrees(),
            lower.to_degrees(),
            upper.to_degrees()
        );
    }
    Ok(())
}

fn fmt_vec(v: &[f64], decimals: usize) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{:.*}", decimals, if *x == 0.0 { 0.0 } else { *x })).collect();
    format!("[{}]", parts.join(", "))
}

#[derive(Serialize)]
struct IkJson {
    solutions: Vec<[f64; 6]>,
}

fn ik_error(error: IkError, args: &IkArgs) -> CliError {
    match error {
        IkError::Unreachable { .. } => {
            CliError::input(format!("--position: `{}` is out of reach of {}: {error}", args.position, args.robot))
        }
        IkError::HintOutOfRange { .. } => {
            CliError::input(format!("--near: `{}`: {error}", args.near.as_deref().unwrap_or("")))
        }
        _ => CliError::input(format!(
            "--position/--quaternion: no inverse kinematics for `{}` / `{}`: {error}",
            args.position, args.quaternion
        )),
    }
}

/// `wristpass ik`.
pub fn ik(args: &IkArgs) -> Result<(), CliError> {
    let robot = preset("--robot", &args.robot)?;
    let position = Vector3::from(parse_list::<3>("--position", &args.position)?);
    let q = parse_list::<4>("--quaternion", &args.quaternion)?;
    let rotation = unit_quaternion("--quaternion", &args.quaternion, q)?;
    let near = match &args.near {
        Some(text) => Some(to_table(&robot, parse_list::<6>("--near", text)?, args.deg, args.maker, "--near")?),
        None => None,
    };
    let mut all = IkSolutions::new();
    robot.inverse_matrix(&position, rotation.matrix(), &mut all).map_err(|e| ik_error(e, args))?;
    let mut solutions: Vec<Joints> = all.iter().copied().collect();
    if let Some(near) = near {
        let pose = Isometry3::from_parts(position.into(), UnitQuaternion::from_rotation_matrix(&rotation));
        let nearest = robot.inverse_near(&pose, &near).map_err(|e| ik_error(e, args))?;
        // Drop the principal solution the nearest one was unwrapped from (the closest modulo 2π).
        let distance = |s: &Joints| (0..6).map(|i| wrap_to_pi(s[i] - nearest[i]).abs()).fold(0.0, f64::max);
        if let Some((index, _)) =
            solutions.iter().enumerate().min_by(|(_, a), (_, b)| distance(a).total_cmp(&distance(b)))
        {
            solutions.remove(index);
        }
        solutions.insert(0, nearest);
    }
    // With --near and --within-limits the nearest solution may lie outside the limits: then the in-limit
    // solution nearest to --near comes first, and says so.
    let mut nearest_tag = "  (nearest to --near)";
    if args.within_limits {
        let limits = robot.limits();
        let first = solutions.first().copied();
        solutions = match near {
            // Each joint turned to its in-limit value nearest to --near; the nearest solution first.
            Some(near) => {
                let mut kept: Vec<Joints> = solutions.iter().filter_map(|s| limits.turned_towards(s, &near)).collect();
                kept.sort_by(|a, b| (a - near).norm_squared().total_cmp(&(b - near).norm_squared()));
                if kept.first() != first.as_ref() {
                    nearest_tag = "  (nearest to --near within the limits; the nearest is outside them)";
                }
                kept
            }
            // Principal values, turned into the limits where a joint's range reaches past ±π.
            None => solutions.iter().filter_map(|s| limits.turned_within(s)).collect(),
        };
        if solutions.is_empty() {
            return Err(CliError::input(format!(
                "--position/--quaternion: `{}` / `{}` is reachable only outside the joint limits of {}",
                args.position, args.quaternion, args.robot
            )));
        }
    }
    let user: Vec<[f64; 6]> = solutions.iter().map(|s| from_table(&robot, s, args.deg, args.maker)).collect();
    if args.json {
        crate::say!("{}", to_json(&IkJson { solutions: user })?);
        return Ok(());
    }
    let unit = if args.deg { "deg" } else { "rad" };
    let convention = if args.maker { "manufacturer" } else { "Table-I" };
    crate::say!("{} solution(s) for {} ({unit}, {convention} convention):", user.len(), args.robot);
    for (i, (s, table)) in user.iter().zip(&solutions).enumerate() {
        let tag = if i == 0 && near.is_some() { nearest_tag } else { "" };
        let limits = if robot.limits().check(table).is_ok() { "" } else { "  [outside joint limits]" };
        crate::say!("  {}: {}{tag}{limits}", i + 1, fmt_vec(s, 6));
    }
    Ok(())
}
