//! Frames, angles and the constants the paper uses.
//!
//! The local frame is the paper's: `x` north (along the initial track), `y` east (to the right),
//! `z` altitude, up, all in metres. Headings are measured from `x` towards `y`, so a right turn
//! increases them (eq. 12, 30).

use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};
use std::ops::{Add, Mul, Neg, Sub};

/// Gravity, m/s^2. The paper uses 9.8: its `psi_dot_max = 0.2263 rad/s` at 75 m/s and
/// `phi_max = pi/3` only comes out with 9.8 (9.81 gives 0.2266).
pub const G_M_S2: f64 = 9.8;
/// One nautical mile in metres.
pub const NM_M: f64 = 1852.0;
/// One foot in metres.
pub const FT_M: f64 = 0.3048;
/// One knot in m/s.
pub const KT_M_S: f64 = NM_M / 3600.0;

/// A vector in the local north-east-up frame, metres or metres per second by context.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vec3 {
    /// North component.
    pub x: f64,
    /// East component.
    pub y: f64,
    /// Up component.
    pub z: f64,
}

impl Vec3 {
    /// The zero vector.
    pub const ZERO: Vec3 = Vec3 {
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };

    /// A vector from its north, east and up components.
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Self { x, y, z }
    }

    /// From an `[x, y, z]` array.
    pub const fn from_array(a: [f64; 3]) -> Self {
        Self::new(a[0], a[1], a[2])
    }

    /// As an `[x, y, z]` array.
    pub const fn to_array(self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }

    /// Dot product.
    pub fn dot(self, o: Vec3) -> f64 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// Euclidean length.
    pub fn norm(self) -> f64 {
        self.dot(self).sqrt()
    }

    /// Length of the horizontal part `(x, y)`.
    pub fn horizontal_norm(self) -> f64 {
        // not `hypot`: its care for overflow and underflow costs several times a square root,
        // and no position or velocity here is near either
        (self.x * self.x + self.y * self.y).sqrt()
    }

    /// True when every component is finite.
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }

    /// The left-right mirror about the x (north) axis: `y -> -y`.
    pub fn mirror_y(self) -> Vec3 {
        Vec3::new(self.x, -self.y, self.z)
    }
}

impl Add for Vec3 {
    type Output = Vec3;
    fn add(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl Sub for Vec3 {
    type Output = Vec3;
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl Mul<f64> for Vec3 {
    type Output = Vec3;
    fn mul(self, k: f64) -> Vec3 {
        Vec3::new(self.x * k, self.y * k, self.z * k)
    }
}

impl Neg for Vec3 {
    type Output = Vec3;
    fn neg(self) -> Vec3 {
        Vec3::new(-self.x, -self.y, -self.z)
    }
}

/// An angle wrapped into `[0, 2 pi)`.
pub fn wrap_two_pi(a_rad: f64) -> f64 {
    // within one turn either way `rem_euclid` is this exactly (the remainder of a smaller
    // dividend is the dividend); the division is skipped for the common case
    let w = if (0.0..TAU).contains(&a_rad) {
        a_rad
    } else if a_rad < 0.0 && a_rad > -TAU {
        a_rad + TAU
    } else {
        a_rad.rem_euclid(TAU)
    };
    if w >= TAU {
        0.0
    } else {
        w
    }
}

/// An angle wrapped into `(-pi, pi]`.
pub fn wrap_pi(a_rad: f64) -> f64 {
    let w = wrap_two_pi(a_rad);
    if w > PI {
        w - TAU
    } else {
        w
    }
}

/// The parameter `s` in `[0, s_max]` at which `d0 + s * step` is horizontally closest to the
/// origin (0 when `step` has no horizontal part): the closest approach of two aircraft moving
/// linearly, with `d0` their separation and `step` its change per unit of `s`.
pub fn horizontal_closest_s(d0: Vec3, step: Vec3, s_max: f64) -> f64 {
    let a = step.x * step.x + step.y * step.y;
    if a > 0.0 {
        (-(d0.x * step.x + d0.y * step.y) / a).clamp(0.0, s_max)
    } else {
        0.0
    }
}

/// Track angle of a horizontal velocity, from north towards east, in `[0, 2 pi)` (eq. 12).
pub fn heading_of(v: Vec3) -> f64 {
    wrap_two_pi(v.y.atan2(v.x))
}

/// Unit horizontal vector along a heading.
pub fn heading_unit(heading_rad: f64) -> Vec3 {
    Vec3::new(heading_rad.cos(), heading_rad.sin(), 0.0)
}

/// Unit horizontal vector to the right of a heading (heading + pi/2).
pub fn right_unit(heading_rad: f64) -> Vec3 {
    Vec3::new(-heading_rad.sin(), heading_rad.cos(), 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_stays_in_range() {
        for a in [-10.0, -PI, -1e-18, 0.0, PI, TAU, 7.0, 1e6] {
            let w = wrap_two_pi(a);
            assert!((0.0..TAU).contains(&w), "{a} -> {w}");
            let p = wrap_pi(a);
            assert!(p > -PI - 1e-12 && p <= PI, "{a} -> {p}");
        }
        assert!((wrap_pi(-PI) - PI).abs() < 1e-12);
    }

    #[test]
    fn wrapping_within_a_turn_is_the_euclidean_remainder_to_the_bit() {
        // the short cut for angles within one turn either way must give what `rem_euclid`
        // gives, rounding included (the evaluation's reports are compared bit for bit)
        let below = |x: f64| f64::from_bits(x.to_bits() - 1);
        let mut angles = vec![
            -0.0,
            1e-300,
            -1e-300,
            -1e-18,
            below(TAU),
            -below(TAU),
            -TAU,
            TAU,
            below(PI),
            -PI,
        ];
        let mut x = 0x9E37_79B9_7F4A_7C15_u64;
        for _ in 0..10_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            angles.push(((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 4.0 * TAU);
        }
        for a in angles {
            let r = a.rem_euclid(TAU);
            let expected = if r >= TAU { 0.0 } else { r };
            assert_eq!(wrap_two_pi(a).to_bits(), expected.to_bits(), "{a}");
        }
    }

    #[test]
    fn headings_follow_the_paper_convention() {
        assert!((heading_of(Vec3::new(0.0, 10.0, 0.0)) - PI / 2.0).abs() < 1e-12);
        assert!((heading_of(Vec3::new(0.0, -10.0, 0.0)) - 1.5 * PI).abs() < 1e-12);
        let r = right_unit(0.0);
        assert!((r.y - 1.0).abs() < 1e-12 && r.x.abs() < 1e-12);
    }
}
