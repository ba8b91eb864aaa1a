//! libFuzzer entry point: every input is decoded into a scene and render settings by
//! `dial_fuzz::run`, which panics on a bug (libFuzzer then saves the input in artifacts/).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    dial_fuzz::run(data);
});
