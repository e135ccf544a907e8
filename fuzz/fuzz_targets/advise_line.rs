#![no_main]
//! cargo fuzz target: see `vfrcas_fuzzing::advise_line`.
libfuzzer_sys::fuzz_target!(|data: &[u8]| vfrcas_fuzzing::advise_line(data));
