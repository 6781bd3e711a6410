//! Any bytes as a log through the analyzers that read logs (EOS, long cell,
//! coexistence, correlation).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    granlog::fuzzing::analyzers(data);
});
