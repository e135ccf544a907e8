//! The 3-DoF point-mass aircraft model of the local trajectory planner (Section 7.1, eq. 30-38)
//! and its differential-flatness inverse.
//!
//! Frame: `x` north, `y` east, `z` up (m); heading `chi` from north towards east, so a right
//! turn increases it; flight-path angle `gamma` positive climbing. State
//! `[x, y, z, gamma, chi, V]`, input `U = [phi, T, n]`, flat output `Y = [x, y, z]` (eq. 31).
//!
//! Eq. 30's `gamma` row is misprinted `(g/V)(n cos(phi) - cos(chi))`; this module uses the
//! standard `(g/V)(n cos(phi) - cos(gamma))`, which is what eq. 36 inverts.

use crate::geometry::{wrap_two_pi, Vec3, G_M_S2};
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};

/// Speed floor of the forward model (eq. 30, 38), m/s: `V` is replaced by
/// `max(V, SPEED_FLOOR_M_S)` wherever it divides, so `derivatives` stays finite at `V = 0`.
pub const SPEED_FLOOR_M_S: f64 = 0.1;
/// Floor on `|cos(gamma)|` in eq. 30's `chi` row (sign kept), so vertical flight stays finite.
pub const COS_GAMMA_FLOOR: f64 = 1e-6;
/// The flatness inverse (eq. 32-34) refuses speeds below this, m/s: as `V -> 0` the heading
/// and flight-path angle are undefined.
pub const INVERSE_SPEED_FLOOR_M_S: f64 = 0.5;
/// The flatness inverse refuses `|gamma|` within this of `pi/2`, rad: in vertical flight the
/// heading (eq. 34) and heading rate are undefined.
pub const VERTICAL_MARGIN_RAD: f64 = 1e-3;

/// Aircraft parameters of the point-mass model (eq. 30, 38) and its envelope.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointMassParams {
    /// Aircraft name, for reports.
    pub name: String,
    /// Total mass `m`, kg (eq. 30, 37).
    pub mass_kg: f64,
    /// Wing area `S`, m^2 (eq. 38).
    pub wing_area_m2: f64,
    /// Air density `rho`, kg/m^3 (eq. 38).
    pub air_density_kg_m3: f64,
    /// Zero-lift (parasitic) drag coefficient `C_D0` of the polar `C_D0 + k C_L^2` (eq. 38).
    pub cd0: f64,
    /// Induced-drag factor `k` of the polar, `1 / (pi e AR)` (eq. 38).
    pub induced_drag_k: f64,
    /// Maximum usable lift coefficient (stall), used for [`PointMassParams::stall_speed_m_s`].
    pub cl_max: f64,
    /// Minimum thrust `T`, N (input of eq. 30).
    pub thrust_min_n: f64,
    /// Maximum thrust `T`, N (input of eq. 30).
    pub thrust_max_n: f64,
    /// Minimum airspeed `V`, m/s (state of eq. 30).
    pub speed_min_m_s: f64,
    /// Maximum airspeed `V`, m/s (state of eq. 30).
    pub speed_max_m_s: f64,
    /// Maximum `|phi|`, rad (input of eq. 30), below `pi/2`.
    pub bank_max_rad: f64,
    /// Maximum `|phi'|`, rad/s: a limit on the input's rate, for planners.
    pub bank_rate_max_rad_s: f64,
    /// Minimum load factor `n = L/(m g)` (input of eq. 30), in `[0, 1]`.
    pub load_factor_min: f64,
    /// Maximum load factor `n` (input of eq. 30), at least 1.
    pub load_factor_max: f64,
    /// Maximum `|gamma|`, rad (state of eq. 30), below `pi/2`.
    pub flight_path_max_rad: f64,
}

/// A parameter set that [`PointMassParams::validate`] refuses.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PointMassError {
    /// The `name` field is empty.
    #[error("point-mass parameters: `name` is empty")]
    EmptyName,
    /// A numeric field is not finite or out of its range.
    #[error("point-mass parameter `{field}` = {value}: {reason}")]
    InvalidParam {
        /// The field's name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is wrong with it.
        reason: &'static str,
    },
}

impl PointMassParams {
    /// The Aerosonde UAV (the paper's aircraft, ref. 63; eq. 30, 38 parameters).
    ///
    /// From Beard & McLain, "Small Unmanned Aircraft: Theory and Practice", Princeton University
    /// Press 2012, Appendix E (Aerosonde parameters, used by Chapter 4's force model):
    /// mass 13.5 kg, wing area S = 0.55 m^2, span b = 2.8956 m, rho = 1.2682 kg/m^3,
    /// Oswald factor e = 0.9, parasitic drag C_D_p = 0.0437 (the constant of the book's
    /// quadratic polar `C_D_p + C_L^2 / (pi e AR)`, hence `cd0`; the book's linear `C_D0 = 0.03`
    /// goes with `C_D_alpha` and is not used). Derived: AR = b^2/S = 15.245,
    /// k = 1/(pi e AR) = 0.02320.
    ///
    /// Assumptions (not in the book):
    /// - `cl_max = 1.4`: the book's blended lift model (C_L0 = 0.28, C_L_alpha = 3.45, M = 50,
    ///   alpha0 = 0.4712) peaks near 1.63 at alpha = 0.41 rad; 1.4 keeps a margin. Stall speed
    ///   `sqrt(2 m g / (rho S C_Lmax))` = 16.5 m/s.
    /// - speeds 20-35 m/s: 20 m/s is about 1.2 times the stall speed; 35 m/s is an assumed cruise
    ///   ceiling (the paper's Section 8 flies at 30 m/s).
    /// - thrust 0-40 N: the book's propeller model `0.5 rho S_prop C_prop ((k_motor d_t)^2 - V^2)`
    ///   (S_prop = 0.2027 m^2, C_prop = 1, k_motor = 80) gives about 700 N at full throttle
    ///   `d_t = 1` and 30 m/s, which is not physical. 40 N (0.3 m g) is
    ///   assumed: level drag is 15 N at 30 m/s, 19.6 N at 35 m/s, and a steady 10 degree climb at
    ///   30 m/s needs 38 N. No reverse thrust.
    /// - bank 60 degrees (`pi/3`, the paper's phi_max in Section 6), bank rate 0.7 rad/s (the
    ///   crate's `AircraftLimits` default), load factor 0 to 2.5 (a level 60 degree turn needs 2),
    ///   flight path +-10 degrees.
    pub fn aerosonde() -> Self {
        let span_m: f64 = 2.8956;
        let wing_area_m2 = 0.55;
        let aspect_ratio = span_m * span_m / wing_area_m2;
        Self {
            name: "Aerosonde".into(),
            mass_kg: 13.5,
            wing_area_m2,
            air_density_kg_m3: 1.2682,
            cd0: 0.0437,
            induced_drag_k: 1.0 / (PI * 0.9 * aspect_ratio),
            cl_max: 1.4,
            thrust_min_n: 0.0,
            thrust_max_n: 40.0,
            speed_min_m_s: 20.0,
            speed_max_m_s: 35.0,
            bank_max_rad: PI / 3.0,
            bank_rate_max_rad_s: 0.7,
            load_factor_min: 0.0,
            load_factor_max: 2.5,
            flight_path_max_rad: 10f64.to_radians(),
        }
    }

    /// Level stall speed `sqrt(2 m g / (rho S C_Lmax))`, m/s (eq. 38's `C_L` at `n = 1`).
    pub fn stall_speed_m_s(&self) -> f64 {
        (2.0 * self.mass_kg * G_M_S2 / (self.air_density_kg_m3 * self.wing_area_m2 * self.cl_max))
            .sqrt()
    }

    /// Checks every field (eq. 30, 38 need positive mass, area, density, ordered limits);
    /// the error names the first bad field.
    pub fn validate(&self) -> Result<(), PointMassError> {
        if self.name.trim().is_empty() {
            return Err(PointMassError::EmptyName);
        }
        // Field by field, in order, so that a limit is only compared with a checked partner.
        macro_rules! require {
            ($field:ident, |$v:ident| $ok:expr, $reason:expr) => {{
                let $v = self.$field;
                let ok: bool = $ok;
                if !$v.is_finite() || !ok {
                    return Err(PointMassError::InvalidParam {
                        field: stringify!($field),
                        value: $v,
                        reason: if $v.is_finite() {
                            $reason
                        } else {
                            "not finite"
                        },
                    });
                }
            }};
        }
        const POS: &str = "must be positive";
        const NONNEG: &str = "must not be negative";
        const ANGLE: &str = "must lie in (0, pi/2)";
        require!(mass_kg, |v| v > 0.0, POS);
        require!(wing_area_m2, |v| v > 0.0, POS);
        require!(air_density_kg_m3, |v| v > 0.0, POS);
        require!(cd0, |v| v >= 0.0, NONNEG);
        require!(induced_drag_k, |v| v >= 0.0, NONNEG);
        require!(cl_max, |v| v > 0.0, POS);
        require!(thrust_min_n, |v| v.is_finite(), "");
        require!(
            thrust_max_n,
            |v| v >= self.thrust_min_n,
            "below thrust_min_n"
        );
        require!(speed_min_m_s, |v| v > 0.0, POS);
        require!(
            speed_max_m_s,
            |v| v > self.speed_min_m_s,
            "not above speed_min_m_s"
        );
        require!(bank_max_rad, |v| v > 0.0 && v < FRAC_PI_2, ANGLE);
        require!(bank_rate_max_rad_s, |v| v > 0.0, POS);
        require!(
            load_factor_min,
            |v| (0.0..=1.0).contains(&v),
            "must lie in [0, 1]"
        );
        require!(load_factor_max, |v| v >= 1.0, "below 1 (no level flight)");
        require!(flight_path_max_rad, |v| v > 0.0 && v < FRAC_PI_2, ANGLE);
        Ok(())
    }
}

/// State of the point-mass model (eq. 30): position, `gamma`, `chi`, `V`.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct PmState {
    /// Position of the centre of gravity, m (`x, y, z` of eq. 30).
    pub pos_m: Vec3,
    /// Flight-path angle `gamma`, rad, positive climbing (eq. 30).
    pub flight_path_rad: f64,
    /// Heading `chi`, rad from north towards east (eq. 30).
    pub heading_rad: f64,
    /// Airspeed `V`, m/s (eq. 30).
    pub speed_m_s: f64,
}

/// Input of the point-mass model, `U = [phi, T, n]` (eq. 31).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct PmInput {
    /// Bank angle `phi`, rad, positive right wing down (turns right) (eq. 30).
    pub bank_rad: f64,
    /// Thrust `T`, N (eq. 30).
    pub thrust_n: f64,
    /// Load factor `n = L / (m g)` (eq. 30).
    pub load_factor: f64,
}

/// Lift coefficient `C_L = 2 n m g / (rho S V^2)` (eq. 38), `V` floored at [`SPEED_FLOOR_M_S`].
pub fn lift_coefficient(p: &PointMassParams, speed_m_s: f64, load_factor: f64) -> f64 {
    let v = speed_m_s.max(SPEED_FLOOR_M_S);
    2.0 * load_factor * p.mass_kg * G_M_S2 / (p.air_density_kg_m3 * p.wing_area_m2 * v * v)
}

/// Drag `D = 0.5 rho S C_D V^2`, `C_D = C_D0 + k C_L^2` (eq. 38), N; `V` floored at
/// [`SPEED_FLOOR_M_S`].
pub fn drag_n(p: &PointMassParams, speed_m_s: f64, load_factor: f64) -> f64 {
    let v = speed_m_s.max(SPEED_FLOOR_M_S);
    let cl = lift_coefficient(p, v, load_factor);
    0.5 * p.air_density_kg_m3 * p.wing_area_m2 * (p.cd0 + p.induced_drag_k * cl * cl) * v * v
}

/// State derivatives of eq. 30, `[x', y', z', gamma', chi', V']`, with the `gamma` row
/// `(g/V)(n cos(phi) - cos(gamma))`. `V` is floored at [`SPEED_FLOOR_M_S`] where it divides and
/// in the drag, `|cos(gamma)|` at [`COS_GAMMA_FLOOR`] in the `chi` row: no panic, no infinity.
pub fn derivatives(p: &PointMassParams, s: &PmState, u: &PmInput) -> [f64; 6] {
    let v = s.speed_m_s;
    let v_div = v.max(SPEED_FLOOR_M_S);
    let (sg, cg) = s.flight_path_rad.sin_cos();
    let (sc, cc) = s.heading_rad.sin_cos();
    let (sp, cp) = u.bank_rad.sin_cos();
    let cg_div = if cg.abs() < COS_GAMMA_FLOOR {
        COS_GAMMA_FLOOR.copysign(cg)
    } else {
        cg
    };
    [
        v * cg * cc,
        v * cg * sc,
        v * sg,
        G_M_S2 / v_div * (u.load_factor * cp - cg),
        G_M_S2 / v_div * (u.load_factor * sp / cg_div),
        (u.thrust_n - drag_n(p, v, u.load_factor)) / p.mass_kg - G_M_S2 * sg,
    ]
}

fn advance(s: &PmState, k: &[f64; 6], h: f64) -> PmState {
    PmState {
        pos_m: s.pos_m + Vec3::new(k[0], k[1], k[2]) * h,
        flight_path_rad: s.flight_path_rad + k[3] * h,
        heading_rad: s.heading_rad + k[4] * h,
        speed_m_s: s.speed_m_s + k[5] * h,
    }
}

/// One classical fourth-order Runge-Kutta step of eq. 30 over `dt_s`, the input held constant;
/// the heading of the result is wrapped into `[0, 2 pi)`.
pub fn step_rk4(p: &PointMassParams, s: &PmState, u: &PmInput, dt_s: f64) -> PmState {
    let k1 = derivatives(p, s, u);
    let k2 = derivatives(p, &advance(s, &k1, 0.5 * dt_s), u);
    let k3 = derivatives(p, &advance(s, &k2, 0.5 * dt_s), u);
    let k4 = derivatives(p, &advance(s, &k3, dt_s), u);
    let k: [f64; 6] = std::array::from_fn(|i| (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0);
    let mut out = advance(s, &k, dt_s);
    out.heading_rad = wrap_two_pi(out.heading_rad);
    out
}

/// Straight, constant-speed, constant-`gamma` (level at `gamma = 0`) input of eq. 30 at the
/// state's speed: `phi = 0`, `n = cos(gamma)`, `T = D + m g sin(gamma)` (eq. 36, 37 with zero
/// rates), clamped to the limits ([`clamp_input`]).
pub fn trim_input(p: &PointMassParams, s: &PmState) -> PmInput {
    let n = s.flight_path_rad.cos();
    let thrust_n = drag_n(p, s.speed_m_s, n) + p.mass_kg * G_M_S2 * s.flight_path_rad.sin();
    clamp_input(
        p,
        &PmInput {
            bank_rad: 0.0,
            thrust_n,
            load_factor: n,
        },
    )
}

/// The input of eq. 30 clamped into `|phi| <= bank_max`, `T` and `n` into their ranges;
/// a NaN component stays NaN (and [`input_within_limits`] is false for it). Never panics,
/// even for invalid limits.
pub fn clamp_input(p: &PointMassParams, u: &PmInput) -> PmInput {
    PmInput {
        bank_rad: clamp_to(u.bank_rad, -p.bank_max_rad, p.bank_max_rad),
        thrust_n: clamp_to(u.thrust_n, p.thrust_min_n, p.thrust_max_n),
        load_factor: clamp_to(u.load_factor, p.load_factor_min, p.load_factor_max),
    }
}

/// `x` into `[lo, hi]` without `f64::clamp`'s panic on bad bounds; NaN stays NaN.
fn clamp_to(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// True when every input of eq. 30 is finite and within its limit.
pub fn input_within_limits(p: &PointMassParams, u: &PmInput) -> bool {
    u.bank_rad.abs() <= p.bank_max_rad
        && (p.thrust_min_n..=p.thrust_max_n).contains(&u.thrust_n)
        && (p.load_factor_min..=p.load_factor_max).contains(&u.load_factor)
}

/// First and second time derivatives of the flat output `Y = [x, y, z]` (eq. 31-37).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatOutputs {
    /// `[x', y', z']`, m/s.
    pub vel_m_s: Vec3,
    /// `[x'', y'', z'']`, m/s^2.
    pub acc_m_s2: Vec3,
}

/// State, state rates and input recovered from the flat outputs (eq. 32-38).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inverse {
    /// `V`, `gamma`, `chi` (eq. 32-34); the position is zero (the flat outputs carry none).
    pub state: PmState,
    /// `gamma'`, rad/s.
    pub flight_path_rate_rad_s: f64,
    /// `chi'`, rad/s.
    pub heading_rate_rad_s: f64,
    /// `V'`, m/s^2.
    pub speed_rate_m_s2: f64,
    /// The input that flies the flat outputs (eq. 35-37), possibly outside the limits.
    pub input: PmInput,
    /// True when some component of `input` is outside its limit.
    pub clamped: bool,
    /// `input` clamped to the limits ([`clamp_input`]).
    pub input_clamped: PmInput,
}

/// Why the flatness inverse (eq. 32-38) has no answer.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InverseError {
    /// A component of the flat outputs is NaN or infinite.
    #[error("flatness inverse (eq. 32-37): flat output `{component}` is not finite ({value})")]
    NonFinite {
        /// `vel_m_s.x` ... `acc_m_s2.z`.
        component: &'static str,
        /// Its value.
        value: f64,
    },
    /// The speed is below [`INVERSE_SPEED_FLOOR_M_S`].
    #[error(
        "flatness inverse (eq. 32-34): speed {speed_m_s} m/s below {floor_m_s} m/s \
         (V -> 0, heading undefined)"
    )]
    SpeedTooLow {
        /// `|Y'|`, m/s.
        speed_m_s: f64,
        /// The floor, m/s.
        floor_m_s: f64,
    },
    /// `|gamma|` is within [`VERTICAL_MARGIN_RAD`] of `pi/2`.
    #[error(
        "flatness inverse (eq. 33-35): flight-path angle {flight_path_rad} rad within \
         {margin_rad} rad of +-pi/2 (vertical flight, heading undefined)"
    )]
    Vertical {
        /// `gamma`, rad.
        flight_path_rad: f64,
        /// The margin, rad.
        margin_rad: f64,
    },
    /// The flat outputs are finite but so large that a result overflowed.
    #[error("flatness inverse (eq. 32-38): `{quantity}` overflowed for finite flat outputs")]
    Overflow {
        /// The quantity that is not finite.
        quantity: &'static str,
    },
}

/// Flatness inverse of eq. 30 (eq. 32-38), in forms that stay correct where the paper's do not.
///
/// - `V = |Y'|` (eq. 32);
/// - `gamma = atan2(z', |(x', y')|)`, equal to eq. 33's `asin(z'/V)` (ratio clamped to [-1, 1])
///   but well conditioned near `+-pi/2`;
/// - `chi = atan2(y', x')` in `[0, 2 pi)`: eq. 34's `asin(y'/(V cos gamma))` only covers
///   `|chi| <= pi/2` and cannot tell a southbound track from a northbound one;
/// - `V' = Y'.Y''/V`, `gamma' = (z'' V - z' V') / (V^2 cos gamma)`,
///   `chi' = (x' y'' - y' x'') / (x'^2 + y'^2)`;
/// - `phi = atan2(chi' V cos gamma, g cos gamma + V gamma')`: eq. 35 with the quadrant kept, so
///   `n >= 0` always and `|phi| > pi/2` means inverted flight (a pushover below zero g);
/// - `n = sqrt((g cos gamma + V gamma')^2 + (V chi' cos gamma)^2) / g`, equal to eq. 36 without
///   its division by `cos(phi)`;
/// - `T = D + m V' + m g sin gamma` (eq. 37, 38).
///
/// `p` is assumed valid ([`PointMassParams::validate`]). `Ok` never holds a NaN or infinity.
pub fn inverse(p: &PointMassParams, f: &FlatOutputs) -> Result<Inverse, InverseError> {
    let (v, a) = (f.vel_m_s, f.acc_m_s2);
    let comps = [
        ("vel_m_s.x", v.x),
        ("vel_m_s.y", v.y),
        ("vel_m_s.z", v.z),
        ("acc_m_s2.x", a.x),
        ("acc_m_s2.y", a.y),
        ("acc_m_s2.z", a.z),
    ];
    if let Some(&(component, value)) = comps.iter().find(|(_, x)| !x.is_finite()) {
        return Err(InverseError::NonFinite { component, value });
    }
    let vh = v.x.hypot(v.y);
    let speed = vh.hypot(v.z);
    if speed < INVERSE_SPEED_FLOOR_M_S {
        return Err(InverseError::SpeedTooLow {
            speed_m_s: speed,
            floor_m_s: INVERSE_SPEED_FLOOR_M_S,
        });
    }
    if !speed.is_finite() {
        return Err(InverseError::Overflow { quantity: "speed" });
    }
    let gamma = v.z.atan2(vh);
    if FRAC_PI_2 - gamma.abs() < VERTICAL_MARGIN_RAD {
        return Err(InverseError::Vertical {
            flight_path_rad: gamma,
            margin_rad: VERTICAL_MARGIN_RAD,
        });
    }
    let (sin_g, cos_g) = (v.z / speed, vh / speed);
    // Unit vectors first, so that no product of two large components overflows.
    let speed_rate = (v.x / speed) * a.x + (v.y / speed) * a.y + sin_g * a.z;
    let gamma_rate = (a.z - speed_rate * sin_g) / vh;
    let heading_rate = ((v.x / vh) * a.y - (v.y / vh) * a.x) / vh;
    let lift_vertical = G_M_S2 * cos_g + speed * gamma_rate; // g n cos(phi)
    let lift_side = heading_rate * vh; // g n sin(phi) = V chi' cos(gamma)
    let bank_rad = lift_side.atan2(lift_vertical);
    let load_factor = lift_vertical.hypot(lift_side) / G_M_S2;
    let thrust_n =
        drag_n(p, speed, load_factor) + p.mass_kg * speed_rate + p.mass_kg * G_M_S2 * sin_g;
    let results = [
        ("speed rate", speed_rate),
        ("flight-path rate", gamma_rate),
        ("heading rate", heading_rate),
        ("bank", bank_rad),
        ("load factor", load_factor),
        ("thrust", thrust_n),
    ];
    if let Some(&(quantity, _)) = results.iter().find(|(_, x)| !x.is_finite()) {
        return Err(InverseError::Overflow { quantity });
    }
    let input = PmInput {
        bank_rad,
        thrust_n,
        load_factor,
    };
    Ok(Inverse {
        state: PmState {
            pos_m: Vec3::ZERO,
            flight_path_rad: gamma,
            heading_rad: wrap_two_pi(v.y.atan2(v.x)),
            speed_m_s: speed,
        },
        flight_path_rate_rad_s: gamma_rate,
        heading_rate_rad_s: heading_rate,
        speed_rate_m_s2: speed_rate,
        input,
        clamped: !input_within_limits(p, &input),
        input_clamped: clamp_input(p, &input),
    })
}
