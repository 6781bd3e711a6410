//! Any text as a config file: load, resolve, print, and read back.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    granlog::fuzzing::config(data);
});
