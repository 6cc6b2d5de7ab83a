//! # wristpass
//!
//! Real-time management of wrist singularities for six-axis anthropomorphic robots with a spherical wrist,
//! after C. Guarino Lo Bianco and M. Raineri, *"An experimentally validated technique for the real-time
//! management of wrist singularities in non-redundant anthropomorphic manipulators"*.
//!
//! The crate is `no_std` (disable the default `std` feature) and never allocates. Its three parts follow the
//! data flow of one control sample:
//!
//! * [`kinematics`]: the robot model of the paper's Table I, forward / closed-form inverse kinematics,
//!   analytic Jacobian, bias acceleration `J̇q̇`, manipulability ellipsoid.
//! * [`trajectory`]: on-the-fly operational-space trajectories (paths, orientation, time laws, sampler).
//! * [`sas`]: the Singularity Avoidance System of the paper's Fig. 4.
//! * [`controller`]: the one object a front end needs, [`Controller`]: the program, the SAS and its
//!   look-ahead driven by one [`Controller::update`] per control cycle.
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]
// `!(x <= bound)` is deliberate throughout: it is true for NaN, so a NaN counts as a violation.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod controller;
pub mod kinematics;
pub mod math;
pub mod sas;
pub mod tolerances;
pub mod trajectory;

/// The fixed-capacity vector of the API (plans, detections, IK solutions, programs), re-exported so that
/// callers need not depend on it themselves.
pub use heapless;

pub use controller::{Controller, ControllerConfig, ControllerError, ControllerOutput, InitialState, Mode, Status};

/// The README's code, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctests;
