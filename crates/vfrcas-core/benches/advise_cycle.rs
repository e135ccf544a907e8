//! One decision cycle (`Dms::step_into`, layers 1-4) with 1, 10 and 100 intruders.
//! `cargo bench -p vfrcas-core --bench advise_cycle`
//!
//! Two traffic pictures: "spread", intruders anywhere within 20 km (a few alerted), and
//! "alerted", every intruder inside AF1 and closing, so the multi-intruder turn check runs;
//! "hover", the alerted picture about a hovering multirotor, whose moves are searched.
//! "flown" is the alerted picture flown: the ownship follows the commanded heading rate and
//! climb, the intruders fly on, and after 30 s (150 cycles, before any intruder's closest
//! approach) the encounter starts again with a new system. In the still pictures nothing moves while the clock runs, so a plan is dropped
//! as not flown and made again every few cycles; the flown one is what a system on board
//! does (plans verified while they are flown, against traffic that closes and passes).

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use vfrcas_core::dms::{CycleOutput, Dms, DmsConfig};
use vfrcas_core::traffic::{AircraftState, Category, Intruder};

/// A small deterministic generator (64-bit LCG), so every run sees the same traffic.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn traffic(n: usize, alerted: bool, seed: u64) -> Vec<Intruder> {
    let mut r = Lcg(seed);
    (0..n)
        .map(|k| {
            let (range, bearing) = if alerted {
                (1000.0 + 3000.0 * r.next(), (r.next() - 0.5) * 1.5)
            } else {
                (500.0 + 19500.0 * r.next(), r.next() * std::f64::consts::TAU)
            };
            let pos = [
                range * bearing.cos(),
                range * bearing.sin(),
                1000.0 + (r.next() - 0.5) * if alerted { 200.0 } else { 1200.0 },
            ];
            // alerted: flying towards the ownship's position in 30-60 s
            let (speed, heading) = if alerted {
                (
                    range / (30.0 + 30.0 * r.next()),
                    bearing + std::f64::consts::PI,
                )
            } else {
                (20.0 + 230.0 * r.next(), r.next() * std::f64::consts::TAU)
            };
            Intruder {
                id: format!("T{k:03}"),
                state: AircraftState::new(
                    pos,
                    [
                        speed * heading.cos(),
                        speed * heading.sin(),
                        (r.next() - 0.5) * 4.0,
                    ],
                ),
                category: Category::Powered,
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let own = AircraftState::new([0.0, 0.0, 1000.0], [50.0, 0.0, 0.0]);
    let mut group = c.benchmark_group("advise_cycle");
    for picture in ["spread", "alerted"] {
        for n in [1usize, 10, 100] {
            let intruders = traffic(n, picture == "alerted", 7 + n as u64);
            let mut out = CycleOutput::default();
            group.bench_with_input(BenchmarkId::new(picture, n), &intruders, |b, intruders| {
                // a fresh system each iteration would time allocation; one system that keeps
                // deciding about the same picture is what runs on board
                let mut dms = Dms::new(DmsConfig::default()).expect("default configuration");
                let mut t = 0.0;
                b.iter(|| {
                    t += 0.2;
                    dms.step_into(
                        black_box(t),
                        black_box(&own),
                        black_box(intruders),
                        &mut out,
                    )
                    .expect("valid input");
                    black_box(&out);
                })
            });
        }
    }
    // a hovering multirotor (dms/hover.rs): its moves are searched every cycle
    let hovering = AircraftState::new([0.0, 0.0, 1000.0], [0.0, 0.0, 0.0]);
    let mut cfg = DmsConfig::default();
    cfg.hover.enabled = true;
    for n in [1usize, 10, 100] {
        let intruders = traffic(n, true, 7 + n as u64);
        let mut out = CycleOutput::default();
        group.bench_with_input(BenchmarkId::new("hover", n), &intruders, |b, intruders| {
            let mut dms = Dms::new(cfg.clone()).expect("hover configuration");
            let mut t = 0.0;
            b.iter(|| {
                t += 0.2;
                dms.step_into(
                    black_box(t),
                    black_box(&hovering),
                    black_box(intruders),
                    &mut out,
                )
                .expect("valid input");
                black_box(&out);
            })
        });
    }
    // the alerted picture flown in closed loop (5 Hz, 30 s per encounter: every intruder is
    // still closing, its closest approach 30-60 s from the start)
    const CYCLES: usize = 150;
    const DT_S: f64 = 0.2;
    for n in [1usize, 10, 100] {
        let start = traffic(n, true, 7 + n as u64);
        let mut out = CycleOutput::default();
        group.bench_with_input(BenchmarkId::new("flown", n), &start, |b, start| {
            let cfg = DmsConfig::default();
            let mut dms = Dms::new(cfg.clone()).expect("default configuration");
            let (mut me, mut traffic, mut k) = (own, start.clone(), 0usize);
            b.iter(|| {
                if k == CYCLES {
                    dms = Dms::new(cfg.clone()).expect("default configuration");
                    (me, k) = (own, 0);
                    traffic.clone_from(start);
                }
                let t = k as f64 * DT_S;
                dms.step_into(black_box(t), black_box(&me), black_box(&traffic), &mut out)
                    .expect("valid input");
                black_box(&out);
                // the ownship flies the command, the intruders fly on
                let (rate, vz) = out.command.map_or((0.0, 0.0), |c| {
                    (c.guidance_rate_rad_s, c.vertical_speed_m_s.unwrap_or(0.0))
                });
                let (s, c) = (rate * DT_S).sin_cos();
                let v = me.vel_m_s;
                me.vel_m_s =
                    vfrcas_core::geometry::Vec3::new(v.x * c - v.y * s, v.x * s + v.y * c, vz);
                me.pos_m = me.pos_m + me.vel_m_s * DT_S;
                for i in &mut traffic {
                    i.state.pos_m = i.state.pos_m + i.state.vel_m_s * DT_S;
                }
                k += 1;
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
