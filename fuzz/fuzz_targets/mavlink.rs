#![no_main]
//! cargo fuzz target: see `vfrcas_fuzzing::mavlink`.
libfuzzer_sys::fuzz_target!(|data: &[u8]| vfrcas_fuzzing::mavlink(data));
