//! Tallies the first advisories of a generated set by the independent judge's verdict, the
//! advisory and the DMS's rule: where the rules of the air are not kept, and why.
//!
//! `cargo run --release -p vfrcas-eval --example rules_cases -- [CONFIG] [ENCOUNTERS] [SEED]`
//! (CONFIG is a configuration name of the default evaluation, default `autonomous`). With
//! `SHOW=PREFIX` in the environment, the encounters whose row starts with PREFIX (for example
//! `SHOW="GiveWay Hold"`) are printed to stderr with their starting states.

use std::collections::BTreeMap;
use vfrcas_core::separation::WellClear;
use vfrcas_eval::encounter::{generate, Mission};
use vfrcas_eval::engine::{fly, Thresholds};
use vfrcas_eval::EvalConfig;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("autonomous", |s| s.as_str());
    let n: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(2026);
    let cfg = EvalConfig::default();
    let Some(conf) = cfg.configuration.iter().find(|c| c.name == name) else {
        eprintln!("no configuration {name} in the default evaluation");
        std::process::exit(2);
    };
    let th = Thresholds {
        well_clear: WellClear::default(),
        well_clear_small: cfg.small_uas_well_clear,
    };
    let show = std::env::var("SHOW").ok();
    let mut tally: BTreeMap<String, (u64, u64, u64, u64)> = BTreeMap::new();
    for i in 0..n {
        let e = generate(&cfg.model, seed, i);
        let o = fly(&e, conf, &cfg.dms, &th, seed ^ 0x5EED, None);
        if let Some(f) = o.first {
            let key = format!("{:?} {:?} {:?}", f.judged, f.ra, f.rule);
            if show.as_deref().is_some_and(|p| key.starts_with(p)) {
                eprintln!(
                    "{i} {key} {:?} own {:?} intruder {:?}",
                    e.category, e.own, e.intruder
                );
            }
            let t = tally.entry(key).or_default();
            t.0 += 1;
            t.1 += u64::from(o.nmac);
            t.2 += u64::from(o.loss_of_well_clear_small);
            let turns =
                matches!(e.intruder.mission, Mission::Straight { t_s, .. } if t_s.is_finite());
            t.3 += u64::from(o.loss_of_well_clear_small && turns);
        }
    }
    println!(
        "{:<50} {:>8} {:>6} {:>10} {:>16}",
        "judged ra rule", "first", "NMAC", "LoWC sUAS", "intruder turned"
    );
    for (k, (c, nm, lw, lt)) in &tally {
        println!("{k:<50} {c:>8} {nm:>6} {lw:>10} {lt:>16}");
    }
}
