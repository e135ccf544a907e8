//! Replays the fuzz corpus kept in `fuzz/corpus/<target>/` (the seeds and whatever cargo fuzz
//! added there) through the same entry points as the fuzz targets, so that an input that once
//! crashed a parser stays fixed.

use std::path::Path;

type Target = fn(&[u8]);

const TARGETS: [(&str, Target); 6] = [
    ("mavlink", vfrcas_fuzzing::mavlink),
    ("sbs", vfrcas_fuzzing::sbs),
    ("beast", vfrcas_fuzzing::beast),
    ("adsb_json", vfrcas_fuzzing::adsb_json),
    ("daa", vfrcas_fuzzing::daa),
    ("advise_line", vfrcas_fuzzing::advise_line),
];

#[test]
fn every_corpus_input_runs_cleanly() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus");
    for (name, target) in TARGETS {
        let dir = root.join(name);
        let mut n = 0;
        for entry in std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let path = entry.unwrap().path();
            let data = std::fs::read(&path).unwrap();
            target(&data);
            n += 1;
        }
        assert!(n > 0, "{}: no corpus", dir.display());
    }
}

#[test]
fn every_fuzz_target_has_a_corpus_and_a_target_file() {
    let fuzz = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz");
    for (name, _) in TARGETS {
        assert!(
            fuzz.join(format!("fuzz_targets/{name}.rs")).is_file(),
            "{name}"
        );
    }
    let targets = std::fs::read_dir(fuzz.join("fuzz_targets"))
        .unwrap()
        .count();
    assert_eq!(targets, TARGETS.len(), "a fuzz target is not replayed here");
}
