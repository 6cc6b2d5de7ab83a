//! Fuzz target `sas_step`: see `wristpass_cli::fuzzing::sas_step` for the invariant it checks.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| wristpass_cli::fuzzing::sas_step(data));
