//! Lists the encounters of a generated set that end in an NMAC under one configuration, with
//! the geometry and the ownship's first advisory: a tool for finding out why. With `lowc` as
//! a fourth argument, the losses of the small-UAS well clear instead, with a tally by the
//! independent judge's encounter type and the first advisory's rule.
//!
//! `cargo run --release -p vfrcas-eval --example nmac_cases -- [CONFIG] [ENCOUNTERS] [SEED] [lowc]`
//! (CONFIG is a configuration name of the default evaluation, default `autonomous`; the
//! environment's `ONLY=i` flies encounter `i` alone, `FROM=k` starts at encounter `k`).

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
    let lowc = args.get(4).is_some_and(|a| a == "lowc");
    let (mut nmac, mut induced) = (0, 0);
    let mut tally = std::collections::BTreeMap::<String, u32>::new();
    // ONLY=i flies that one encounter (for a trace)
    let only: Option<u64> = std::env::var("ONLY").ok().and_then(|s| s.parse().ok());
    // FROM=k starts the set at encounter k (to split a run over processes)
    let from: u64 = std::env::var("FROM")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    for i in only.map_or(from..from + n, |i| i..i + 1) {
        let e = generate(&cfg.model, seed, i);
        let o = fly(&e, conf, &cfg.dms, &th, seed ^ 0x5EED, None);
        let hit = if lowc {
            o.loss_of_well_clear_small
        } else {
            o.nmac
        };
        if !hit {
            continue;
        }
        nmac += 1;
        let u = fly(&e, reference, &cfg.dms, &th, seed ^ 0x5EED, None);
        let missed = if lowc {
            !u.loss_of_well_clear_small
        } else {
            !u.nmac
        };
        induced += u32::from(missed);
        let key = o.first.map_or("no advisory".to_string(), |f| {
            let turning =
                matches!(e.intruder.mission, Mission::Straight { t_s, .. } if t_s.is_finite());
            format!(
                "{:?} {:?}{}",
                f.judged,
                f.rule,
                if turning { " (intruder turns)" } else { "" }
            )
        });
        *tally.entry(key).or_default() += 1;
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
            if missed { " INDUCED" } else { "" }
        );
    }
    for (k, v) in &tally {
        println!("{v:6} {k}");
    }
    let what = if lowc {
        "small-UAS losses of well clear"
    } else {
        "NMACs"
    };
    println!("{nmac} {what} ({induced} induced) of {n}");
}
