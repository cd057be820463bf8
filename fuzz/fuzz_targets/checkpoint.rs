#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| rheodisk_fuzz::harness::checkpoint(data));
