#![no_main]
//! cargo fuzz target: see `vfrcas_fuzzing::daa`.
libfuzzer_sys::fuzz_target!(|data: &[u8]| vfrcas_fuzzing::daa(data));
