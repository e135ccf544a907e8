//! Lists the encounters of a generated set that end in an NMAC under one configuration, with
//! the geometry and the ownship's first advisory: a tool for finding out why.
//!
//! `cargo run --release -p vfrcas-eval --example nmac_cases -- [CONFIG] [ENCOUNTERS] [SEED]`
//! (CONFIG is a configuration name of the default evaluation, default `autonomous`).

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
    let conf = cfg
        .configuration
        .iter()
        .find(|c| c.name == name)
        .expect("a configuration of the default evaluation");
    let reference = &cfg.configuration[0];
    let th = Thresholds {
        well_clear: WellClear::default(),
        well_clear_small: cfg.small_uas_well_clear,
    };
    let (mut nmac, mut induced) = (0, 0);
    for i in 0..n {
        let e = generate(&cfg.model, seed, i);
        let o = fly(&e, conf, &cfg.dms, &th, seed, None);
        if !o.nmac {
            continue;
        }
        nmac += 1;
        let u = fly(&e, reference, &cfg.dms, &th, seed, None);
        induced += u32::from(!u.nmac);
        let turn = match e.intruder.mission {
            Mission::Straight { t_s, turn_rad, .. } if t_s.is_finite() => {
                format!("turns {:.0} deg at {t_s:.0} s", turn_rad.to_degrees())
            }
            _ => "straight".into(),
        };
        let first = o.first.map_or("-".to_string(), |f| {
            format!("{:?} {:?} {:?}", f.judged, f.ra, f.rule)
        });
        println!(
            "#{i} {:?} vo {:.0} vi {:.0} dpsi {:.0} deg {turn}; unequipped {:.0} m; now {:.0} m at {:.1} s; first alert {:?} s: {first}; manoeuvred {}{}",
            e.category,
            e.own.speed_m_s,
            e.intruder.speed_m_s,
            (e.intruder.heading_rad - e.own.heading_rad).to_degrees(),
            u.min_distance_m,
            o.min_distance_m,
            o.t_min_s,
            o.first_alert_s,
            o.manoeuvred,
            if u.nmac { "" } else { " INDUCED" }
        );
    }
    println!("{nmac} NMACs ({induced} induced) of {n}");
}
