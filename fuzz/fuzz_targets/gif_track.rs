#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| wakey_harness::gif_track(data));
