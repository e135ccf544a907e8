//! WGS84 positions to the local frame of interface.md (x north, y east, z up, metres) about a
//! reference point, and back. The horizontal axes are the exact east-north-up (ENU) tangent
//! plane of the reference (geodetic -> ECEF -> ENU rotation); the vertical axis is the
//! altitude itself, not the ENU "up", so that two aircraft at the same altitude are level in the
//! local frame however far apart they are (the tangent plane drops 8 m below the ellipsoid at
//! 10 km). Separation minima are flown by altitude, so this is the frame the DMS wants.

/// WGS84 semi-major axis, m.
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;

fn e2() -> f64 {
    WGS84_F * (2.0 - WGS84_F)
}

/// A WGS84 position: latitude and longitude in degrees, altitude in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geodetic {
    /// Latitude, degrees north, in [-90, 90].
    pub lat_deg: f64,
    /// Longitude, degrees east, in [-180, 180].
    pub lon_deg: f64,
    /// Altitude, m.
    pub alt_m: f64,
}

impl Geodetic {
    /// A position, checked: finite, latitude within +-90 and longitude within +-180 degrees.
    pub fn new(lat_deg: f64, lon_deg: f64, alt_m: f64) -> Result<Self, String> {
        if !(lat_deg.is_finite() && (-90.0..=90.0).contains(&lat_deg)) {
            return Err(format!("latitude {lat_deg} deg is not within [-90, 90]"));
        }
        if !(lon_deg.is_finite() && (-180.0..=180.0).contains(&lon_deg)) {
            return Err(format!("longitude {lon_deg} deg is not within [-180, 180]"));
        }
        if !alt_m.is_finite() {
            return Err(format!("altitude {alt_m} m is not a finite number"));
        }
        Ok(Self {
            lat_deg,
            lon_deg,
            alt_m,
        })
    }

    /// Earth-centred, earth-fixed coordinates, m.
    pub fn to_ecef(self) -> [f64; 3] {
        let (lat, lon) = (self.lat_deg.to_radians(), self.lon_deg.to_radians());
        let n = WGS84_A_M / (1.0 - e2() * lat.sin().powi(2)).sqrt();
        [
            (n + self.alt_m) * lat.cos() * lon.cos(),
            (n + self.alt_m) * lat.cos() * lon.sin(),
            (n * (1.0 - e2()) + self.alt_m) * lat.sin(),
        ]
    }

    /// The geodetic position of ECEF coordinates (Bowring's iteration, converged to well below
    /// a millimetre in three steps for aircraft altitudes).
    pub fn from_ecef(p: [f64; 3]) -> Self {
        let [x, y, z] = p;
        let lon = y.atan2(x);
        let r = x.hypot(y);
        let mut lat = z.atan2(r * (1.0 - e2()));
        let mut alt = 0.0;
        for _ in 0..5 {
            let n = WGS84_A_M / (1.0 - e2() * lat.sin().powi(2)).sqrt();
            alt = if lat.cos().abs() > 1e-9 {
                r / lat.cos() - n
            } else {
                z.abs() - n * (1.0 - e2())
            };
            lat = z.atan2(r * (1.0 - e2() * n / (n + alt)));
        }
        Self {
            lat_deg: lat.to_degrees(),
            lon_deg: lon.to_degrees(),
            alt_m: alt,
        }
    }

    /// This position in the local frame about `reference`: `[north, east, altitude]`, m.
    pub fn to_local(self, reference: Geodetic) -> [f64; 3] {
        let (p, r) = (self.to_ecef(), reference.with_alt(self.alt_m).to_ecef());
        let d = [p[0] - r[0], p[1] - r[1], p[2] - r[2]];
        let (lat, lon) = (
            reference.lat_deg.to_radians(),
            reference.lon_deg.to_radians(),
        );
        let east = -lon.sin() * d[0] + lon.cos() * d[1];
        let north = -lat.sin() * lon.cos() * d[0] - lat.sin() * lon.sin() * d[1] + lat.cos() * d[2];
        [north, east, self.alt_m]
    }

    /// The position at `[north, east, altitude]` m of the local frame about `reference`: the
    /// inverse of [`Geodetic::to_local`].
    pub fn from_local(local_m: [f64; 3], reference: Geodetic) -> Geodetic {
        // The tangent-plane point at the target altitude, then a few fixed-point corrections
        // so that the altitude is exactly the local z (to_local measures the horizontal offset
        // between points at the same altitude).
        let mut guess = Self::from_enu(local_m, reference.with_alt(local_m[2]));
        for _ in 0..3 {
            let back = guess.with_alt(local_m[2]).to_local(reference);
            let (dn, de) = (local_m[0] - back[0], local_m[1] - back[1]);
            let m_per_deg_lat = 111_132.954;
            let m_per_deg_lon = m_per_deg_lat * guess.lat_deg.to_radians().cos().max(1e-6);
            guess.lat_deg += dn / m_per_deg_lat;
            guess.lon_deg += de / m_per_deg_lon;
        }
        guess.with_alt(local_m[2])
    }

    fn from_enu(local_m: [f64; 3], reference: Geodetic) -> Geodetic {
        let [north, east, _] = local_m;
        let (lat, lon) = (
            reference.lat_deg.to_radians(),
            reference.lon_deg.to_radians(),
        );
        let r = reference.to_ecef();
        let d = [
            -lon.sin() * east - lat.sin() * lon.cos() * north,
            lon.cos() * east - lat.sin() * lon.sin() * north,
            lat.cos() * north,
        ];
        Self::from_ecef([r[0] + d[0], r[1] + d[1], r[2] + d[2]])
    }

    fn with_alt(self, alt_m: f64) -> Self {
        Self { alt_m, ..self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PARIS: Geodetic = Geodetic {
        lat_deg: 48.8566,
        lon_deg: 2.3522,
        alt_m: 300.0,
    };

    #[test]
    fn ecef_round_trip_and_a_known_value() {
        // On the equator at the prime meridian, ECEF x is the semi-major axis plus altitude.
        let p = Geodetic::new(0.0, 0.0, 100.0).unwrap().to_ecef();
        assert!((p[0] - (WGS84_A_M + 100.0)).abs() < 1e-6 && p[1].abs() < 1e-9);
        for &(lat, lon, alt) in &[
            (48.8, 2.3, 1000.0),
            (-33.9, 151.2, 11_000.0),
            (89.9, -10.0, 0.0),
        ] {
            let g = Geodetic::new(lat, lon, alt).unwrap();
            let back = Geodetic::from_ecef(g.to_ecef());
            assert!((back.lat_deg - lat).abs() < 1e-9, "{back:?}");
            assert!((back.lon_deg - lon).abs() < 1e-9, "{back:?}");
            assert!((back.alt_m - alt).abs() < 1e-4, "{back:?}");
        }
    }

    #[test]
    fn one_arc_minute_of_latitude_is_about_a_nautical_mile() {
        let north = Geodetic::new(PARIS.lat_deg + 1.0 / 60.0, PARIS.lon_deg, 300.0).unwrap();
        let l = north.to_local(PARIS);
        // The meridian arc per minute at 48.9 deg at 300 m is (M + h) * 1' = 1853.54 m (1852 m is the mean).
        assert!((l[0] - 1853.54).abs() < 0.01, "{l:?}");
        assert!(l[1].abs() < 1e-6);
        assert_eq!(l[2], 300.0);
        let east = Geodetic::new(PARIS.lat_deg, PARIS.lon_deg + 0.01, 2000.0).unwrap();
        let l = east.to_local(PARIS);
        // 0.01 deg of longitude at 2000 m: (N + h) cos(lat) * 0.01 deg = 734.05 m.
        assert!((l[1] - 734.05).abs() < 0.01, "{l:?}");
        assert!(l[0].abs() < 0.1, "{l:?}");
        assert_eq!(l[2], 2000.0);
    }

    #[test]
    fn local_round_trip_within_a_millimetre_out_to_100_km() {
        for &(n, e, z) in &[
            (0.0, 0.0, 0.0),
            (3000.0, -200.0, 1500.0),
            (-100_000.0, 50_000.0, 10_000.0),
            (70_000.0, 70_000.0, 35.0),
        ] {
            let g = Geodetic::from_local([n, e, z], PARIS);
            let back = g.to_local(PARIS);
            assert!(
                (back[0] - n).abs() < 1e-3 && (back[1] - e).abs() < 1e-3,
                "{n} {e}: {back:?}"
            );
            assert_eq!(back[2], z);
        }
    }

    #[test]
    fn bad_positions_say_what_is_wrong() {
        assert!(Geodetic::new(91.0, 0.0, 0.0)
            .unwrap_err()
            .contains("latitude 91"));
        assert!(Geodetic::new(0.0, 180.5, 0.0)
            .unwrap_err()
            .contains("longitude"));
        assert!(Geodetic::new(0.0, 0.0, f64::NAN)
            .unwrap_err()
            .contains("altitude"));
    }
}
