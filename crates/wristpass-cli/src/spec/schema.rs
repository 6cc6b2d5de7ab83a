//! Trajectory files, schema: the serde structs of the format (`docs/trajectory-format.md`;
//! `deny_unknown_fields` everywhere, every value [`Spanned`] so that the builder can name its line) and the
//! physical ranges of their numbers.

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use toml::Spanned;

/// Physically meaningful ranges of the file's numbers. Beyond them a value is a typo or an attack: it
/// would only give absurd runs (300-digit summaries) or hang the plots, so it is refused with its name.
pub mod ranges {
    /// Largest joint velocity bound (rad/s); industrial joints reach about 10 rad/s.
    pub const JOINT_VELOCITY: f64 = 100.0;
    /// Smallest joint velocity bound (rad/s): below it the joints barely move, and the bound ratios of a
    /// run overflow into 300-digit summaries (1e-300 rad/s was accepted).
    pub const JOINT_VELOCITY_MIN: f64 = 1e-3;
    /// Smallest joint acceleration bound (rad/s²).
    pub const JOINT_ACCELERATION_MIN: f64 = 1e-3;
    /// Smallest tool speed (m/s) of a segment or a law's reference speed: 0.1 mm/s.
    pub const PATH_SPEED_MIN: f64 = 1e-4;
    /// Smallest path acceleration (m/s²) of a time law.
    pub const PATH_ACCELERATION_MIN: f64 = 1e-4;
    /// Smallest path jerk (m/s³) of a double-S time law.
    pub const PATH_JERK_MIN: f64 = 1e-4;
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

pub(super) type Num = Spanned<f64>;
pub(super) type Nums = Spanned<Vec<Num>>;

/// The whole trajectory file.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct FileSpec {
    pub(super) title: Option<Spanned<String>>,
    pub(super) robot: Spanned<RobotSpec>,
    pub(super) sample_time_s: Option<Num>,
    pub(super) limits: Spanned<LimitsSpec>,
    pub(super) initial: Spanned<InitialSpec>,
    pub(super) sas: Option<SasSpec>,
    pub(super) segments: Spanned<Vec<SegmentSpec>>,
}

/// `robot = "preset-name"` or a `[robot]` table.
#[derive(Debug)]
pub(super) enum RobotSpec {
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
pub(super) struct RobotTable {
    pub(super) preset: Option<Spanned<String>>,
    pub(super) l1: Option<Num>,
    pub(super) l2: Option<Num>,
    pub(super) l3: Option<Num>,
    pub(super) l4: Option<Num>,
    pub(super) l5: Option<Num>,
    pub(super) lower_limits_deg: Option<Nums>,
    pub(super) upper_limits_deg: Option<Nums>,
    pub(super) base: Option<Spanned<TransformSpec>>,
    pub(super) tool: Option<Spanned<TransformSpec>>,
}

/// A rigid transform: translation (m) and unit quaternion `[w, x, y, z]`.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct TransformSpec {
    pub(super) position: Option<Nums>,
    pub(super) quaternion: Option<Nums>,
}

/// One number for every joint, or six.
#[derive(Debug)]
pub(super) enum OneOrSix {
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
pub(super) struct LimitsSpec {
    pub(super) joint_velocity: Spanned<OneOrSix>,
    pub(super) joint_acceleration: Spanned<OneOrSix>,
}

/// `[initial]`: joints, or a pose and the joints to take the nearest IK solution to.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct InitialSpec {
    pub(super) joints: Option<Nums>,
    pub(super) position: Option<Nums>,
    pub(super) quaternion: Option<Nums>,
    pub(super) near_joints: Option<Nums>,
}

/// `[sas]`.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct SasSpec {
    pub(super) enabled: Option<Spanned<bool>>,
    pub(super) predictive: Option<Spanned<bool>>,
    /// A named set of SAS choices (`SasConfig::preset`), applied before the other keys.
    pub(super) preset: Option<Spanned<String>>,
    pub(super) max_deviation_rad: Option<Num>,
    pub(super) gamma: Option<Num>,
    /// δ of the detector (mm).
    pub(super) delta_mm: Option<Num>,
    /// `fixed`, `speed:V_REF`, `width:F` (`sas_flags::star_distance`).
    pub(super) star_distance: Option<Spanned<String>>,
    /// `central` or `asymptote`.
    pub(super) slope: Option<Spanned<String>>,
    /// `wrist` or `arm-jacobian`.
    pub(super) axis: Option<Spanned<String>>,
    /// `away`, `clearance` or `fixed`.
    pub(super) gamma_sign: Option<Spanned<String>>,
    /// μ of the continuous bound evaluator.
    pub(super) margin: Option<Num>,
    /// `LEAD,TRAIL,END` (`sas_flags::window`).
    pub(super) window: Option<Spanned<String>>,
    /// `exact` or `golden`.
    pub(super) least_violation: Option<Spanned<String>>,
    /// `cut` or `ignore` (`sas_flags::rest_end`).
    pub(super) rest_end: Option<Spanned<String>>,
    /// `plan` or `max` (`sas_flags::deviation_cap`).
    pub(super) deviation_cap: Option<Spanned<String>>,
    /// `always` or `needed:MARGIN` (`sas_flags::activation`).
    pub(super) activation: Option<Spanned<String>>,
    /// `plan` or `skip-narrow` (`sas_flags::clipped_window`).
    pub(super) clipped_window: Option<Spanned<String>>,
    pub(super) coefficients: Option<Spanned<CoefficientsSpec>>,
}

/// `coefficients = "file.toml"` or an inline `[sas.coefficients]` table.
#[derive(Debug)]
pub(super) enum CoefficientsSpec {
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
pub(super) struct CoefficientsTable {
    pub(super) theta_law: Spanned<ThetaLawSpec>,
    pub(super) activation_law: Spanned<ActivationLawSpec>,
}

/// Paper eqs. 23–24.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct ThetaLawSpec {
    pub(super) a: Num,
    pub(super) b: Num,
    pub(super) c: Num,
    pub(super) theta0: Num,
    pub(super) reference_speed: Num,
}

/// Paper eqs. 25–26.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct ActivationLawSpec {
    pub(super) k: Num,
    pub(super) d0: Num,
    pub(super) d1: Num,
    pub(super) q_bar: Num,
    pub(super) reference_speed: Num,
}

/// `[[segments]]`.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct SegmentSpec {
    pub(super) kind: Spanned<SegmentKind>,
    pub(super) to: Nums,
    pub(super) via: Option<Nums>,
    pub(super) speed: Num,
    pub(super) time_law: Option<Spanned<TimeLawKind>>,
    pub(super) max_acceleration: Option<Num>,
    pub(super) max_jerk: Option<Num>,
    pub(super) end_speed: Option<Num>,
    pub(super) orientation_to: Option<Nums>,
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

/// A document holding only a `robot` entry (`robot = "preset"` or a `[robot]` table), or a whole trajectory
/// file, whose other keys are then ignored: what the Python package's `Robot.from_toml` reads.
#[derive(Deserialize, Debug)]
pub(super) struct RobotOnly {
    pub(super) robot: Spanned<RobotSpec>,
}
