//! `eval/wide-miss.toml`: encounters that pass 1500-4000 m apart, flown straight. None needs a
//! resolution, so a manoeuvre on any of them is a nuisance.

use vfrcas_core::separation::WellClear;
use vfrcas_eval::encounter::generate;
use vfrcas_eval::engine::{fly, Thresholds};
use vfrcas_eval::EvalConfig;

fn config() -> EvalConfig {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../eval/wide-miss.toml"
    ))
    .unwrap();
    let cfg: EvalConfig = toml::from_str(&text).unwrap_or_else(|e| panic!("{e}"));
    cfg.validate().unwrap();
    cfg
}

#[test]
fn wide_misses_pass_1500_to_4000_m_apart_unequipped() {
    let cfg = config();
    let th = Thresholds {
        well_clear: WellClear::default(),
        well_clear_small: cfg.small_uas_well_clear,
    };
    for i in 0..200 {
        let e = generate(&cfg.model, cfg.seed, i);
        let o = fly(&e, &cfg.configuration[0], &cfg.dms, &th, 1, None);
        // the straight-line miss is the model's, within the flown paths' discretisation
        assert!(
            (1490.0..=4010.0).contains(&o.min_horizontal_m),
            "encounter {i}: {} m",
            o.min_horizontal_m
        );
        assert!(!o.nmac);
    }
}

/// At most 1 % of wide misses make the DMS fly a manoeuvre or give a resolution (an advisory
/// above traffic information), in every equipped configuration.
#[test]
fn wide_misses_draw_no_manoeuvre() {
    let cfg = config();
    let th = Thresholds {
        well_clear: WellClear::default(),
        well_clear_small: cfg.small_uas_well_clear,
    };
    let n = 300u64;
    for conf in cfg.configuration.iter().skip(1) {
        let (mut manoeuvred, mut resolutions) = (0, 0);
        for i in 0..n {
            let e = generate(&cfg.model, cfg.seed, i);
            let o = fly(&e, conf, &cfg.dms, &th, 1, None);
            manoeuvred += u64::from(o.manoeuvred);
            resolutions += u64::from(o.resolution);
        }
        assert!(
            resolutions * 100 <= n,
            "{}: {resolutions} of {n} wide misses drew a resolution",
            conf.name
        );
        assert!(
            manoeuvred * 100 <= n,
            "{}: {manoeuvred} of {n} wide misses drew a manoeuvre",
            conf.name
        );
    }
}
