//! The scenario's expectations, checked against a run: the paper's numbers for the paper's
//! scenarios, the rules of the air and the separations for the others.

use crate::results::{Check, RunResult};
use crate::scenario::Scenario;
use vfrcas_core::dms::manoeuvre::ManoeuvreKind;
use vfrcas_core::geometry::{heading_unit, right_unit};

fn close(got: f64, want: f64, rel: f64) -> bool {
    (got - want).abs() <= rel * want.abs().max(1.0)
}

/// Checks every expectation of `s` against `r`.
pub fn evaluate(s: &Scenario, r: &RunResult) -> Vec<Check> {
    let mut checks = Vec::new();
    for e in &s.expect.manoeuvre {
        let tol = e.tolerance.unwrap_or(0.005);
        let what = format!("{} flies {} ({})", e.aircraft, e.kind, e.source);
        let Some(m) = r
            .manoeuvres
            .iter()
            .find(|m| m.aircraft == e.aircraft && m.plan.kind != ManoeuvreKind::Return)
        else {
            checks.push(Check {
                what,
                ok: false,
                detail: "no manoeuvre was flown".into(),
            });
            continue;
        };
        let p = &m.plan;
        let mut ok = p.kind.name() == e.kind;
        let mut detail = format!("kind {}", p.kind.name());
        if let Some(w) = e.heading_rate_rad_s {
            ok &= close(p.heading_rate_rad_s, w, tol);
            detail += &format!(", psi_dot1 {:.4} rad/s (want {w})", p.heading_rate_rad_s);
        }
        if let Some(w) = e.turn_radius_m {
            ok &= close(p.turn_radius_m, w, tol);
            detail += &format!(", R {:.1} m (want {w})", p.turn_radius_m);
        }
        if let Some(w) = &e.periods_s {
            ok &= w.len() == p.periods_s.len()
                && w.iter().zip(&p.periods_s).all(|(w, g)| close(*g, *w, tol));
            let got: Vec<String> = p.periods_s.iter().map(|x| format!("{x:.2}")).collect();
            detail += &format!(", periods [{}] s (want {w:?})", got.join(", "));
        }
        checks.push(Check { what, ok, detail });
    }
    for e in &s.expect.advisory {
        let mine: Vec<_> = r
            .advisories
            .iter()
            .filter(|a| a.aircraft == e.aircraft)
            .collect();
        let first = mine.iter().find(|a| a.ra.name() != "none");
        if let Some(want) = &e.first_ra {
            let got = first.map_or("none", |a| a.ra.name());
            checks.push(Check {
                what: format!("{}'s first advisory is {want}", e.aircraft),
                ok: got == want,
                detail: format!("got {got}"),
            });
        }
        if let Some(want) = &e.encounter {
            let got = first.map_or("none", |a| a.encounter.name());
            checks.push(Check {
                what: format!("{} assesses {want}", e.aircraft),
                ok: got == want,
                detail: format!("got {got}"),
            });
        }
        for n in &e.never {
            let hit = mine.iter().find(|a| a.ra.name() == n);
            checks.push(Check {
                what: format!("{} is never advised {n}", e.aircraft),
                ok: hit.is_none(),
                detail: hit.map_or("never".into(), |a| format!("at t = {:.1} s", a.t_s)),
            });
        }
        for w in &e.includes {
            let hit = mine.iter().find(|a| a.ra.name() == w);
            checks.push(Check {
                what: format!("{} is advised {w}", e.aircraft),
                ok: hit.is_some(),
                detail: hit.map_or("never".into(), |a| {
                    format!("at t = {:.1} s ({})", a.t_s, a.rule.name())
                }),
            });
        }
    }
    for e in &s.expect.pair {
        let p = r
            .pairs
            .iter()
            .find(|p| (p.a == e.a && p.b == e.b) || (p.a == e.b && p.b == e.a));
        checks.push(match p {
            Some(p) => Check {
                what: format!(
                    "{} and {} stay more than {} m apart",
                    e.a, e.b, e.min_distance_above_m
                ),
                ok: p.min_distance_m > e.min_distance_above_m,
                detail: format!(
                    "closest {:.0} m at t = {:.1} s",
                    p.min_distance_m, p.t_min_s
                ),
            },
            None => Check {
                what: format!("pair {} / {}", e.a, e.b),
                ok: false,
                detail: "no such pair".into(),
            },
        });
    }
    for e in &s.expect.passes_behind {
        let what = format!("{} crosses {}'s track behind it", e.aircraft, e.of);
        let (Some(a), Some(b)) = (
            r.tracks.iter().find(|t| t.0 == e.aircraft),
            r.tracks.iter().find(|t| t.0 == e.of),
        ) else {
            checks.push(Check {
                what,
                ok: false,
                detail: "no such aircraft".into(),
            });
            continue;
        };
        // In the other's frame: where the aircraft is along its track when it crosses it.
        let frame = |k: usize| {
            let (p, q) = (a.1[k].pos_m, b.1[k].pos_m);
            let d = p - q;
            (
                d.dot(heading_unit(b.1[k].heading_rad)),
                d.dot(right_unit(b.1[k].heading_rad)),
            )
        };
        let n = a.1.len().min(b.1.len());
        let crossings: Vec<(f64, f64)> = (1..n)
            .filter_map(|k| {
                let ((_, l0), (along, l1)) = (frame(k - 1), frame(k));
                (l0.signum() != l1.signum() && l0 != 0.0).then_some((a.1[k].t_s, along))
            })
            .collect();
        let ahead = crossings.iter().find(|c| c.1 > 0.0);
        let detail = match (crossings.first(), ahead) {
            (None, _) => "never crossed its track".to_string(),
            (_, Some(c)) => format!("crossed {:.0} m ahead of it at t = {:.1} s", c.1, c.0),
            (Some(c), None) => format!("crossed {:.0} m behind it at t = {:.1} s", -c.1, c.0),
        };
        checks.push(Check {
            what,
            ok: !crossings.is_empty() && ahead.is_none(),
            detail,
        });
    }
    for id in &s.expect.no_manoeuvre {
        let m = r
            .manoeuvres
            .iter()
            .find(|m| &m.aircraft == id && m.plan.kind != ManoeuvreKind::Return);
        checks.push(Check {
            what: format!("{id} flies no avoidance manoeuvre"),
            ok: m.is_none(),
            detail: m.map_or("none flown".into(), |m| {
                format!("{} at t = {:.1} s", m.plan.kind.name(), m.t_s)
            }),
        });
    }
    if let Some(limit) = s.expect.final_cross_track_below_m {
        let a = r.aircraft.iter().find(|a| a.equipped);
        checks.push(match a {
            Some(a) => Check {
                what: format!("{} ends within {limit} m of its original track", a.id),
                ok: a.final_cross_track_m.abs() < limit,
                detail: format!("{:.1} m", a.final_cross_track_m),
            },
            None => Check {
                what: "final cross-track".into(),
                ok: false,
                detail: "no equipped aircraft".into(),
            },
        });
    }
    checks
}
