//! Fuzz target `trajectory_file`: see `wristpass_cli::fuzzing::trajectory_file` for the invariant it checks.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| wristpass_cli::fuzzing::trajectory_file(data));
