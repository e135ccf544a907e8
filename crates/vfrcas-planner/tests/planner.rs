//! The planner's problem and solver as a user of the library sees them.

use proptest::prelude::*;
use vfrcas_core::geometry::{heading_unit, Vec3};
use vfrcas_core::pointmass::{inverse, trim_input, FlatOutputs, PmState, PointMassParams};
use vfrcas_planner::cost::{Obstacle, Problem, Weights, OBSTACLE_PENALTY, PERFORMANCE_PENALTY};
use vfrcas_planner::planner::{Line, PlanStart, Planner, PlannerConfig, PlannerError, Reference};
use vfrcas_planner::trajectory::{Horizon, Start, N_VARS};

fn problem<'a>(h: &'a Horizon, p: &'a PointMassParams, obstacles: Vec<Obstacle>) -> Problem<'a> {
    let line = Line::level(Vec3::new(0.0, 10.0, 1000.0), 0.0, 30.0);
    let (ref_pos, ref_vel) = h.t_s.iter().map(|t| line.at(*t)).unzip();
    Problem {
        horizon: h,
        start: Start::new(
            Vec3::new(0.0, 10.0, 1000.0),
            Vec3::new(30.0, 0.5, 0.2),
            Vec3::new(0.1, 0.3, 0.0),
            Vec3::ZERO,
            h.horizon_s,
        ),
        ref_pos,
        ref_vel,
        obstacles,
        weights: Weights::default(),
        performance: PERFORMANCE_PENALTY,
        obstacle: OBSTACLE_PENALTY,
        aircraft: p,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The exact gradient agrees with central finite differences, with obstacles near and far
    /// and speed profiles that come close to the performance limits.
    #[test]
    fn gradient_matches_finite_differences(
        base in 22.0f64..33.0,
        wiggle in proptest::collection::vec(-4.0f64..4.0, N_VARS),
        obstacle_x in 300.0f64..900.0,
        obstacle_y in -150.0f64..150.0,
    ) {
        let h = Horizon::new(20.0, 100);
        let p = PointMassParams::aerosonde();
        let obstacles = vec![Obstacle { center_m: Vec3::new(obstacle_x, 10.0 + obstacle_y, 1000.0), vel_m_s: Vec3::new(-18.0, 0.0, 0.0), radius_m: 100.0 }];
        let pr = problem(&h, &p, obstacles);
        let mut x = [0.0; N_VARS];
        for k in 0..4 {
            x[k] = base + wiggle[k];          // north speed coefficients
            x[4 + k] = wiggle[4 + k];         // east
            x[8 + k] = 0.3 * wiggle[8 + k];   // up
        }
        let mut g = [0.0; N_VARS];
        let f = pr.cost_grad(&x, &mut g);
        prop_assert!(f.is_finite() && (f - pr.cost(&x)).abs() <= 1e-9 * f.abs());
        for k in 0..N_VARS {
            let step = 1e-5;
            let mut up = x;
            up[k] += step;
            let mut down = x;
            down[k] -= step;
            let fd = (pr.cost(&up) - pr.cost(&down)) / (2.0 * step);
            let scale = g[k].abs().max(fd.abs()).max(1e-3 * f.abs() / 30.0);
            prop_assert!((g[k] - fd).abs() <= 1e-4 * scale, "k {}: analytic {} fd {}", k, g[k], fd);
        }
    }
}

/// The cost's inverse dynamics and the core's flatness inverse (eq. 32-38) agree sample by sample.
#[test]
fn cost_inverse_matches_the_core_inverse() {
    let h = Horizon::new(20.0, 100);
    let p = PointMassParams::aerosonde();
    let pr = problem(&h, &p, vec![]);
    let x: [f64; N_VARS] = [
        31.0, 29.0, 32.0, 30.0, 4.0, -6.0, 3.0, 0.0, 1.0, -1.0, 0.5, 0.0,
    ];
    let inputs = pr.inputs(&x);
    for (i, s) in inputs.iter().enumerate().step_by(7) {
        let pt = h.point(&pr.start, &x, i);
        let inv = inverse(
            &p,
            &FlatOutputs {
                vel_m_s: pt.vel_m_s,
                acc_m_s2: pt.acc_m_s2,
            },
        )
        .unwrap();
        assert!(
            (inv.input.bank_rad - s.bank_rad).abs() < 1e-6,
            "sample {i}: bank {} vs {}",
            inv.input.bank_rad,
            s.bank_rad
        );
        assert!((inv.input.load_factor - s.load_factor).abs() < 1e-5);
        assert!((inv.input.thrust_n - s.thrust_n).abs() < 1e-3);
        // the cost smooths the horizontal speed by 1e-6 m^2/s^2 so that it is never zero
        assert!((inv.state.speed_m_s - s.speed_m_s).abs() < 1e-6);
    }
}

/// With nothing in the way, a plan from the global trajectory's own state stays on it.
#[test]
fn on_track_with_nothing_in_the_way_stays_on_track() {
    let p = PointMassParams::aerosonde();
    let state = PmState {
        pos_m: Vec3::new(0.0, 10.0, 1000.0),
        flight_path_rad: 0.0,
        heading_rad: 0.0,
        speed_m_s: 30.0,
    };
    let mut planner = Planner::new(PlannerConfig::default(), p.clone()).unwrap();
    let global = Line::level(Vec3::new(0.0, 10.0, 1000.0), 0.0, 30.0);
    let r = planner
        .replan(
            &PlanStart {
                t_s: 0.0,
                state,
                input: trim_input(&p, &state),
                jerk_m_s3: Vec3::ZERO,
            },
            &global,
            &[],
        )
        .unwrap();
    assert!(r.feasible && r.kept == "solved", "{r:?}");
    let plan = *planner.plan().unwrap();
    for &t in &planner.horizon().t_s {
        let (pt, _) = planner.horizon().at(&plan.start, &plan.x, t);
        assert!(
            (pt.pos_m - global.at(t).0).norm() < 1.0,
            "t {t}: {:?}",
            pt.pos_m
        );
    }
    let (u, _) = planner.command(5.0).unwrap();
    assert!(u.bank_rad.abs() < 1e-3 && (u.load_factor - 1.0).abs() < 1e-3);
}

/// An obstacle dead ahead is avoided by the plan: the 27 candidates break the symmetry.
#[test]
fn an_obstacle_dead_ahead_is_planned_around() {
    let p = PointMassParams::aerosonde();
    let state = PmState {
        pos_m: Vec3::new(0.0, 0.0, 1000.0),
        flight_path_rad: 0.0,
        heading_rad: 0.0,
        speed_m_s: 30.0,
    };
    let global = Line::level(Vec3::new(0.0, 0.0, 1000.0), 0.0, 30.0);
    let obstacle = Obstacle {
        center_m: Vec3::new(450.0, 0.0, 1000.0),
        vel_m_s: Vec3::ZERO,
        radius_m: 100.0,
    };
    let mut planner = Planner::new(PlannerConfig::default(), p.clone()).unwrap();
    let r = planner
        .replan(
            &PlanStart {
                t_s: 0.0,
                state,
                input: trim_input(&p, &state),
                jerk_m_s3: Vec3::ZERO,
            },
            &global,
            &[obstacle],
        )
        .unwrap();
    assert!(r.feasible, "{r:?}");
    assert!(
        r.min_obstacle_distance_m > 0.0,
        "the plan enters the obstacle: {r:?}"
    );
}

#[test]
fn bad_configuration_and_states_are_errors() {
    let p = PointMassParams::aerosonde();
    let cases: [(PlannerConfig, &str); 5] = [
        (
            PlannerConfig {
                horizon_s: -20.0,
                ..Default::default()
            },
            "horizon_s",
        ),
        (
            PlannerConfig {
                sample_time_s: 0.0,
                ..Default::default()
            },
            "sample_time_s",
        ),
        (
            PlannerConfig {
                replan_period_s: 30.0,
                ..Default::default()
            },
            "replan_period_s",
        ),
        (
            PlannerConfig {
                max_iterations: 0,
                ..Default::default()
            },
            "max_iterations",
        ),
        (
            PlannerConfig {
                time_budget_ms: f64::NAN,
                ..Default::default()
            },
            "time_budget_ms",
        ),
    ];
    for (cfg, field) in cases {
        let e = Planner::new(cfg, p.clone()).unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
    let bad_aircraft = PointMassParams {
        mass_kg: -1.0,
        ..p.clone()
    };
    assert!(matches!(
        Planner::new(PlannerConfig::default(), bad_aircraft),
        Err(PlannerError::Aircraft(_))
    ));
    let mut planner = Planner::new(PlannerConfig::default(), p.clone()).unwrap();
    let global = Line::level(Vec3::ZERO, 0.0, 30.0);
    let ok = PmState {
        pos_m: Vec3::new(0.0, 0.0, 1000.0),
        flight_path_rad: 0.0,
        heading_rad: 0.0,
        speed_m_s: 30.0,
    };
    let start = |state: PmState| PlanStart {
        t_s: 0.0,
        state,
        input: trim_input(&p, &ok),
        jerk_m_s3: Vec3::ZERO,
    };
    let nan = PmState {
        speed_m_s: f64::NAN,
        ..ok
    };
    assert!(matches!(
        planner.replan(&start(nan), &global, &[]),
        Err(PlannerError::State(_))
    ));
    let stopped = PmState {
        speed_m_s: 1.0,
        ..ok
    };
    assert!(matches!(
        planner.replan(&start(stopped), &global, &[]),
        Err(PlannerError::State(_))
    ));
    let zero = Obstacle {
        center_m: Vec3::new(500.0, 0.0, 1000.0),
        vel_m_s: Vec3::ZERO,
        radius_m: 0.0,
    };
    assert!(matches!(
        planner.replan(&start(ok), &global, &[zero]),
        Err(PlannerError::Obstacle { index: 0, .. })
    ));
    // after the errors the planner still plans, and its commands are finite
    planner.replan(&start(ok), &global, &[]).unwrap();
    let (u, j) = planner.command(1.0).unwrap();
    assert!(
        u.bank_rad.is_finite()
            && u.thrust_n.is_finite()
            && u.load_factor.is_finite()
            && j.is_finite()
    );
    let _ = heading_unit(0.0);
}
