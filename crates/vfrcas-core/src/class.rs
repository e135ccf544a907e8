//! The aircraft's class as the traffic data tells it: the ADS-B emitter category (DO-260B,
//! the identification message's type code and category, "A3" in dump1090's JSON), MAVLink's
//! ADSB_EMITTER_TYPE (the same list, numbered) or a FLARM aircraft type. The class says how
//! slowly an aircraft can manoeuvre (the floor of its stall speed when it is the ownship), which
//! category of the rules of the air it has when nothing more precise is known, and whether it
//! is a vehicle on the ground.

use crate::traffic::Category;
use serde::{Deserialize, Serialize};

/// An aircraft's class: the ADS-B emitter categories (DO-260B §2.2.3.2.5.2, sets A to C) that
/// carry information, in MAVLink ADSB_EMITTER_TYPE's order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AircraftClass {
    /// A1: light, maximum take-off mass under 7,000 kg (15,500 lb).
    Light,
    /// A2: small, 7,000 to 34,000 kg.
    Small,
    /// A3: large, 34,000 to 136,000 kg.
    Large,
    /// A4: high-vortex large (the Boeing 757).
    HighVortexLarge,
    /// A5: heavy, over 136,000 kg.
    Heavy,
    /// A6: high performance (over 5 g and 400 kt).
    HighPerformance,
    /// A7: rotorcraft.
    Rotorcraft,
    /// B1: glider or sailplane.
    Glider,
    /// B2: lighter than air.
    LighterThanAir,
    /// B3: parachutist or skydiver.
    Parachutist,
    /// B4: ultralight, hang glider or paraglider.
    Ultralight,
    /// B6: unmanned aerial vehicle.
    Uav,
    /// B7: space or trans-atmospheric vehicle.
    Space,
    /// C1: surface vehicle, emergency.
    SurfaceEmergency,
    /// C2: surface vehicle, service.
    SurfaceService,
    /// C3 to C5: a point, cluster or line obstacle (tethered balloons included).
    Obstacle,
}

impl AircraftClass {
    /// Every class, in MAVLink's order.
    pub const ALL: [AircraftClass; 16] = [
        AircraftClass::Light,
        AircraftClass::Small,
        AircraftClass::Large,
        AircraftClass::HighVortexLarge,
        AircraftClass::Heavy,
        AircraftClass::HighPerformance,
        AircraftClass::Rotorcraft,
        AircraftClass::Glider,
        AircraftClass::LighterThanAir,
        AircraftClass::Parachutist,
        AircraftClass::Ultralight,
        AircraftClass::Uav,
        AircraftClass::Space,
        AircraftClass::SurfaceEmergency,
        AircraftClass::SurfaceService,
        AircraftClass::Obstacle,
    ];

    /// The name used in files and on the wire.
    pub fn name(self) -> &'static str {
        match self {
            AircraftClass::Light => "light",
            AircraftClass::Small => "small",
            AircraftClass::Large => "large",
            AircraftClass::HighVortexLarge => "high_vortex_large",
            AircraftClass::Heavy => "heavy",
            AircraftClass::HighPerformance => "high_performance",
            AircraftClass::Rotorcraft => "rotorcraft",
            AircraftClass::Glider => "glider",
            AircraftClass::LighterThanAir => "lighter_than_air",
            AircraftClass::Parachutist => "parachutist",
            AircraftClass::Ultralight => "ultralight",
            AircraftClass::Uav => "uav",
            AircraftClass::Space => "space",
            AircraftClass::SurfaceEmergency => "surface_emergency",
            AircraftClass::SurfaceService => "surface_service",
            AircraftClass::Obstacle => "obstacle",
        }
    }

    /// The class of an ADS-B emitter category as dump1090, readsb and tar1090 write it (`A1`
    /// .. `A7`, `B1` .. `B7`, `C1` .. `C7`, any case): the set letter and the category
    /// number. `A0`, `B0` and `C0` (no information), the reserved `B5`, `C6`, `C7` and set `D`
    /// give `None`, as does anything else.
    pub fn from_emitter_code(code: &str) -> Option<Self> {
        let [set, n] = code.trim().as_bytes() else {
            return None;
        };
        let n = n.checked_sub(b'0').filter(|n| *n <= 7)?;
        Self::from_set(set.to_ascii_uppercase(), n)
    }

    /// The class of an ADS-B identification message (type code 1-4, DF17/DF18): type code 4 is
    /// set A, 3 set B, 2 set C and 1 set D (reserved), with the message's 3-bit category
    /// (ME bits 6-8). Set C follows DO-260B as dump1090 and MAVLink do (C2 a service vehicle,
    /// C3 to C5 obstacles); pyModeS reads C3 as the service vehicle and rs1090 C2 as an
    /// obstacle, so a C2 or C3 is on the ground, or an obstacle, by either reading.
    pub fn from_identification(type_code: u8, category: u8) -> Option<Self> {
        let set = match type_code {
            4 => b'A',
            3 => b'B',
            2 => b'C',
            _ => return None,
        };
        Self::from_set(set, category)
    }

    /// Set `set`'s category `n` through the MAVLink number of the same list: set A from 1,
    /// set B from 9, set C from 17 (its three obstacles share 19).
    fn from_set(set: u8, n: u8) -> Option<Self> {
        let emitter_type = match (set, n) {
            (b'A', 1..=7) => n,
            (b'B', 1..=4 | 6 | 7) => 8 + n,
            (b'C', 1 | 2) => 16 + n,
            (b'C', 3..=5) => 19,
            _ => return None,
        };
        Self::from_mavlink(emitter_type)
    }

    /// The class of a MAVLink ADSB_EMITTER_TYPE: 1-7 set A, 9-12 and 14-15 set B, 17-19
    /// set C; 0 (no information), the unassigned 8, 13 and 16, and values past the list give
    /// `None`.
    pub fn from_mavlink(emitter_type: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.mavlink() == emitter_type)
    }

    /// The MAVLink ADSB_EMITTER_TYPE of this class (the inverse of [`Self::from_mavlink`]).
    pub fn mavlink(self) -> u8 {
        use AircraftClass::*;
        match self {
            Light => 1,
            Small => 2,
            Large => 3,
            HighVortexLarge => 4,
            Heavy => 5,
            HighPerformance => 6,
            Rotorcraft => 7,
            Glider => 9,
            LighterThanAir => 10,
            Parachutist => 11,
            Ultralight => 12,
            Uav => 14,
            Space => 15,
            SurfaceEmergency => 17,
            SurfaceService => 18,
            Obstacle => 19,
        }
    }

    /// The class of OpenSky's state-vector `category` (its REST API's extended states):
    /// 2-8 set A, 9-12 and 14-15 set B, 16-20 set C; 0 and 1 (no information) and 13
    /// (reserved) give `None`, as does anything past 20.
    pub fn from_opensky(category: u8) -> Option<Self> {
        match category {
            2..=8 => Self::from_mavlink(category - 1),
            9..=12 | 14 | 15 => Self::from_mavlink(category),
            16 | 17 => Self::from_mavlink(category + 1),
            18..=20 => Some(AircraftClass::Obstacle),
            _ => None,
        }
    }

    /// The category for the rules of the air when nothing more precise is known (an aircraft
    /// type can say `towing`): a glider is a glider, lighter than air a balloon (everyone gives
    /// way to it, as to the free balloon it most often is), the powered classes (light to
    /// rotorcraft, ultralight) powered; parachutists, UAVs, space vehicles, surface vehicles and
    /// obstacles give `None` (the track table treats an unknown category as powered).
    pub fn category(self) -> Option<Category> {
        use AircraftClass::*;
        match self {
            Light | Small | Large | HighVortexLarge | Heavy | HighPerformance | Rotorcraft
            | Ultralight => Some(Category::Powered),
            Glider => Some(Category::Glider),
            LighterThanAir => Some(Category::Balloon),
            Parachutist | Uav | Space | SurfaceEmergency | SurfaceService | Obstacle => None,
        }
    }

    /// The lowest speed at which an aircraft of this class flies a coordinated turn, m/s: the
    /// floor of the ownship's level stall speed when its class comes from the data. Each is
    /// about the lowest clean stall speed of the class's common aircraft, so that no aircraft
    /// of the class is planned a tighter turn than it can fly:
    /// - light, 20 (39 kt: light-sport aircraft stall at 45 kt or less, a Cessna 172 at 48);
    /// - small, 40 (78 kt: turboprop twins and business jets, 80-110 kt);
    /// - large and high-vortex large, 60 (117 kt: an A320 or a 737 clean at a light weight);
    /// - heavy, 65 (126 kt);
    /// - high performance, 50 (97 kt: jet trainers);
    /// - glider, 18 (33-40 kt, more with water ballast).
    ///
    /// Rotorcraft hover, lighter-than-air aircraft manoeuvre at walking pace or not at all,
    /// ultralights include paragliders at 7-10 m/s, and a UAV can be anything: no floor (0),
    /// the configured stall speed stands; the rest do not fly turns (0).
    pub fn min_manoeuvring_speed_m_s(self) -> f64 {
        use AircraftClass::*;
        match self {
            Light => 20.0,
            Small => 40.0,
            Large | HighVortexLarge => 60.0,
            Heavy => 65.0,
            HighPerformance => 50.0,
            Glider => 18.0,
            Rotorcraft | LighterThanAir | Parachutist | Ultralight | Uav | Space
            | SurfaceEmergency | SurfaceService | Obstacle => 0.0,
        }
    }

    /// A vehicle on the airport's surface (C1, C2): always on the ground, never traffic.
    pub fn is_surface_vehicle(self) -> bool {
        matches!(
            self,
            AircraftClass::SurfaceEmergency | AircraftClass::SurfaceService
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The identification messages' type code and category as the two decoding oracles read
    /// them (pyModeS 3.6.1 `decode(...)["wake_vortex"]`, rs1090 0.7.0 `decode(...)
    /// ["wake_vortex"]`, of frames `8D4840D6` + TC/CA + `TEST1234`), where they agree.
    #[test]
    fn identification_sets_and_categories_as_the_oracles_read_them() {
        let cases = [
            (4, 0, None),                       // "No category information" / "n/a"
            (4, 1, Some(AircraftClass::Light)), // "Light" / "<7000kg"
            (4, 2, Some(AircraftClass::Small)), // "Medium 1" / "<34,000kg"
            (4, 3, Some(AircraftClass::Large)), // "Medium 2" / "<136,000kg"
            (4, 4, Some(AircraftClass::HighVortexLarge)),
            (4, 5, Some(AircraftClass::Heavy)),
            (4, 6, Some(AircraftClass::HighPerformance)),
            (4, 7, Some(AircraftClass::Rotorcraft)),
            (3, 0, None),
            (3, 1, Some(AircraftClass::Glider)),
            (3, 2, Some(AircraftClass::LighterThanAir)),
            (3, 3, Some(AircraftClass::Parachutist)),
            (3, 4, Some(AircraftClass::Ultralight)),
            (3, 5, None), // "Reserved" in both
            (3, 6, Some(AircraftClass::Uav)),
            (3, 7, Some(AircraftClass::Space)),
            (2, 0, None),
            (2, 1, Some(AircraftClass::SurfaceEmergency)),
            (2, 4, Some(AircraftClass::Obstacle)), // "Ground obstacle" / "Obstruction"
            (2, 5, Some(AircraftClass::Obstacle)),
            (1, 3, None), // set D: "Reserved" in rs1090, no information in pyModeS
            (5, 1, None), // not an identification message
        ];
        for (tc, ca, want) in cases {
            assert_eq!(
                AircraftClass::from_identification(tc, ca),
                want,
                "TC {tc} CA {ca}"
            );
        }
        // C6 and C7 are reserved in DO-260B (the oracles call them obstacles)
        assert_eq!(AircraftClass::from_identification(2, 6), None);
    }

    #[test]
    fn every_code_maps_back_and_forth() {
        for c in AircraftClass::ALL {
            assert_eq!(AircraftClass::from_mavlink(c.mavlink()), Some(c), "{c:?}");
        }
        for (code, want) in [
            ("A1", Some(AircraftClass::Light)),
            ("a5", Some(AircraftClass::Heavy)),
            (" B1 ", Some(AircraftClass::Glider)),
            ("B6", Some(AircraftClass::Uav)),
            ("C1", Some(AircraftClass::SurfaceEmergency)),
            ("C2", Some(AircraftClass::SurfaceService)),
            ("C3", Some(AircraftClass::Obstacle)),
            ("A0", None),
            ("B5", None),
            ("C6", None),
            ("D1", None),
            ("A8", None),
            ("A", None),
            ("A12", None),
            ("", None),
        ] {
            assert_eq!(AircraftClass::from_emitter_code(code), want, "{code:?}");
        }
        for n in [0, 8, 13, 16, 20, 255] {
            assert_eq!(AircraftClass::from_mavlink(n), None, "{n}");
        }
        let names: std::collections::HashSet<_> =
            AircraftClass::ALL.iter().map(|c| c.name()).collect();
        assert_eq!(names.len(), AircraftClass::ALL.len());
    }

    /// OpenSky's numbering (its REST API documentation): 0 no information, 1 no ADS-B
    /// category information, 2 light ... 8 rotorcraft, 9 glider ... 12 ultralight, 13
    /// reserved, 14 UAV, 15 space, 16 emergency and 17 service surface vehicles, 18-20 point,
    /// cluster and line obstacles.
    #[test]
    fn opensky_categories() {
        use AircraftClass::*;
        let want = [
            None,
            None,
            Some(Light),
            Some(Small),
            Some(Large),
            Some(HighVortexLarge),
            Some(Heavy),
            Some(HighPerformance),
            Some(Rotorcraft),
            Some(Glider),
            Some(LighterThanAir),
            Some(Parachutist),
            Some(Ultralight),
            None,
            Some(Uav),
            Some(Space),
            Some(SurfaceEmergency),
            Some(SurfaceService),
            Some(Obstacle),
            Some(Obstacle),
            Some(Obstacle),
            None,
        ];
        for (n, w) in want.into_iter().enumerate() {
            assert_eq!(AircraftClass::from_opensky(n as u8), w, "{n}");
        }
    }

    #[test]
    fn surface_vehicles_and_categories() {
        let surface: Vec<_> = AircraftClass::ALL
            .into_iter()
            .filter(|c| c.is_surface_vehicle())
            .collect();
        assert_eq!(
            surface,
            [
                AircraftClass::SurfaceEmergency,
                AircraftClass::SurfaceService
            ]
        );
        assert_eq!(AircraftClass::Glider.category(), Some(Category::Glider));
        assert_eq!(
            AircraftClass::LighterThanAir.category(),
            Some(Category::Balloon)
        );
        assert_eq!(AircraftClass::Heavy.category(), Some(Category::Powered));
        assert_eq!(AircraftClass::Uav.category(), None);
        // the floors rise with the size of the powered fixed-wing classes
        let f = |c: AircraftClass| c.min_manoeuvring_speed_m_s();
        use AircraftClass::*;
        assert!(f(Light) < f(Small) && f(Small) < f(Large) && f(Large) < f(Heavy));
        assert_eq!(f(Glider), Category::Glider.min_manoeuvring_speed_m_s());
    }
}
