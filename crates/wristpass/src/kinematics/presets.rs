//! Robot presets, each with its source, and the OPW → Table I mapping.
//!
//! # OPW → Table I
//! The OPW parameter set (Brandstötter et al., 2014: `a1, a2, b, c1, c2, c3, c4`) describes the same
//! geometry as Table I when `b = 0`:
//!
//! | Table I | OPW | meaning |
//! |---|---|---|
//! | L1 | a1 | shoulder offset |
//! | L2 | c2 | upper arm |
//! | L3 | −a2 | elbow offset |
//! | L4 | c3 | forearm |
//! | L5 | c4 | wrist centre → flange |
//! | base height | c1 | floor → shoulder (a base translation) |
//!
//! OPW's internal joint angles θ relate to Table I's by θ1 = q1, θ2 = q2 + π/2, θ3 = q3 + π/2,
//! θ4 = q4, θ5 = q5, θ6 = q6, and OPW's flange frame is Table-I frame 6 turned by π about ẑ6
//! (OPW's flange x axis is −x̂6, its y axis −ŷ6, its z axis ẑ6).
//!
//! OPW parameter files (the C++ `opw_kinematics`, ROS-Industrial `opw_parameters_*.yaml`,
//! `rs-opw-kinematics`) give `offsets` and `sign_corrections` with the meaning
//! **θ = sign ⊙ q_m − offset** for the manufacturer's joints `q_m`. The Table-I joints are therefore
//!
//! `q = sign ⊙ q_m − offset − [0, π/2, π/2, 0, 0, 0]`,
//!
//! which [`from_opw`] stores as the robot's [`JointConvention`] (`sign`, `offset = −offset_opw −
//! [0, π/2, π/2, 0, 0, 0]`). Derivation: compare the OPW chain (Rz θ1; a1 along x; Ry θ2; c2 along z;
//! Ry θ3; a2 along x; Rz θ4; c3 along z; Ry θ5; c4 along z; Rz θ6) with Table I link by link: both
//! joint-2/3 axes are +ŷ1, the upper arm is x̂2 = Ry(θ2)·ẑ, the forearm is ŷ3 = Ry(θ2 + θ3)·ẑ and the
//! elbow offset is L3·x̂3 = a2·Ry(θ2 + θ3)·x̂; joints 4–6 turn about the same axes with the same zero.
//! Verified numerically against `rs-opw-kinematics` 3.0.0 (FK to 1e-9 m / 1e-9 rad, all IK
//! solutions) and against the ROS-Industrial URDF joint chains in `tests/opw_oracle.rs`.

use core::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::{JointConvention, JointLimits, Robot, RobotError, RobotParameters};

/// An OPW parameter set (metres, radians) with the manufacturer's joint conventions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpwParameters {
    /// Shoulder offset a1 (m).
    pub a1: f64,
    /// Elbow offset a2 (m, usually ≤ 0).
    pub a2: f64,
    /// Lateral offset b (m); Table I needs b = 0.
    pub b: f64,
    /// Base height c1 (m).
    pub c1: f64,
    /// Upper arm c2 (m).
    pub c2: f64,
    /// Forearm c3 (m).
    pub c3: f64,
    /// Wrist centre → flange c4 (m).
    pub c4: f64,
    /// OPW joint offsets (rad), as published: θ_OPW = sign ⊙ q_maker − offsets.
    pub offsets: [f64; 6],
    /// OPW sign corrections (±1), as published: θ_OPW = sign ⊙ q_maker − offsets.
    pub sign_corrections: [f64; 6],
}

/// Why an OPW set does not map to Table I.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OpwError {
    /// Table I has no lateral offset: b must be 0.
    LateralOffset {
        /// The b given (m).
        b: f64,
    },
    /// Table I needs a2 ≤ 0 (L3 = −a2 ≥ 0).
    PositiveElbowOffset {
        /// The a2 given (m).
        a2: f64,
    },
    /// An OPW field (or a maker limit) that no robot has: not finite, a length of the wrong sign, a sign
    /// correction other than ±1. Named as the OPW set names it, before the mapping to Table I.
    InvalidField {
        /// The field, e.g. `"c2"`, `"offsets[3]"`, `"lower_maker_deg[5]"`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// The mapped parameters are invalid.
    Robot(RobotError),
}

impl core::fmt::Display for OpwError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::LateralOffset { b } => write!(f, "OPW field `b` must be 0 for Table I, got {b}"),
            Self::PositiveElbowOffset { a2 } => write!(f, "OPW field `a2` must be <= 0 for Table I, got {a2}"),
            Self::InvalidField { field, value, expected } => {
                write!(f, "OPW field `{field}` must be {expected}, got {}", crate::math::Shown(*value))
            }
            Self::Robot(e) => write!(f, "{e}"),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for OpwError {}

/// Table I's θ ↔ OPW's θ difference on joints 2 and 3: q_table = θ_OPW + this.
const OPW_TO_TABLE: [f64; 6] = [0.0, -FRAC_PI_2, -FRAC_PI_2, 0.0, 0.0, 0.0];

/// Builds a Table-I robot from an OPW parameter set; `lower_maker_deg` / `upper_maker_deg` are the
/// manufacturer's joint limits in degrees, converted to Table I by the joint convention
/// `q = sign ⊙ q_maker − offsets − [0, π/2, π/2, 0, 0, 0]` (module docs). The base is a translation by
/// `c1` (floor → shoulder), the flange is OPW's flange frame (frame 6 turned by π about ẑ6).
///
/// # Errors
/// [`OpwError`] naming the OPW field: a non-finite value, `c2` or `c3` not positive, `a1` or `c4`
/// negative, a sign correction not ±1 ([`OpwError::InvalidField`]), `b ≠ 0`, `a2 > 0`; or the mapped robot
/// is invalid (e.g. a lower limit not below the upper one).
pub fn from_opw(opw: &OpwParameters, lower_maker_deg: [f64; 6], upper_maker_deg: [f64; 6]) -> Result<Robot, OpwError> {
    check_opw_fields(opw, &lower_maker_deg, &upper_maker_deg)?;
    if opw.b != 0.0 {
        return Err(OpwError::LateralOffset { b: opw.b });
    }
    if opw.a2 > 0.0 {
        return Err(OpwError::PositiveElbowOffset { a2: opw.a2 });
    }
    let mut offset = [0.0; 6];
    for i in 0..6 {
        // θ_OPW = sign ⊙ q_m − offsets (OPW files' convention) and q = θ_OPW + OPW_TO_TABLE.
        offset[i] = -opw.offsets[i] + OPW_TO_TABLE[i];
    }
    let convention = JointConvention { sign: opw.sign_corrections, offset };
    let mut lower = [0.0; 6];
    let mut upper = [0.0; 6];
    for i in 0..6 {
        let a = convention.sign[i] * lower_maker_deg[i].to_radians() + offset[i];
        let b = convention.sign[i] * upper_maker_deg[i].to_radians() + offset[i];
        lower[i] = a.min(b);
        upper[i] = a.max(b);
    }
    Robot::new(RobotParameters {
        l1: opw.a1,
        l2: opw.c2,
        l3: 0.0 - opw.a2, // not `-a2`: a2 = 0 must give L3 = +0, not −0
        l4: opw.c3,
        l5: opw.c4,
        limits: JointLimits { lower, upper },
        base: Isometry3::translation(0.0, 0.0, opw.c1),
        flange: Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI),
        ),
        tool: Isometry3::identity(),
        convention,
    })
    .map_err(OpwError::Robot)
}

/// The checks of [`from_opw`] that name OPW fields; what is left (limits' order, the frames) is
/// [`Robot::new`]'s, after the mapping.
fn check_opw_fields(opw: &OpwParameters, lower_deg: &[f64; 6], upper_deg: &[f64; 6]) -> Result<(), OpwError> {
    const OFFSETS: [&str; 6] = ["offsets[1]", "offsets[2]", "offsets[3]", "offsets[4]", "offsets[5]", "offsets[6]"];
    const SIGNS: [&str; 6] = [
        "sign_corrections[1]",
        "sign_corrections[2]",
        "sign_corrections[3]",
        "sign_corrections[4]",
        "sign_corrections[5]",
        "sign_corrections[6]",
    ];
    const LOWER: [&str; 6] = [
        "lower_maker_deg[1]",
        "lower_maker_deg[2]",
        "lower_maker_deg[3]",
        "lower_maker_deg[4]",
        "lower_maker_deg[5]",
        "lower_maker_deg[6]",
    ];
    const UPPER: [&str; 6] = [
        "upper_maker_deg[1]",
        "upper_maker_deg[2]",
        "upper_maker_deg[3]",
        "upper_maker_deg[4]",
        "upper_maker_deg[5]",
        "upper_maker_deg[6]",
    ];
    let invalid = |field, value, expected| Err(OpwError::InvalidField { field, value, expected });
    let lengths =
        [("a1", opw.a1), ("a2", opw.a2), ("b", opw.b), ("c1", opw.c1), ("c2", opw.c2), ("c3", opw.c3), ("c4", opw.c4)];
    for (field, value) in lengths {
        if !value.is_finite() {
            return invalid(field, value, "finite (m)");
        }
    }
    for (field, value) in [("c2", opw.c2), ("c3", opw.c3)] {
        if value <= 0.0 {
            return invalid(field, value, "a positive length (m)");
        }
    }
    for (field, value) in [("a1", opw.a1), ("c4", opw.c4)] {
        if value < 0.0 {
            return invalid(field, value, "a non-negative length (m)");
        }
    }
    for i in 0..6 {
        let sign = opw.sign_corrections[i];
        if sign != 1.0 && sign != -1.0 {
            return invalid(SIGNS[i], sign, "1 or -1");
        }
        for (field, value, unit) in [
            (OFFSETS[i], opw.offsets[i], "finite (rad)"),
            (LOWER[i], lower_deg[i], "finite (deg)"),
            (UPPER[i], upper_deg[i], "finite (deg)"),
        ] {
            if !value.is_finite() {
                return invalid(field, value, unit);
            }
        }
    }
    Ok(())
}

/// Floor-to-shoulder height of the Comau Smart SiX 6-1.4 (m): the base plate lies 0.450 m below Table I's
/// frame 0 (dqrobotics `ComauSmartSixRobot.cpp`, d1 = −0.45; gvcf20/comau-smartsix `comau_model.m`).
pub const COMAU_SMART_SIX_SHOULDER_HEIGHT_M: f64 = 0.450;

/// Comau Smart SiX 6-1.4, the robot of the paper (Table I), in Table I's own base frame (frame 0 at
/// shoulder height, z up) so that all the paper's numbers carry over.
///
/// * Lengths L1 = 0.150, L2 = 0.590, L3 = 0.130, L4 = 0.64707, L5 = 0.095 m: dqrobotics/cpp
///   `src/robots/ComauSmartSixRobot.cpp`, dqrobotics/matlab `DQ_COMAU.m`, gvcf20/comau-smartsix, and
///   miguellrodrigues/robotic_tools agree (`docs/kinematics.md`, Table-I model). Status: consistent across
///   four public models; not checked against a Comau datasheet.
/// * Limits, Table-I convention (`docs/kinematics.md`, joint conventions and limits; from
///   lar-lab-unibo/lar_comau, hardware values):
///   q1 ±170°, q2 −175°…65°, q3 −90°…80°, q4 ±210°, q5 ±130°, q6 ±2700°. The signs of q4–q6 relative to
///   Comau's are unverified.
/// * Joint convention (`docs/kinematics.md`, Comau Smart SiX): q2 = q2_Comau − π/2, q3 = −q3_Comau − π/2,
///   others identical.
/// * Use [`comau_smart_six_on_floor`] for a base frame on the floor (0.450 m below the shoulder).
pub fn comau_smart_six() -> Robot {
    Robot::new(RobotParameters {
        l1: 0.150,
        l2: 0.590,
        l3: 0.130,
        l4: 0.64707,
        l5: 0.095,
        limits: JointLimits::from_deg(
            [-170.0, -175.0, -90.0, -210.0, -130.0, -2700.0],
            [170.0, 65.0, 80.0, 210.0, 130.0, 2700.0],
        ),
        base: Isometry3::identity(),
        flange: Isometry3::identity(),
        tool: Isometry3::identity(),
        convention: JointConvention {
            sign: [1.0, 1.0, -1.0, 1.0, 1.0, 1.0],
            offset: [0.0, -FRAC_PI_2, -FRAC_PI_2, 0.0, 0.0, 0.0],
        },
    })
    .unwrap_or_else(|_| unreachable!("preset parameters are valid (tested)"))
}

/// [`comau_smart_six`] with its world frame on the floor, [`COMAU_SMART_SIX_SHOULDER_HEIGHT_M`] below the
/// shoulder.
pub fn comau_smart_six_on_floor() -> Robot {
    comau_smart_six()
        .with_base(Isometry3::translation(0.0, 0.0, COMAU_SMART_SIX_SHOULDER_HEIGHT_M))
        .unwrap_or_else(|_| unreachable!("a translation is a valid base"))
}

// ---------------------------------------------------------------------------------------------------------
// OPW presets. Every OPW set is copied verbatim from its published parameter file (θ_OPW = sign ⊙ q − offset);
// every limit is the manufacturer's, in the manufacturer's (= the ROS-Industrial) joint convention, in
// degrees. "Tested" means: forward kinematics equals `rs-opw-kinematics` 3.0.0 and an independent joint
// chain (ROS-Industrial URDF, or a second published DH model) to 1e-9 m / 1e-9 rad, and both IK solvers
// return the same solution sets (tests/opw_oracle.rs).
// ---------------------------------------------------------------------------------------------------------

fn opw_preset(opw: &OpwParameters, lower_maker_deg: [f64; 6], upper_maker_deg: [f64; 6]) -> Robot {
    from_opw(opw, lower_maker_deg, upper_maker_deg)
        .unwrap_or_else(|_| unreachable!("preset parameters are valid (tested)"))
}

/// ABB IRB 2400/10 OPW set: ROS-Industrial / `opw_kinematics` (C++) and `rs-opw-kinematics`
/// `Parameters::irb2400_10` (the Tesseract example uses c4 = 0.086; the ROS-I URDF has 0.085).
pub const ABB_IRB2400_10_OPW: OpwParameters = OpwParameters {
    a1: 0.100,
    a2: -0.135,
    b: 0.0,
    c1: 0.615,
    c2: 0.705,
    c3: 0.755,
    c4: 0.085,
    offsets: [0.0, 0.0, -FRAC_PI_2, 0.0, 0.0, 0.0],
    sign_corrections: [1.0; 6],
};

/// ABB IRB 2400/10 (floor-mounted, base frame on the floor, flange = ROS-I `tool0`).
///
/// * Geometry: [`ABB_IRB2400_10_OPW`] (L1 = 0.100, L2 = 0.705, L3 = 0.135, L4 = 0.755, L5 = 0.085 m,
///   base height 0.615 m). Cross-checked against ros-industrial/abb `abb_irb2400_support/urdf/irb2400_macro.xacro`.
/// * Limits (ABB axes, degrees; same URDF, from the ABB data sheet): ±180, −100…110, −60…65, ±200, ±120, ±400.
/// * Convention: ABB = ROS-I joints; ABB zero is upper arm vertical, forearm horizontal.
/// * Status: **tested** (rs-opw FK + IK, URDF chain, zero pose; tests/opw_oracle.rs).
pub fn abb_irb2400_10() -> Robot {
    opw_preset(
        &ABB_IRB2400_10_OPW,
        [-180.0, -100.0, -60.0, -200.0, -120.0, -400.0],
        [180.0, 110.0, 65.0, 200.0, 120.0, 400.0],
    )
}

/// ABB IRB 1600-10/1.45 OPW set: ros-industrial/abb `opw_parameters_irb1600_10_145.yaml` via
/// `rs-opw-kinematics` `Parameters::abb_1600`.
pub const ABB_IRB1600_10_145_OPW: OpwParameters = OpwParameters {
    a1: 0.150,
    a2: 0.0,
    b: 0.0,
    c1: 0.4865,
    c2: 0.700,
    c3: 0.600,
    c4: 0.065,
    offsets: [0.0, 0.0, -FRAC_PI_2, 0.0, 0.0, 0.0],
    sign_corrections: [1.0; 6],
};

/// ABB IRB 1600-10/1.45 (base frame on the floor, flange = ROS-I `tool0`).
///
/// * Geometry: [`ABB_IRB1600_10_145_OPW`] (L1 = 0.150, L2 = 0.700, L3 = 0, L4 = 0.600, L5 = 0.065 m, base
///   height 0.4865 m). Cross-checked against ros-industrial/abb `abb_irb1600_support/urdf/irb1600_10_145_macro.xacro`.
/// * Limits (ABB axes, degrees; same URDF): ±180, −90…120, −245…65, ±200, ±115, ±400.
/// * Status: **tested** (rs-opw FK + IK, URDF chain, zero pose).
pub fn abb_irb1600_10_145() -> Robot {
    opw_preset(
        &ABB_IRB1600_10_145_OPW,
        [-180.0, -90.0, -245.0, -200.0, -115.0, -400.0],
        [180.0, 120.0, 65.0, 200.0, 115.0, 400.0],
    )
}

/// KUKA sign pattern of the ROS-I OPW files: A1, A4, A6 turn opposite to the OPW paper's axes.
const KUKA_SIGNS: [f64; 6] = [-1.0, 1.0, 1.0, -1.0, 1.0, -1.0];
/// KUKA offsets: A2 = −90° is the upper arm vertical.
const KUKA_OFFSETS: [f64; 6] = [0.0, -FRAC_PI_2, 0.0, 0.0, 0.0, 0.0];
/// KUKA limits of A4 and A6 shared by the small KR AGILUS / KR CYBERTECH models below (degrees).
const KUKA_A4_A6_DEG: [f64; 2] = [185.0, 350.0];

/// KUKA KR 6 R700 sixx OPW set: `opw_kinematics` (C++) and `rs-opw-kinematics` `Parameters::kuka_kr6_r700_sixx`.
pub const KUKA_KR6_R700_SIXX_OPW: OpwParameters = OpwParameters {
    a1: 0.025,
    a2: -0.035,
    b: 0.0,
    c1: 0.400,
    c2: 0.315,
    c3: 0.365,
    c4: 0.080,
    offsets: KUKA_OFFSETS,
    sign_corrections: KUKA_SIGNS,
};

/// KUKA KR 6 R700 sixx (KR AGILUS; base frame on the floor, flange = ROS-I `tool0`).
///
/// * Geometry: [`KUKA_KR6_R700_SIXX_OPW`] (L1 = 0.025, L2 = 0.315, L3 = 0.035, L4 = 0.365, L5 = 0.080 m,
///   base height 0.400 m). Cross-checked against ros-industrial/kuka_experimental
///   `kuka_kr6_support/urdf/kr6r700sixx_macro.xacro` (copy in rs-opw-kinematics' test data).
/// * Limits (KUKA axes A1…A6, degrees; same URDF): ±170, −190…45, −120…156, ±185, ±120, ±350.
/// * Convention: KUKA controller = ROS-I joints (A1, A4, A6 reversed w.r.t. OPW; home A2 = −90°, A3 = 90°).
/// * Status: **tested** (rs-opw FK + IK, URDF chain, home pose).
pub fn kuka_kr6_r700_sixx() -> Robot {
    let [a4, a6] = KUKA_A4_A6_DEG;
    opw_preset(&KUKA_KR6_R700_SIXX_OPW, [-170.0, -190.0, -120.0, -a4, -120.0, -a6], [170.0, 45.0, 156.0, a4, 120.0, a6])
}

/// KUKA KR 6 R900-2 OPW set: ros-industrial/kuka_experimental `opw_parameters_kr6r900_2.yaml` via
/// `rs-opw-kinematics` `Parameters::kuka_kr6_r900_2`.
pub const KUKA_KR6_R900_2_OPW: OpwParameters = OpwParameters {
    a1: 0.025,
    a2: -0.025,
    b: 0.0,
    c1: 0.400,
    c2: 0.455,
    c3: 0.420,
    c4: 0.090,
    offsets: KUKA_OFFSETS,
    sign_corrections: KUKA_SIGNS,
};

/// KUKA KR 6 R900-2 (KR AGILUS; base frame on the floor, flange = ROS-I `tool0`).
///
/// * Geometry: [`KUKA_KR6_R900_2_OPW`] (L1 = 0.025, L2 = 0.455, L3 = 0.025, L4 = 0.420, L5 = 0.090 m,
///   base height 0.400 m). Cross-checked against kuka_experimental `kuka_kr6_support/urdf/kr6r900_2_macro.xacro`.
/// * Limits (A1…A6, degrees; same URDF): ±170, −190…45, −120…156, ±185, ±120, ±350.
/// * Status: **tested** (rs-opw FK + IK, URDF chain, home pose).
pub fn kuka_kr6_r900_2() -> Robot {
    let [a4, a6] = KUKA_A4_A6_DEG;
    opw_preset(&KUKA_KR6_R900_2_OPW, [-170.0, -190.0, -120.0, -a4, -120.0, -a6], [170.0, 45.0, 156.0, a4, 120.0, a6])
}

/// KUKA KR 10 R1420 OPW set: ros-industrial/kuka_experimental `opw_parameters_kr10r1420.yaml` via
/// `rs-opw-kinematics` `Parameters::kuka_kr10_r1420`.
pub const KUKA_KR10_R1420_OPW: OpwParameters = OpwParameters {
    a1: 0.150,
    a2: -0.020,
    b: 0.0,
    c1: 0.450,
    c2: 0.610,
    c3: 0.660,
    c4: 0.080,
    offsets: KUKA_OFFSETS,
    sign_corrections: KUKA_SIGNS,
};

/// KUKA KR 10 R1420 (KR CYBERTECH nano; base frame on the floor, flange = ROS-I `tool0`).
///
/// * Geometry: [`KUKA_KR10_R1420_OPW`] (L1 = 0.150, L2 = 0.610, L3 = 0.020, L4 = 0.660, L5 = 0.080 m,
///   base height 0.450 m). Cross-checked against kuka_experimental `kuka_kr10_support/urdf/kr10r1420_macro.xacro`.
/// * Limits (A1…A6, degrees; same URDF): ±170, −185…65, −137…163, ±185, ±120, ±350.
/// * Status: **tested** (rs-opw FK + IK, URDF chain, home pose).
pub fn kuka_kr10_r1420() -> Robot {
    let [a4, a6] = KUKA_A4_A6_DEG;
    opw_preset(&KUKA_KR10_R1420_OPW, [-170.0, -185.0, -137.0, -a4, -120.0, -a6], [170.0, 65.0, 163.0, a4, 120.0, a6])
}

/// FANUC M-20iA OPW set: ros-industrial/fanuc `fanuc_m20ia_support/config/opw_parameters_m20ia.yaml` via
/// `rs-opw-kinematics` `Parameters::fanuc_m20ia`.
pub const FANUC_M20IA_OPW: OpwParameters = OpwParameters {
    a1: 0.150,
    a2: -0.250,
    b: 0.0,
    c1: 0.525,
    c2: 0.790,
    c3: 0.835,
    c4: 0.100,
    offsets: [0.0, 0.0, -FRAC_PI_2, 0.0, 0.0, PI],
    sign_corrections: [1.0, 1.0, -1.0, -1.0, -1.0, -1.0],
};

/// FANUC M-20iA (base frame on the floor, flange = ROS-I `tool0`).
///
/// * Geometry: [`FANUC_M20IA_OPW`] (L1 = 0.150, L2 = 0.790, L3 = 0.250, L4 = 0.835, L5 = 0.100 m, base
///   height 0.525 m). Cross-checked against ros-industrial/fanuc `fanuc_m20ia_support/urdf/m20ia_macro.xacro`.
/// * Limits (ROS-I joints, from the same URDF, given there in rad): ±170, −100…160, −185…273.1, ±200, ±140,
///   ±270 degrees.
/// * Convention caveat: the joints are **ROS-Industrial** joint coordinates, where joint 3 is measured
///   relative to link 2: `j3_ros = J3_controller + J2_controller` (FANUC's J2/J3 interaction). A FANUC
///   controller's J3 must be converted before [`JointConvention::to_table`], which is per-joint only.
/// * Status: **tested** (rs-opw FK + IK, URDF chain, zero pose).
pub fn fanuc_m20ia() -> Robot {
    let lower = [-2.967060, -1.745329, -3.228859, -3.490658, -2.443461, -4.712389].map(f64::to_degrees);
    let upper = [2.967060, 2.792527, 4.766843, 3.490658, 2.443461, 4.712389].map(f64::to_degrees);
    opw_preset(&FANUC_M20IA_OPW, lower, upper)
}

/// Stäubli TX2-140 OPW set: `rs-opw-kinematics` `Parameters::staubli_tx2_140` (from the Stäubli TX2-140/160
/// data sheet).
pub const STAUBLI_TX2_140_OPW: OpwParameters = OpwParameters {
    a1: 0.150,
    a2: 0.0,
    b: 0.0,
    c1: 0.550,
    c2: 0.625,
    c3: 0.625,
    c4: 0.110,
    offsets: [0.0; 6],
    sign_corrections: [1.0; 6],
};

/// Stäubli TX2-140 (base frame on the floor; Stäubli zero = arm straight up).
///
/// * Geometry: [`STAUBLI_TX2_140_OPW`] (L1 = 0.150, L2 = 0.625, L3 = 0, L4 = 0.625, L5 = 0.110 m, base height
///   0.550 m). A second source, the modified-DH model `Staubli_TX2_140.py` of the `robotkinematicscatalogue`
///   1.1.2 package (PyPI), agrees (tested).
/// * Limits (degrees): ±180, −130…147.5, ±145, ±270, −115…140, ±270 from that same package. **Provisional**:
///   they are identical to that package's TX2-90XL entry and were not checked against a Stäubli data sheet.
/// * Status: **geometry tested** (rs-opw FK + IK, second DH model, zero pose); limits unverified.
pub fn staubli_tx2_140() -> Robot {
    opw_preset(
        &STAUBLI_TX2_140_OPW,
        [-180.0, -130.0, -145.0, -270.0, -115.0, -270.0],
        [180.0, 147.5, 145.0, 270.0, 140.0, 270.0],
    )
}

/// A named preset.
#[derive(Clone, Copy, Debug)]
pub struct Preset {
    /// CLI name, e.g. `"comau-smart-six"`.
    pub name: &'static str,
    /// Manufacturer and model.
    pub model: &'static str,
    /// Where the numbers come from, and whether they were tested.
    pub source: &'static str,
    /// Test status in one line (what was checked against what).
    pub status: &'static str,
    /// The published OPW parameter set the preset is built from (`None` for Table-I-native presets).
    pub opw: Option<OpwParameters>,
    /// Builds the robot.
    pub build: fn() -> Robot,
}

/// Status text shared by the OPW presets checked against rs-opw-kinematics and a URDF.
const TESTED_OPW_URDF: &str =
    "tested: FK and all IK solutions equal rs-opw-kinematics 3.0.0; FK equals the ROS-Industrial URDF chain (tests/opw_oracle.rs)";

/// Every preset.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "comau-smart-six",
        model: "Comau Smart SiX 6-1.4 (paper robot, Table I base frame at shoulder height)",
        source: "dqrobotics ComauSmartSixRobot.cpp / DQ_COMAU.m, gvcf20/comau-smartsix; limits lar-lab-unibo/lar_comau (docs/kinematics.md)",
        status: "four public models agree; not checked against a Comau datasheet; q4-q6 limit signs unverified",
        opw: None,
        build: comau_smart_six,
    },
    Preset {
        name: "abb-irb2400-10",
        model: "ABB IRB 2400/10",
        source: "OPW: opw_kinematics / rs-opw-kinematics irb2400_10; limits: ros-industrial/abb abb_irb2400_support irb2400_macro.xacro",
        status: TESTED_OPW_URDF,
        opw: Some(ABB_IRB2400_10_OPW),
        build: abb_irb2400_10,
    },
    Preset {
        name: "abb-irb1600-10-145",
        model: "ABB IRB 1600-10/1.45",
        source: "OPW: ros-industrial/abb opw_parameters_irb1600_10_145.yaml (rs-opw-kinematics abb_1600); limits: irb1600_10_145_macro.xacro",
        status: TESTED_OPW_URDF,
        opw: Some(ABB_IRB1600_10_145_OPW),
        build: abb_irb1600_10_145,
    },
    Preset {
        name: "kuka-kr6-r700-sixx",
        model: "KUKA KR 6 R700 sixx (KR AGILUS)",
        source: "OPW: opw_kinematics / rs-opw-kinematics kuka_kr6_r700_sixx; limits: ros-industrial/kuka_experimental kr6r700sixx_macro.xacro",
        status: TESTED_OPW_URDF,
        opw: Some(KUKA_KR6_R700_SIXX_OPW),
        build: kuka_kr6_r700_sixx,
    },
    Preset {
        name: "kuka-kr6-r900-2",
        model: "KUKA KR 6 R900-2 (KR AGILUS)",
        source: "OPW: ros-industrial/kuka_experimental opw_parameters_kr6r900_2.yaml; limits: kr6r900_2_macro.xacro",
        status: TESTED_OPW_URDF,
        opw: Some(KUKA_KR6_R900_2_OPW),
        build: kuka_kr6_r900_2,
    },
    Preset {
        name: "kuka-kr10-r1420",
        model: "KUKA KR 10 R1420 (KR CYBERTECH nano)",
        source: "OPW: ros-industrial/kuka_experimental opw_parameters_kr10r1420.yaml; limits: kr10r1420_macro.xacro",
        status: TESTED_OPW_URDF,
        opw: Some(KUKA_KR10_R1420_OPW),
        build: kuka_kr10_r1420,
    },
    Preset {
        name: "fanuc-m20ia",
        model: "FANUC M-20iA (ROS-Industrial joint coordinates: j3 = J3 + J2 of the controller)",
        source: "OPW: ros-industrial/fanuc opw_parameters_m20ia.yaml; limits: fanuc_m20ia_support m20ia_macro.xacro",
        status: TESTED_OPW_URDF,
        opw: Some(FANUC_M20IA_OPW),
        build: fanuc_m20ia,
    },
    Preset {
        name: "staubli-tx2-140",
        model: "Stäubli TX2-140",
        source: "OPW: rs-opw-kinematics staubli_tx2_140 (Stäubli data sheet); limits: robotkinematicscatalogue 1.1.2 Staubli_TX2_140.py (provisional)",
        status: "geometry tested: FK and all IK solutions equal rs-opw-kinematics 3.0.0 and a second published DH model; limits unverified",
        opw: Some(STAUBLI_TX2_140_OPW),
        build: staubli_tx2_140,
    },
];

/// The preset called `name`.
pub fn by_name(name: &str) -> Option<Robot> {
    PRESETS.iter().find(|p| p.name == name).map(|p| (p.build)())
}
