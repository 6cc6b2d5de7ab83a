//! Streams the SAS's joint references to a robot controller, one reply per controller cycle.
//!
//! * [`protocol`]: the interface a wire protocol implements (decode a datagram into a [`protocol::RobotState`],
//!   encode a [`protocol::Reply`] into a caller-owned buffer).
//! * [`rsi`]: KUKA RSI over UDP/XML.
//! * [`source`]: where the commanded joints come from, one cycle at a time.
//! * [`safety`]: the start check and the braking stop used on every fault.
//! * [`server`]: the per-datagram loop (decode → next command → safety → encode → send).
//! * [`emulator`]: the controller's side on loopback, for tests and demos.
//!
//! The protocol, the KUKA configuration and what the server does on every fault: `docs/serve.md`.

// `!(x <= bound)` is deliberate: it is true for NaN, which must fail every check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod emulator;
pub mod protocol;
pub mod rsi;
pub mod safety;
pub mod server;
pub mod source;
