//! Any bytes through `granlog info`'s library entry point.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    granlog::fuzzing::info(data);
});
