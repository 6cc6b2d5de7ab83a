//! Trajectory files, building: the schema's values turned into the core's objects (robot, bounds, SAS
//! configuration, program). The core's constructors validate; their typed errors are mapped to the file's
//! field and line. The builder itself checks only what the core does not: the physical ranges
//! ([`ranges`]), the file's own rules (which keys go together) and the tool's capacities.

use std::fmt::Display;
use std::ops::Range;
use std::path::{Path, PathBuf};
use wristpass::math::Shown;

use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use toml::Spanned;
use wristpass::kinematics::{
    presets, IkError, JointConvention, JointLimits, Joints, Robot, RobotError, RobotParameters,
};
use wristpass::sas::{ActivationLaw, ConfigError, JointBounds, SasConfig, SasMode, ThetaLaw};
use wristpass::tolerances::{IK_HINT_MAX_RAD, UNIT_QUATERNION_NORM};
use wristpass::trajectory::{Arc, Line, Orientation, Path as GeoPath, Program, Segment, TimeLaw, TrajectoryError};

use super::read::{read_capped, Source};
use super::schema::{
    ranges, CoefficientsSpec, CoefficientsTable, FileSpec, InitialSpec, LimitsSpec, Num, Nums, OneOrSix, RobotOnly,
    RobotSpec, SasSpec, SegmentKind, SegmentSpec, TimeLawKind, TransformSpec,
};
use super::{RunProgram, MAX_SAMPLES, MAX_SEGMENTS, MAX_TITLE_CHARS};
use crate::error::CliError;

/// The samples a program of `segment` alone would have (`Program::sample_count`): the count the file's limit
/// applies to, so that a segment is blamed exactly when it alone is over it.
fn samples_alone(segment: &Segment, sample_time: f64) -> usize {
    let Ok(mut program) = Program::<1>::new(sample_time) else {
        return 0;
    };
    if program.push(*segment).is_err() {
        return 0;
    }
    program.sample_count()
}

/// One segment as given and as built.
#[derive(Clone, Debug)]
pub struct SegmentInfo {
    /// `segments[i]`.
    pub path: String,
    /// Path kind.
    pub kind: SegmentKind,
    /// Time law kind.
    pub time_law: TimeLawKind,
    /// Length (m).
    pub length: f64,
    /// Duration (s).
    pub duration: f64,
    /// Program time at which it starts (s).
    pub start_time: f64,
    /// Requested (maximum) speed (m/s).
    pub speed: f64,
    /// Speed actually reached (m/s); below `speed` when the segment is too short.
    pub peak_speed: f64,
    /// Total SLERP rotation (rad), 0 for a constant orientation.
    pub rotation_angle: f64,
    /// Span of the segment's `to` (for errors found while running, e.g. an unreachable path).
    pub to_span: Range<usize>,
}

/// A validated trajectory file, ready to run.
#[derive(Debug)]
pub struct RunSpec {
    /// The input file.
    pub source: Source,
    /// Title for plots and the summary (`title`, default: the file name).
    pub title: String,
    /// Robot name (preset name, or `custom`).
    pub robot_name: String,
    /// The robot (with base and tool).
    pub robot: Robot,
    /// Joint velocity / acceleration bounds.
    pub bounds: JointBounds,
    /// SAS settings (mode `Bypass` when the SAS is disabled).
    pub config: SasConfig,
    /// The SAS is on.
    pub sas_enabled: bool,
    /// Predictive look-ahead.
    pub predictive: bool,
    /// Where the coefficients come from: `paper` (preset v1), the fidelity study's (presets v2–v6), `inline` or
    /// the file path.
    pub coefficients: String,
    /// Initial joints (rad, Table-I convention).
    pub initial: Joints,
    /// The program.
    pub program: Box<RunProgram>,
    /// Per-segment details, in order.
    pub segments: Vec<SegmentInfo>,
}

/// Command-line overrides of the `[sas]` table.
#[derive(Clone, Copy, Debug, Default)]
pub struct Overrides {
    /// `--no-sas`.
    pub no_sas: bool,
    /// `--predictive`.
    pub predictive: bool,
}

/// Parses and validates a trajectory file.
///
/// # Errors
/// A one-line input error naming the file, line, column and field.
pub fn load(source: Source, overrides: Overrides) -> Result<RunSpec, CliError> {
    let file: FileSpec = source.parse()?;
    Builder { src: &source }.build(&file, overrides)
}

/// Parses and validates the robot of a trajectory file (or of a document with only its `robot` entry), with
/// the same schema and messages as [`load`].
///
/// # Errors
/// A one-line input error naming the file, line, column and field.
pub fn load_robot(source: &Source) -> Result<(String, Robot), CliError> {
    let file: RobotOnly = source.parse()?;
    Builder { src: source }.robot(&file.robot)
}

/// A `[limits]` value as given: one number per joint, and where each stands in the file.
struct PerJoint {
    values: [f64; 6],
    /// `limits.joint_velocity` or `limits.joint_acceleration`.
    field: String,
    /// The whole value.
    whole: Range<usize>,
    /// Each joint's number, when six were given.
    items: Option<Vec<Range<usize>>>,
}

impl PerJoint {
    /// The span and field path of joint `joint` (1..=6): its own number when six were given, else the one.
    fn joint(&self, joint: usize) -> (Range<usize>, String) {
        let i = joint.saturating_sub(1);
        match self.items.as_ref().and_then(|items| items.get(i)) {
            Some(span) => (span.clone(), format!("{}[{i}]", self.field)),
            None => (self.whole.clone(), self.field.clone()),
        }
    }
}

/// Validation against one source file.
struct Builder<'a> {
    src: &'a Source,
}

impl Builder<'_> {
    fn err(&self, span: &Range<usize>, field: &str, message: impl Display) -> CliError {
        self.src.error(span, field, message)
    }

    fn finite(&self, n: &Num, field: &str) -> Result<f64, CliError> {
        let v = *n.get_ref();
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(&n.span(), field, format!("must be a finite number, got {v}", v = Shown(v))))
        }
    }

    /// A number in [`min`, `max`], `min` > 0.
    fn positive(&self, n: &Num, field: &str, unit: &str, (min, max): (f64, f64)) -> Result<f64, CliError> {
        let v = self.finite(n, field)?;
        if v <= 0.0 {
            Err(self.err(&n.span(), field, format!("must be > 0 {unit}, got {v}", v = Shown(v))))
        } else if v < min {
            Err(self.err(&n.span(), field, format!("must be at least {} {unit}, got {}", Shown(min), Shown(v))))
        } else if v > max {
            Err(self.err(&n.span(), field, format!("must be at most {max:e} {unit}, got {v:e}")))
        } else {
            Ok(v)
        }
    }

    /// A number in [`lo`, `hi`].
    fn within(&self, n: &Num, field: &str, unit: &str, (lo, hi): (f64, f64)) -> Result<f64, CliError> {
        let v = self.finite(n, field)?;
        if (lo..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(self.err(&n.span(), field, format!("must lie in [{lo:e}, {hi:e}] {unit}, got {v:e}")))
        }
    }

    /// A number of magnitude at most `max` (`unit`): the physical range of a value whose sign the core
    /// checks. A value that is not finite is left to the core, which names it.
    fn magnitude(&self, n: &Num, field: &str, unit: &str, max: f64) -> Result<f64, CliError> {
        let v = *n.get_ref();
        if v.is_finite() && v.abs() > max {
            Err(self.err(&n.span(), field, format!("must be at most {max:e} {unit} in magnitude, got {v:e}")))
        } else {
            Ok(v)
        }
    }

    /// As [`Self::magnitude`], and a positive value at least `min` (zero and negative values are the
    /// core's to refuse, with its reason).
    fn bound(&self, n: &Num, field: &str, unit: &str, (min, max): (f64, f64)) -> Result<f64, CliError> {
        let v = self.magnitude(n, field, unit, max)?;
        if v > 0.0 && v < min {
            Err(self.err(&n.span(), field, format!("must be at least {} {unit}, got {}", Shown(min), Shown(v))))
        } else {
            Ok(v)
        }
    }

    /// `N` numbers, each of magnitude at most `max_abs`.
    fn array<const N: usize>(&self, v: &Nums, field: &str, max_abs: f64) -> Result<[f64; N], CliError> {
        let items = v.get_ref();
        if items.len() != N {
            return Err(self.err(&v.span(), field, format!("expected an array of {N} numbers, got {}", items.len())));
        }
        let mut out = [0.0; N];
        for (i, (slot, item)) in out.iter_mut().zip(items).enumerate() {
            *slot = self.within(item, &format!("{field}[{i}]"), "", (-max_abs, max_abs))?;
        }
        Ok(out)
    }

    fn quaternion(&self, v: &Nums, field: &str) -> Result<Rotation3<f64>, CliError> {
        let q = self.array::<4>(v, field, 2.0)?;
        let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > UNIT_QUATERNION_NORM {
            return Err(self.err(
                &v.span(),
                field,
                format!(
                    "expected a unit quaternion [w, x, y, z] (|norm - 1| <= {UNIT_QUATERNION_NORM:e}), got norm {norm}"
                ),
            ));
        }
        let [w, x, y, z] = q.map(|c| c / norm);
        Ok(UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(w, x, y, z)).to_rotation_matrix())
    }

    fn transform(&self, t: &Spanned<TransformSpec>, field: &str) -> Result<Isometry3<f64>, CliError> {
        let spec = t.get_ref();
        let position = match &spec.position {
            Some(p) => Vector3::from(self.array::<3>(p, &format!("{field}.position"), ranges::COORDINATE)?),
            None => Vector3::zeros(),
        };
        let rotation = match &spec.quaternion {
            Some(q) => self.quaternion(q, &format!("{field}.quaternion"))?,
            None => Rotation3::identity(),
        };
        Ok(Isometry3::from_parts(Translation3::from(position), UnitQuaternion::from_rotation_matrix(&rotation)))
    }

    fn build(&self, file: &FileSpec, overrides: Overrides) -> Result<RunSpec, CliError> {
        let (robot_name, robot) = self.robot(&file.robot)?;
        let mut config = SasConfig::default();
        if let Some(t) = &file.sample_time_s {
            let v = *t.get_ref();
            self.set_sas(&mut config, (&t.span(), "sample_time_s", &format!("{} s", Shown(v))), |c| c.sample_time = v)?;
        }
        let sample_time = config.sample_time;
        let bounds = self.limits(&file.limits)?;
        let initial = self.initial(&file.initial, &robot)?;
        let (config, sas_enabled, predictive, coefficients) = self.sas(file.sas.as_ref(), config, overrides)?;
        let (program, segments) = self.segments(&file.segments, &robot, &initial, sample_time)?;
        if program.sample_count() > MAX_SAMPLES {
            let duration = program.duration();
            let duration = if duration < 1e6 { format!("{duration:.3}") } else { format!("{duration:.3e}") };
            let message = format!(
                "the program lasts {duration} s, i.e. {} samples (one every {} s from t = 0), more than the \
                 {MAX_SAMPLES} supported",
                program.sample_count(),
                Shown(sample_time)
            );
            // The segment that lasts longest is the cause when it alone would have too many samples (a tiny
            // speed), counted as the program counts them; else the sample time.
            let longest = program
                .segments()
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.duration().total_cmp(&b.1.duration()))
                .filter(|(_, s)| samples_alone(s, sample_time) > MAX_SAMPLES)
                .and_then(|(i, s)| file.segments.get_ref().get(i).map(|spec| (i, s, spec)));
            return Err(match (longest, &file.sample_time_s) {
                (Some((i, segment, spec)), _) => {
                    // At its speed the segment would be short: the ramps are what last (a tiny acceleration
                    // or jerk), so name the time law's value.
                    let cruise = segment.time_law.length() / *spec.speed.get_ref();
                    // The longer ramp phase: a/j of the jerk against v/a of the acceleration (double-S).
                    let (speed, acc) = (*spec.speed.get_ref(), spec.max_acceleration.as_ref().map(|a| *a.get_ref()));
                    let jerk_longer = match (acc, &spec.max_jerk) {
                        (Some(a), Some(j)) => a / *j.get_ref() > speed / a,
                        _ => false,
                    };
                    let ramp = if jerk_longer {
                        spec.max_jerk.as_ref().map(|v| (v, "max_jerk", "m/s³"))
                    } else {
                        spec.max_acceleration.as_ref().map(|v| (v, "max_acceleration", "m/s²"))
                    }
                    .filter(|_| segment.duration() > 2.0 * cruise);
                    match ramp {
                        Some((v, name, unit)) => self.err(
                            &v.span(),
                            &format!("segments[{i}].{name}"),
                            format!(
                                "{message}; this segment alone lasts that long with {name} = {} {unit}",
                                Shown(*v.get_ref())
                            ),
                        ),
                        None => self.err(
                            &spec.speed.span(),
                            &format!("segments[{i}].speed"),
                            format!(
                                "{message}; this segment alone lasts that long at {} m/s",
                                Shown(*spec.speed.get_ref())
                            ),
                        ),
                    }
                }
                (None, Some(t)) => self.err(&t.span(), "sample_time_s", message),
                (None, None) => self.err(&file.segments.span(), "segments", message),
            });
        }
        let title = match &file.title {
            Some(t) => {
                let chars = t.get_ref().chars().count();
                if chars > MAX_TITLE_CHARS {
                    return Err(self.err(
                        &t.span(),
                        "title",
                        format!("{chars} characters, at most {MAX_TITLE_CHARS} are supported"),
                    ));
                }
                crate::text::printable(t.get_ref())
            }
            None => Path::new(&self.src.name).file_stem().map_or_else(
                || crate::text::printable(&self.src.name),
                |s| crate::text::printable(&s.to_string_lossy()),
            ),
        };
        Ok(RunSpec {
            source: self.src.clone(),
            title,
            robot_name,
            robot,
            bounds,
            config,
            sas_enabled,
            predictive,
            coefficients,
            initial,
            program,
            segments,
        })
    }

    fn robot(&self, spec: &Spanned<RobotSpec>) -> Result<(String, Robot), CliError> {
        let unknown = |span: &Range<usize>, field: &str, name: &str| {
            let known: Vec<&str> = presets::PRESETS.iter().map(|p| p.name).collect();
            self.err(span, field, format!("unknown robot preset `{name}` (known: {})", known.join(", ")))
        };
        let table = match spec.get_ref() {
            RobotSpec::Preset(name) => {
                return presets::by_name(name)
                    .map(|r| (name.clone(), r))
                    .ok_or_else(|| unknown(&spec.span(), "robot", name))
            }
            RobotSpec::Table(t) => t,
        };
        let lengths = [("l1", &table.l1), ("l2", &table.l2), ("l3", &table.l3), ("l4", &table.l4), ("l5", &table.l5)];
        let (name, mut robot) = match &table.preset {
            Some(preset) => {
                if let Some((key, Some(n))) = lengths.iter().find(|(_, v)| v.is_some()) {
                    return Err(self.err(
                        &n.span(),
                        &format!("robot.{key}"),
                        "lengths cannot be combined with `robot.preset` (a preset's geometry is fixed; \
                         remove `preset` for a custom robot)",
                    ));
                }
                let name = preset.get_ref();
                let robot = presets::by_name(name).ok_or_else(|| unknown(&preset.span(), "robot.preset", name))?;
                (name.clone(), robot)
            }
            None => {
                // Valid placeholder lengths, replaced one at a time: an error of `Robot::new` is then the
                // length just set, reported at its line.
                let mut parameters = RobotParameters {
                    l1: 0.0,
                    l2: 1.0,
                    l3: 0.0,
                    l4: 1.0,
                    l5: 0.0,
                    limits: JointLimits::symmetric([std::f64::consts::PI; 6]),
                    base: Isometry3::identity(),
                    flange: Isometry3::identity(),
                    tool: Isometry3::identity(),
                    convention: JointConvention::IDENTITY,
                };
                type Setter = fn(&mut RobotParameters, f64);
                let setters: [Setter; 5] =
                    [|p, v| p.l1 = v, |p, v| p.l2 = v, |p, v| p.l3 = v, |p, v| p.l4 = v, |p, v| p.l5 = v];
                for ((key, value), set) in lengths.into_iter().zip(setters) {
                    let field = format!("robot.{key}");
                    let Some(value) = value else {
                        return Err(self.err(
                            &spec.span(),
                            &field,
                            "missing: a custom robot needs l1, l2, l3, l4, l5 (m), lower_limits_deg and upper_limits_deg \
                             (or set `preset`)",
                        ));
                    };
                    let v = self.within(value, &field, "m", (-ranges::COORDINATE, ranges::COORDINATE))?;
                    set(&mut parameters, v);
                    Robot::new(parameters).map_err(|e| self.err(&value.span(), &field, e))?;
                }
                if table.lower_limits_deg.is_none() || table.upper_limits_deg.is_none() {
                    let field = if table.lower_limits_deg.is_none() {
                        "robot.lower_limits_deg"
                    } else {
                        "robot.upper_limits_deg"
                    };
                    return Err(self.err(&spec.span(), field, "missing: a custom robot needs joint limits (degrees)"));
                }
                let robot = Robot::new(parameters).map_err(|e| self.robot_error(&spec.span(), e))?;
                ("custom".to_string(), robot)
            }
        };
        if table.lower_limits_deg.is_some() || table.upper_limits_deg.is_some() {
            let current = robot.limits();
            let mut lower = current.lower.map(f64::to_degrees);
            let mut upper = current.upper.map(f64::to_degrees);
            if let Some(v) = &table.lower_limits_deg {
                lower = self.array::<6>(v, "robot.lower_limits_deg", ranges::JOINT_LIMIT_DEG)?;
            }
            if let Some(v) = &table.upper_limits_deg {
                upper = self.array::<6>(v, "robot.upper_limits_deg", ranges::JOINT_LIMIT_DEG)?;
            }
            robot = robot.with_limits(JointLimits::from_deg(lower, upper)).map_err(|e| {
                let RobotError::InconsistentLimits { joint, .. } = e else { return self.robot_error(&spec.span(), e) };
                // The joint's value in the file: the lower limit's if given, else the upper's.
                let i = joint.saturating_sub(1).min(5);
                let (name, given) = match (&table.lower_limits_deg, &table.upper_limits_deg) {
                    (Some(v), _) => ("lower_limits_deg", v),
                    (None, Some(v)) => ("upper_limits_deg", v),
                    (None, None) => return self.robot_error(&spec.span(), e),
                };
                let span = given.get_ref().get(i).map_or_else(|| given.span(), Spanned::span);
                let message = format!("lower {}°, upper {}°: {e}", lower[i], upper[i]);
                self.err(&span, &format!("robot.{name}[{i}]"), message)
            })?;
        }
        if let Some(base) = &table.base {
            let iso = self.transform(base, "robot.base")?;
            robot = robot.with_base(iso).map_err(|e| self.robot_error(&base.span(), e))?;
        }
        if let Some(tool) = &table.tool {
            let iso = self.transform(tool, "robot.tool")?;
            robot = robot.with_tool(iso).map_err(|e| self.robot_error(&tool.span(), e))?;
        }
        Ok((name, robot))
    }

    fn robot_error(&self, span: &Range<usize>, e: RobotError) -> CliError {
        let field = match e {
            RobotError::NonFinite { field, .. }
            | RobotError::NonPositiveLength { field, .. }
            | RobotError::NegativeLength { field, .. }
            | RobotError::NotARotation { field, .. }
            | RobotError::OutOfRange { field, .. } => format!("robot.{field}"),
            RobotError::InconsistentLimits { .. } => "robot.lower_limits_deg".to_string(),
            RobotError::InvalidSign { .. } => "robot".to_string(),
        };
        self.err(span, &field, e)
    }

    /// A `[limits]` value: one number for every joint, or six, each within ±`max` (the physical range; the
    /// sign is the core's to check, see [`Self::limits`]), with where each joint's number stands.
    fn per_joint(
        &self,
        v: &Spanned<OneOrSix>,
        field: &str,
        unit: &str,
        range: (f64, f64),
    ) -> Result<PerJoint, CliError> {
        let mut out = PerJoint { values: [0.0; 6], field: field.to_string(), whole: v.span(), items: None };
        match v.get_ref() {
            OneOrSix::One(x) => out.values = [self.bound(&Spanned::new(v.span(), *x), field, unit, range)?; 6],
            OneOrSix::Six(items) => {
                if items.len() != 6 {
                    return Err(self.err(
                        &v.span(),
                        field,
                        format!("expected one number or an array of 6 numbers, got an array of {}", items.len()),
                    ));
                }
                for (i, (slot, item)) in out.values.iter_mut().zip(items).enumerate() {
                    *slot = self.bound(item, &format!("{field}[{i}]"), unit, range)?;
                }
                out.items = Some(items.iter().map(Spanned::span).collect());
            }
        }
        Ok(out)
    }

    /// The joint bounds, judged by the core ([`JointBounds::validate`]): first the velocities with valid
    /// placeholder accelerations, so that an error is the velocities', then with the accelerations.
    fn limits(&self, spec: &Spanned<LimitsSpec>) -> Result<JointBounds, CliError> {
        let l = spec.get_ref();
        let velocity = self.per_joint(
            &l.joint_velocity,
            "limits.joint_velocity",
            "rad/s",
            (ranges::JOINT_VELOCITY_MIN, ranges::JOINT_VELOCITY),
        )?;
        let acceleration = self.per_joint(
            &l.joint_acceleration,
            "limits.joint_acceleration",
            "rad/s²",
            (ranges::JOINT_ACCELERATION_MIN, ranges::JOINT_ACCELERATION),
        )?;
        let placeholder = [1.0; 6];
        for (bounds, given, (unit, rule)) in [
            (JointBounds::per_joint(velocity.values, placeholder), &velocity, ("rad/s", "|q̇| <= v")),
            (JointBounds::per_joint(velocity.values, acceleration.values), &acceleration, ("rad/s²", "|q̈| <= a")),
        ] {
            bounds.validate().map_err(|e| {
                // The joint the core names, or the first one whose number is not finite.
                let joint = match e {
                    ConfigError::InconsistentBounds { joint, .. } => joint,
                    _ => given.values.iter().position(|v| !v.is_finite()).map_or(1, |i| i + 1),
                };
                let (span, field) = given.joint(joint);
                let v = given.values[joint.saturating_sub(1).min(5)];
                self.err(&span, &field, format!("{} {unit} (a symmetric bound {rule}, so > 0): {e}", Shown(v)))
            })?;
        }
        Ok(JointBounds::per_joint(velocity.values, acceleration.values))
    }

    fn initial(&self, spec: &Spanned<InitialSpec>, robot: &Robot) -> Result<Joints, CliError> {
        let i = spec.get_ref();
        let (q, field, span) = match (&i.joints, &i.position, &i.quaternion) {
            (Some(joints), None, None) => {
                if let Some(near) = &i.near_joints {
                    return Err(self.err(
                        &near.span(),
                        "initial.near_joints",
                        "only used with `initial.position` and `initial.quaternion`, not with `initial.joints`",
                    ));
                }
                (
                    Joints::from(self.array::<6>(joints, "initial.joints", IK_HINT_MAX_RAD)?),
                    "initial.joints",
                    joints.span(),
                )
            }
            (None, Some(position), Some(quaternion)) => {
                let p = Vector3::from(self.array::<3>(position, "initial.position", ranges::COORDINATE)?);
                let r = self.quaternion(quaternion, "initial.quaternion")?;
                let near = match &i.near_joints {
                    Some(n) => Joints::from(self.array::<6>(n, "initial.near_joints", IK_HINT_MAX_RAD)?),
                    None => Joints::zeros(),
                };
                let q = robot.inverse_near_matrix(&p, r.matrix(), &near).map_err(|e| {
                    if let (IkError::HintOutOfRange { .. }, Some(n)) = (&e, &i.near_joints) {
                        return self.err(&n.span(), "initial.near_joints", e);
                    }
                    let message = match e {
                        IkError::Unreachable { .. } => format!("the start pose is out of reach of the robot: {e}"),
                        _ => format!("no inverse kinematics for the start pose: {e}"),
                    };
                    self.err(&position.span(), "initial.position", message)
                })?;
                (q, "initial.position", position.span())
            }
            (Some(joints), _, _) => {
                return Err(self.err(
                    &joints.span(),
                    "initial.joints",
                    "give either `joints` or `position` + `quaternion` (+ `near_joints`), not both",
                ))
            }
            (None, Some(_), None) | (None, None, Some(_)) => {
                let missing = if i.position.is_none() { "initial.position" } else { "initial.quaternion" };
                return Err(self.err(&spec.span(), missing, "missing: `position` and `quaternion` go together"));
            }
            (None, None, None) => {
                return Err(self.err(
                    &spec.span(),
                    "initial",
                    "give `joints` (rad) or `position` + `quaternion` (+ `near_joints`)",
                ))
            }
        };
        if let Err(IkError::OutOfLimits { joint, value, lower, upper }) = robot.limits().check(&q) {
            // The solution is unwrapped towards `near_joints`: when whole turns would bring it within the
            // limits, the hint chose the turn, and it is what to change.
            let hinted =
                i.near_joints.as_ref().filter(|_| i.joints.is_none() && robot.limits().turned_within(&q).is_some());
            let (span, field, why) = match hinted {
                Some(near) => {
                    (near.span(), "initial.near_joints", ", the turn this hint chose (whole turns of it are within)")
                }
                None => (span, field, ""),
            };
            return Err(self.err(
                &span,
                field,
                format!(
                    "the initial joint q{joint} = {value:.6} rad ({:.3}°) is outside its limits [{:.3}°, {:.3}°]{why}",
                    value.to_degrees(),
                    lower.to_degrees(),
                    upper.to_degrees()
                ),
            ));
        }
        Ok(q)
    }

    /// Sets one value of the SAS configuration with `set`, then lets the core judge it
    /// ([`SasConfig::validate`]). The configuration was valid before, so an error is this value's: it is
    /// reported at `span` as the file's `field`, with the value as the file gave it (`given`).
    fn set_sas(
        &self,
        config: &mut SasConfig,
        (span, field, given): (&Range<usize>, &str, &dyn Display),
        set: impl FnOnce(&mut SasConfig),
    ) -> Result<(), CliError> {
        set(config);
        config.validate().map_err(|e| self.err(span, field, format!("{given} is refused by the SAS: {e}")))
    }

    /// The SAS configuration of `[sas]` on top of `config` (the defaults at the file's sample time).
    fn sas(
        &self,
        spec: Option<&SasSpec>,
        mut config: SasConfig,
        overrides: Overrides,
    ) -> Result<(SasConfig, bool, bool, String), CliError> {
        let mut enabled = true;
        let mut predictive = false;
        let mut coefficients = String::new();
        if let Some(s) = spec {
            enabled = s.enabled.as_ref().is_none_or(|e| *e.get_ref());
            predictive = s.predictive.as_ref().is_some_and(|p| *p.get_ref());
            if let Some(name) = &s.preset {
                let preset =
                    crate::sas_flags::preset(name.get_ref()).map_err(|e| self.err(&name.span(), "sas.preset", e))?;
                let sample_time = config.sample_time;
                self.set_sas(&mut config, (&name.span(), "sas.preset", name.get_ref()), |c| {
                    *c = SasConfig { sample_time, ..preset }
                })?;
            }
            self.study_choices(s, &mut config)?;
            if let Some(d) = &s.max_deviation_rad {
                let v = *d.get_ref();
                self.set_sas(&mut config, (&d.span(), "sas.max_deviation_rad", &Shown(v)), |c| c.max_deviation = v)?;
            }
            if let Some(g) = &s.gamma {
                let v = self.within(g, "sas.gamma", "rad", (-ranges::GAMMA, ranges::GAMMA))?;
                self.set_sas(&mut config, (&g.span(), "sas.gamma", &Shown(v)), |c| c.gamma = v)?;
            }
            if let Some(c) = &s.coefficients {
                coefficients = match c.get_ref() {
                    CoefficientsSpec::Inline(table) => {
                        self.coefficients(table, "sas.coefficients.", &mut config)?;
                        "inline".to_string()
                    }
                    CoefficientsSpec::File(path) => {
                        let full = match &self.src.dir {
                            Some(dir) if Path::new(path).is_relative() => dir.join(path),
                            _ => PathBuf::from(path),
                        };
                        let text = read_capped(&full).map_err(|e| {
                            self.err(&c.span(), "sas.coefficients", format!("cannot read `{}`: {e}", full.display()))
                        })?;
                        let source = Source { name: full.display().to_string(), text, dir: None };
                        let table: CoefficientsTable = source.parse()?;
                        Builder { src: &source }.coefficients(&table, "", &mut config)?;
                        full.display().to_string()
                    }
                };
            }
        }
        if coefficients.is_empty() {
            let paper = config.theta_law == ThetaLaw::default() && config.activation_law == ActivationLaw::default();
            coefficients = if paper { "paper" } else { "fidelity study (presets v2–v6, docs/sas.md)" }.to_string();
        }
        if overrides.no_sas && overrides.predictive {
            return Err(CliError::input(
                "--no-sas with --predictive: the predictive look-ahead runs the SAS; give one of them",
            ));
        }
        if overrides.no_sas {
            enabled = false;
            predictive = false;
        }
        if overrides.predictive {
            predictive = true;
        }
        // The look-ahead runs the SAS: asked for with the SAS off (by the file), it was dropped without a word.
        if predictive && !enabled {
            if let Some(e) = spec.and_then(|s| s.enabled.as_ref()) {
                let by = if overrides.predictive { "--predictive" } else { "`sas.predictive = true`" };
                return Err(self.err(
                    &e.span(),
                    "sas.enabled",
                    format!("is false, but {by} asks for the predictive look-ahead, which runs the SAS: drop one"),
                ));
            }
        }
        config.mode = if enabled { SasMode::Paper } else { SasMode::Bypass };
        Ok((config, enabled, predictive && enabled, coefficients))
    }

    /// The `[sas]` keys of the fidelity study (docs/sas.md): δ, the s* rule, the slope measure, the axis,
    /// the γ sign rule and μ.
    fn study_choices(&self, s: &SasSpec, config: &mut SasConfig) -> Result<(), CliError> {
        use crate::sas_flags as f;
        if let Some(d) = &s.delta_mm {
            let v = *d.get_ref();
            self.set_sas(config, (&d.span(), "sas.delta_mm", &format!("{} mm", Shown(v))), |c| {
                c.detector.delta = v * 1e-3
            })?;
        }
        let text = |t: &Option<Spanned<String>>| t.as_ref().map(|t| (t.get_ref().clone(), t.span()));
        if let Some((t, span)) = text(&s.star_distance) {
            let v = f::star_distance(&t).map_err(|e| self.err(&span, "sas.star_distance", e))?;
            self.set_sas(config, (&span, "sas.star_distance", &t), |c| c.detector.star_distance = v)?;
        }
        if let Some((t, span)) = text(&s.slope) {
            config.detector.slope = f::slope(&t).map_err(|e| self.err(&span, "sas.slope", e))?;
        }
        if let Some((t, span)) = text(&s.axis) {
            config.axis = f::axis(&t).map_err(|e| self.err(&span, "sas.axis", e))?;
        }
        if let Some((t, span)) = text(&s.gamma_sign) {
            config.gamma_sign = f::gamma_sign(&t).map_err(|e| self.err(&span, "sas.gamma_sign", e))?;
        }
        if let Some(m) = &s.margin {
            let v = *m.get_ref();
            self.set_sas(config, (&m.span(), "sas.margin", &Shown(v)), |c| c.margin = v)?;
        }
        if let Some((t, span)) = text(&s.window) {
            let v = f::window(&t).map_err(|e| self.err(&span, "sas.window", e))?;
            self.set_sas(config, (&span, "sas.window", &t), |c| c.window = v)?;
        }
        if let Some((t, span)) = text(&s.least_violation) {
            config.least_violation = f::least_violation(&t).map_err(|e| self.err(&span, "sas.least_violation", e))?;
        }
        if let Some((t, span)) = text(&s.rest_end) {
            let v = f::rest_end(&t).map_err(|e| self.err(&span, "sas.rest_end", e))?;
            self.set_sas(config, (&span, "sas.rest_end", &t), |c| c.rest_end = v)?;
        }
        if let Some((t, span)) = text(&s.deviation_cap) {
            config.deviation_cap = f::deviation_cap(&t).map_err(|e| self.err(&span, "sas.deviation_cap", e))?;
        }
        if let Some((t, span)) = text(&s.activation) {
            config.activation = f::activation(&t).map_err(|e| self.err(&span, "sas.activation", e))?;
        }
        if let Some((t, span)) = text(&s.clipped_window) {
            config.clipped_window = f::clipped_window(&t).map_err(|e| self.err(&span, "sas.clipped_window", e))?;
        }
        Ok(())
    }

    /// Sets the θ and activation laws of a coefficients table into `config`; `prefix` is prepended to field
    /// paths (`sas.coefficients.` inline). The builder checks the magnitudes ([`ranges`]), the core the signs.
    fn coefficients(&self, table: &CoefficientsTable, prefix: &str, config: &mut SasConfig) -> Result<(), CliError> {
        type Setter = fn(&mut SasConfig, f64);
        let t = table.theta_law.get_ref();
        let a = table.activation_law.get_ref();
        let entries: [(&Num, &str, &str, f64, Setter); 10] = [
            (&t.a, "theta_law.a", "rad", ranges::THETA_COEFFICIENT, |c, v| c.theta_law.a = v),
            (&t.b, "theta_law.b", "rad per rad/m", ranges::THETA_COEFFICIENT, |c, v| c.theta_law.b = v),
            (&t.c, "theta_law.c", "rad/m", ranges::SLOPE, |c, v| c.theta_law.c = v),
            (&t.theta0, "theta_law.theta0", "rad", ranges::THETA_COEFFICIENT, |c, v| c.theta_law.theta0 = v),
            (&t.reference_speed, "theta_law.reference_speed", "m/s", ranges::PATH_SPEED, |c, v| {
                c.theta_law.reference_speed = v
            }),
            (&a.k, "activation_law.k", "", ranges::ACTIVATION_GAIN, |c, v| c.activation_law.k = v),
            (&a.d0, "activation_law.d0", "m", ranges::COORDINATE, |c, v| c.activation_law.d0 = v),
            (&a.d1, "activation_law.d1", "m", ranges::COORDINATE, |c, v| c.activation_law.d1 = v),
            (&a.q_bar, "activation_law.q_bar", "rad/m", ranges::SLOPE, |c, v| c.activation_law.q_bar = v),
            (&a.reference_speed, "activation_law.reference_speed", "m/s", ranges::PATH_SPEED, |c, v| {
                c.activation_law.reference_speed = v
            }),
        ];
        for (n, name, unit, max, set) in entries {
            let field = format!("{prefix}{name}");
            let v = self.within(n, &field, unit, (-max, max))?;
            self.set_sas(config, (&n.span(), &field, &Shown(v)), |c| set(c, v))?;
        }
        Ok(())
    }

    fn segments(
        &self,
        spec: &Spanned<Vec<SegmentSpec>>,
        robot: &Robot,
        initial: &Joints,
        sample_time: f64,
    ) -> Result<(Box<RunProgram>, Vec<SegmentInfo>), CliError> {
        let list = spec.get_ref();
        if list.is_empty() {
            return Err(self.err(&spec.span(), "segments", "at least one [[segments]] table is needed"));
        }
        if list.len() > MAX_SEGMENTS {
            return Err(self.err(
                &spec.span(),
                "segments",
                format!("{} segments given, at most {MAX_SEGMENTS} are supported", list.len()),
            ));
        }
        let mut program = Box::new(
            Program::<MAX_SEGMENTS>::new(sample_time)
                .map_err(|e| CliError::input(format!("{}: `sample_time_s`: {e}", self.src.name)))?,
        );
        let (mut position, mut rotation) = robot.forward_matrix(initial);
        let mut end_speed: Option<f64> = None;
        let mut infos = Vec::with_capacity(list.len());
        for (i, s) in list.iter().enumerate() {
            let path = format!("segments[{i}]");
            let field = |name: &str| format!("{path}.{name}");
            let kind = *s.kind.get_ref();
            let law_kind = s.time_law.as_ref().map_or(TimeLawKind::Constant, |t| *t.get_ref());
            let to = Vector3::from(self.array::<3>(&s.to, &field("to"), ranges::COORDINATE)?);
            let geo = match kind {
                SegmentKind::Line => {
                    if let Some(via) = &s.via {
                        return Err(self.err(&via.span(), &field("via"), "only used by kind = \"arc\""));
                    }
                    Line::new(position, to).map(GeoPath::Line).map_err(|e| self.path_error(s, &path, e))?
                }
                SegmentKind::Arc => {
                    let Some(via) = &s.via else {
                        return Err(self.err(
                            &s.kind.span(),
                            &field("via"),
                            "missing: an arc goes from the previous end through `via` to `to`",
                        ));
                    };
                    let via = Vector3::from(self.array::<3>(via, &field("via"), ranges::COORDINATE)?);
                    Arc::through_points(position, via, to)
                        .map(GeoPath::Arc)
                        .map_err(|e| self.path_error(s, &path, e))?
                }
            };
            let length = geo.length();
            let orientation = match &s.orientation_to {
                Some(q) => {
                    let target = self.quaternion(q, &field("orientation_to"))?;
                    Orientation::slerp(rotation, target, length).map_err(|e| match e {
                        TrajectoryError::TurnTooLarge { angle, max, .. } => self.err(
                            &q.span(),
                            &field("orientation_to"),
                            format!(
                                "turns the tool by {} rad ({:.6}°) from the orientation at the segment's start, more \
                                 than π − {} rad: the direction of a half turn is ambiguous; split the turn over two \
                                 segments",
                                Shown(angle),
                                angle.to_degrees(),
                                Shown(std::f64::consts::PI - max)
                            ),
                        ),
                        e => self.err(&q.span(), &field("orientation_to"), e),
                    })?
                }
                None => Orientation::constant(rotation),
            };
            let rotation_angle = match &orientation {
                Orientation::Slerp(slerp) => slerp.angle(),
                Orientation::Constant(_) => 0.0,
            };
            let speed =
                self.positive(&s.speed, &field("speed"), "m/s", (ranges::PATH_SPEED_MIN, ranges::PATH_SPEED))?;
            let law_span = s.time_law.as_ref().map_or_else(|| s.kind.span(), Spanned::span);
            let only = |value: &Option<Num>, name: &str, users: &[TimeLawKind]| -> Result<(), CliError> {
                match value {
                    Some(v) if !users.contains(&law_kind) => {
                        let names: Vec<String> = users.iter().map(|k| format!("\"{}\"", k.name())).collect();
                        Err(self.err(
                            &v.span(),
                            &field(name),
                            format!(
                                "only used by time_law = {} (this segment is \"{}\")",
                                names.join(" or "),
                                law_kind.name()
                            ),
                        ))
                    }
                    _ => Ok(()),
                }
            };
            only(&s.max_acceleration, "max_acceleration", &[TimeLawKind::Trapezoid, TimeLawKind::DoubleS])?;
            only(&s.max_jerk, "max_jerk", &[TimeLawKind::DoubleS])?;
            only(&s.end_speed, "end_speed", &[TimeLawKind::Trapezoid])?;
            let required = |value: &Option<Num>, name: &str, unit: &str, range: (f64, f64)| -> Result<f64, CliError> {
                match value {
                    Some(v) => self.positive(v, &field(name), unit, range),
                    None => Err(self.err(
                        &law_span,
                        &field(name),
                        format!("missing: time_law = \"{}\" needs `{name}` ({unit})", law_kind.name()),
                    )),
                }
            };
            let previous_speed = end_speed.unwrap_or(0.0);
            let law = match law_kind {
                TimeLawKind::Constant => TimeLaw::constant_speed(length, speed),
                TimeLawKind::Trapezoid => {
                    let a = required(
                        &s.max_acceleration,
                        "max_acceleration",
                        "m/s²",
                        (ranges::PATH_ACCELERATION_MIN, ranges::PATH_ACCELERATION),
                    )?;
                    // The core checks the end speed against [0, speed].
                    let v1 = s.end_speed.as_ref().map_or(0.0, |v| *v.get_ref());
                    TimeLaw::trapezoid_with_speeds(length, previous_speed.min(speed), speed, v1, a)
                }
                TimeLawKind::DoubleS => {
                    let a = required(
                        &s.max_acceleration,
                        "max_acceleration",
                        "m/s²",
                        (ranges::PATH_ACCELERATION_MIN, ranges::PATH_ACCELERATION),
                    )?;
                    let j = required(&s.max_jerk, "max_jerk", "m/s³", (ranges::PATH_JERK_MIN, ranges::PATH_JERK))?;
                    TimeLaw::double_s(length, speed, a, j)
                }
            }
            .map_err(|e| self.law_error(s, &path, e))?;
            let segment = Segment::new(geo, orientation, law).map_err(|e| self.err(&s.kind.span(), &path, e))?;
            let start_time = program.duration();
            program.push(segment).map_err(|e| self.push_error(s, i, &law, previous_speed, e))?;
            infos.push(SegmentInfo {
                path: path.clone(),
                kind,
                time_law: law_kind,
                length,
                duration: segment.duration(),
                start_time,
                speed,
                peak_speed: law.peak_speed(),
                rotation_angle,
                to_span: s.to.span(),
            });
            position = geo.end();
            rotation = segment.orientation.end();
            end_speed = Some(law.end_speed());
        }
        Ok((program, infos))
    }

    fn path_error(&self, s: &SegmentSpec, path: &str, e: TrajectoryError) -> CliError {
        let (name, span) = match e {
            TrajectoryError::DegeneratePath { field: "arc.via", .. }
            | TrajectoryError::NonFinite { field: "arc.via", .. }
            | TrajectoryError::ArcTooLarge { field: "arc.via", .. } => {
                ("via", s.via.as_ref().map_or_else(|| s.to.span(), Spanned::span))
            }
            _ => ("to", s.to.span()),
        };
        let message = match e {
            TrajectoryError::DegeneratePath { reason, .. } => {
                let what = if name == "via" { "the via point" } else { "the end point" };
                format!(
                    "degenerate {} segment: {what} {reason} (a segment starts where the previous one ends)",
                    s.kind.get_ref().name()
                )
            }
            TrajectoryError::ArcTooLarge { radius, max, .. } => format!(
                "the arc from the previous end through `via` to `to` has a radius of {} m, more than the {} m \
                 supported: the three points are nearly collinear; use kind = \"line\"",
                Shown(radius),
                Shown(max)
            ),
            other => other.to_string(),
        };
        self.err(&span, &format!("{path}.{name}"), message)
    }

    /// The error of `Program::push` for segment `i` (spec `s`, time law `law`), the previous segment ending
    /// at `previous_speed` (m/s). A segment starts at the previous end's position and orientation by
    /// construction, so a jump in either is the geometry's rounding: it is reported as the jump it is, on
    /// the value that made this segment's start, and only a speed jump as a speed problem.
    fn push_error(
        &self,
        s: &SegmentSpec,
        i: usize,
        law: &TimeLaw,
        previous_speed: f64,
        e: TrajectoryError,
    ) -> CliError {
        let path = format!("segments[{i}]");
        let law_kind = s.time_law.as_ref().map_or(TimeLawKind::Constant, |t| *t.get_ref());
        let law_span = s.time_law.as_ref().map_or_else(|| s.kind.span(), Spanned::span);
        let previous = i.saturating_sub(1);
        let TrajectoryError::Discontinuity { field, gap, tolerance, .. } = e else {
            return self.err(&law_span, &path, e);
        };
        if field == "speed" {
            let speed = *s.speed.get_ref();
            return match law_kind {
                TimeLawKind::Trapezoid => self.err(
                    &s.speed.span(),
                    &format!("{path}.speed"),
                    format!(
                        "the trapezoid's maximum speed {speed} m/s is below the speed {previous_speed} m/s at which \
                         segments[{previous}] ends"
                    ),
                ),
                // At constant speed the speed is what to change; otherwise the time law.
                _ => {
                    let (span, name) = if law_kind == TimeLawKind::Constant {
                        (s.speed.span(), "speed")
                    } else {
                        (law_span, "time_law")
                    };
                    self.err(
                        &span,
                        &format!("{path}.{name}"),
                        format!(
                            "time_law = \"{}\" starts at {} m/s but segments[{previous}] ends at {previous_speed} m/s \
                             (the path speed must be continuous)",
                            law_kind.name(),
                            law.start_speed()
                        ),
                    )
                }
            };
        }
        let (name, span, unit) = match (field, &s.via, &s.orientation_to) {
            ("orientation", _, Some(q)) => ("orientation_to", q.span(), "rad"),
            ("orientation", _, None) => ("kind", s.kind.span(), "rad"),
            (_, Some(via), _) => ("via", via.span(), "m"),
            _ => ("to", s.to.span(), "m"),
        };
        self.err(
            &span,
            &format!("{path}.{name}"),
            format!(
                "the segment's {field} at its start differs from the one at which segments[{previous}] ends by {} \
                 {unit} (at most {} {unit} is allowed)",
                Shown(gap),
                Shown(tolerance)
            ),
        )
    }

    fn law_error(&self, s: &SegmentSpec, path: &str, e: TrajectoryError) -> CliError {
        let (field, span) = match e {
            TrajectoryError::NonFinite { field, .. }
            | TrajectoryError::NonPositive { field, .. }
            | TrajectoryError::OutOfRange { field, .. }
            | TrajectoryError::SpeedNotReachable { field, .. } => match field {
                "time_law.max_acceleration" => ("max_acceleration", s.max_acceleration.as_ref().map(Spanned::span)),
                "time_law.max_jerk" => ("max_jerk", s.max_jerk.as_ref().map(Spanned::span)),
                "time_law.end_speed" => ("end_speed", s.end_speed.as_ref().map(Spanned::span)),
                _ => ("speed", Some(s.speed.span())),
            },
            _ => ("time_law", s.time_law.as_ref().map(Spanned::span)),
        };
        self.err(&span.unwrap_or_else(|| s.kind.span()), &format!("{path}.{field}"), e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXAMPLE: &str = include_str!("../../../../examples/custom_robot.toml");

    /// Loads the custom-robot example with `from` replaced by `to`, expecting an error; returns it.
    fn refused(from: &str, to: &str) -> String {
        assert!(EXAMPLE.contains(from), "{from}");
        let source = Source { name: "t.toml".into(), text: EXAMPLE.replacen(from, to, 1), dir: None };
        match load(source, Overrides::default()) {
            Ok(_) => panic!("{to}: accepted"),
            Err(e) => e.message,
        }
    }

    const FIG10: &str = include_str!("../../../../examples/fig10.toml");

    /// fig10.toml with its speed replaced.
    fn fig10_at(speed: &str) -> Result<RunSpec, CliError> {
        assert!(FIG10.contains("speed = 0.4 "));
        let text = FIG10.replacen("speed = 0.4 ", &format!("speed = {speed} "), 1);
        load(Source { name: "t.toml".into(), text, dir: None }, Overrides::default())
    }

    /// The limit is on the program's samples, t = 0 included, and a segment alone is counted the same way.
    #[test]
    fn the_sample_limit_is_the_programs_count() {
        // 0.58 m in 1999.999 s: 1 000 000 samples at 2 ms, the most supported.
        let spec = fig10_at("0.00029000014500007").expect("1 000 000 samples");
        assert_eq!(spec.program.sample_count(), MAX_SAMPLES);
        assert_eq!(samples_alone(&spec.program.segments()[0], 0.002), MAX_SAMPLES);
        // In 2000 s: one sample more, refused on the speed that makes it.
        let message = fig10_at("0.00029").expect_err("1 000 001 samples").message;
        assert!(message.contains("`segments[0].speed`") && message.contains("1000001 samples"), "{message}");
    }

    /// A position or orientation jump at a junction is reported as such: every jump used to be called a
    /// speed mismatch ("starts at 0.4 m/s but segments[0] ends at 0.4 m/s").
    #[test]
    fn a_junctions_position_gap_is_not_called_a_speed_jump() {
        let source = Source { name: "t.toml".into(), text: FIG10.into(), dir: None };
        let file: FileSpec = source.parse().unwrap();
        let spec = &file.segments.get_ref()[0];
        let builder = Builder { src: &source };
        let law = TimeLaw::constant_speed(1.0, 0.4).unwrap();
        let gap = TrajectoryError::Discontinuity { segment: 1, field: "position", gap: 7e-9, tolerance: 1e-9 };
        let message = builder.push_error(spec, 1, &law, 0.4, gap).message;
        assert!(message.contains("`segments[1].to`") && message.contains("position"), "{message}");
        assert!(message.contains("by 7e-9 m") && message.contains("at most 1e-9 m"), "{message}");
        assert!(!message.contains("speed"), "{message}");
        let turn = TrajectoryError::Discontinuity { segment: 1, field: "orientation", gap: 2e-9, tolerance: 1e-9 };
        let message = builder.push_error(spec, 1, &law, 0.4, turn).message;
        assert!(message.contains("orientation") && message.contains("2e-9 rad"), "{message}");
        // Pushed for real, a segment that does not start at the previous end is refused as a gap.
        let mut program = RunProgram::new(0.002).unwrap();
        let line = |from: f64, to: f64| {
            let path = GeoPath::Line(Line::new(Vector3::new(from, 0.0, 0.0), Vector3::new(to, 0.0, 0.0)).unwrap());
            Segment::new(
                path,
                Orientation::constant(Rotation3::identity()),
                TimeLaw::constant_speed(to - from, 0.4).unwrap(),
            )
            .unwrap()
        };
        program.push(line(0.0, 1.0)).unwrap();
        let e = program.push(line(1.0 + 1e-8, 2.0)).unwrap_err();
        let message = builder.push_error(spec, 1, &law, 0.4, e).message;
        assert!(message.contains("position") && !message.contains("speed"), "{message}");
        // A speed jump is still the speed's.
        let jump = TrajectoryError::Discontinuity { segment: 1, field: "speed", gap: 0.1, tolerance: 4e-10 };
        let message = builder.push_error(spec, 1, &law, 0.3, jump).message;
        assert!(message.contains("`segments[1].speed`") && message.contains("ends at 0.3 m/s"), "{message}");
    }

    /// The core judges these values; the message names the file's field at its line, and the value.
    #[test]
    fn the_cores_errors_name_the_files_field_and_line() {
        assert!(load(Source { name: "t.toml".into(), text: EXAMPLE.into(), dir: None }, Overrides::default()).is_ok());
        let line_of = |needle: &str| EXAMPLE.lines().position(|l| l.starts_with(needle)).unwrap() + 1;
        let cases = [
            ("l2 = 0.70", "l2 = 0.0", "robot.l2", "l2"),
            ("l5 = 0.10", "l5 = -0.1", "robot.l5", "l5"),
            (
                "lower_limits_deg = [-170.0, -175.0, -90.0",
                "lower_limits_deg = [-170.0, -175.0, 90.0",
                "robot.lower_limits_deg[2]",
                "lower_limits_deg",
            ),
            (
                "joint_velocity = ",
                "joint_velocity = [1, 1, 1, -1, 1, 1] #",
                "limits.joint_velocity[3]",
                "joint_velocity",
            ),
            ("sample_time_s = 0.002", "sample_time_s = 2.0", "sample_time_s", "sample_time_s"),
        ];
        for (from, to, field, line_key) in cases {
            let message = refused(from, to);
            let at = format!("t.toml:{}:", line_of(line_key));
            assert!(message.starts_with(&at) && message.contains(&format!("`{field}`")), "{to}: {message}");
        }
        // A [sas] value: the configuration is valid before it is set, so the core's error is this value's.
        let sas = refused("[limits]", "[sas]\nstar_distance = \"speed:50\"\n\n[limits]");
        assert!(sas.contains("`sas.star_distance`") && sas.contains("speed:50"), "{sas}");
        assert!(sas.starts_with(&format!("t.toml:{}:", line_of("[limits]") + 1)), "{sas}");
    }
}
