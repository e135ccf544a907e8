//! The clearance of a predicted path from one intruder: what must be kept (the volume, the
//! buffer of the intruder's projection errors, the distance now), and the path flown against
//! the intruder's straight (or turning) projection, its closest approach between samples found
//! exactly. The verified resolution (`dms/verify.rs`) sizes and checks every path with it.

use super::volume::{ResolutionConfig, Volume};
use crate::geometry::{horizontal_closest_s, Vec3};
use crate::traffic::{AircraftState, Relative};

/// Step of the verification's predicted paths, s. Between samples the closest approach is
/// exact for straight flight; on a turn at the double advisory's rate the chord is within a few
/// metres of the arc.
pub(super) const VERIFY_STEP_S: f64 = 2.0;

/// Inside the volume already, a path must open the distance at least this fast, m/s.
pub(super) const RECOVERY_RATE_M_S: f64 = 3.0;

/// What one intruder must be kept from: the volume, the buffer and the distance now.
#[derive(Clone, Copy, Debug)]
pub(super) struct Requirement {
    /// The volume.
    pub volume: Volume,
    /// Buffer growth, m/s, and its cap, m.
    pub growth_m_s: f64,
    pub cap_m: f64,
    /// The buffer's growth per m/s of the intruder's speed (the sine of its heading error).
    pub drift_per_speed: f64,
    /// Vertical buffer growth, m/s, and its cap, m.
    pub vertical_growth_m_s: f64,
    pub vertical_cap_m: f64,
    /// The horizontal distance now when the intruder is inside the volume now (both planes),
    /// m: the path must then open it; infinity otherwise (the volume itself is needed).
    pub now_m: f64,
    /// When `now_m` was measured, s ahead (0: now).
    pub now_at_s: f64,
    /// Only from this time ahead on does the path count, s (0: all of it); see
    /// [`Requirement::from`].
    pub from_s: f64,
    /// A loss counts no worse than the vertical distance short of the volume's half-height,
    /// scaled to its radius; see [`Requirement::graded`].
    pub graded: bool,
}

/// The horizontal and vertical distances to an intruder now, m.
pub(super) type Now = (f64, f64);

/// The distances now of `rel`.
pub(super) fn now_of(rel: &Relative) -> Now {
    (rel.horizontal_range_m, rel.relative_altitude_m)
}

impl Requirement {
    /// Inside the volume already (`now`, in both planes) a path must open the horizontal
    /// distance at [`RECOVERY_RATE_M_S`]. Only inside it: an intruder within the horizontal
    /// radius but vertically apart has not taken the volume yet, and a path that merely opens
    /// the distance slowly would let it (a stand-on aircraft overtaken from below held on,
    /// cycle after cycle, to a loss it could still have avoided).
    pub(super) fn new(volume: Volume, res: Option<&ResolutionConfig>, (h_m, v_m): Now) -> Self {
        let now_m = if v_m.abs() < volume.vertical_m {
            h_m
        } else {
            f64::INFINITY
        };
        let none = (0.0, 0.0, 0.0, (0.0, 0.0));
        let (growth_m_s, cap_m, drift_per_speed, (vertical_growth_m_s, vertical_cap_m)) = res
            .map_or(none, |r| {
                (
                    r.uncertainty_growth_m_s,
                    r.uncertainty_cap_m,
                    r.heading_error_rad.sin(),
                    (r.vertical_uncertainty_m_s, r.vertical_uncertainty_cap_m),
                )
            });
        Self {
            volume,
            growth_m_s,
            cap_m,
            drift_per_speed,
            vertical_growth_m_s,
            vertical_cap_m,
            now_m,
            now_at_s: 0.0,
            from_s: 0.0,
            graded: false,
        }
    }

    /// The buffer of an intruder flying at `speed_m_s`: its heading error
    /// (`resolution.heading_error_rad`) moves it sideways at its speed times the error's sine,
    /// when that is more than the configured growth. A fast intruder's buffer grows with it
    /// (20,000 encounters of `vfrcas eval` with 3 degrees: the 12.5 s pilot's NMACs 15 to 9,
    /// the 5 s pilot's 1 to 0, small-UAS losses of well clear 3-7 % fewer, 3 % more deviation;
    /// 2 degrees gave 13, 4 degrees 10).
    pub(super) fn for_speed(mut self, speed_m_s: f64) -> Self {
        self.growth_m_s = self.growth_m_s.max(self.drift_per_speed * speed_m_s);
        self
    }

    /// Counts the path from `from_s` ahead on only. Behind a response delay every candidate
    /// begins with the same pipeline of commands already published (dms/pipeline.rs), and
    /// what it meets there no candidate can change: judged over it, a loss within the delay
    /// makes every candidate's margin the same (a vertical escape looked no better than the
    /// turn it was flown with, and an overtaker closed from 290 to 90 m on the 12.5 s pilot).
    /// Inside the volume at `from_s`, the distance to open is the one there.
    pub(super) fn from(mut self, from_s: f64) -> Self {
        self.from_s = from_s;
        self
    }

    /// Grades a loss by the vertical distance too (how far the path is from leaving the volume
    /// through its top or bottom, scaled to its radius), so that of two paths that both lose
    /// it, the one further apart vertically counts as the better: a vertical escape is judged
    /// by how far it comes into the NMAC volume. Not for the protection volume's margin: its
    /// best efforts, ranked by it, kept well clear less often (20,000 encounters: small-UAS
    /// losses of well clear 40 % more, its vertical buffer rewarding distances that do not
    /// keep well clear).
    pub(super) fn graded(mut self) -> Self {
        self.graded = true;
        self
    }

    /// The vertical distance needed `t_s` ahead, m: the volume's half-height and the buffer of
    /// the intruder's vertical rate error.
    pub(super) fn vertical_needed_m(&self, t_s: f64) -> f64 {
        self.volume.vertical_m + (self.vertical_growth_m_s * t_s).min(self.vertical_cap_m)
    }

    /// The horizontal distance needed `t_s` ahead, m.
    pub(super) fn needed_m(&self, t_s: f64) -> f64 {
        let buffered = self.volume.horizontal_m + (self.growth_m_s * t_s).min(self.cap_m);
        buffered.min(self.now_m + RECOVERY_RATE_M_S * (t_s - self.now_at_s))
    }

    /// The requirement from `t_s` ahead on, where the distances are `(h_m, v_m)`: inside the
    /// volume there, the path must open the horizontal distance from there (as
    /// [`Requirement::new`] from now).
    fn opening_from(mut self, t_s: f64, (h_m, v_m): Now) -> Self {
        self.now_m = if v_m.abs() < self.volume.vertical_m {
            h_m
        } else {
            f64::INFINITY
        };
        self.now_at_s = t_s;
        self
    }
}

/// A path against one intruder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Prediction {
    /// The worst of `distance - needed` over the horizon, m (positive: kept); graded by the
    /// vertical distance for a [`Requirement::graded`].
    pub margin_m: f64,
    /// When the requirement is first not met, s ahead.
    pub loss_s: Option<f64>,
}

/// Flies `path` (positions every [`VERIFY_STEP_S`]) against `intr`: flying straight, and
/// when it turns, also turning and rolling out after each of [`ROLL_OUTS_S`]. Between samples
/// both move linearly, and the horizontal closest approach of each step is found exactly; a
/// step counts when the vertical distance there is inside the volume (grown by its vertical
/// buffer). The worst of the projections is the prediction.
pub(super) fn predict(path: &[Vec3], intr: &Track, req: &Requirement) -> Prediction {
    predict_below(path, intr, req, f64::NEG_INFINITY)
}

/// The margin of [`predict`], or a value below `cutoff` as soon as the margin is known to be
/// below it (the projections and the path are then flown no further).
pub(super) fn margin_below(path: &[Vec3], intr: &Track, req: &Requirement, cutoff: f64) -> f64 {
    predict_below(path, intr, req, cutoff).margin_m
}

/// [`predict`], flown no further once the margin is below `cutoff`.
fn predict_below(path: &[Vec3], intr: &Track, req: &Requirement, cutoff: f64) -> Prediction {
    let mut worst = predict_until(path, &intr.state, (0.0, 0.0), req, cutoff);
    if intr.turn_rad_s == 0.0 {
        return worst;
    }
    // a turning intruder may roll out at any time: every roll-out must keep the volume
    for hold_s in ROLL_OUTS_S {
        if worst.margin_m < cutoff {
            break;
        }
        let p = predict_until(path, &intr.state, (intr.turn_rad_s, hold_s), req, cutoff);
        worst = Prediction {
            margin_m: worst.margin_m.min(p.margin_m),
            loss_s: match (worst.loss_s, p.loss_s) {
                (Some(a), Some(b)) => Some(a.min(b)),
                (a, b) => a.or(b),
            },
        };
    }
    worst
}

/// True when `path` keeps `req` from `intr` (see [`predict`]; stops at the first loss).
pub(super) fn keeps(path: &[Vec3], intr: &Track, req: &Requirement) -> bool {
    let kept = |turn: (f64, f64)| {
        predict_until(path, &intr.state, turn, req, 0.0)
            .loss_s
            .is_none()
    };
    kept((0.0, 0.0))
        && (intr.turn_rad_s == 0.0
            || ROLL_OUTS_S
                .into_iter()
                .all(|hold_s| kept((intr.turn_rad_s, hold_s))))
}

/// An intruder as the verification projects it: its state, and its measured turn rate (0 for
/// straight flight), with which it is also projected along an arc for at most
/// the longest of [`ROLL_OUTS_S`].
#[derive(Clone, Copy, Debug)]
pub(super) struct Track {
    pub state: AircraftState,
    pub turn_rad_s: f64,
}

/// A turning intruder is projected rolling out after each of these times, then straight, s:
/// up to a 90 degree turn at 3 deg/s. With only the two ends (straight now, or turning for
/// 30 s) a resolution could be sized between them, against a roll-out in the middle: 20,000
/// encounters behind the 12.5 s pilot had an intruder that turned 34 degrees and met the
/// ownship that had been sized against no turn and a 90 degree one.
const ROLL_OUTS_S: [f64; 3] = [10.0, 20.0, 30.0];

/// `path` against `intr` turning at `turn_rad_s` for `hold_s`, then straight; flown no
/// further once the margin is below `stop_below` (0: at the first loss).
fn predict_until(
    path: &[Vec3],
    intr: &AircraftState,
    (turn_rad_s, hold_s): (f64, f64),
    req: &Requirement,
    stop_below: f64,
) -> Prediction {
    let dt = VERIFY_STEP_S;
    // the intruder's velocity over each step (turned at mid-step while it turns)
    let (hs, hc) = (0.5 * turn_rad_s * dt).sin_cos();
    let (ws, wc) = (turn_rad_s * dt).sin_cos();
    let rot = |v: Vec3, (s, c): (f64, f64)| Vec3::new(v.x * c - v.y * s, v.x * s + v.y * c, v.z);
    let mut vel = intr.vel_m_s;
    let mut q = intr.pos_m;
    let mut out = Prediction {
        margin_m: f64::INFINITY,
        loss_s: None,
    };
    let mut req = *req;
    // counted from `from_s` on, the distance to open is the one there (where every candidate
    // is alike)
    let mut rebased = req.from_s <= 0.0;
    let note = |t: f64, d: Vec3, out: &mut Prediction, req: &Requirement| {
        let vertical_m = req.vertical_needed_m(t);
        if d.z.abs() < vertical_m && t >= req.from_s {
            let needed_m = req.needed_m(t);
            let mut m = (d.x * d.x + d.y * d.y).sqrt() - needed_m;
            if m < 0.0 && req.graded {
                // a loss, graded by the vertical distance too (see `Requirement::graded`)
                m = m.max((d.z.abs() - vertical_m) * needed_m / vertical_m);
            }
            out.margin_m = out.margin_m.min(m);
            if m < 0.0 && out.loss_s.is_none() {
                out.loss_s = Some(t);
            }
        }
    };
    let Some(&first) = path.first() else {
        return out;
    };
    // vertically apart over the whole path: nothing to check
    let span = (path.len() - 1) as f64 * dt;
    if vertically_apart(path, intr, req.vertical_needed_m(span)) {
        return out;
    }
    let mut d0 = intr.pos_m - first;
    note(0.0, d0, &mut out, &req);
    for (k, w) in path.windows(2).enumerate() {
        if out.margin_m < stop_below {
            return out;
        }
        if turn_rad_s != 0.0 && (k as f64) * dt < hold_s {
            q = q + rot(vel, (hs, hc)) * dt;
            vel = rot(vel, (ws, wc));
        } else {
            q = q + vel * dt;
        }
        let d1 = q - w[1];
        let dd = d1 - d0;
        let s = horizontal_closest_s(d0, dd, 1.0);
        let t0 = k as f64 * dt;
        if s > 0.0 && s < 1.0 {
            note(t0 + s * dt, d0 + dd * s, &mut out, &req);
        }
        if !rebased && t0 + dt >= req.from_s {
            rebased = true;
            req = req.opening_from(t0 + dt, (d1.x.hypot(d1.y), d1.z));
        }
        note(t0 + dt, d1, &mut out, &req);
        d0 = d1;
    }
    out
}

/// True when `intr`, climbing straight, is at least `needed_m` above or below `path` (samples
/// every [`VERIFY_STEP_S`]) all along: at every sample, and on one side of it throughout (the
/// vertical distance is linear between samples, so it can only come closer than at both ends
/// by changing sides). The path may climb at any profile (a vertical escape begins after the
/// response delay).
fn vertically_apart(path: &[Vec3], intr: &AircraftState, needed_m: f64) -> bool {
    let (z0, vz) = (intr.pos_m.z, intr.vel_m_s.z * VERIFY_STEP_S);
    let mut above = None;
    for (k, p) in path.iter().enumerate() {
        let dz = z0 + vz * k as f64 - p.z;
        if dz.abs() < needed_m || above.is_some_and(|a| a != (dz > 0.0)) {
            return false;
        }
        above = Some(dz > 0.0);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dms::volume::WellClearDefinition;

    /// The default protection volume, 2000 ft and 250 ft.
    fn small_uas() -> Volume {
        WellClearDefinition::SmallUas.volume(500.0)
    }

    /// A path every [`VERIFY_STEP_S`] north at 50 m/s from the origin at `z(t)`.
    fn north_path(n: usize, z: impl Fn(f64) -> f64) -> Vec<Vec3> {
        (0..n)
            .map(|k| {
                let t = k as f64 * VERIFY_STEP_S;
                Vec3::new(50.0 * t, 0.0, z(t))
            })
            .collect()
    }

    /// A path that ends as far below a level intruder as it began, but climbs to it on the way
    /// (a vertical escape reversed), is checked all along: judged by its ends alone it had
    /// been vertically apart.
    #[test]
    fn a_path_that_climbs_and_descends_is_checked_all_along() {
        // head-on from 4 km, 200 m above the path's ends; the path is at 1180 m from 30 to 50 s
        let intr = AircraftState::new([4000.0, 0.0, 1200.0], [-50.0, 0.0, 0.0]);
        let hump =
            |t: f64| 1000.0 + 180.0 * (1.0 - ((t - 40.0).abs() / 10.0 - 1.0).max(0.0)).min(1.0);
        let path = north_path(46, |t| {
            if (20.0..=60.0).contains(&t) {
                hump(t)
            } else {
                1000.0
            }
        });
        assert_eq!(path[0].z, path[45].z);
        let req = Requirement::new(small_uas(), None, (f64::INFINITY, 0.0));
        let track = Track {
            state: intr,
            turn_rad_s: 0.0,
        };
        let p = predict(&path, &track, &req);
        assert!(p.loss_s.is_some_and(|t| t < 40.0), "{p:?}");
        assert!(!vertically_apart(&path, &intr, 76.2));
        // level all along, the same intruder is apart
        assert!(vertically_apart(&north_path(46, |_| 1000.0), &intr, 76.2));
    }

    /// Counted from 10 s on, a loss before then is not seen, and inside the volume there the
    /// distance to open is the one there; graded, a loss 60 m apart vertically counts for less
    /// than one at the same height.
    #[test]
    fn a_requirement_from_later_on_and_one_graded_by_the_vertical() {
        let volume = Volume {
            horizontal_m: 600.0,
            vertical_m: 100.0,
        };
        // an intruder 300 m east, flying north beside the path: 300 m all along
        let beside = Track {
            state: AircraftState::new([0.0, 300.0, 1000.0], [50.0, 0.0, 0.0]),
            turn_rad_s: 0.0,
        };
        let path = north_path(31, |_| 1000.0);
        let plain = Requirement::new(volume, None, (f64::INFINITY, 0.0));
        assert!((predict(&path, &beside, &plain).margin_m + 300.0).abs() < 1e-9);
        // inside now (300 m, level): it must open at 3 m/s from 300 m; from 10 s on, from the
        // 300 m there, so that at 60 s it lacks 150 m, not 180 m
        let inside = Requirement::new(volume, None, (300.0, 0.0));
        let now = predict(&path, &beside, &inside).margin_m;
        assert!((now + 180.0).abs() < 1e-9, "{now}");
        let later = predict(&path, &beside, &inside.from(10.0));
        assert!((later.margin_m + 150.0).abs() < 1e-9, "{later:?}");
        assert!(later.loss_s.is_some_and(|t| t >= 10.0), "{later:?}");
        // 60 m above: the loss graded by the 40 m it lacks vertically, scaled by 6
        let above = Track {
            state: AircraftState::new([0.0, 300.0, 1060.0], [50.0, 0.0, 0.0]),
            turn_rad_s: 0.0,
        };
        let graded = predict(&path, &above, &plain.graded()).margin_m;
        assert!((graded + 240.0).abs() < 1e-9, "{graded}");
        assert!((predict(&path, &above, &plain).margin_m + 300.0).abs() < 1e-9);
        // graded or not, a path that keeps the volume keeps it
        let far = Track {
            state: AircraftState::new([0.0, 900.0, 1060.0], [50.0, 0.0, 0.0]),
            turn_rad_s: 0.0,
        };
        assert!(predict(&path, &far, &plain.graded()).margin_m > 0.0);
    }

    /// The buffer covers a 3 degree error of a fast intruder's heading: 20 s ahead, a 120 m/s
    /// intruder 3 degrees off its reported track is 125 m from its projection, more than the
    /// configured 2 m/s growth (40 m); a slow one keeps the configured growth.
    #[test]
    fn a_fast_intruders_buffer_covers_its_heading_error() {
        let res = ResolutionConfig::default();
        let volume = small_uas();
        let req = Requirement::new(volume, Some(&res), (f64::INFINITY, 0.0));
        let off_track = |speed: f64, t: f64| speed * t * 3f64.to_radians().sin();
        let fast = req.for_speed(120.0).needed_m(20.0) - volume.horizontal_m;
        assert!(fast >= off_track(120.0, 20.0) - 0.5, "{fast}");
        let slow = req.for_speed(30.0).needed_m(20.0) - volume.horizontal_m;
        assert!(
            (slow - res.uncertainty_growth_m_s * 20.0).abs() < 1e-9,
            "{slow}"
        );
        // the cap still holds, and a requirement without a buffer gets none
        assert!(
            req.for_speed(120.0).needed_m(1000.0) <= volume.horizontal_m + res.uncertainty_cap_m
        );
        let bare = Requirement::new(volume, None, (f64::INFINITY, 0.0)).for_speed(120.0);
        assert_eq!(bare.needed_m(20.0), volume.horizontal_m);
        // a heading error of 0 leaves the configured growth alone; more than 45 degrees is
        // refused, by name
        let off = ResolutionConfig {
            heading_error_rad: 0.0,
            ..res.clone()
        };
        let plain = Requirement::new(volume, Some(&off), (f64::INFINITY, 0.0)).for_speed(120.0);
        assert!((plain.needed_m(20.0) - volume.horizontal_m - 40.0).abs() < 1e-9);
        let mut cfg = crate::dms::DmsConfig::default();
        cfg.resolution.heading_error_rad = 1.0;
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("resolution.heading_error_rad"), "{e}");
    }

    /// A turning intruder may roll out at any time, not only now or after a 90 degree turn: a
    /// point 60 s along the path of an intruder that turns at 3 deg/s for 10 s, then flies
    /// straight, is clear of its straight projection and of its projection turning for 30 s by
    /// more than 1.1 km, and is lost to the roll-out after 10 s.
    #[test]
    fn a_turning_intruder_is_checked_rolling_out_at_any_time() {
        let (v, w) = (50.0, 3f64.to_radians());
        let r = v / w;
        // the roll-out after 10 s, by the arc's geometry: heading 30 deg, then 50 s straight
        let th = w * 10.0;
        let (sx, sy) = (r * th.sin(), r * (1.0 - th.cos()));
        let p = Vec3::new(sx + v * 50.0 * th.cos(), sy + v * 50.0 * th.sin(), 1000.0);
        let path = vec![p; 38];
        let track = Track {
            state: AircraftState::new([0.0, 0.0, 1000.0], [v, 0.0, 0.0]),
            turn_rad_s: w,
        };
        let volume = Volume {
            horizontal_m: 600.0,
            vertical_m: 100.0,
        };
        let req = Requirement::new(volume, None, (f64::INFINITY, 0.0));
        // the two ends alone keep the volume (what the check was before)
        let ends = [(0.0, 0.0), (w, 30.0)]
            .map(|turn| predict_until(&path, &track.state, turn, &req, f64::NEG_INFINITY).margin_m);
        assert!(ends.iter().all(|&m| m > 500.0), "{ends:?}");
        let p = predict(&path, &track, &req);
        assert!(p.margin_m < -550.0, "{p:?}");
        let loss = p.loss_s.expect("lost");
        // it comes within 600 m of the point 12 s before it gets there
        assert!((45.0..=60.0).contains(&loss), "{loss}");
        assert!(!keeps(&path, &track, &req));
        // straight, the same point is clear
        let straight = Track {
            turn_rad_s: 0.0,
            ..track
        };
        assert!(keeps(&path, &straight, &req));
        // the margin with a cutoff: the full margin when it is above the cutoff, some value
        // below the cutoff when it is below (there the flight stops early)
        for (trk, cutoff) in [
            (track, -600.0),
            (track, 0.0),
            (straight, 0.0),
            (straight, 1e4),
        ] {
            let full = predict(&path, &trk, &req).margin_m;
            let cut = margin_below(&path, &trk, &req, cutoff);
            if full >= cutoff {
                assert_eq!(cut, full, "{cutoff}");
            } else {
                assert!(cut < cutoff && cut >= full, "{cut} {full} {cutoff}");
            }
        }
    }

    /// The vertical buffer: a head-on intruder 40 m below climbing at 2.5 m/s, 60 s away, is
    /// predicted 95 m above when it comes within the volume's radius and 110 m at the closest
    /// approach, outside the 76.2 m half-height; with its vertical rate uncertain (1 m/s, the
    /// default) that is not relied on. Level traffic 1000 ft apart stays clear of it (the
    /// cap, 75 m).
    #[test]
    fn a_vertical_separation_from_a_small_rate_is_not_relied_on() {
        let res = ResolutionConfig::default();
        let volume = small_uas();
        let own = |t: f64| Vec3::new(50.0 * t, 0.0, 1000.0);
        let path: Vec<Vec3> = (0..38).map(|k| own(k as f64 * VERIFY_STEP_S)).collect();
        let at = |dz: f64, vz: f64| Track {
            // head-on, meeting the ownship at 60 s
            state: AircraftState::new([6000.0, 0.0, 1000.0 + dz], [-50.0, 0.0, vz]),
            turn_rad_s: 0.0,
        };
        let bare = Requirement::new(volume, None, (f64::INFINITY, 0.0));
        let buffered = Requirement::new(volume, Some(&res), (f64::INFINITY, 0.0));
        let climbing = at(-40.0, 2.5);
        assert!(keeps(&path, &climbing, &bare));
        let p = predict(&path, &climbing, &buffered);
        assert!(p.loss_s.is_some_and(|t| (50.0..60.0).contains(&t)), "{p:?}");
        let level = at(1000.0 * crate::geometry::FT_M, 0.0);
        assert!(keeps(&path, &level, &buffered));
        // at most the cap: 76.2 + 75 m
        assert!((buffered.vertical_needed_m(1e6) - 151.2).abs() < 1e-9);
    }
}
