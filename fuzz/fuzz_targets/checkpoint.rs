//! Any bytes as a restart file.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    granlog::fuzzing::checkpoint(data);
});
