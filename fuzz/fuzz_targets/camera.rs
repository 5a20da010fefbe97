#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| reachline_fuzzing::camera(data));
