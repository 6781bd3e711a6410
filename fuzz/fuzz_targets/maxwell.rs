//! Arbitrary f64s as an EOS through the fit and the Maxwell construction.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    granlog::fuzzing::maxwell(data);
});
