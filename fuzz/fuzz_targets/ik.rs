//! Fuzz target `ik`: see `wristpass_cli::fuzzing::ik` for the invariant it checks.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| wristpass_cli::fuzzing::ik(data));
