//! Aircraft states, intruder categories, straight-line projection and the closest point of
//! approach (CPA).

use crate::geometry::{heading_of, right_unit, wrap_pi, Vec3};
use serde::{Deserialize, Serialize};

/// Position and velocity of one aircraft in the local frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AircraftState {
    /// Position, m.
    pub pos_m: Vec3,
    /// Velocity, m/s.
    pub vel_m_s: Vec3,
}

impl AircraftState {
    /// A state from position and velocity arrays.
    pub const fn new(pos_m: [f64; 3], vel_m_s: [f64; 3]) -> Self {
        Self {
            pos_m: Vec3::from_array(pos_m),
            vel_m_s: Vec3::from_array(vel_m_s),
        }
    }

    /// Horizontal (ground) speed, m/s.
    pub fn ground_speed_m_s(&self) -> f64 {
        self.vel_m_s.horizontal_norm()
    }

    /// Track angle, rad in `[0, 2 pi)`.
    pub fn heading_rad(&self) -> f64 {
        heading_of(self.vel_m_s)
    }

    /// Position after `dt_s` of straight flight at the present velocity.
    pub fn projected_m(&self, dt_s: f64) -> Vec3 {
        self.pos_m + self.vel_m_s * dt_s
    }

    /// The left-right mirror image of this state (`y -> -y`).
    pub fn mirror_y(&self) -> Self {
        Self {
            pos_m: self.pos_m.mirror_y(),
            vel_m_s: self.vel_m_s.mirror_y(),
        }
    }
}

/// Aircraft category, for the right of way (SERA.3210, 14 CFR 91.113(d)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Category {
    /// Power-driven heavier-than-air aircraft (the default).
    #[default]
    Powered,
    /// Sailplane.
    Glider,
    /// Free balloon.
    Balloon,
    /// Airship.
    Airship,
    /// An aircraft seen to be towing other aircraft or objects.
    Towing,
}

impl Category {
    /// Every category, in the order of its name list.
    pub const ALL: [Category; 5] = [
        Category::Powered,
        Category::Glider,
        Category::Balloon,
        Category::Airship,
        Category::Towing,
    ];

    /// The name used in files and on the wire.
    pub fn name(self) -> &'static str {
        match self {
            Category::Powered => "powered",
            Category::Glider => "glider",
            Category::Balloon => "balloon",
            Category::Airship => "airship",
            Category::Towing => "towing",
        }
    }

    /// Parses a category name.
    pub fn from_name(name: &str) -> Option<Category> {
        Category::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Right-of-way rank: an aircraft gives way to one of higher rank when converging.
    /// SERA.3210(c)(3): power-driven aircraft give way to airships, sailplanes and balloons,
    /// airships to sailplanes and balloons, sailplanes to balloons, and power-driven aircraft
    /// to aircraft towing. Towing and airships share a rank (the rules do not order them).
    pub fn right_of_way_rank(self) -> u8 {
        match self {
            Category::Powered => 0,
            Category::Airship | Category::Towing => 1,
            Category::Glider => 2,
            Category::Balloon => 3,
        }
    }

    /// The lowest speed at which an aircraft of this category flies a coordinated turn, m/s:
    /// the floor of the ownship's level stall speed when the data gives its category but no
    /// class ([`crate::class::AircraftClass::min_manoeuvring_speed_m_s`] when it does), and for
    /// `towing` in any case. A glider stalls at 33-40 kt (17-20 m/s, more with water ballast): 18;
    /// a tug towing a glider flies the tow at 55-65 kt and its stall with the glider behind it
    /// is about 45 kt: 23. Powered aircraft span a 12 m/s UAV to an airliner, and airships and
    /// balloons manoeuvre at walking pace or not at all: no floor (0), the configured stall
    /// speed stands.
    pub fn min_manoeuvring_speed_m_s(self) -> f64 {
        match self {
            Category::Glider => 18.0,
            Category::Towing => 23.0,
            Category::Powered | Category::Airship | Category::Balloon => 0.0,
        }
    }
}

/// One intruder as the decision-making system sees it.
#[derive(Debug, PartialEq)]
pub struct Intruder {
    /// Identifier (ICAO address, call sign, simulator name).
    pub id: String,
    /// Its state.
    pub state: AircraftState,
    /// Its category.
    pub category: Category,
}

impl Clone for Intruder {
    fn clone(&self) -> Self {
        Intruder {
            id: self.id.clone(),
            state: self.state,
            category: self.category,
        }
    }

    /// Reuses the id's buffer: the decision cycle copies its input into buffers it keeps, and
    /// the derived `clone_from` allocated a new id (and freed the old) for every intruder
    /// every cycle.
    fn clone_from(&mut self, source: &Self) {
        self.id.clone_from(&source.id);
        self.state = source.state;
        self.category = source.category;
    }
}

/// The geometry of one intruder relative to the ownship, from which every layer works.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Relative {
    /// Intruder position minus ownship position, m.
    pub dp_m: Vec3,
    /// Intruder velocity minus ownship velocity, m/s.
    pub dv_m_s: Vec3,
    /// Slant range, m.
    pub range_m: f64,
    /// Horizontal range, m.
    pub horizontal_range_m: f64,
    /// Intruder altitude minus ownship altitude, m.
    pub relative_altitude_m: f64,
    /// Closure rate `-d(range)/dt`, m/s: positive while closing. The paper's `V_r` is the range
    /// rate, `d(R_a)/dt`, the negative of this.
    pub closure_rate_m_s: f64,
    /// True bearing of the intruder from the ownship, rad in `[0, 2 pi)`.
    pub bearing_rad: f64,
    /// Bearing relative to the ownship's track, rad in `(-pi, pi]`, positive to the right.
    pub relative_bearing_rad: f64,
    /// Rate of change of the true bearing, rad/s, positive when it moves clockwise.
    pub bearing_rate_rad_s: f64,
    /// Time to the horizontal closest point of approach, s (0 when it is past or undefined).
    pub t_cpa_s: f64,
    /// Horizontal miss distance at the CPA, m.
    pub hmd_m: f64,
    /// Relative altitude at the CPA, m (signed, intruder above is positive).
    pub dz_cpa_m: f64,
    /// Where the intruder will be relative to the ownship's present track at the CPA, m:
    /// positive to the right of it.
    pub lateral_cpa_m: f64,
}

impl Relative {
    /// Computes the relative geometry. Identical positions give a zero range, a closure rate
    /// equal to the relative speed and a bearing straight ahead, so nothing downstream divides
    /// by zero.
    pub fn new(own: &AircraftState, intruder: &AircraftState) -> Relative {
        let dp = intruder.pos_m - own.pos_m;
        let dv = intruder.vel_m_s - own.vel_m_s;
        let range = dp.norm();
        let h2 = dp.x * dp.x + dp.y * dp.y;
        let horizontal = h2.sqrt();
        let closure = if range > 1e-9 {
            -dp.dot(dv) / range
        } else {
            dv.norm()
        };
        let own_heading = own.heading_rad();
        let (bearing, bearing_rate) = if horizontal > 1e-9 {
            (heading_of(dp), (dp.x * dv.y - dp.y * dv.x) / h2)
        } else {
            (own_heading, 0.0)
        };
        let dv2 = dv.x * dv.x + dv.y * dv.y;
        let t_cpa = if dv2 > 1e-12 {
            (-(dp.x * dv.x + dp.y * dv.y) / dv2).max(0.0)
        } else {
            0.0
        };
        let cpa = dp + dv * t_cpa;
        let lateral = (intruder.projected_m(t_cpa) - own.pos_m).dot(right_unit(own_heading));
        Relative {
            dp_m: dp,
            dv_m_s: dv,
            range_m: range,
            horizontal_range_m: horizontal,
            relative_altitude_m: dp.z,
            closure_rate_m_s: closure,
            bearing_rad: bearing,
            relative_bearing_rad: if horizontal > 1e-9 {
                wrap_pi(bearing - own_heading)
            } else {
                0.0
            },
            bearing_rate_rad_s: bearing_rate,
            t_cpa_s: t_cpa,
            hmd_m: cpa.horizontal_norm(),
            dz_cpa_m: cpa.z,
            lateral_cpa_m: lateral,
        }
    }

    /// Time to collision `T_c = R_a / V_r` (Section 4.1), s; `None` unless closing.
    pub fn time_to_collision_s(&self) -> Option<f64> {
        (self.closure_rate_m_s > 1e-9).then(|| self.range_m / self.closure_rate_m_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_intruder_copied_over_another_keeps_its_id_buffer() {
        let at = |id: &str, x: f64, category| Intruder {
            id: id.into(),
            state: AircraftState::new([x, 0.0, 0.0], [0.0, 50.0, 0.0]),
            category,
        };
        let mut kept = at("N12345", 0.0, Category::Powered);
        let buffer = kept.id.as_ptr();
        let other = at("D-KXYZ", 900.0, Category::Glider);
        kept.clone_from(&other);
        assert_eq!(kept, other);
        assert_eq!(kept.id.as_ptr(), buffer);
        assert_eq!(other.clone(), other);
    }

    #[test]
    fn head_on_geometry() {
        let own = AircraftState::new([0.0, 0.0, 1000.0], [50.0, 0.0, 0.0]);
        let int = AircraftState::new([3000.0, 0.0, 1000.0], [-50.0, 0.0, 0.0]);
        let r = Relative::new(&own, &int);
        assert_eq!(r.range_m, 3000.0);
        assert_eq!(r.closure_rate_m_s, 100.0);
        assert_eq!(r.time_to_collision_s(), Some(30.0));
        assert_eq!(r.t_cpa_s, 30.0);
        assert_eq!(r.hmd_m, 0.0);
        assert_eq!(r.relative_bearing_rad, 0.0);
    }

    // X-Val: Section 6.1 — an equilateral collision triangle of side 1500 m: T_c = 20 s.
    #[test]
    fn section_6_1_time_to_collision() {
        let own = AircraftState::new([0.0, 0.0, 0.0], [75.0, 0.0, 0.0]);
        let h = -std::f64::consts::PI / 3.0;
        let int = AircraftState::new(
            [750.0, 1500.0 * (std::f64::consts::PI / 3.0).sin(), 0.0],
            [75.0 * h.cos(), 75.0 * h.sin(), 0.0],
        );
        let r = Relative::new(&own, &int);
        assert!((r.time_to_collision_s().unwrap() - 20.0).abs() < 1e-9);
        assert!(r.hmd_m < 1e-6 && r.bearing_rate_rad_s.abs() < 1e-12);
        assert!((r.relative_bearing_rad - std::f64::consts::PI / 3.0).abs() < 1e-12);
    }

    #[test]
    fn identical_positions_are_finite() {
        let s = AircraftState::new([5.0, 5.0, 5.0], [10.0, 0.0, 0.0]);
        let r = Relative::new(&s, &s);
        assert_eq!(r.range_m, 0.0);
        assert!(r.closure_rate_m_s.is_finite() && r.bearing_rate_rad_s.is_finite());
        assert_eq!(r.time_to_collision_s(), None);
    }

    #[test]
    fn categories_round_trip() {
        for c in Category::ALL {
            assert_eq!(Category::from_name(c.name()), Some(c));
        }
        assert!(Category::Glider.right_of_way_rank() > Category::Powered.right_of_way_rank());
        assert_eq!(Category::from_name("zeppelin"), None);
    }
}
