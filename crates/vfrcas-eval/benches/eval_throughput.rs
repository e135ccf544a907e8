//! Encounters per second on one core with the geometric DMS in the loop:
//! `cargo bench -p vfrcas-sim --bench eval_throughput`. One iteration flies 100 generated
//! encounters under one configuration (unequipped, or autonomous with the DMS); the planner
//! configuration (a point mass flown by the local trajectory planner) flies 10.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use vfrcas_core::separation::WellClear;
use vfrcas_eval::encounter::generate;
use vfrcas_eval::engine::{fly, Thresholds};
use vfrcas_eval::EvalConfig;

fn bench(c: &mut Criterion) {
    let cfg = EvalConfig::default();
    let th = Thresholds {
        well_clear: WellClear::default(),
        well_clear_small: cfg.small_uas_well_clear,
    };
    let encounters: Vec<_> = (0..100).map(|i| generate(&cfg.model, 7, i)).collect();
    let mut g = c.benchmark_group("eval_100_encounters");
    g.throughput(Throughput::Elements(100));
    for conf in [&cfg.configuration[0], &cfg.configuration[1]] {
        g.bench_function(conf.name.as_str(), |b| {
            b.iter(|| {
                for e in &encounters {
                    black_box(fly(e, conf, &cfg.dms, &th, 1, None));
                }
            })
        });
    }
    g.finish();
    // the planner-flown ownship: 10 encounters an iteration
    let planner = vfrcas_eval::engine::Configuration {
        name: "planner".into(),
        ownship_equipped: true,
        planner: true,
        ..cfg.configuration[0].clone()
    };
    let mut g = c.benchmark_group("eval_10_encounters");
    g.throughput(Throughput::Elements(10)).sample_size(10);
    g.bench_function("planner", |b| {
        b.iter(|| {
            for e in &encounters[..10] {
                black_box(fly(e, &planner, &cfg.dms, &th, 1, None));
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
