#![no_main]
include!("../harness.rs");
libfuzzer_sys::fuzz_target!(|data: &[u8]| model_parse(data));
