//! An independent judge of the rules of the air, written for the evaluation from the rules
//! themselves (SERA.3210, ICAO Annex 2 3.2.2) and not from the DMS's assessment, so that a
//! misclassification by the DMS counts against it.
//!
//! From the two aircraft's states when the ownship's first advisory is given:
//!
//! - `b_own`: the intruder's bearing from the ownship's heading, `b_int`: the ownship's
//!   bearing from the intruder's heading, both in (-180, 180] degrees, positive to the right;
//!   `d_psi`: the intruder's heading less the ownship's, in (-180, 180].
//! - **Overtaking** (SERA.3210 (c)(3)): the ownship is behind the intruder's beam by more than
//!   [`OVERTAKE_SECTOR_DEG`] (`|b_int| > 110`: it could see neither of the intruder's side
//!   lights), on a course within 70 degrees of the intruder's, and closing. The ownship gives
//!   way and turns right.
//! - **Overtaken**: the same with the roles exchanged; the ownship stands on.
//! - **Head-on** (SERA.3210 (c)(1)): courses within [`HEAD_ON_DEG`] of reciprocal and each in
//!   the other's forward sector within the same angle; both turn right.
//! - **Converging** (SERA.3210 (c)(2)): the two tracks cross ahead of both aircraft (each
//!   reaches the crossing point in the future) and neither of the above holds. The aircraft
//!   that has the other on its right gives way; the other stands on. By category (SERA.3210
//!   (c)(2)(i)-(iv)) a powered aircraft gives way to an airship, a glider, a balloon or an
//!   aircraft towing, an airship to a glider or a balloon, and a glider to a balloon, whatever
//!   the side. (The rules do not rank an aircraft towing against an airship or a glider; here it
//!   ranks with the airship.)
//! - **Diverging / passing**: anything else (no duty).
//!
//! What the first advisory should be: a give-way or head-on ownship turns right; a stand-on
//! ownship holds (or gives no advisory) until the DMS's last resort.

use vfrcas_core::traffic::{AircraftState, Category};

/// Half-width of the head-on sector, degrees: reciprocal courses within it, each aircraft
/// within it of the other's nose.
pub const HEAD_ON_DEG: f64 = 20.0;
/// Bearing from an aircraft's nose beyond which another is in its rear sector (SERA.3210: the
/// side lights cover 110 degrees each side of the nose), degrees.
pub const OVERTAKE_SECTOR_DEG: f64 = 110.0;
/// The largest course difference of an overtaking (less than 70 degrees with the plane of
/// symmetry of the aircraft overtaken), degrees.
pub const OVERTAKE_COURSE_DEG: f64 = 70.0;

/// The encounter by the rules, from the ownship's side.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Judged {
    /// Both give way to the right.
    HeadOn,
    /// The ownship gives way: it has the intruder on its right, or it gives way by category.
    GiveWay,
    /// The ownship stands on: it has the intruder on its left, or it has right of way by
    /// category.
    StandOn,
    /// The ownship overtakes: it gives way to the right.
    Overtaking,
    /// The ownship is overtaken: it stands on.
    Overtaken,
    /// No duty: the tracks do not cross ahead and neither overtakes.
    NoDuty,
}

impl Judged {
    /// Every verdict, in the order of [`Judged::name`]'s names.
    pub const ALL: [Judged; 6] = [
        Judged::HeadOn,
        Judged::GiveWay,
        Judged::StandOn,
        Judged::Overtaking,
        Judged::Overtaken,
        Judged::NoDuty,
    ];

    /// Its name: `head_on`, `give_way`, `stand_on`, `overtaking`, `overtaken`, `no_duty`.
    pub fn name(self) -> &'static str {
        match self {
            Judged::HeadOn => "head_on",
            Judged::GiveWay => "give_way",
            Judged::StandOn => "stand_on",
            Judged::Overtaking => "overtaking",
            Judged::Overtaken => "overtaken",
            Judged::NoDuty => "no_duty",
        }
    }

    /// The ownship must give way (turn right, pass behind).
    pub fn gives_way(self) -> bool {
        matches!(self, Judged::HeadOn | Judged::GiveWay | Judged::Overtaking)
    }

    /// The ownship must hold its course and speed.
    pub fn stands_on(self) -> bool {
        matches!(self, Judged::StandOn | Judged::Overtaken)
    }
}

/// `(-180, 180]`.
fn wrap_deg(a: f64) -> f64 {
    let r = a.rem_euclid(360.0);
    if r > 180.0 {
        r - 360.0
    } else {
        r
    }
}

fn heading_deg(s: &AircraftState) -> f64 {
    s.vel_m_s.y.atan2(s.vel_m_s.x).to_degrees()
}

/// Bearing of `to` from `from`'s heading, degrees in (-180, 180], positive to the right.
fn relative_bearing_deg(from: &AircraftState, to: &AircraftState) -> f64 {
    let d = to.pos_m - from.pos_m;
    wrap_deg(d.y.atan2(d.x).to_degrees() - heading_deg(from))
}

/// Right of way by category alone (SERA.3210 (c)(2)): `Some(true)` when the ownship must give
/// way to the intruder's category, `Some(false)` when the intruder must give way to it, `None`
/// when the categories rank equal. Deliberately not `Category::right_of_way_rank`, the DMS's
/// own table: the judge is written from the rules so that an error in the DMS's ranking would
/// count against it instead of agreeing with it.
fn by_category(own: Category, intruder: Category) -> Option<bool> {
    fn rank(c: Category) -> u8 {
        // lower gives way to higher
        match c {
            Category::Powered => 0,
            Category::Towing => 1,
            Category::Airship => 1,
            Category::Glider => 2,
            Category::Balloon => 3,
        }
    }
    match rank(own).cmp(&rank(intruder)) {
        std::cmp::Ordering::Less => Some(true),
        std::cmp::Ordering::Greater => Some(false),
        std::cmp::Ordering::Equal => None,
    }
}

/// True when the two straight tracks cross ahead of both aircraft: the lines through their
/// positions along their velocities meet at a point each reaches in the future.
fn tracks_cross_ahead(own: &AircraftState, intruder: &AircraftState) -> bool {
    let (p, u) = (own.pos_m, own.vel_m_s);
    let (q, v) = (intruder.pos_m, intruder.vel_m_s);
    // p + s u = q + t v (horizontal), solve for s, t
    let den = u.x * v.y - u.y * v.x;
    if den.abs() < 1e-9 * (u.x.hypot(u.y) * v.x.hypot(v.y)).max(1e-12) {
        return false; // parallel tracks never cross
    }
    let (dx, dy) = (q.x - p.x, q.y - p.y);
    let s = (dx * v.y - dy * v.x) / den;
    let t = (dx * u.y - dy * u.x) / den;
    s > 0.0 && t > 0.0
}

/// True when the two aircraft are closing (the range is decreasing).
fn closing(own: &AircraftState, intruder: &AircraftState) -> bool {
    let d = intruder.pos_m - own.pos_m;
    let w = intruder.vel_m_s - own.vel_m_s;
    d.x * w.x + d.y * w.y < 0.0
}

/// The encounter by the rules of the air, from the ownship's side (see the module's rules).
pub fn judge(
    own: &AircraftState,
    own_category: Category,
    intruder: &AircraftState,
    intruder_category: Category,
) -> Judged {
    let b_own = relative_bearing_deg(own, intruder);
    let b_int = relative_bearing_deg(intruder, own);
    let d_psi = wrap_deg(heading_deg(intruder) - heading_deg(own));
    let closing = closing(own, intruder);
    if closing
        && b_int.abs() > OVERTAKE_SECTOR_DEG
        && d_psi.abs() < OVERTAKE_COURSE_DEG
        && b_own.abs() < OVERTAKE_SECTOR_DEG
    {
        return Judged::Overtaking;
    }
    if closing
        && b_own.abs() > OVERTAKE_SECTOR_DEG
        && d_psi.abs() < OVERTAKE_COURSE_DEG
        && b_int.abs() < OVERTAKE_SECTOR_DEG
    {
        return Judged::Overtaken;
    }
    let category = by_category(own_category, intruder_category);
    if closing
        && (180.0 - d_psi.abs()) < HEAD_ON_DEG
        && b_own.abs() < HEAD_ON_DEG
        && b_int.abs() < HEAD_ON_DEG
    {
        return match category {
            Some(true) => Judged::GiveWay,
            Some(false) => Judged::StandOn,
            None => Judged::HeadOn,
        };
    }
    if !closing || !tracks_cross_ahead(own, intruder) {
        return Judged::NoDuty;
    }
    match category {
        Some(true) => Judged::GiveWay,
        Some(false) => Judged::StandOn,
        None if b_own > 0.0 => Judged::GiveWay,
        None => Judged::StandOn,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An aircraft at `(north, east)` km flying `heading_deg` at `speed` m/s.
    fn at(north_km: f64, east_km: f64, heading_deg: f64, speed: f64) -> AircraftState {
        let h = heading_deg.to_radians();
        AircraftState::new(
            [north_km * 1000.0, east_km * 1000.0, 1000.0],
            [speed * h.cos(), speed * h.sin(), 0.0],
        )
    }

    const P: Category = Category::Powered;

    #[test]
    fn the_encounters_of_sera_3210() {
        let own = at(0.0, 0.0, 0.0, 50.0);
        // head-on: reciprocal, nose to nose
        assert_eq!(
            judge(&own, P, &at(3.0, 0.1, 180.0, 50.0), P),
            Judged::HeadOn
        );
        // converging from the right (crossing ahead): give way
        assert_eq!(
            judge(&own, P, &at(2.0, 2.0, 270.0, 50.0), P),
            Judged::GiveWay
        );
        // converging from the left: stand on
        assert_eq!(
            judge(&own, P, &at(2.0, -2.0, 90.0, 50.0), P),
            Judged::StandOn
        );
        // overtaking a slower aircraft ahead on the same course
        assert_eq!(
            judge(&own, P, &at(1.0, 0.05, 5.0, 25.0), P),
            Judged::Overtaking
        );
        // overtaken by a faster one from behind
        assert_eq!(
            judge(&own, P, &at(-1.0, -0.05, 355.0, 80.0), P),
            Judged::Overtaken
        );
    }

    #[test]
    fn reciprocal_traffic_passing_abeam_is_no_duty() {
        // 50 degrees off the nose, flying the reciprocal: it passes 1.1 km to the right and the
        // tracks never cross (parallel).
        let own = at(0.0, 0.0, 0.0, 50.0);
        let b = 50f64.to_radians();
        let int = at(1.5 * b.cos(), 1.5 * b.sin(), 180.0, 50.0);
        assert_eq!(judge(&own, P, &int, P), Judged::NoDuty);
        // diverging traffic on the right
        assert_eq!(judge(&own, P, &at(1.0, 1.0, 90.0, 50.0), P), Judged::NoDuty);
    }

    #[test]
    fn categories_come_before_sides() {
        let own = at(0.0, 0.0, 0.0, 50.0);
        let from_left = at(2.0, -2.0, 90.0, 30.0);
        let from_right = at(2.0, 2.0, 270.0, 30.0);
        // a powered ownship gives way to a glider on its left
        assert_eq!(
            judge(&own, P, &from_left, Category::Glider),
            Judged::GiveWay
        );
        // a glider ownship stands on against powered traffic on its right
        assert_eq!(
            judge(&own, Category::Glider, &from_right, P),
            Judged::StandOn
        );
        // a balloon head-on: the powered ownship gives way
        assert_eq!(
            judge(&own, P, &at(3.0, 0.0, 180.0, 5.0), Category::Balloon),
            Judged::GiveWay
        );
    }

    #[test]
    fn duties_are_mirror_images() {
        // whatever the geometry, two powered aircraft never both stand on in a crossing, and a
        // head-on is head-on from both sides
        let mut both_stand = 0;
        for k in 0..360 {
            let h = k as f64;
            for &(n, e) in &[(2.0, 1.0), (1.0, -2.0), (3.0, 0.2), (-1.0, 0.3), (0.5, 2.5)] {
                let own = at(0.0, 0.0, 0.0, 50.0);
                let int = at(n, e, h, 40.0);
                let (a, b) = (judge(&own, P, &int, P), judge(&int, P, &own, P));
                if a == Judged::HeadOn {
                    assert_eq!(b, Judged::HeadOn, "{n} {e} {h}");
                }
                if a == Judged::Overtaking {
                    assert_eq!(b, Judged::Overtaken, "{n} {e} {h}");
                }
                if a == Judged::GiveWay {
                    assert!(b == Judged::StandOn, "{n} {e} {h}: {b:?}");
                }
                both_stand += usize::from(a.stands_on() && b.stands_on());
            }
        }
        assert_eq!(both_stand, 0);
    }
}
