//! Fuzz target `rsi_decode`: see `wristpass_cli::fuzzing::rsi_decode` for the invariant it checks.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| wristpass_cli::fuzzing::rsi_decode(data));
