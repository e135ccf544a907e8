//! Formations and tows (issue 11). Two aircraft flying in formation (close, with matched
//! velocities, for a while) are not a collision threat to each other, and a glider on the rope
//! behind its tug is one unit with it, to which other traffic gives way as to an aircraft
//! towing. Partners are declared by the input (`formation_with`) or found from the tracks:
//!
//! - **Confirmed** when, for `confirm_s` without a break, the two are within `distance_m`
//!   horizontally and `vertical_m` vertically and their velocities differ by at most
//!   `speed_difference_m_s` (3D).
//! - While matched but not yet confirmed (closing at under `closing_m_s`, so at most 20 m in
//!   the 20 s), the other draws no advisory: a tow just airborne is not told to break up.
//! - **Broken** when the distance grows beyond `break_distance_m`, the vertical one beyond
//!   twice `vertical_m`, the velocity difference beyond `break_speed_difference_m_s` or the
//!   closing speed beyond twice `closing_m_s`, for `break_confirm_s` (2 s) without a break
//!   (the same holds for a pair still being matched): one bad report does not break it, and a
//!   rope break (the glider slows and climbs away from the tug), a formation break-up or a
//!   partner turning away ends it within about 2 s; the other is judged as any traffic from
//!   then on.
//!
//! How it can fail: a join-up that matches speed within `distance_m` is taken as a partner
//! after `confirm_s` and gets no advisory while it stays matched; two partners drifting into
//! each other at under `break_speed_difference_m_s` are not alerted (a formation keeps its own
//! separation); and two unrelated aircraft that fly matched within 300 m for 20 s (a thermal
//! shared by gliders circling together rarely does: their velocities differ by the circle) are
//! taken as a formation.
//!
//! A confirmed pair of intruders one of which is a glider and the other powered (or towing) is
//! a tow: both are judged as `towing`. The ownship confirmed with such a partner is judged
//! `towing` too.

use std::collections::{BTreeMap, BTreeSet};

use serde::{Deserialize, Serialize};

use crate::traffic::{AircraftState, Category, Intruder};

/// Settings of the formation and tow detection.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FormationConfig {
    /// Detection from the tracks on (declared partners count always).
    pub enabled: bool,
    /// Within this horizontal distance, m ...
    pub distance_m: f64,
    /// ... and this vertical distance, m ...
    pub vertical_m: f64,
    /// ... with velocities this close, m/s ...
    pub speed_difference_m_s: f64,
    /// ... and closing no faster than this, m/s (twice this breaks a confirmed formation) ...
    pub closing_m_s: f64,
    /// ... for this long without a break, s.
    pub confirm_s: f64,
    /// A confirmed formation breaks beyond this horizontal distance, m ...
    pub break_distance_m: f64,
    /// ... or this velocity difference, m/s ...
    pub break_speed_difference_m_s: f64,
    /// ... for this long without a break, s: one bad report does not break a formation.
    pub break_confirm_s: f64,
}

impl Default for FormationConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            distance_m: 300.0,
            vertical_m: 60.0,
            speed_difference_m_s: 3.0,
            closing_m_s: 1.0,
            confirm_s: 20.0,
            break_distance_m: 500.0,
            break_speed_difference_m_s: 6.0,
            break_confirm_s: 2.0,
        }
    }
}

impl FormationConfig {
    /// Every distance and time is finite and positive, and the break limits are at least the
    /// join limits.
    pub fn validate(&self) -> Result<(), super::DmsError> {
        let bad = |field: &str, reason: String| {
            Err(super::DmsError::Config {
                field: format!("formation.{field}"),
                reason,
            })
        };
        for (f, v) in [
            ("distance_m", self.distance_m),
            ("vertical_m", self.vertical_m),
            ("speed_difference_m_s", self.speed_difference_m_s),
            ("closing_m_s", self.closing_m_s),
            ("confirm_s", self.confirm_s),
            ("break_distance_m", self.break_distance_m),
            (
                "break_speed_difference_m_s",
                self.break_speed_difference_m_s,
            ),
            ("break_confirm_s", self.break_confirm_s),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 1e5) {
                return bad(f, format!("must be in (0, 100000], got {v}"));
            }
        }
        if self.break_distance_m < self.distance_m {
            return bad(
                "break_distance_m",
                format!("must be at least distance_m ({})", self.distance_m),
            );
        }
        if self.break_speed_difference_m_s < self.speed_difference_m_s {
            return bad(
                "break_speed_difference_m_s",
                format!(
                    "must be at least speed_difference_m_s ({})",
                    self.speed_difference_m_s
                ),
            );
        }
        Ok(())
    }
}

/// One pair's state: matched since (not yet confirmed), or confirmed.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Pairing {
    Matching { since_s: f64 },
    Confirmed,
}

/// A pair being watched: its state, and since when it has been outside the limits (a pair is
/// given up only once that has lasted `break_confirm_s`).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Watched {
    pairing: Pairing,
    outside_since_s: Option<f64>,
}

/// The pairs being watched, by id (the ownship's partners under the empty id).
#[derive(Clone, Debug, Default)]
pub(super) struct Formations {
    pairs: BTreeMap<(String, String), Watched>,
    /// The ownship's partners declared by the input.
    declared: BTreeSet<String>,
}

/// The ownship's key in the pairs.
const OWNSHIP: &str = "";

/// What the cycle's picture is, formation-wise.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Picture {
    /// Per intruder of the picture: a partner of the ownship (no threat to it).
    pub partner: Vec<bool>,
    /// Per intruder: matched with the ownship, not yet confirmed (closing at under
    /// `closing_m_s`: no resolution while it lasts).
    pub matching: Vec<bool>,
    /// Per intruder: its category for the rules (`towing` when it is in a tow).
    pub category: Vec<Category>,
    /// The ownship's category for the rules.
    pub ownship_category: Category,
}

fn matched(a: &AircraftState, b: &AircraftState, cfg: &FormationConfig, confirmed: bool) -> bool {
    let d = b.pos_m - a.pos_m;
    let w = b.vel_m_s - a.vel_m_s;
    let dv = w.norm();
    let range = d.norm().max(1e-9);
    // the range rate, negative when closing
    let range_rate = (d.x * w.x + d.y * w.y + d.z * w.z) / range;
    if confirmed {
        d.horizontal_norm() <= cfg.break_distance_m
            && d.z.abs() <= 2.0 * cfg.vertical_m
            && dv <= cfg.break_speed_difference_m_s
            && range_rate >= -2.0 * cfg.closing_m_s
    } else {
        d.horizontal_norm() <= cfg.distance_m
            && d.z.abs() <= cfg.vertical_m
            && dv <= cfg.speed_difference_m_s
            && range_rate >= -cfg.closing_m_s
    }
}

fn is_tow(a: Category, b: Category) -> bool {
    let tug = |c: Category| matches!(c, Category::Powered | Category::Towing);
    (a == Category::Glider && tug(b)) || (b == Category::Glider && tug(a))
}

impl Formations {
    /// The ownship's partners declared by the input (they replace the previous declaration).
    pub(super) fn declare(&mut self, ids: &[String]) {
        self.declared = ids.iter().cloned().collect();
    }

    /// The declared partners.
    pub(super) fn declared(&self) -> Vec<String> {
        self.declared.iter().cloned().collect()
    }

    /// One cycle of the pair `key()` (made only when the pair is or becomes watched).
    fn step(
        &mut self,
        key: impl FnOnce() -> (String, String),
        a: &AircraftState,
        b: &AircraftState,
        t_s: f64,
        cfg: &FormationConfig,
    ) -> Option<Pairing> {
        // no pair watched and this one not matched: nothing to keep (the common cycle, with
        // no key made)
        if self.pairs.is_empty() && !matched(a, b, cfg, false) {
            return None;
        }
        let key = key();
        let state = self.pairs.get(&key).copied();
        let confirmed = state.is_some_and(|w| w.pairing == Pairing::Confirmed);
        let inside = matched(a, b, cfg, confirmed);
        let next = match (state, inside) {
            (None, false) => None,
            (None, true) => Some(Watched {
                pairing: Pairing::Matching { since_s: t_s },
                outside_since_s: None,
            }),
            (Some(w), true) => Some(Watched {
                pairing: match w.pairing {
                    Pairing::Matching { since_s } if t_s - since_s >= cfg.confirm_s => {
                        Pairing::Confirmed
                    }
                    p => p,
                },
                outside_since_s: None,
            }),
            // a pair only just matched has no grace: an aircraft alongside that turns in is
            // traffic at once
            (
                Some(Watched {
                    pairing: Pairing::Matching { since_s },
                    ..
                }),
                false,
            ) if t_s - since_s < cfg.break_confirm_s => None,
            (Some(w), false) => {
                let since = w.outside_since_s.unwrap_or(t_s);
                (t_s - since < cfg.break_confirm_s).then_some(Watched {
                    outside_since_s: Some(since),
                    ..w
                })
            }
        };
        match next {
            Some(w) => {
                self.pairs.insert(key, w);
            }
            None => {
                self.pairs.remove(&key);
            }
        }
        next.map(|w| w.pairing)
    }

    /// Takes the cycle's picture (with the set of its ids) in and says who is whose partner,
    /// in `out` (its buffers reused from cycle to cycle).
    pub(super) fn update(
        &mut self,
        t_s: f64,
        own: &AircraftState,
        own_category: Category,
        (picture, ids): (&[Intruder], &super::tracking::Ids),
        cfg: &FormationConfig,
        out: &mut Picture,
    ) {
        let n = picture.len();
        out.partner.clear();
        out.partner.resize(n, false);
        out.matching.clear();
        out.matching.resize(n, false);
        out.category.clear();
        out.category.extend(picture.iter().map(|i| i.category));
        out.ownship_category = own_category;
        if !cfg.enabled && self.declared.is_empty() {
            self.pairs.clear();
            return;
        }
        // forget the pairs of aircraft no longer in the picture
        self.pairs.retain(|(a, b), _| {
            (a == OWNSHIP || ids.contains(a.as_str())) && ids.contains(b.as_str())
        });
        for (k, intr) in picture.iter().enumerate() {
            let declared = self.declared.contains(&intr.id);
            let pairing = cfg
                .enabled
                .then(|| {
                    self.step(
                        || (OWNSHIP.into(), intr.id.clone()),
                        own,
                        &intr.state,
                        t_s,
                        cfg,
                    )
                })
                .flatten();
            let found = pairing == Some(Pairing::Confirmed);
            out.matching[k] = !declared && matches!(pairing, Some(Pairing::Matching { .. }));
            if declared || found {
                out.partner[k] = true;
                if is_tow(own_category, intr.category) {
                    out.ownship_category = Category::Towing;
                    out.category[k] = Category::Towing;
                }
            }
        }
        if cfg.enabled {
            // tows among the traffic: pairs of a glider and a powered aircraft, close enough
            // to be checked at all
            for i in 0..picture.len() {
                for j in (i + 1)..picture.len() {
                    let (a, b) = (&picture[i], &picture[j]);
                    if !is_tow(a.category, b.category) {
                        continue;
                    }
                    // keyed the same whatever the input's order
                    let key = if a.id <= b.id {
                        (a.id.clone(), b.id.clone())
                    } else {
                        (b.id.clone(), a.id.clone())
                    };
                    let d = b.state.pos_m - a.state.pos_m;
                    if d.x.abs() > cfg.break_distance_m || d.y.abs() > cfg.break_distance_m {
                        self.pairs.remove(&key);
                        continue;
                    }
                    let p = self.step(|| key, &a.state, &b.state, t_s, cfg);
                    if p == Some(Pairing::Confirmed) {
                        out.category[i] = Category::Towing;
                        out.category[j] = Category::Towing;
                    }
                }
            }
        }
    }
}

impl super::Dms {
    /// The ownship's formation partners declared by the input (`formation_with`): intruder ids
    /// that are no threat to it, from this cycle on, in place of the previous declaration.
    pub fn declare_formation(&mut self, ids: &[String]) {
        self.formations.declare(ids);
    }

    /// The partners declared now.
    pub fn declared_formation(&self) -> Vec<String> {
        self.formations.declared()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`Formations::update`] with the picture's ids.
    fn up(
        f: &mut Formations,
        t_s: f64,
        own: &AircraftState,
        own_category: Category,
        picture: &[Intruder],
        cfg: &FormationConfig,
    ) -> Picture {
        let ids = crate::dms::tracking::Ids::of(picture);
        let mut out = Picture::default();
        f.update(t_s, own, own_category, (picture, &ids), cfg, &mut out);
        out
    }

    fn at(id: &str, x: f64, v: f64, category: Category) -> Intruder {
        Intruder {
            id: id.into(),
            state: AircraftState::new([x, 0.0, 1000.0], [v, 0.0, 0.0]),
            category,
        }
    }

    #[test]
    fn a_formation_is_confirmed_after_the_confirmation_time_and_broken_at_once() {
        let cfg = FormationConfig::default();
        let mut f = Formations::default();
        let own = |t: f64| AircraftState::new([30.0 * t, 0.0, 1000.0], [30.0, 0.0, 0.0]);
        let mut confirmed_at = None;
        for k in 0..150 {
            let t = k as f64 * 0.2;
            let tug = at("TUG", 30.0 * t + 80.0, 30.0, Category::Powered);
            let p = up(&mut f, t, &own(t), Category::Glider, &[tug], &cfg);
            if p.partner[0] {
                confirmed_at.get_or_insert(t);
                assert_eq!(p.ownship_category, Category::Towing);
                assert_eq!(p.category[0], Category::Towing);
            }
        }
        assert!(
            (confirmed_at.unwrap() - 20.0).abs() < 1e-9,
            "{confirmed_at:?}"
        );
        // one bad ground speed (8 m/s off) does not break it
        let tug = |t: f64| at("TUG", 30.0 * t + 80.0, 30.0, Category::Powered);
        let bad = AircraftState::new([900.0, 0.0, 1000.0], [22.0, 0.0, 0.0]);
        assert!(up(&mut f, 30.0, &bad, Category::Glider, &[tug(30.0)], &cfg).partner[0]);
        assert!(
            up(
                &mut f,
                30.2,
                &own(30.2),
                Category::Glider,
                &[tug(30.2)],
                &cfg
            )
            .partner[0]
        );
        // the rope breaks: the glider (the ownship) slows by 8 m/s and stays slow: no partner
        // after 2 s
        let mut broken_at = None;
        for k in 0..20 {
            let t = 31.0 + k as f64 * 0.2;
            let slow =
                AircraftState::new([930.0 + 22.0 * (t - 31.0), 0.0, 1000.0], [22.0, 0.0, 0.0]);
            let p = up(&mut f, t, &slow, Category::Glider, &[tug(t)], &cfg);
            if !p.partner[0] {
                broken_at.get_or_insert(t);
                assert_eq!(p.ownship_category, Category::Glider);
            }
        }
        assert!((broken_at.unwrap() - 33.0).abs() < 1e-9, "{broken_at:?}");
    }

    #[test]
    fn a_tow_among_the_traffic_is_judged_towing_and_a_passing_aircraft_is_not_a_partner() {
        let cfg = FormationConfig::default();
        let mut f = Formations::default();
        let own = AircraftState::new([0.0, 0.0, 1000.0], [50.0, 0.0, 0.0]);
        let mut last = Picture::default();
        for k in 0..120 {
            let t = k as f64 * 0.2;
            let tug = at("TUG", 5000.0 - 30.0 * t, -30.0, Category::Powered);
            let glider = at("GLD", 5060.0 - 30.0 * t, -30.0, Category::Glider);
            last = up(&mut f, t, &own, Category::Powered, &[tug, glider], &cfg);
        }
        assert_eq!(last.category, vec![Category::Towing, Category::Towing]);
        assert_eq!(last.partner, vec![false, false]);
        // two powered aircraft in formation are not a tow
        let mut f = Formations::default();
        for k in 0..120 {
            let t = k as f64 * 0.2;
            let a = at("A", 5000.0 - 30.0 * t, -30.0, Category::Powered);
            let b = at("B", 5060.0 - 30.0 * t, -30.0, Category::Powered);
            last = up(&mut f, t, &own, Category::Powered, &[a, b], &cfg);
        }
        assert_eq!(last.category, vec![Category::Powered, Category::Powered]);
        // declared partners count at once, detection off or not
        let mut f = Formations::default();
        f.declare(&["W2".into()]);
        let off = FormationConfig {
            enabled: false,
            ..cfg
        };
        let p = up(
            &mut f,
            0.0,
            &own,
            Category::Powered,
            &[at("W2", 100.0, 50.0, Category::Powered)],
            &off,
        );
        assert_eq!(p.partner, vec![true]);
    }

    #[test]
    fn bad_settings_name_the_field() {
        let c = FormationConfig {
            break_distance_m: 100.0,
            ..FormationConfig::default()
        };
        let e = c.validate().unwrap_err().to_string();
        assert!(
            e.contains("formation.break_distance_m: must be at least"),
            "{e}"
        );
        let c = FormationConfig {
            confirm_s: f64::NAN,
            ..FormationConfig::default()
        };
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("formation.confirm_s: must be in"));
    }
}
