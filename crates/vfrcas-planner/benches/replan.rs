//! Per-re-plan solve time on the paper's Section 8.2 (head-on intruder 1, overtaken intruder 2),
//! 27-candidate start included, with the analytic gradient and with finite differences (the
//! stand-in for a solver without one, like MATLAB's fminunc by default).
//! `cargo bench -p vfrcas-planner --bench replan`

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use vfrcas_core::geometry::{heading_unit, Vec3};
use vfrcas_core::pointmass::{trim_input, PmState, PointMassParams};
use vfrcas_planner::cost::Obstacle;
use vfrcas_planner::planner::{Gradient, Line, PlanStart, Planner, PlannerConfig};

fn situation(t: f64) -> (PlanStart, Vec<Obstacle>) {
    let p = PointMassParams::aerosonde();
    let state = PmState {
        pos_m: Vec3::new(30.0 * t, 10.0, 1000.0),
        flight_path_rad: 0.0,
        heading_rad: 0.0,
        speed_m_s: 30.0,
    };
    let intruder = |pos: [f64; 3], h: f64, v: f64| Obstacle {
        center_m: Vec3::from_array(pos) + heading_unit(h) * (v * t),
        vel_m_s: heading_unit(h) * v,
        radius_m: 200.0,
    };
    let obstacles = vec![
        intruder([2000.0, 10.0, 1000.0], std::f64::consts::PI, 18.0),
        intruder([2100.0, 10.0, 1000.0], 0.0, 15.0),
    ];
    (
        PlanStart {
            t_s: t,
            state,
            input: trim_input(&p, &state),
            jerk_m_s3: Vec3::ZERO,
        },
        obstacles,
    )
}

fn bench(c: &mut Criterion) {
    let global = Line::level(Vec3::new(0.0, 10.0, 1000.0), 0.0, 30.0);
    let mut g = c.benchmark_group("replan_8_2");
    // t = 0: intruder 1 still beyond the horizon's reach; t = 16 s: the avoidance is under way
    for t in [0.0, 16.0] {
        let (start, obstacles) = situation(t);
        for gradient in [Gradient::Analytic, Gradient::FiniteDifference] {
            let cfg = PlannerConfig {
                gradient,
                ..Default::default()
            };
            g.bench_function(format!("{gradient:?}_t{t}"), |b| {
                b.iter(|| {
                    let mut planner =
                        Planner::new(cfg.clone(), PointMassParams::aerosonde()).unwrap();
                    black_box(planner.replan(&start, &global, &obstacles).unwrap())
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
