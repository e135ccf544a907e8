#![no_main]
//! cargo fuzz target: see `vfrcas_fuzzing::adsb_json`.
libfuzzer_sys::fuzz_target!(|data: &[u8]| vfrcas_fuzzing::adsb_json(data));
