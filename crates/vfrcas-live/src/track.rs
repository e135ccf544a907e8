//! The track table of a live or recorded traffic picture: the latest news of each aircraft,
//! put together from the pieces that feeds send (position, velocity, identity), aged, bounded,
//! and turned into the DMS's intruders in the local frame about the ownship.
//!
//! Rules, all counted in [`TrackStats`]:
//! - an update older than the track's last one is out of order and dropped; an update equal to
//!   the last one at the same time is a duplicate and dropped;
//! - a track whose position or velocity is older than `stale_after_s` is not given to the DMS
//!   (no advisory from a stale track), and [`TrackTable::expire`] removes tracks not heard for
//!   that long;
//! - the table holds at most `max_tracks` tracks (and the ownship's); when it is full a new
//!   aircraft is refused (the tracks already held are kept, so a flood of made-up addresses
//!   cannot push out the traffic that is really there);
//! - the ownship's own ICAO address never becomes an intruder;
//! - an aircraft that has never reported a vertical rate is taken as level;
//! - a position repeated exactly while the aircraft moves is old news (OpenSky state vectors
//!   and some receivers re-send the last position with a new time): it does not refresh the
//!   position's time, so the track is dead-reckoned from when the position was really heard
//!   and goes stale if nothing new comes;
//! - a position or altitude that jumps farther than the aircraft could have flown since the
//!   last one (700 m/s horizontally, 150 m/s vertically, plus 500 m / 100 m of slack) is a
//!   glitch and held back; it is used only if the next report confirms it.

use std::collections::HashMap;

use crate::geodesy::Geodetic;
use vfrcas_core::class::AircraftClass;
use vfrcas_core::geometry::Vec3;
use vfrcas_core::traffic::{AircraftState, Category, Intruder};
use vfrcas_formats::feed::{icao_id, Update, MAX_GROUND_SPEED_M_S, MAX_VERTICAL_RATE_M_S};

/// Track-table settings.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackConfig {
    /// A track's position and velocity are used for this long after they were heard, s.
    pub stale_after_s: f64,
    /// The most tracks held.
    pub max_tracks: usize,
    /// The ownship's ICAO address, if it transmits: filtered out of the intruders.
    pub ownship_icao: Option<u32>,
    /// Intruders farther than this from the ownship are not given to the DMS, m.
    pub max_range_m: f64,
    /// The elevation of the field the traffic flies from, m (the altitudes' datum): a track that
    /// has never said whether it is on the ground (FLARM, MAVLink, many JSON sources) counts as
    /// on the ground while it is within [`TrackConfig::ground_height_m`] of it and slower than
    /// [`TrackConfig::ground_speed_m_s`]. `None`: only the on-ground flags count.
    pub field_elevation_m: Option<f64>,
    /// See `field_elevation_m`, m (default 15 m, 50 ft).
    pub ground_height_m: f64,
    /// See `field_elevation_m`, m/s (default 25 m/s, about 49 kt: taxiing and the take-off
    /// roll).
    pub ground_speed_m_s: f64,
}

impl Default for TrackConfig {
    fn default() -> Self {
        Self {
            stale_after_s: 6.0,
            max_tracks: 4096,
            ownship_icao: None,
            max_range_m: 50_000.0,
            field_elevation_m: None,
            ground_height_m: 15.0,
            ground_speed_m_s: 25.0,
        }
    }
}

/// What the table has done, for the operator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TrackStats {
    /// Updates applied.
    pub updates: u64,
    /// Tracks started.
    pub tracks_started: u64,
    /// Updates dropped because they were older than the track's last update.
    pub out_of_order: u64,
    /// Updates dropped because they repeated the last one.
    pub duplicates: u64,
    /// Updates dropped because they carried an impossible value.
    pub invalid: u64,
    /// New aircraft refused because the table was full.
    pub refused_full: u64,
    /// Tracks removed because they went stale.
    pub expired: u64,
    /// Reports of the ownship's own address (used as the ownship, never as traffic).
    pub ownship_reports: u64,
    /// Positions repeated exactly by a moving aircraft (not taken as new).
    pub repeated_positions: u64,
    /// Positions held back as impossible jumps.
    pub position_jumps: u64,
    /// Altitudes held back as impossible jumps.
    pub altitude_jumps: u64,
}

/// One aircraft's track.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// ICAO address.
    pub icao: u32,
    /// Callsign, once heard.
    pub callsign: Option<String>,
    /// Category for the rules of the air (powered unless a feed said otherwise).
    pub category: Category,
    /// Class (ADS-B emitter category, MAVLink emitter type, FLARM type), once a feed told it.
    pub class: Option<AircraftClass>,
    /// Latitude, longitude (deg) and when they were heard (s).
    pub position: Option<(f64, f64, f64)>,
    /// Altitude (m) and when it was heard.
    pub altitude: Option<(f64, f64)>,
    /// That altitude is geometric (GNSS), not barometric.
    pub altitude_is_geometric: bool,
    /// Ground speed (m/s), track (rad) and when they were heard.
    pub velocity: Option<(f64, f64, f64)>,
    /// Vertical rate, m/s, once heard.
    pub vertical_rate_m_s: Option<f64>,
    /// Reported on the ground (or, without any flag from its source, low and slow near the
    /// configured field elevation).
    pub on_ground: bool,
    /// The last on-ground flag, or without flags the inference near the field; `on_ground`
    /// adds a surface vehicle's class to it.
    pub reported_on_ground: bool,
    /// Some report of it has said whether it is on the ground.
    pub ground_flag_seen: bool,
    /// When the track was last heard, s.
    pub last_heard_s: f64,
    last_update: Update,
    pending_position: Option<(f64, f64, f64)>,
    pending_altitude: Option<(f64, f64)>,
}

impl Track {
    /// The track's state at `t_s` in the local frame about `reference`: its last position
    /// moved on along its last velocity. `None` unless position, altitude and velocity are
    /// all known and none is older than `stale_after_s`.
    pub fn state_at(
        &self,
        t_s: f64,
        reference: Geodetic,
        stale_after_s: f64,
    ) -> Option<AircraftState> {
        let (lat, lon, t_pos) = self.position?;
        let (alt, t_alt) = self.altitude?;
        let (gs, trk, t_vel) = self.velocity?;
        if [t_pos, t_alt, t_vel]
            .iter()
            .any(|&t| t_s - t > stale_after_s)
        {
            return None;
        }
        let vz = self.vertical_rate_m_s.unwrap_or(0.0);
        let vel = [gs * trk.cos(), gs * trk.sin(), vz];
        let here = Geodetic {
            lat_deg: lat,
            lon_deg: lon,
            alt_m: alt + vz * (t_pos - t_alt),
        }
        .to_local(reference);
        let dt = t_s - t_pos;
        Some(AircraftState::new(
            [
                here[0] + vel[0] * dt,
                here[1] + vel[1] * dt,
                here[2] + vz * dt,
            ],
            vel,
        ))
    }

    /// Where the track is at `t_s` and its velocity (north, east, up, m/s): [`Track::state_at`]
    /// about its last known position, back in WGS84. `None` as for [`Track::state_at`].
    pub fn position_at(&self, t_s: f64, stale_after_s: f64) -> Option<(Geodetic, [f64; 3])> {
        let last = self.geodetic()?;
        let s = self.state_at(t_s, last, stale_after_s)?;
        Some((
            Geodetic::from_local(s.pos_m.to_array(), last),
            s.vel_m_s.to_array(),
        ))
    }

    /// Its last known position, if it has one with an altitude.
    pub fn geodetic(&self) -> Option<Geodetic> {
        let (lat, lon, _) = self.position?;
        let (alt, _) = self.altitude?;
        Some(Geodetic {
            lat_deg: lat,
            lon_deg: lon,
            alt_m: alt,
        })
    }
}

/// Why an update was not applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refused {
    /// Older than the track's last update.
    OutOfOrder,
    /// The same as the last update.
    Duplicate,
    /// An impossible value (named).
    Invalid(&'static str),
    /// The table is full.
    Full,
}

/// The track table.
#[derive(Clone, Debug, Default)]
pub struct TrackTable {
    tracks: HashMap<u32, Track>,
    /// Settings.
    pub config: TrackConfig,
    /// Counters.
    pub stats: TrackStats,
}

impl TrackTable {
    /// An empty table.
    pub fn new(config: TrackConfig) -> Self {
        Self {
            tracks: HashMap::new(),
            config,
            stats: TrackStats::default(),
        }
    }

    /// The number of tracks held.
    pub fn len(&self) -> usize {
        self.tracks.len()
    }

    /// No track is held.
    pub fn is_empty(&self) -> bool {
        self.tracks.is_empty()
    }

    /// A track by ICAO address.
    pub fn get(&self, icao: u32) -> Option<&Track> {
        self.tracks.get(&icao)
    }

    /// Every track, in no particular order.
    pub fn tracks(&self) -> impl Iterator<Item = &Track> {
        self.tracks.values()
    }

    /// Applies an update heard at `t_s`. Returns whether a new track was started.
    pub fn update(&mut self, u: &Update, t_s: f64) -> Result<bool, Refused> {
        let r = self.apply(u, t_s);
        match r {
            Ok(_) => self.stats.updates += 1,
            Err(Refused::OutOfOrder) => self.stats.out_of_order += 1,
            Err(Refused::Duplicate) => self.stats.duplicates += 1,
            Err(Refused::Invalid(_)) => self.stats.invalid += 1,
            Err(Refused::Full) => self.stats.refused_full += 1,
        }
        r
    }

    fn apply(&mut self, u: &Update, t_s: f64) -> Result<bool, Refused> {
        check(u, t_s)?;
        if Some(u.icao) == self.config.ownship_icao {
            self.stats.ownship_reports += 1;
        }
        let new = !self.tracks.contains_key(&u.icao);
        // The ownship's own track is never refused.
        if new
            && self.tracks.len() >= self.config.max_tracks
            && Some(u.icao) != self.config.ownship_icao
        {
            return Err(Refused::Full);
        }
        let t = self.tracks.entry(u.icao).or_insert_with(|| Track {
            icao: u.icao,
            callsign: None,
            category: Category::Powered,
            class: None,
            position: None,
            altitude: None,
            altitude_is_geometric: false,
            velocity: None,
            vertical_rate_m_s: None,
            on_ground: false,
            reported_on_ground: false,
            ground_flag_seen: false,
            last_heard_s: t_s,
            last_update: Update::default(),
            pending_position: None,
            pending_altitude: None,
        });
        if !new {
            if t_s < t.last_heard_s {
                return Err(Refused::OutOfOrder);
            }
            if t_s == t.last_heard_s && *u == t.last_update {
                return Err(Refused::Duplicate);
            }
        }
        if let Some((lat, lon)) = u.lat_lon_deg {
            let moving = t.velocity.is_some_and(|v| v.0 > 1.0);
            let reachable = |from: Option<(f64, f64, f64)>| {
                from.is_none_or(|(a, b, t0)| {
                    horizontal_m((a, b), (lat, lon))
                        <= MAX_GROUND_SPEED_M_S * (t_s - t0) + POSITION_SLACK_M
                })
            };
            if moving && t.position.is_some_and(|(a, b, _)| a == lat && b == lon) {
                self.stats.repeated_positions += 1;
            } else if reachable(t.position)
                || t.pending_position.is_some_and(|p| reachable(Some(p)))
            {
                // Reachable from the last position, or confirming a held-back one.
                t.position = Some((lat, lon, t_s));
                t.pending_position = None;
            } else {
                self.stats.position_jumps += 1;
                t.pending_position = Some((lat, lon, t_s));
            }
        }
        if let Some(a) = u.altitude_m {
            let reachable = |from: Option<(f64, f64)>| {
                from.is_none_or(|(a0, t0)| {
                    (a - a0).abs() <= MAX_VERTICAL_RATE_M_S * (t_s - t0) + ALTITUDE_SLACK_M
                })
            };
            if reachable(t.altitude) || t.pending_altitude.is_some_and(|p| reachable(Some(p))) {
                t.altitude = Some((a, t_s));
                t.altitude_is_geometric = u.altitude_is_geometric;
                t.pending_altitude = None;
            } else {
                self.stats.altitude_jumps += 1;
                t.pending_altitude = Some((a, t_s));
            }
        }
        match (u.ground_speed_m_s, u.track_rad) {
            (Some(gs), Some(trk)) => t.velocity = Some((gs, trk, t_s)),
            // A stopped aircraft may report no track.
            (Some(0.0), None) => t.velocity = Some((0.0, 0.0, t_s)),
            _ => {}
        }
        if u.vertical_rate_m_s.is_some() {
            t.vertical_rate_m_s = u.vertical_rate_m_s;
        }
        if let Some(c) = &u.callsign {
            t.callsign = Some(c.clone());
        }
        if let Some(g) = u.on_ground {
            t.reported_on_ground = g;
            t.ground_flag_seen = true;
        } else if let (false, Some(field)) = (t.ground_flag_seen, self.config.field_elevation_m) {
            // no flag from this source: on the ground when low and slow near the field
            let low = t
                .altitude
                .is_some_and(|(a, _)| (a - field).abs() <= self.config.ground_height_m);
            let slow = t
                .velocity
                .is_some_and(|(gs, _, _)| gs <= self.config.ground_speed_m_s);
            t.reported_on_ground = low && slow;
        }
        if let Some(c) = u.category {
            t.category = c;
        }
        if u.class.is_some() {
            t.class = u.class;
        }
        // a surface vehicle (emitter category C1, C2) is on the ground, whatever else it says
        t.on_ground =
            t.reported_on_ground || t.class.is_some_and(AircraftClass::is_surface_vehicle);
        t.last_heard_s = t_s;
        t.last_update = u.clone();
        if new {
            self.stats.tracks_started += 1;
        }
        Ok(new)
    }

    /// Removes the tracks not heard for `stale_after_s` at `t_s`; returns their addresses.
    pub fn expire(&mut self, t_s: f64) -> Vec<u32> {
        let limit = self.config.stale_after_s;
        let gone: Vec<u32> = self
            .tracks
            .values()
            .filter(|t| t_s - t.last_heard_s > limit)
            .map(|t| t.icao)
            .collect();
        for icao in &gone {
            self.tracks.remove(icao);
        }
        self.stats.expired += gone.len() as u64;
        gone
    }

    /// The DMS's intruders at `t_s` about `reference` (the ownship's position): every airborne
    /// track but the ownship that is complete, fresh and within `max_range_m`, sorted by ICAO
    /// address so that the result does not depend on hash order. Ids are the six-digit ICAO
    /// address in upper-case hex.
    pub fn intruders(&self, t_s: f64, reference: Geodetic) -> Vec<Intruder> {
        self.intruders_with(t_s, reference, 0.0)
    }

    /// [`TrackTable::intruders`], with `pressure_to_ownship_m` added to every barometric
    /// altitude: the difference between the ownship's altitude reference and pressure altitude
    /// (its GNSS altitude less its own transponder's pressure altitude, or the QNH correction),
    /// so that the traffic's altitudes and the ownship's are measured alike.
    pub fn intruders_with(
        &self,
        t_s: f64,
        reference: Geodetic,
        pressure_to_ownship_m: f64,
    ) -> Vec<Intruder> {
        self.intruders_near(t_s, reference, Vec3::ZERO, pressure_to_ownship_m)
    }

    /// [`TrackTable::intruders_with`], keeping the tracks within `max_range_m` of `centre_m`
    /// (local, about `reference`) rather than of the reference itself: the ownship's position,
    /// so that no traffic near the aircraft is dropped because the frame is anchored elsewhere
    /// (a frame held fixed during a manoeuvre).
    pub fn intruders_near(
        &self,
        t_s: f64,
        reference: Geodetic,
        centre_m: Vec3,
        pressure_to_ownship_m: f64,
    ) -> Vec<Intruder> {
        let mut out: Vec<(u32, Intruder)> = self
            .tracks
            .values()
            .filter(|t| Some(t.icao) != self.config.ownship_icao && !t.on_ground)
            .filter_map(|t| {
                let mut state = t.state_at(t_s, reference, self.config.stale_after_s)?;
                if !t.altitude_is_geometric {
                    state.pos_m.z += pressure_to_ownship_m;
                }
                let d = state.pos_m - centre_m;
                if d.x.hypot(d.y) > self.config.max_range_m {
                    return None;
                }
                Some((
                    t.icao,
                    Intruder {
                        id: icao_id(t.icao),
                        state,
                        category: t.category,
                    },
                ))
            })
            .collect();
        out.sort_by_key(|(icao, _)| *icao);
        out.into_iter().map(|(_, i)| i).collect()
    }

    /// The tracks that report no altitude (a transponder without Mode C, an ADSB_VEHICLE
    /// without VALID_ALTITUDE), or whose altitude is stale while their position and velocity
    /// are fresh, within `max_range_m` of `centre_m`: their id, and their horizontal position
    /// and velocity at `t_s` (local about `reference`, north and east, m and m/s).
    pub fn without_altitude_near(
        &self,
        t_s: f64,
        reference: Geodetic,
        centre_m: Vec3,
    ) -> Vec<(String, [f64; 2], [f64; 2])> {
        let stale = self.config.stale_after_s;
        let mut out: Vec<(u32, String, [f64; 2], [f64; 2])> = self
            .tracks
            .values()
            .filter(|t| Some(t.icao) != self.config.ownship_icao && !t.on_ground)
            .filter(|t| t.altitude.is_none_or(|(_, heard)| t_s - heard > stale))
            .filter_map(|t| {
                let (lat, lon, t_pos) = t.position?;
                let (gs, trk, t_vel) = t.velocity?;
                if t_s - t_pos > stale || t_s - t_vel > stale {
                    return None;
                }
                let here = Geodetic {
                    lat_deg: lat,
                    lon_deg: lon,
                    alt_m: reference.alt_m,
                }
                .to_local(reference);
                let v = [gs * trk.cos(), gs * trk.sin()];
                let dt = t_s - t_pos;
                let p = [here[0] + v[0] * dt, here[1] + v[1] * dt];
                if (p[0] - centre_m.x).hypot(p[1] - centre_m.y) > self.config.max_range_m {
                    return None;
                }
                Some((t.icao, icao_id(t.icao), p, v))
            })
            .collect();
        out.sort_by_key(|x| x.0);
        out.into_iter().map(|(_, id, p, v)| (id, p, v)).collect()
    }

    /// Some track other than the ownship reports a barometric altitude.
    pub fn has_barometric(&self) -> bool {
        self.tracks.values().any(|t| {
            Some(t.icao) != self.config.ownship_icao
                && t.altitude.is_some()
                && !t.altitude_is_geometric
        })
    }

    /// The number of tracks that are held but too old to be given to the DMS at `t_s`.
    pub fn stale_count(&self, t_s: f64) -> usize {
        self.tracks
            .values()
            .filter(|t| {
                let old = |x: Option<f64>| x.is_none_or(|h| t_s - h > self.config.stale_after_s);
                old(t.position.map(|p| p.2)) || old(t.velocity.map(|v| v.2))
            })
            .count()
    }
}

/// Slack on the reachable distance between two positions, m (position quantisation, a
/// receiver's clock).
const POSITION_SLACK_M: f64 = 500.0;
/// Slack on the reachable altitude change, m (25 ft steps, baro against GNSS).
const ALTITUDE_SLACK_M: f64 = 100.0;

/// The horizontal distance between two nearby positions (deg), m: equirectangular, good to a
/// fraction of a per cent over the tens of kilometres that a jump test needs.
fn horizontal_m(a: (f64, f64), b: (f64, f64)) -> f64 {
    let r = 6_371_000.0;
    let mid = ((a.0 + b.0) / 2.0).to_radians();
    let dn = (b.0 - a.0).to_radians() * r;
    let de = vfrcas_core::geometry::wrap_pi((b.1 - a.1).to_radians()) * r * mid.cos();
    dn.hypot(de)
}

fn check(u: &Update, t_s: f64) -> Result<(), Refused> {
    if !t_s.is_finite() {
        return Err(Refused::Invalid("time"));
    }
    if u.icao > (vfrcas_formats::feed::NON_ICAO | 0xff_ffff) {
        return Err(Refused::Invalid("ICAO address"));
    }
    if let Some((lat, lon)) = u.lat_lon_deg {
        if Geodetic::new(lat, lon, 0.0).is_err() {
            return Err(Refused::Invalid("position"));
        }
    }
    let bad = |x: Option<f64>, lo: f64, hi: f64| {
        x.is_some_and(|v| !(v.is_finite() && (lo..=hi).contains(&v)))
    };
    if bad(u.altitude_m, -1_000.0, 30_000.0) {
        return Err(Refused::Invalid("altitude"));
    }
    if bad(u.ground_speed_m_s, 0.0, MAX_GROUND_SPEED_M_S) {
        return Err(Refused::Invalid("ground speed"));
    }
    if bad(u.track_rad, 0.0, std::f64::consts::TAU) {
        return Err(Refused::Invalid("track"));
    }
    if bad(
        u.vertical_rate_m_s,
        -MAX_VERTICAL_RATE_M_S,
        MAX_VERTICAL_RATE_M_S,
    ) {
        return Err(Refused::Invalid("vertical rate"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const REF: Geodetic = Geodetic {
        lat_deg: 48.0,
        lon_deg: 2.0,
        alt_m: 1000.0,
    };

    fn report(icao: u32, north_m: f64, track_deg: f64) -> Update {
        let g = Geodetic::from_local([north_m, 0.0, 1000.0], REF);
        Update {
            icao,
            lat_lon_deg: Some((g.lat_deg, g.lon_deg)),
            altitude_m: Some(1000.0),
            ground_speed_m_s: Some(50.0),
            track_rad: Some(track_deg.to_radians()),
            vertical_rate_m_s: Some(0.0),
            ..Update::default()
        }
    }

    #[test]
    fn a_head_on_track_becomes_an_intruder_moved_on_to_the_cycle_time() {
        let mut tt = TrackTable::new(TrackConfig::default());
        assert_eq!(tt.update(&report(0xABC123, 3000.0, 180.0), 10.0), Ok(true));
        let i = tt.intruders(11.0, REF);
        assert_eq!(i.len(), 1);
        assert_eq!(i[0].id, "ABC123");
        let p = i[0].state.pos_m;
        assert!((p.x - 2950.0).abs() < 1e-3 && p.y.abs() < 1e-3, "{p:?}");
        assert!((i[0].state.vel_m_s.x + 50.0).abs() < 1e-9);
    }

    /// Issue 11: parked and taxiing aircraft without an on-ground flag (FLARM) were advised and
    /// were intruders. With the field elevation known, a track that never says is on the
    /// ground while low and slow; a flag, once heard, decides instead.
    #[test]
    fn low_and_slow_near_the_field_is_on_the_ground_without_a_flag() {
        let mut tt = TrackTable::new(TrackConfig {
            field_elevation_m: Some(990.0),
            ..TrackConfig::default()
        });
        let taxi = Update {
            ground_speed_m_s: Some(1.8),
            ..report(0x4B0002, 2000.0, 90.0)
        };
        tt.update(&taxi, 0.0).unwrap();
        assert!(tt.get(0x4B0002).unwrap().on_ground);
        assert!(
            tt.intruders(0.0, REF).is_empty(),
            "a taxiing glider is no intruder"
        );
        // airborne: 50 m/s at the same height (a low pass) is flying
        let pass = Update {
            ground_speed_m_s: Some(50.0),
            ..report(0x4B0002, 2100.0, 90.0)
        };
        tt.update(&pass, 2.0).unwrap();
        assert!(!tt.get(0x4B0002).unwrap().on_ground);
        assert_eq!(tt.intruders(2.0, REF).len(), 1);
        // a source with flags: a slow aircraft that says it is airborne (a hovering
        // helicopter) is airborne
        let hover = Update {
            ground_speed_m_s: Some(0.5),
            on_ground: Some(false),
            ..report(0x4B0003, 1500.0, 0.0)
        };
        tt.update(&hover, 2.0).unwrap();
        let hover2 = Update {
            on_ground: None,
            ..hover
        };
        tt.update(&hover2, 3.0).unwrap();
        assert!(!tt.get(0x4B0003).unwrap().on_ground);
        // without a field elevation nothing is guessed
        let mut plain = TrackTable::new(TrackConfig::default());
        plain.update(&taxi, 0.0).unwrap();
        assert!(!plain.get(0x4B0002).unwrap().on_ground);
    }

    /// A surface vehicle (emitter category C1, C2: a follow-me car, a fuel truck with a
    /// transponder) is on the ground whatever its flags say, and no intruder; once its class
    /// says otherwise (a reused address) the flags decide again.
    #[test]
    fn a_surface_vehicle_is_on_the_ground() {
        let mut tt = TrackTable::new(TrackConfig::default());
        let car = Update {
            on_ground: Some(false),
            class: Some(AircraftClass::SurfaceService),
            ..report(0x4B0004, 1500.0, 0.0)
        };
        tt.update(&car, 0.0).unwrap();
        assert!(tt.get(0x4B0004).unwrap().on_ground);
        assert!(tt.intruders(0.0, REF).is_empty());
        // its next position, without a class, keeps it on the ground
        let moved = Update {
            class: None,
            ..report(0x4B0004, 1510.0, 0.0)
        };
        tt.update(&moved, 1.0).unwrap();
        assert!(tt.get(0x4B0004).unwrap().on_ground);
        let plane = Update {
            on_ground: Some(false),
            class: Some(AircraftClass::Light),
            ..report(0x4B0004, 1520.0, 0.0)
        };
        tt.update(&plane, 2.0).unwrap();
        assert!(!tt.get(0x4B0004).unwrap().on_ground);
        assert_eq!(tt.intruders(2.0, REF).len(), 1);
    }

    /// Issue 11: a real 80 m pass of two circling gliders drew no advisory because the frame,
    /// held fixed during a manoeuvre that was never flown, was more than 50 km away. The range
    /// limit is taken from the ownship, not from the frame's origin.
    #[test]
    fn traffic_near_the_ownship_is_kept_wherever_the_frame_is() {
        let mut tt = TrackTable::new(TrackConfig::default());
        let far = TrackConfig::default().max_range_m + 10_000.0;
        tt.update(&report(0x4B0001, far + 80.0, 0.0), 0.0).unwrap();
        // about the frame's origin the track is beyond the range limit...
        assert!(tt.intruders_with(0.0, REF, 0.0).is_empty());
        // ... but 80 m from an ownship that has flown there, it is traffic
        let own = Vec3::new(far, 0.0, 1000.0);
        let near = tt.intruders_near(0.0, REF, own, 0.0);
        assert_eq!(near.len(), 1);
        assert!((near[0].state.pos_m - own).horizontal_norm() < 100.0);
    }

    #[test]
    fn pieces_make_a_track_and_a_stale_one_gives_no_intruder() {
        let mut tt = TrackTable::new(TrackConfig::default());
        let full = report(1, 3000.0, 180.0);
        let pos = Update {
            ground_speed_m_s: None,
            track_rad: None,
            vertical_rate_m_s: None,
            ..full.clone()
        };
        tt.update(&pos, 0.0).unwrap();
        assert!(tt.intruders(0.0, REF).is_empty(), "no velocity yet");
        let vel = Update {
            lat_lon_deg: None,
            altitude_m: None,
            ..full
        };
        tt.update(&vel, 1.0).unwrap();
        assert_eq!(tt.intruders(1.0, REF).len(), 1);
        assert_eq!(tt.intruders(5.9, REF).len(), 1);
        assert!(
            tt.intruders(6.1, REF).is_empty(),
            "the position is 6.1 s old"
        );
        assert_eq!(tt.stale_count(6.1), 1);
        assert_eq!(tt.expire(6.1), Vec::<u32>::new(), "heard 5.1 s ago");
        assert_eq!(tt.expire(7.1), vec![1]);
        assert!(tt.is_empty());
        assert_eq!(tt.stats.expired, 1);
    }

    #[test]
    fn out_of_order_duplicate_invalid_and_full_are_counted() {
        let mut tt = TrackTable::new(TrackConfig {
            max_tracks: 2,
            ..TrackConfig::default()
        });
        let r = report(7, 1000.0, 0.0);
        tt.update(&r, 5.0).unwrap();
        assert_eq!(tt.update(&r, 5.0), Err(Refused::Duplicate));
        assert_eq!(tt.update(&r, 4.0), Err(Refused::OutOfOrder));
        let fast = Update {
            ground_speed_m_s: Some(5000.0),
            ..r.clone()
        };
        assert_eq!(tt.update(&fast, 6.0), Err(Refused::Invalid("ground speed")));
        let nan = Update {
            altitude_m: Some(f64::NAN),
            ..r.clone()
        };
        assert_eq!(tt.update(&nan, 6.0), Err(Refused::Invalid("altitude")));
        tt.update(&report(8, 0.0, 0.0), 6.0).unwrap();
        assert_eq!(tt.update(&report(9, 0.0, 0.0), 6.0), Err(Refused::Full));
        let s = tt.stats;
        assert_eq!(
            (
                s.updates,
                s.duplicates,
                s.out_of_order,
                s.invalid,
                s.refused_full
            ),
            (2, 1, 1, 2, 1)
        );
    }

    #[test]
    fn repeated_positions_are_old_news_and_jumps_wait_for_confirmation() {
        let mut tt = TrackTable::new(TrackConfig::default());
        let r = report(5, 3000.0, 180.0);
        tt.update(&r, 0.0).unwrap();
        // The same position re-sent with new times: not new, so dead reckoning carries on from
        // t = 0 and the track goes stale 6 s after it was really heard.
        for t in 1..=7 {
            tt.update(
                &Update {
                    callsign: Some(format!("R{t}")),
                    ..r.clone()
                },
                t as f64,
            )
            .unwrap();
        }
        assert_eq!(tt.stats.repeated_positions, 7);
        assert!(
            tt.intruders(7.0, REF).is_empty(),
            "no fresh position since t = 0"
        );
        let i = tt.intruders(5.0, REF);
        assert!(
            (i[0].state.pos_m.x - 2750.0).abs() < 1e-3,
            "{:?}",
            i[0].state
        );

        // An altitude glitch (a 38000 ft report in a 600 ft approach, as in the Paris data) is
        // held back; a second report at the new altitude would have confirmed it.
        let mut tt = TrackTable::new(TrackConfig::default());
        tt.update(&report(6, 0.0, 0.0), 0.0).unwrap();
        let glitch = Update {
            altitude_m: Some(11_582.4),
            ..report(6, 50.0, 0.0)
        };
        tt.update(&glitch, 1.0).unwrap();
        assert_eq!(tt.get(6).unwrap().altitude, Some((1000.0, 0.0)));
        assert_eq!(tt.stats.altitude_jumps, 1);
        tt.update(&report(6, 100.0, 0.0), 2.0).unwrap();
        assert_eq!(tt.get(6).unwrap().altitude, Some((1000.0, 2.0)));
        // A position 100 km away is held back, then accepted when confirmed.
        let far = report(6, 100_000.0, 0.0);
        tt.update(&far, 3.0).unwrap();
        assert_eq!(tt.stats.position_jumps, 1);
        assert_eq!(tt.get(6).unwrap().position.unwrap().2, 2.0);
        tt.update(&report(6, 100_050.0, 0.0), 4.0).unwrap();
        assert_eq!(tt.get(6).unwrap().position.unwrap().2, 4.0);
    }

    #[test]
    fn the_ownship_address_is_never_an_intruder_and_a_flood_stays_bounded() {
        let mut tt = TrackTable::new(TrackConfig {
            ownship_icao: Some(0x111111),
            ..TrackConfig::default()
        });
        tt.update(&report(0x111111, 0.0, 0.0), 0.0).unwrap();
        tt.update(&report(0x222222, 2000.0, 180.0), 0.0).unwrap();
        let ids: Vec<String> = tt.intruders(0.0, REF).into_iter().map(|i| i.id).collect();
        assert_eq!(ids, ["222222"]);
        assert_eq!(tt.stats.ownship_reports, 1);
        for icao in 0..100_000u32 {
            let _ = tt.update(&report(icao + 0x300000, 5000.0, 90.0), 1.0);
        }
        assert_eq!(tt.len(), 4096);
        assert_eq!(tt.stats.refused_full, 100_000 - 4094);
        // A full table still takes the ownship.
        let mut full = TrackTable::new(TrackConfig {
            max_tracks: 1,
            ownship_icao: Some(0x111111),
            ..TrackConfig::default()
        });
        full.update(&report(0x222222, 0.0, 0.0), 0.0).unwrap();
        assert_eq!(
            full.update(&report(0x333333, 0.0, 0.0), 0.0),
            Err(Refused::Full)
        );
        assert_eq!(full.update(&report(0x111111, 0.0, 0.0), 0.0), Ok(true));
    }
}
