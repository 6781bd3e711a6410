//! Any bytes as an MCAP log: every record of the streaming reader, then the
//! granlog checks. Must never panic or allocate without bound.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    granlog::fuzzing::log_reader(data);
});
