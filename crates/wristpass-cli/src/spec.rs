//! The TOML trajectory format of `wristpass run` (documented in `docs/trajectory-format.md`): the serde
//! schema (`deny_unknown_fields` everywhere, every value [`Spanned`] so that semantic errors can name the
//! line), the validation, and the [`RunSpec`] it builds (robot, bounds, SAS configuration, program).
//!
//! Every error is a one-line [`CliError::input`] of the form `FILE:LINE:COL: `field.path`: message`.

use std::fmt::Display;
use std::ops::Range;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use toml::Spanned;
use wristpass::kinematics::{
    presets, IkError, JointConvention, JointLimits, Joints, Robot, RobotError, RobotParameters,
};
use wristpass::sas::{ActivationLaw, ConfigError, JointBounds, SasConfig, SasMode, ThetaLaw};
use wristpass::tolerances::{IK_HINT_MAX_RAD, UNIT_QUATERNION_NORM};
use wristpass::trajectory::{
    Arc, Line, Orientation, Path as GeoPath, Program, Segment, TimeLaw, TrajectoryError, JUNCTION_SPEED_RELATIVE,
};

use crate::error::CliError;

/// Most segments in one file (the capacity of the fixed-size [`Program`]).
pub const MAX_SEGMENTS: usize = 64;

/// Most samples in one run (duration / sample time): about 0.4 GB of records in memory, 2000 s at 2 ms.
pub const MAX_SAMPLES: usize = 1_000_000;

/// Largest trajectory or coefficients file read (bytes): a real file is a few kB; `/dev/zero` fails fast.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// Longest `title` (characters): it goes into plot titles and the summary.
pub const MAX_TITLE_CHARS: usize = 200;

/// Physically meaningful ranges of the file's numbers. Beyond them a value is a typo or an attack: it
/// would only give absurd runs (300-digit summaries) or hang the plots, so it is refused with its name.
pub mod ranges {
    /// Largest joint velocity bound (rad/s); industrial joints reach about 10 rad/s.
    pub const JOINT_VELOCITY: f64 = 100.0;
    /// Largest joint acceleration bound (rad/s²).
    pub const JOINT_ACCELERATION: f64 = 1e4;
    /// Largest tool speed (m/s) of a segment; industrial arms reach a few m/s.
    pub const PATH_SPEED: f64 = 10.0;
    /// Largest path acceleration (m/s²) of a time law.
    pub const PATH_ACCELERATION: f64 = 1e3;
    /// Largest path jerk (m/s³) of a double-S time law.
    pub const PATH_JERK: f64 = 1e6;
    /// Largest coordinate or length (m): points, base and tool offsets, Table-I lengths.
    pub const COORDINATE: f64 = 100.0;
    /// Largest joint limit magnitude (degrees): ten turns.
    pub const JOINT_LIMIT_DEG: f64 = 3600.0;
    /// Largest |γ| (rad): γ is an angle about the tool z axis.
    pub const GAMMA: f64 = std::f64::consts::PI;
    /// Largest coefficient of the θ law (rad, or rad per rad/m): θ itself is capped at 1.5 rad.
    pub const THETA_COEFFICIENT: f64 = 10.0;
    /// Largest `c` of the θ law and |`q_bar`| of the activation law (rad/m).
    pub const SLOPE: f64 = 1e4;
    /// Largest `k` of the activation law.
    pub const ACTIVATION_GAIN: f64 = 100.0;
}

/// The fixed-capacity program of a run.
pub type RunProgram = Program<MAX_SEGMENTS>;

type Num = Spanned<f64>;
type Nums = Spanned<Vec<Num>>;

// ---------------------------------------------------------------------------------------------------------
// Sources and error locations
// ---------------------------------------------------------------------------------------------------------

/// The text of an input file and how to name it in messages.
#[derive(Clone, Debug)]
pub struct Source {
    /// Name used in messages (the path as given, or `builtin:NAME.toml`).
    pub name: String,
    /// The file's text.
    pub text: String,
    /// Directory against which relative paths in the file are resolved (`None`: the working directory).
    pub dir: Option<PathBuf>,
}

/// Reads a UTF-8 text file of at most [`MAX_FILE_BYTES`] (never more is read: `/dev/zero` fails at once).
///
/// # Errors
/// The I/O error, or a message giving the limit.
pub fn read_capped(path: &Path) -> Result<String, String> {
    use std::io::Read;
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes).map_err(|e| e.to_string())?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(format!("larger than the limit of {MAX_FILE_BYTES} bytes (a trajectory file is a few kB)"));
    }
    String::from_utf8(bytes).map_err(|e| format!("not UTF-8 text: {e}"))
}

impl Source {
    /// Reads `path` (UTF-8).
    ///
    /// # Errors
    /// An input error naming the file when it cannot be read.
    pub fn read(path: &Path) -> Result<Self, CliError> {
        let text = read_capped(path)
            .map_err(|e| CliError::input(format!("{}: cannot read the trajectory file: {e}", path.display())))?;
        Ok(Self { name: path.display().to_string(), text, dir: path.parent().map(Path::to_path_buf) })
    }

    /// 1-based line and column (in characters) of byte `offset`.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = self.text.get(..offset).unwrap_or(&self.text);
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let col = before.get(line_start..).map_or(0, |s| s.chars().count()) + 1;
        (line, col)
    }

    fn location(&self, span: Option<&Range<usize>>) -> String {
        match span {
            Some(span) => {
                let (line, col) = self.line_col(span.start);
                format!("{}:{line}:{col}", self.name)
            }
            None => self.name.clone(),
        }
    }

    /// `NAME:LINE:COL: `field`: message`.
    pub fn error(&self, span: &Range<usize>, field: &str, message: impl Display) -> CliError {
        CliError::input(format!("{}: `{field}`: {message}", self.location(Some(span))))
    }

    /// A TOML syntax or schema error, with the field path guessed from the enclosing table header and key.
    fn toml_error(&self, e: &toml::de::Error) -> CliError {
        let span = e.span();
        let location = self.location(span.as_ref());
        let message = e.message().trim();
        // A missing field is reported at its table: the key on that line is not the culprit.
        let path = span.and_then(|s| self.field_path_at(s.start, !message.starts_with("missing field")));
        match path {
            Some(path) => CliError::input(format!("{location}: `{path}`: {message}")),
            None => CliError::input(format!("{location}: {message}")),
        }
    }

    /// The dotted path of the key at byte `offset`: the last table header before it (`[[segments]]` headers
    /// are counted, giving `segments[N]`) and the key on that line, if any.
    fn field_path_at(&self, offset: usize, with_key: bool) -> Option<String> {
        let (line, _) = self.line_col(offset);
        let lines: Vec<&str> = self.text.lines().collect();
        let current = lines.get(line.checked_sub(1)?)?;
        let header_of = |l: &str| -> Option<(String, bool)> {
            let t = l.split('#').next().unwrap_or("").trim();
            if let Some(inner) = t.strip_prefix("[[").and_then(|r| r.strip_suffix("]]")) {
                Some((inner.trim().to_string(), true))
            } else {
                t.strip_prefix('[').and_then(|r| r.strip_suffix(']')).map(|inner| (inner.trim().to_string(), false))
            }
        };
        let mut table: Option<String> = None;
        for index in (0..line).rev() {
            let Some((name, is_array)) = lines.get(index).and_then(|l| header_of(l)) else { continue };
            table = Some(if is_array {
                let count = lines[..=index].iter().filter(|l| header_of(l) == Some((name.clone(), true))).count();
                format!("{name}[{}]", count.saturating_sub(1))
            } else {
                name
            });
            break;
        }
        let key = if !with_key || header_of(current).is_some() {
            None
        } else {
            let code = current.split('#').next().unwrap_or("");
            let key = code.split('=').next().filter(|_| code.contains('=')).map(str::trim);
            key.filter(|k| !k.is_empty() && !k.contains('[') && !k.contains('{')).map(str::to_string)
        };
        match (table, key) {
            (Some(t), Some(k)) => Some(format!("{t}.{k}")),
            (Some(t), None) => Some(t),
            (None, Some(k)) => Some(k),
            (None, None) => None,
        }
    }
}

// ---------------------------------------------------------------------------------------------------------
// Schema
// ---------------------------------------------------------------------------------------------------------

/// The whole trajectory file.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct FileSpec {
    title: Option<Spanned<String>>,
    robot: Spanned<RobotSpec>,
    sample_time_s: Option<Num>,
    limits: Spanned<LimitsSpec>,
    initial: Spanned<InitialSpec>,
    sas: Option<SasSpec>,
    segments: Spanned<Vec<SegmentSpec>>,
}

/// `robot = "preset-name"` or a `[robot]` table.
#[derive(Debug)]
enum RobotSpec {
    Preset(String),
    Table(Box<RobotTable>),
}

impl<'de> Deserialize<'de> for RobotSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct RobotVisitor;
        impl<'de> Visitor<'de> for RobotVisitor {
            type Value = RobotSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a preset name (string) or a [robot] table")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<RobotSpec, E> {
                Ok(RobotSpec::Preset(v.to_string()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<RobotSpec, A::Error> {
                RobotTable::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(|t| RobotSpec::Table(Box::new(t)))
            }
        }
        deserializer.deserialize_any(RobotVisitor)
    }
}

/// A `[robot]` table: a preset with overrides, or a custom Table-I robot.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct RobotTable {
    preset: Option<Spanned<String>>,
    l1: Option<Num>,
    l2: Option<Num>,
    l3: Option<Num>,
    l4: Option<Num>,
    l5: Option<Num>,
    lower_limits_deg: Option<Nums>,
    upper_limits_deg: Option<Nums>,
    base: Option<Spanned<TransformSpec>>,
    tool: Option<Spanned<TransformSpec>>,
}

/// A rigid transform: translation (m) and unit quaternion `[w, x, y, z]`.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct TransformSpec {
    position: Option<Nums>,
    quaternion: Option<Nums>,
}

/// One number for every joint, or six.
#[derive(Debug)]
enum OneOrSix {
    One(f64),
    Six(Vec<Num>),
}

impl<'de> Deserialize<'de> for OneOrSix {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct OneOrSixVisitor;
        impl<'de> Visitor<'de> for OneOrSixVisitor {
            type Value = OneOrSix;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or an array of 6 numbers")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<OneOrSix, E> {
                Ok(OneOrSix::One(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<OneOrSix, E> {
                Ok(OneOrSix::One(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<OneOrSix, E> {
                Ok(OneOrSix::One(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<OneOrSix, A::Error> {
                let mut values = Vec::new();
                while let Some(v) = seq.next_element::<Num>()? {
                    values.push(v);
                }
                Ok(OneOrSix::Six(values))
            }
        }
        deserializer.deserialize_any(OneOrSixVisitor)
    }
}

/// `[limits]`: joint velocity (rad/s) and acceleration (rad/s²) bounds, symmetric.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct LimitsSpec {
    joint_velocity: Spanned<OneOrSix>,
    joint_acceleration: Spanned<OneOrSix>,
}

/// `[initial]`: joints, or a pose and the joints to take the nearest IK solution to.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct InitialSpec {
    joints: Option<Nums>,
    position: Option<Nums>,
    quaternion: Option<Nums>,
    near_joints: Option<Nums>,
}

/// `[sas]`.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct SasSpec {
    enabled: Option<Spanned<bool>>,
    predictive: Option<Spanned<bool>>,
    /// A named set of SAS choices (`SasConfig::preset`), applied before the other keys.
    preset: Option<Spanned<String>>,
    max_deviation_rad: Option<Num>,
    gamma: Option<Num>,
    /// δ of the detector (mm).
    delta_mm: Option<Num>,
    /// `fixed`, `speed:V_REF`, `width:F` (`sas_flags::star_distance`).
    star_distance: Option<Spanned<String>>,
    /// `central` or `asymptote`.
    slope: Option<Spanned<String>>,
    /// `wrist` or `arm-jacobian`.
    axis: Option<Spanned<String>>,
    /// `away` or `fixed`.
    gamma_sign: Option<Spanned<String>>,
    /// μ of the continuous bound evaluator.
    margin: Option<Num>,
    coefficients: Option<Spanned<CoefficientsSpec>>,
}

/// `coefficients = "file.toml"` or an inline `[sas.coefficients]` table.
#[derive(Debug)]
enum CoefficientsSpec {
    File(String),
    Inline(Box<CoefficientsTable>),
}

impl<'de> Deserialize<'de> for CoefficientsSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct CoefficientsVisitor;
        impl<'de> Visitor<'de> for CoefficientsVisitor {
            type Value = CoefficientsSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a coefficients file path (string) or a table with [theta_law] and [activation_law]")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<CoefficientsSpec, E> {
                Ok(CoefficientsSpec::File(v.to_string()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<CoefficientsSpec, A::Error> {
                CoefficientsTable::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(|t| CoefficientsSpec::Inline(Box::new(t)))
            }
        }
        deserializer.deserialize_any(CoefficientsVisitor)
    }
}

/// Tuned coefficients: the format `wristpass tune` writes (also accepted inline).
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct CoefficientsTable {
    theta_law: Spanned<ThetaLawSpec>,
    activation_law: Spanned<ActivationLawSpec>,
}

/// Paper eqs. 23–24.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct ThetaLawSpec {
    a: Num,
    b: Num,
    c: Num,
    theta0: Num,
    reference_speed: Num,
}

/// Paper eqs. 25–26.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct ActivationLawSpec {
    k: Num,
    d0: Num,
    d1: Num,
    q_bar: Num,
    reference_speed: Num,
}

/// `[[segments]]`.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct SegmentSpec {
    kind: Spanned<SegmentKind>,
    to: Nums,
    via: Option<Nums>,
    speed: Num,
    time_law: Option<Spanned<TimeLawKind>>,
    max_acceleration: Option<Num>,
    max_jerk: Option<Num>,
    end_speed: Option<Num>,
    orientation_to: Option<Nums>,
}

/// The geometric path of a segment.
#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum SegmentKind {
    /// Straight line to `to`.
    Line,
    /// Circular arc through `via` to `to`.
    Arc,
}

/// The time law of a segment.
#[derive(Deserialize, Debug, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum TimeLawKind {
    /// Constant speed, entered and left at `speed`.
    Constant,
    /// Trapezoidal speed profile (`max_acceleration`), from the previous segment's end speed to `end_speed`.
    Trapezoid,
    /// Rest-to-rest jerk-limited double-S (`max_acceleration`, `max_jerk`).
    DoubleS,
}

impl SegmentKind {
    /// The name used in the file.
    pub fn name(self) -> &'static str {
        match self {
            Self::Line => "line",
            Self::Arc => "arc",
        }
    }
}

impl TimeLawKind {
    /// The name used in the file.
    pub fn name(self) -> &'static str {
        match self {
            Self::Constant => "constant",
            Self::Trapezoid => "trapezoid",
            Self::DoubleS => "double-s",
        }
    }
}

// ---------------------------------------------------------------------------------------------------------
// The validated run
// ---------------------------------------------------------------------------------------------------------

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
    /// Where the coefficients come from: `paper` (preset v1), the default preset, `inline` or the file path.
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
    let file: FileSpec = toml::from_str(&source.text).map_err(|e| source.toml_error(&e))?;
    Builder { src: &source }.build(&file, overrides)
}

/// A document holding only a `robot` entry (`robot = "preset"` or a `[robot]` table), or a whole trajectory
/// file, whose other keys are then ignored: what the Python package's `Robot.from_toml` reads.
#[derive(Deserialize, Debug)]
struct RobotOnly {
    robot: Spanned<RobotSpec>,
}

/// Parses and validates the robot of a trajectory file (or of a document with only its `robot` entry), with
/// the same schema and messages as [`load`].
///
/// # Errors
/// A one-line input error naming the file, line, column and field.
pub fn load_robot(source: &Source) -> Result<(String, Robot), CliError> {
    let file: RobotOnly = toml::from_str(&source.text).map_err(|e| source.toml_error(&e))?;
    Builder { src: source }.robot(&file.robot)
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
            Err(self.err(&n.span(), field, format!("must be a finite number, got {v}")))
        }
    }

    /// A number in (0, `max`].
    fn positive(&self, n: &Num, field: &str, unit: &str, max: f64) -> Result<f64, CliError> {
        let v = self.finite(n, field)?;
        if v <= 0.0 {
            Err(self.err(&n.span(), field, format!("must be > 0 {unit}, got {v}")))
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
        let sample_time = match &file.sample_time_s {
            Some(t) => self.positive(t, "sample_time_s", "s", 1.0)?,
            None => 0.002,
        };
        let bounds = self.limits(&file.limits)?;
        let initial = self.initial(&file.initial, &robot)?;
        let (config, sas_enabled, predictive, coefficients) = self.sas(file.sas.as_ref(), sample_time, overrides)?;
        let (program, segments) = self.segments(&file.segments, &robot, &initial, sample_time)?;
        if program.sample_count() > MAX_SAMPLES {
            let message = format!(
                "the program lasts {:.3} s, i.e. {} samples; at most {MAX_SAMPLES} are supported",
                program.duration(),
                program.sample_count()
            );
            return Err(match &file.sample_time_s {
                Some(t) => self.err(&t.span(), "sample_time_s", message),
                None => self.err(&file.segments.span(), "segments", message),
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
                let mut l = [0.0; 5];
                for (slot, (key, value)) in l.iter_mut().zip(lengths) {
                    let field = format!("robot.{key}");
                    let Some(value) = value else {
                        return Err(self.err(
                            &spec.span(),
                            &field,
                            "missing: a custom robot needs l1, l2, l3, l4, l5 (m), lower_limits_deg and upper_limits_deg \
                             (or set `preset`)",
                        ));
                    };
                    *slot = self.within(value, &field, "m", (-ranges::COORDINATE, ranges::COORDINATE))?;
                    let must_be_positive = matches!(key, "l2" | "l4");
                    if must_be_positive && *slot <= 0.0 || *slot < 0.0 {
                        let expected = if must_be_positive { "> 0" } else { ">= 0" };
                        return Err(self.err(&value.span(), &field, format!("must be {expected} m, got {}", *slot)));
                    }
                }
                if table.lower_limits_deg.is_none() || table.upper_limits_deg.is_none() {
                    let field = if table.lower_limits_deg.is_none() {
                        "robot.lower_limits_deg"
                    } else {
                        "robot.upper_limits_deg"
                    };
                    return Err(self.err(&spec.span(), field, "missing: a custom robot needs joint limits (degrees)"));
                }
                let parameters = RobotParameters {
                    l1: l[0],
                    l2: l[1],
                    l3: l[2],
                    l4: l[3],
                    l5: l[4],
                    limits: JointLimits::symmetric([std::f64::consts::PI; 6]),
                    base: Isometry3::identity(),
                    flange: Isometry3::identity(),
                    tool: Isometry3::identity(),
                    convention: JointConvention::IDENTITY,
                };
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
            for i in 0..6 {
                if lower[i] >= upper[i] {
                    let (field, span) = match (&table.lower_limits_deg, &table.upper_limits_deg) {
                        (Some(v), _) => (format!("robot.lower_limits_deg[{i}]"), v.get_ref()[i].span()),
                        (None, Some(v)) => (format!("robot.upper_limits_deg[{i}]"), v.get_ref()[i].span()),
                        (None, None) => unreachable!("checked above"),
                    };
                    return Err(self.err(
                        &span,
                        &field,
                        format!(
                            "inconsistent limits of joint {}: lower {}° must be below upper {}°",
                            i + 1,
                            lower[i],
                            upper[i]
                        ),
                    ));
                }
            }
            robot = robot
                .with_limits(JointLimits::from_deg(lower, upper))
                .map_err(|e| self.robot_error(&spec.span(), e))?;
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
            | RobotError::NotARotation { field, .. } => format!("robot.{field}"),
            RobotError::InconsistentLimits { .. } => "robot.lower_limits_deg".to_string(),
            RobotError::InvalidSign { .. } => "robot".to_string(),
        };
        self.err(span, &field, e)
    }

    fn per_joint(&self, v: &Spanned<OneOrSix>, field: &str, unit: &str, max: f64) -> Result<[f64; 6], CliError> {
        let values = match v.get_ref() {
            OneOrSix::One(x) => {
                let n = Spanned::new(v.span(), *x);
                [self.positive(&n, field, unit, max)?; 6]
            }
            OneOrSix::Six(items) => {
                if items.len() != 6 {
                    return Err(self.err(
                        &v.span(),
                        field,
                        format!("expected one number or an array of 6 numbers, got an array of {}", items.len()),
                    ));
                }
                let mut out = [0.0; 6];
                for (i, (slot, item)) in out.iter_mut().zip(items).enumerate() {
                    *slot = self.positive(item, &format!("{field}[{i}]"), unit, max)?;
                }
                out
            }
        };
        Ok(values)
    }

    fn limits(&self, spec: &Spanned<LimitsSpec>) -> Result<JointBounds, CliError> {
        let l = spec.get_ref();
        let velocity = self.per_joint(
            &l.joint_velocity,
            "limits.joint_velocity",
            "rad/s (a symmetric bound |q̇| <= v)",
            ranges::JOINT_VELOCITY,
        )?;
        let acceleration = self.per_joint(
            &l.joint_acceleration,
            "limits.joint_acceleration",
            "rad/s² (a symmetric bound |q̈| <= a)",
            ranges::JOINT_ACCELERATION,
        )?;
        let bounds = JointBounds::per_joint(velocity, acceleration);
        bounds.validate().map_err(|e| self.err(&spec.span(), "limits", e))?;
        Ok(bounds)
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
            return Err(self.err(
                &span,
                field,
                format!(
                    "the initial joint q{joint} = {value:.6} rad ({:.3}°) is outside its limits [{:.3}°, {:.3}°]",
                    value.to_degrees(),
                    lower.to_degrees(),
                    upper.to_degrees()
                ),
            ));
        }
        Ok(q)
    }

    fn sas(
        &self,
        spec: Option<&SasSpec>,
        sample_time: f64,
        overrides: Overrides,
    ) -> Result<(SasConfig, bool, bool, String), CliError> {
        let mut config = SasConfig { sample_time, ..SasConfig::default() };
        let mut enabled = true;
        let mut predictive = false;
        let mut coefficients = String::new();
        if let Some(s) = spec {
            enabled = s.enabled.as_ref().is_none_or(|e| *e.get_ref());
            predictive = s.predictive.as_ref().is_some_and(|p| *p.get_ref());
            if let Some(name) = &s.preset {
                let preset =
                    crate::sas_flags::preset(name.get_ref()).map_err(|e| self.err(&name.span(), "sas.preset", e))?;
                config = SasConfig { sample_time, ..preset };
            }
            self.study_choices(s, &mut config)?;
            if let Some(d) = &s.max_deviation_rad {
                config.max_deviation = self.positive(d, "sas.max_deviation_rad", "rad", 1.5)?;
            }
            if let Some(g) = &s.gamma {
                config.gamma = self.within(g, "sas.gamma", "rad", (-ranges::GAMMA, ranges::GAMMA))?;
            }
            if let Some(c) = &s.coefficients {
                let (theta, activation, origin) = match c.get_ref() {
                    CoefficientsSpec::Inline(table) => {
                        let (t, a) = self.coefficients(table, "sas.coefficients.")?;
                        (t, a, "inline".to_string())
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
                        let table: CoefficientsTable =
                            toml::from_str(&source.text).map_err(|e| source.toml_error(&e))?;
                        let (t, a) = Builder { src: &source }.coefficients(&table, "")?;
                        (t, a, full.display().to_string())
                    }
                };
                config.theta_law = theta;
                config.activation_law = activation;
                coefficients = origin;
            }
        }
        if coefficients.is_empty() {
            let paper = config.theta_law == ThetaLaw::default() && config.activation_law == ActivationLaw::default();
            coefficients = if paper { "paper" } else { "default (preset v3, docs/sas.md)" }.to_string();
        }
        if overrides.no_sas {
            enabled = false;
            predictive = false;
        }
        if overrides.predictive {
            predictive = true;
        }
        config.mode = if enabled { SasMode::Paper } else { SasMode::Bypass };
        config.validate().map_err(|e| {
            let (field, detail) = match e {
                ConfigError::NonFinite { field, .. }
                | ConfigError::OutOfRange { field, .. }
                | ConfigError::InconsistentBounds { field, .. } => (field, e),
            };
            CliError::input(format!("{}: `sas`: invalid setting `{field}`: {detail}", self.src.name))
        })?;
        Ok((config, enabled, predictive && enabled, coefficients))
    }

    /// The `[sas]` keys of the fidelity study (docs/sas.md): δ, the s* rule, the slope measure, the axis,
    /// the γ sign rule and μ.
    fn study_choices(&self, s: &SasSpec, config: &mut SasConfig) -> Result<(), CliError> {
        use crate::sas_flags as f;
        if let Some(d) = &s.delta_mm {
            let v = self.finite(d, "sas.delta_mm")?;
            if !(0.0..=500.0).contains(&v) {
                return Err(self.err(&d.span(), "sas.delta_mm", format!("must lie in [0, 500] mm, got {v}")));
            }
            config.detector.delta = v * 1e-3;
        }
        let text = |t: &Option<Spanned<String>>| t.as_ref().map(|t| (t.get_ref().clone(), t.span()));
        if let Some((t, span)) = text(&s.star_distance) {
            config.detector.star_distance =
                f::star_distance(&t).map_err(|e| self.err(&span, "sas.star_distance", e))?;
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
            let v = self.finite(m, "sas.margin")?;
            if !(v > 0.0 && v <= 1.0) {
                return Err(self.err(&m.span(), "sas.margin", format!("must lie in (0, 1], got {v}")));
            }
            config.margin = v;
        }
        Ok(())
    }

    /// Validates a coefficients table; `prefix` is prepended to field paths (`sas.coefficients.` inline).
    fn coefficients(&self, table: &CoefficientsTable, prefix: &str) -> Result<(ThetaLaw, ActivationLaw), CliError> {
        let t = table.theta_law.get_ref();
        let f = |name: &str| format!("{prefix}theta_law.{name}");
        let nonneg = |n: &Num, field: &str, unit: &str, max: f64| self.within(n, field, unit, (0.0, max));
        let speed = |n: &Num, field: &str| self.positive(n, field, "m/s", ranges::PATH_SPEED);
        let theta = ThetaLaw {
            a: nonneg(&t.a, &f("a"), "rad", ranges::THETA_COEFFICIENT)?,
            b: nonneg(&t.b, &f("b"), "rad per rad/m", ranges::THETA_COEFFICIENT)?,
            c: self.positive(&t.c, &f("c"), "rad/m", ranges::SLOPE)?,
            theta0: nonneg(&t.theta0, &f("theta0"), "rad", ranges::THETA_COEFFICIENT)?,
            reference_speed: speed(&t.reference_speed, &f("reference_speed"))?,
        };
        let a = table.activation_law.get_ref();
        let g = |name: &str| format!("{prefix}activation_law.{name}");
        let q_bar = self.within(&a.q_bar, &g("q_bar"), "rad/m", (-ranges::SLOPE, ranges::SLOPE))?;
        if q_bar >= 0.0 {
            return Err(self.err(&a.q_bar.span(), &g("q_bar"), format!("must be < 0 rad/m, got {q_bar}")));
        }
        let activation = ActivationLaw {
            k: nonneg(&a.k, &g("k"), "", ranges::ACTIVATION_GAIN)?,
            d0: self.within(&a.d0, &g("d0"), "m", (-ranges::COORDINATE, ranges::COORDINATE))?,
            d1: self.within(&a.d1, &g("d1"), "m", (-ranges::COORDINATE, ranges::COORDINATE))?,
            q_bar,
            reference_speed: speed(&a.reference_speed, &g("reference_speed"))?,
        };
        Ok((theta, activation))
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
                    Orientation::slerp(rotation, target, length)
                        .map_err(|e| self.err(&q.span(), &field("orientation_to"), e))?
                }
                None => Orientation::constant(rotation),
            };
            let rotation_angle = match &orientation {
                Orientation::Slerp(slerp) => slerp.angle(),
                Orientation::Constant(_) => 0.0,
            };
            let speed = self.positive(&s.speed, &field("speed"), "m/s", ranges::PATH_SPEED)?;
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
            let required = |value: &Option<Num>, name: &str, unit: &str, max: f64| -> Result<f64, CliError> {
                match value {
                    Some(v) => self.positive(v, &field(name), unit, max),
                    None => Err(self.err(
                        &law_span,
                        &field(name),
                        format!("missing: time_law = \"{}\" needs `{name}` ({unit})", law_kind.name()),
                    )),
                }
            };
            let previous_speed = end_speed.unwrap_or(0.0);
            let mismatch = |expected_start: f64| -> CliError {
                // At constant speed the speed is what to change; otherwise the time law.
                let (span, name) = if law_kind == TimeLawKind::Constant {
                    (s.speed.span(), "speed")
                } else {
                    (law_span.clone(), "time_law")
                };
                self.err(
                    &span,
                    &field(name),
                    format!(
                        "time_law = \"{}\" starts at {expected_start} m/s but segments[{}] ends at {previous_speed} m/s \
                         (the path speed must be continuous)",
                        law_kind.name(),
                        i.saturating_sub(1)
                    ),
                )
            };
            let continuous =
                |start: f64| (start - previous_speed).abs() <= JUNCTION_SPEED_RELATIVE * start.max(previous_speed);
            let law = match law_kind {
                TimeLawKind::Constant => {
                    if end_speed.is_some() && !continuous(speed) {
                        return Err(mismatch(speed));
                    }
                    TimeLaw::constant_speed(length, speed)
                }
                TimeLawKind::Trapezoid => {
                    let a = required(&s.max_acceleration, "max_acceleration", "m/s²", ranges::PATH_ACCELERATION)?;
                    let v1 = match &s.end_speed {
                        Some(v) => {
                            let v1 = self.finite(v, &field("end_speed"))?;
                            if !(0.0..=speed).contains(&v1) {
                                return Err(self.err(
                                    &v.span(),
                                    &field("end_speed"),
                                    format!("must lie in [0, speed = {speed}] m/s, got {v1}"),
                                ));
                            }
                            v1
                        }
                        None => 0.0,
                    };
                    if previous_speed > speed * (1.0 + JUNCTION_SPEED_RELATIVE) {
                        return Err(self.err(
                            &s.speed.span(),
                            &field("speed"),
                            format!(
                                "the trapezoid's maximum speed {speed} m/s is below the speed {previous_speed} m/s at which \
                                 segments[{}] ends",
                                i.saturating_sub(1)
                            ),
                        ));
                    }
                    TimeLaw::trapezoid_with_speeds(length, previous_speed.min(speed), speed, v1, a)
                }
                TimeLawKind::DoubleS => {
                    let a = required(&s.max_acceleration, "max_acceleration", "m/s²", ranges::PATH_ACCELERATION)?;
                    let j = required(&s.max_jerk, "max_jerk", "m/s³", ranges::PATH_JERK)?;
                    if previous_speed != 0.0 {
                        return Err(mismatch(0.0));
                    }
                    TimeLaw::double_s(length, speed, a, j)
                }
            }
            .map_err(|e| self.law_error(s, &path, e))?;
            let segment = Segment::new(geo, orientation, law).map_err(|e| self.err(&s.kind.span(), &path, e))?;
            let start_time = program.duration();
            program.push(segment).map_err(|e| self.err(&law_span, &path, e))?;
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
            | TrajectoryError::NonFinite { field: "arc.via", .. } => {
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
            other => other.to_string(),
        };
        self.err(&span, &format!("{path}.{name}"), message)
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

    fn source(text: &str) -> Source {
        Source { name: "t.toml".into(), text: text.into(), dir: None }
    }

    #[test]
    fn field_paths_from_positions() {
        let s = source("robot = 1\n[limits]\njoint_velocity = 3\n[[segments]]\nkind = 1\n[[segments]]\nto = [1]\n");
        let at = |needle: &str| s.field_path_at(s.text.find(needle).unwrap(), true);
        assert_eq!(at("1\n[limits]").as_deref(), Some("robot"));
        assert_eq!(at("3").as_deref(), Some("limits.joint_velocity"));
        assert_eq!(at("kind").as_deref(), Some("segments[0].kind"));
        assert_eq!(at("[1]").as_deref(), Some("segments[1].to"));
        assert_eq!(s.line_col(s.text.find("3").unwrap()), (3, 18));
        assert_eq!(s.field_path_at(s.text.find("kind").unwrap(), false).as_deref(), Some("segments[0]"));
        assert_eq!(s.field_path_at(0, false), None);
    }
}
