#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| wakey_harness::svg(data));
