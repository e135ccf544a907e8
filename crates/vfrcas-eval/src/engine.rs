//! One encounter flown under one configuration, with its metrics accumulated on the fly (no
//! histories): coordinated turns with a first-order, rate-limited bank (the
//! [`vfrcas_sim::flight`] model, the aircraft of `vfrcas simulate` and `vfrcas demo` too), the
//! DMS at 5 Hz, a pilot response delay, and sensor noise and latency on the
//! intruder's state.

use super::encounter::{Encounter, Mission, Start};
use super::rng::Rng;
use crate::rules::{judge, Judged};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use vfrcas_core::aircraft::AircraftLimits;
use vfrcas_core::dms::advise::{side_allowed, Ra, Rule};
use vfrcas_core::dms::assess::Encounter as Kind;
use vfrcas_core::dms::{AlertLevel, Command, CycleOutput, Dms, DmsConfig, VerticalReason};
use vfrcas_core::geometry::{heading_unit, Vec3};
use vfrcas_core::pointmass::{step_rk4, PmState, PointMassParams};
use vfrcas_core::separation::{is_nmac, WellClear};
use vfrcas_core::traffic::{AircraftState, Category, Intruder};
use vfrcas_planner::cost::Obstacle;
use vfrcas_planner::planner::{velocity, Line, PlannerConfig, Reference};
use vfrcas_sim::flight::Aircraft;
use vfrcas_sim::pilot::Pilot;

/// Step of the evaluation loop and the DMS period, s.
pub const DT_S: f64 = 0.2;

/// One configuration of the evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Configuration {
    /// Its name in the report.
    pub name: String,
    /// The ownship runs the DMS.
    #[serde(default)]
    pub ownship_equipped: bool,
    /// The intruder runs the DMS too.
    #[serde(default)]
    pub intruder_equipped: bool,
    /// Time from an advisory to the aircraft following it, s (0 for autonomous, about 5 for a
    /// remote pilot, 12.5 for a pilot, the paper's figure).
    #[serde(default)]
    pub response_delay_s: f64,
    /// Standard deviation of the noise on the intruder's position as the DMS sees it, m.
    #[serde(default)]
    pub noise_position_m: f64,
    /// Standard deviation of the noise on the intruder's velocity, m/s.
    #[serde(default)]
    pub noise_velocity_m_s: f64,
    /// Age of the intruder's state when the DMS sees it, s.
    #[serde(default)]
    pub latency_s: f64,
    /// The ownship is a planner-flown UAV (Section 7): the local trajectory planner avoids the
    /// intruder's protection sphere and tracks the DMS's manoeuvres. Its point-mass model has the
    /// Aerosonde's mass and aerodynamics with the speed range widened to 0.6-1.3 times the
    /// encounter's speed and the thrust limit scaled with the square of the top speed.
    #[serde(default)]
    pub planner: bool,
    /// Radius of the intruder's protection sphere for the planner, m.
    #[serde(default = "default_protection")]
    pub protection_radius_m: f64,
}

fn default_protection() -> f64 {
    150.0
}

impl Configuration {
    /// Checks the values; the error names the configuration and the field.
    pub fn validate(&self) -> Result<(), String> {
        for (f, v) in [
            ("response_delay_s", self.response_delay_s),
            ("noise_position_m", self.noise_position_m),
            ("noise_velocity_m_s", self.noise_velocity_m_s),
            ("latency_s", self.latency_s),
        ] {
            if !(v.is_finite() && (0.0..=120.0).contains(&v)) {
                return Err(format!(
                    "configuration '{}': {f} must be in [0, 120], got {v}",
                    self.name
                ));
            }
        }
        if self.planner
            && (!self.ownship_equipped || self.intruder_equipped || self.response_delay_s > 0.0)
        {
            return Err(format!("configuration '{}': planner needs ownship_equipped, an unequipped intruder and no response delay", self.name));
        }
        if !(self.protection_radius_m.is_finite() && self.protection_radius_m > 0.0) {
            return Err(format!(
                "configuration '{}': protection_radius_m must be positive",
                self.name
            ));
        }
        if self.name.is_empty() {
            return Err("configuration: empty name".into());
        }
        Ok(())
    }
}

/// What one encounter under one configuration gave.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outcome {
    /// Minimum horizontal separation, m.
    pub min_horizontal_m: f64,
    /// Vertical separation at that time, m.
    pub vertical_at_min_m: f64,
    /// Time of the minimum horizontal separation, s.
    pub t_min_s: f64,
    /// Minimum 3-D distance, m.
    pub min_distance_m: f64,
    /// Ever inside the NMAC volume.
    pub nmac: bool,
    /// Ever lost DO-365 well clear.
    pub loss_of_well_clear: bool,
    /// Ever lost the small-UAS well clear.
    pub loss_of_well_clear_small: bool,
    /// Time of the ownship's first advisory, s.
    pub first_alert_s: Option<f64>,
    /// Largest horizontal distance of the ownship from where its mission alone would have put it, m.
    pub max_deviation_m: f64,
    /// Advisory changes of the ownship (turns, holds, level-offs).
    pub advisories: u32,
    /// Of those, the ones that keep to the rules of the air for their encounter type.
    pub compliant: u32,
    /// The ownship flew an avoidance manoeuvre.
    pub manoeuvred: bool,
    /// The ownship was given a resolution (not only traffic information): see
    /// [`vfrcas_core::dms::AlertLevel`].
    pub resolution: bool,
    /// The ownship was commanded a vertical escape (`vfrcas_core::dms::vertical`).
    pub vertical_escape: bool,
    /// ... of those, one that guarded a turn against a late turn of the traffic
    /// (`VerticalReason::LateTurn`).
    pub late_turn_vertical: bool,
    /// The ownship's first advisory, judged by the independent [`crate::rules`] classifier
    /// from the true states of that cycle.
    pub first: Option<FirstAdvisory>,
}

/// The ownship's first advisory and the encounter the rules of the air make of that moment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirstAdvisory {
    /// The encounter by the rules ([`crate::rules::judge`]), not by the DMS.
    pub judged: Judged,
    /// The advisory.
    pub ra: Ra,
    /// The rule the DMS gave for it.
    pub rule: Rule,
}

struct Body {
    ac: Aircraft,
    vz_target: f64,
    mission_heading: f64,
    mission_ref: f64,
    mission: Mission,
    mission_started: bool,
    displaced: bool,
    dms: Option<Dms>,
    queue: VecDeque<(f64, Option<Command>)>,
    active: Option<(Command, f64)>,
}

impl Body {
    fn new(s: &Start, dms: Option<Dms>) -> Self {
        Self {
            ac: Aircraft::new(s.pos_m, s.heading_rad, s.speed_m_s, s.vertical_speed_m_s),
            vz_target: s.vertical_speed_m_s,
            mission_heading: s.heading_rad,
            mission_ref: s.heading_rad,
            mission: s.mission.clone(),
            mission_started: false,
            displaced: false,
            dms,
            queue: VecDeque::new(),
            active: None,
        }
    }

    fn state(&self) -> AircraftState {
        let h = heading_unit(self.ac.psi) * self.ac.v;
        AircraftState {
            pos_m: self.ac.pos,
            vel_m_s: Vec3::new(h.x, h.y, self.ac.vz),
        }
    }

    /// One step of flight: the delayed command if any, else the mission.
    fn fly(&mut self, t: f64, delay: f64, limits: &AircraftLimits) {
        // the command issued `delay` ago is the one followed now
        while self
            .queue
            .front()
            .is_some_and(|(ti, _)| *ti <= t - delay + 1e-9)
        {
            let (ti, c) = self.queue.pop_front().expect("checked");
            self.active = c.map(|c| (c, ti));
        }
        let mut rate_ff = 0.0;
        let psi_ref = match self.active {
            // behind a delay, the interface's follower: it flies the published guidance rate
            // `commanded_heading_rate_rad_s` issued `delay` ago, with no heading loop of its
            // own (as an outside harness or a remote pilot on a lagging link would)
            Some((c, _)) if delay > 0.0 => {
                self.displaced = true;
                rate_ff = c.guidance_rate_rad_s;
                self.ac.psi
            }
            // autonomous: the autopilot steers to the published heading on the DMS's cycle
            Some((c, ti)) => {
                self.displaced = true;
                rate_ff = c.heading_rate_rad_s;
                c.heading_rad + c.heading_rate_rad_s * (t - delay - ti)
            }
            None => match &self.mission {
                Mission::Straight {
                    t_s,
                    turn_rad,
                    vertical_speed_m_s,
                } => {
                    if !self.mission_started && t >= *t_s {
                        self.mission_started = true;
                        self.mission_heading += turn_rad;
                        if let Some(vs) = vertical_speed_m_s {
                            self.vz_target = *vs;
                        }
                    }
                    let step = 3f64.to_radians() * DT_S;
                    let slew = (self.mission_heading - self.mission_ref).clamp(-step, step);
                    self.mission_ref += slew;
                    rate_ff = slew / DT_S;
                    self.mission_ref
                }
                Mission::Recorded {
                    dt_s,
                    pos_m,
                    trk_gs_vs,
                } => {
                    let i = ((t / dt_s).round() as usize).min(trk_gs_vs.len() - 1);
                    let (trk, gs, vs) = trk_gs_vs[i];
                    self.ac.v = gs;
                    self.vz_target = vs;
                    if !self.displaced {
                        // never commanded: the recording itself
                        let j = (((t + DT_S) / dt_s).round() as usize).min(pos_m.len() - 1);
                        self.ac.pos = pos_m[j];
                        self.ac.psi = trk;
                        self.ac.vz = vs;
                        return;
                    }
                    trk
                }
            },
        };
        // a vertical escape's climb or descent while it is commanded, then the mission's
        let vz_target = self
            .active
            .and_then(|(c, _)| c.vertical_speed_m_s)
            .unwrap_or(self.vz_target);
        self.ac.step(limits, psi_ref, rate_ff, vz_target, DT_S);
    }
}

/// The sensor model: what one aircraft's DMS sees of another, `latency_s` old and with Gaussian
/// noise (the vertical components at 0.3 of the horizontal standard deviation).
struct Sensor {
    lag: usize,
    history: VecDeque<AircraftState>,
    position_sd_m: f64,
    velocity_sd_m_s: f64,
}

impl Sensor {
    fn new(cfg: &Configuration) -> Self {
        let lag = (cfg.latency_s / DT_S).round() as usize;
        Self {
            lag,
            history: VecDeque::with_capacity(lag + 2),
            position_sd_m: cfg.noise_position_m,
            velocity_sd_m_s: cfg.noise_velocity_m_s,
        }
    }

    /// Records the other aircraft's true state of this step.
    fn record(&mut self, s: AircraftState) {
        self.history.push_back(s);
        if self.history.len() > self.lag + 1 {
            self.history.pop_front();
        }
    }

    /// The state as sensed now (no draw from `rng` without noise).
    fn sensed(&self, rng: &mut Rng) -> AircraftState {
        let s = self.history.front().copied().unwrap_or_default();
        if self.position_sd_m == 0.0 && self.velocity_sd_m_s == 0.0 {
            return s;
        }
        let n = |rng: &mut Rng, sd: f64| {
            Vec3::new(
                rng.normal() * sd,
                rng.normal() * sd,
                rng.normal() * sd * 0.3,
            )
        };
        AircraftState {
            pos_m: s.pos_m + n(rng, self.position_sd_m),
            vel_m_s: s.vel_m_s + n(rng, self.velocity_sd_m_s),
        }
    }
}

/// The ownship's position under its mission alone at time `t` (the undisturbed path).
fn nominal(s: &Start, t: f64) -> Vec3 {
    match &s.mission {
        Mission::Straight { .. } => s.pos_m + heading_unit(s.heading_rad) * (s.speed_m_s * t),
        Mission::Recorded { dt_s, pos_m, .. } => {
            pos_m[((t / dt_s).round() as usize).min(pos_m.len() - 1)]
        }
    }
}

impl Outcome {
    fn start() -> Self {
        Outcome {
            min_horizontal_m: f64::INFINITY,
            min_distance_m: f64::INFINITY,
            ..Default::default()
        }
    }

    /// One step's separations and the ownship's deviation from its mission path. With the
    /// previous sample `prev` (the pair's states one step `dt` before), the closest approach
    /// between the two samples counts too: the relative motion over the step taken straight,
    /// `d(s) = d0 + (d1 - d0) s`, `s` in [0, 1], its minima found in closed form (the NMAC
    /// cylinder and the well-clear volume as intervals of `s`), so a pair that passes its CPA
    /// mid-step is scored as an outside scorer that interpolates finely scores it.
    fn record(
        &mut self,
        t: f64,
        so: &AircraftState,
        si: &AircraftState,
        th: &Thresholds,
        nominal_m: Vec3,
        prev: Option<(&AircraftState, &AircraftState, f64)>,
    ) {
        let d = si.pos_m - so.pos_m;
        let h = d.horizontal_norm();
        if h < self.min_horizontal_m {
            self.min_horizontal_m = h;
            self.vertical_at_min_m = d.z.abs();
            self.t_min_s = t;
        }
        self.min_distance_m = self.min_distance_m.min(d.norm());
        self.nmac |= is_nmac(h, d.z);
        self.loss_of_well_clear |= th.well_clear.lost(so, si);
        self.loss_of_well_clear_small |= th.well_clear_small.lost(so, si);
        if let Some((po, pi, dt)) = prev {
            let d0 = pi.pos_m - po.pos_m;
            let seg = Segment { d0, step: d - d0 };
            let s = seg.closest_horizontal();
            let hs = seg.at(s);
            if hs.horizontal_norm() < self.min_horizontal_m {
                self.min_horizontal_m = hs.horizontal_norm();
                self.vertical_at_min_m = hs.z.abs();
                self.t_min_s = t - dt * (1.0 - s);
            }
            self.min_distance_m = self.min_distance_m.min(seg.at(seg.closest()).norm());
            self.nmac |= seg.enters_nmac();
            self.loss_of_well_clear |= seg.loses_well_clear(&th.well_clear, dt);
            self.loss_of_well_clear_small |= seg.loses_well_clear(&th.well_clear_small, dt);
        }
        self.max_deviation_m = self
            .max_deviation_m
            .max((so.pos_m - nominal_m).horizontal_norm());
    }
}

/// The relative position over one step taken straight: `d(s) = d0 + step s`, `s` in [0, 1].
struct Segment {
    d0: Vec3,
    step: Vec3,
}

/// The part of [0, 1] where `a s^2 + b s + c < 0` (`a >= 0`), as an open interval.
fn below_zero(a: f64, b: f64, c: f64) -> Option<(f64, f64)> {
    let (lo, hi) = if a <= 1e-12 * (b.abs() + c.abs()).max(1e-300) {
        // linear (or constant)
        if b.abs() <= f64::MIN_POSITIVE {
            return (c < 0.0).then_some((0.0, 1.0));
        }
        let r = -c / b;
        if b > 0.0 {
            (f64::NEG_INFINITY, r)
        } else {
            (r, f64::INFINITY)
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc <= 0.0 {
            return None;
        }
        let q = disc.sqrt();
        ((-b - q) / (2.0 * a), (-b + q) / (2.0 * a))
    };
    let (lo, hi) = (lo.max(0.0), hi.min(1.0));
    (lo < hi).then_some((lo, hi))
}

fn meet(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> Option<(f64, f64)> {
    let ((a0, a1), (b0, b1)) = (a?, b?);
    let (lo, hi) = (a0.max(b0), a1.min(b1));
    (lo < hi).then_some((lo, hi))
}

impl Segment {
    fn at(&self, s: f64) -> Vec3 {
        self.d0 + self.step * s
    }

    fn h2(v: Vec3) -> f64 {
        v.x * v.x + v.y * v.y
    }

    fn hdot(a: Vec3, b: Vec3) -> f64 {
        a.x * b.x + a.y * b.y
    }

    /// `s` of the smallest horizontal distance.
    fn closest_horizontal(&self) -> f64 {
        vfrcas_core::geometry::horizontal_closest_s(self.d0, self.step, 1.0)
    }

    /// `s` of the smallest 3-D distance.
    fn closest(&self) -> f64 {
        let a = self.step.dot(self.step);
        if a <= 0.0 {
            return 0.0;
        }
        (-self.d0.dot(self.step) / a).clamp(0.0, 1.0)
    }

    /// Where `|d_z(s)| < limit`.
    fn within_vertical(&self, limit: f64) -> Option<(f64, f64)> {
        // (z0 + dz s)^2 - limit^2 < 0
        let (z0, dz) = (self.d0.z, self.step.z);
        below_zero(dz * dz, 2.0 * z0 * dz, z0 * z0 - limit * limit)
    }

    /// Where the horizontal distance is below `limit`.
    fn within_horizontal(&self, limit: f64) -> Option<(f64, f64)> {
        below_zero(
            Self::h2(self.step),
            2.0 * Self::hdot(self.d0, self.step),
            Self::h2(self.d0) - limit * limit,
        )
    }

    /// Inside the NMAC cylinder at some `s` in [0, 1].
    fn enters_nmac(&self) -> bool {
        use vfrcas_core::separation::{NMAC_HORIZONTAL_M, NMAC_VERTICAL_M};
        meet(
            self.within_horizontal(NMAC_HORIZONTAL_M),
            self.within_vertical(NMAC_VERTICAL_M),
        )
        .is_some()
    }

    /// Loses well clear ([`WellClear::lost`]) at some `s` in [0, 1], with the segment's own
    /// relative velocity `step / dt`: vertically within the threshold and either horizontally
    /// within DMOD, or converging with `tau_mod <= T` and the line's HMD under DMOD
    /// (`tau_mod <= T` is `DMOD^2 - r^2 >= T r r_dot` while converging, a quadratic in `s`).
    fn loses_well_clear(&self, wc: &WellClear, dt: f64) -> bool {
        let vertical = self.within_vertical(wc.vertical_m);
        if vertical.is_none() {
            return false;
        }
        let dmod = wc.horizontal_m;
        if meet(self.within_horizontal(dmod), vertical).is_some() {
            return true;
        }
        let a = Self::h2(self.step);
        if a <= 0.0 || dt <= 0.0 {
            return false;
        }
        let b0 = Self::hdot(self.d0, self.step);
        // converging: d(s) . step < 0  <=>  s < -b0 / a
        let converging = below_zero(0.0, a, b0);
        // the line's horizontal miss distance
        let cross = self.d0.x * self.step.y - self.d0.y * self.step.x;
        if cross * cross / a >= dmod * dmod {
            return false;
        }
        let k = wc.tau_mod_s / dt;
        let tau = below_zero(
            a,
            2.0 * b0 + k * a,
            Self::h2(self.d0) - dmod * dmod + k * b0,
        );
        meet(meet(converging, tau), vertical).is_some()
    }
}

/// The thresholds an evaluation uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thresholds {
    /// DO-365 well clear.
    pub well_clear: WellClear,
    /// The small-UAS variant.
    pub well_clear_small: WellClear,
}

/// Flies `e` under `cfg`. `noise_seed` seeds the sensor noise. `path`, when given, receives
/// both aircraft's positions every step (for the plots of the worst encounters).
pub fn fly(
    e: &Encounter,
    cfg: &Configuration,
    dms_cfg: &DmsConfig,
    th: &Thresholds,
    noise_seed: u64,
    mut path: Option<&mut Vec<(Vec3, Vec3)>>,
) -> Outcome {
    if cfg.planner {
        return fly_planner(e, cfg, dms_cfg, th, noise_seed, path);
    }
    let make = |cat: Category, equipped: bool| {
        equipped.then(|| {
            let mut c = dms_cfg.clone();
            c.ownship.category = cat;
            // the DMS knows how far behind its follower is (the guidance gain, dms/guidance.rs)
            c.ownship.response_delay_s = cfg.response_delay_s;
            Dms::new(c).expect("validated configuration")
        })
    };
    let limits = dms_cfg.ownship.limits.clone();
    let mut own = Body::new(&e.own, make(Category::Powered, cfg.ownship_equipped));
    let mut intr = Body::new(&e.intruder, make(e.category, cfg.intruder_equipped));
    let mut rng = Rng::for_encounter(noise_seed, e.index);
    // what the ownship's DMS sees of the intruder, and the intruder's of the ownship
    let (mut of_intruder, mut of_own) = (Sensor::new(cfg), Sensor::new(cfg));
    let mut out = CycleOutput::default();
    let mut o = Outcome::start();
    let mut last_ra = Ra::None;
    let steps = (e.duration_s / DT_S).round() as usize;
    let ids = ["ownship".to_string(), "intruder".to_string()];
    let mut prev: Option<(AircraftState, AircraftState)> = None;
    for k in 0..=steps {
        let t = k as f64 * DT_S;
        let (so, si) = (own.state(), intr.state());
        of_intruder.record(si);
        of_own.record(so);
        for (which, me, sensor, other_cat) in [
            (0usize, &mut own, &of_intruder, e.category),
            (1usize, &mut intr, &of_own, Category::Powered),
        ] {
            let Some(dms) = me.dms.as_mut() else { continue };
            let mine = if which == 0 { so } else { si };
            let traffic = [Intruder {
                id: ids[1 - which].clone(),
                state: sensor.sensed(&mut rng),
                category: other_cat,
            }];
            if dms.step_into(t, &mine, &traffic, &mut out).is_err() {
                // an implausible noisy state: the cycle is skipped, as on board
                continue;
            }
            if which == 0 {
                let adv = out.advisory;
                if adv.ra != Ra::None && o.first.is_none() {
                    o.first = Some(FirstAdvisory {
                        judged: judge(&so, dms_cfg.ownship.category, &si, e.category),
                        ra: adv.ra,
                        rule: adv.rule,
                    });
                }
                o.resolution |= out.alert_level() >= AlertLevel::Resolution;
                if adv.ra != last_ra {
                    if adv.ra != Ra::None {
                        o.advisories += 1;
                        o.compliant += u32::from(
                            side_allowed(adv.encounter, adv.rule, adv.ra)
                                && adv.encounter != Kind::None,
                        );
                        o.first_alert_s.get_or_insert(t);
                    }
                    last_ra = adv.ra;
                }
                o.manoeuvred |= out.command.is_some_and(|c| c.started);
                let vertical = out.command.is_some_and(|c| c.vertical_speed_m_s.is_some());
                o.vertical_escape |= vertical;
                o.late_turn_vertical |= vertical
                    && dms
                        .plan()
                        .and_then(|p| p.vertical)
                        .is_some_and(|v| v.reason == VerticalReason::LateTurn);
            }
            me.queue.push_back((t, out.command));
        }
        if let Some(p) = path.as_deref_mut() {
            p.push((so.pos_m, si.pos_m));
        }
        o.record(
            t,
            &so,
            &si,
            th,
            nominal(&e.own, t),
            prev.as_ref().map(|(a, b)| (a, b, DT_S)),
        );
        prev = Some((so, si));
        own.fly(
            t,
            if cfg.ownship_equipped {
                cfg.response_delay_s
            } else {
                0.0
            },
            &limits,
        );
        intr.fly(
            t,
            if cfg.intruder_equipped {
                cfg.response_delay_s
            } else {
                0.0
            },
            &limits,
        );
    }
    o
}

/// Re-planning period of the planner configuration, in evaluation steps (2 s).
const REPLAN_STEPS: usize = 10;

/// The point-mass aircraft of the planner configuration for an ownship flying `speed_m_s`.
fn planner_aircraft(speed_m_s: f64) -> PointMassParams {
    let mut p = PointMassParams::aerosonde();
    p.speed_min_m_s = p.speed_min_m_s.min(0.6 * speed_m_s);
    p.speed_max_m_s = p.speed_max_m_s.max(1.3 * speed_m_s);
    p.thrust_max_n *= (p.speed_max_m_s / 35.0).powi(2).max(1.0);
    p
}

/// `fly` for the planner configuration: the ownship is a point mass flown by the planner with
/// the DMS (see [`Configuration::planner`]); the intruder flies its mission.
fn fly_planner(
    e: &Encounter,
    cfg: &Configuration,
    dms_cfg: &DmsConfig,
    th: &Thresholds,
    noise_seed: u64,
    mut path: Option<&mut Vec<(Vec3, Vec3)>>,
) -> Outcome {
    let params = planner_aircraft(e.own.speed_m_s);
    let limits = dms_cfg.ownship.limits.clone();
    let v = e.own.speed_m_s.max(1.0);
    let mut state = PmState {
        pos_m: e.own.pos_m,
        flight_path_rad: (e.own.vertical_speed_m_s / v).atan(),
        heading_rad: e.own.heading_rad,
        speed_m_s: e.own.speed_m_s,
    };
    let mission = Line {
        start_m: e.own.pos_m,
        vel_m_s: heading_unit(e.own.heading_rad) * e.own.speed_m_s
            + Vec3::new(0.0, 0.0, e.own.vertical_speed_m_s),
    };
    let mut o = Outcome::start();
    let Ok(mut pilot) = Pilot::new(
        PlannerConfig::default(),
        params.clone(),
        Some(dms_cfg),
        &state,
    ) else {
        return o;
    };
    let mut intr = Body::new(&e.intruder, None);
    let mut rng = Rng::for_encounter(noise_seed, e.index);
    let mut sensor = Sensor::new(cfg);
    let steps = (e.duration_s / DT_S).round() as usize;
    let mut prev: Option<(AircraftState, AircraftState)> = None;
    for k in 0..=steps {
        let t = k as f64 * DT_S;
        let so = AircraftState {
            pos_m: state.pos_m,
            vel_m_s: velocity(&state),
        };
        let si = intr.state();
        sensor.record(si);
        let seen = sensor.sensed(&mut rng);
        let traffic = [Intruder {
            id: "intruder".into(),
            state: seen,
            category: e.category,
        }];
        let before = pilot.advisories.len();
        if pilot.dms_cycle(t, &state, &traffic).is_ok()
            && pilot.advisories.len() > before
            && pilot.last_ra() != Ra::None
        {
            o.advisories += 1;
            o.first_alert_s.get_or_insert(t);
        }
        o.manoeuvred |= pilot.following_manoeuvre();
        if k % REPLAN_STEPS == 0 {
            let obstacles = [Obstacle {
                center_m: seen.pos_m,
                vel_m_s: seen.vel_m_s,
                radius_m: cfg.protection_radius_m,
            }];
            // a state the planner refuses (a stall on the way) keeps the previous plan
            let _ = pilot.replan(t, &state, &mission, &obstacles);
        }
        if let Some(p) = path.as_deref_mut() {
            p.push((so.pos_m, si.pos_m));
        }
        o.record(
            t,
            &so,
            &si,
            th,
            mission.at(t).0,
            prev.as_ref().map(|(a, b)| (a, b, DT_S)),
        );
        prev = Some((so, si));
        let input = pilot.command(t, DT_S);
        state = step_rk4(&params, &state, &input, DT_S);
        intr.fly(t, 0.0, &limits);
    }
    o.compliant = pilot.compliant;
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The scenarios (`vfrcas_sim::run`) and the evaluation fly one aircraft: the same two
    /// scripted turns with climbs and descents, flown by both at the evaluation's step, give the
    /// same paths. This fails if either loop gets a bank, turn or climb model of its own again
    /// (with the former Euler bank of the scenarios the paths part by 0.38 m here; they now agree
    /// to 1.3e-12 m).
    #[test]
    fn scenarios_and_evaluation_fly_the_same_aircraft() {
        let toml = format!(
            r#"
name = "same-aircraft"
duration_s = 60
dt_s = {DT_S}
dms_period_s = {DT_S}

[[aircraft]]
id = "a"
pos_m = [0, 0, 1000]
speed_m_s = 50
heading_deg = 350
script = [{{ t_s = 10, turn_deg = 90, vertical_speed_m_s = 3 }}]

[[aircraft]]
id = "b"
pos_m = [-6000, 6000, 1200]
speed_m_s = 30
heading_deg = 200
script = [{{ t_s = 5, turn_deg = -120, vertical_speed_m_s = -2 }}]
"#
        );
        let s = vfrcas_sim::scenario::parse(&toml, "same-aircraft.toml").expect("valid");
        let r = vfrcas_sim::run::run(&s).expect("flies");
        let start = |i: usize, t_s: f64, turn_deg: f64, vz: f64| Start {
            pos_m: s.aircraft[i].pos_m,
            heading_rad: s.aircraft[i].heading_rad,
            speed_m_s: s.aircraft[i].spec.speed_m_s,
            vertical_speed_m_s: 0.0,
            mission: Mission::Straight {
                t_s,
                turn_rad: turn_deg.to_radians(),
                vertical_speed_m_s: Some(vz),
            },
        };
        let e = Encounter {
            index: 0,
            own: start(0, 10.0, 90.0, 3.0),
            intruder: start(1, 5.0, -120.0, -2.0),
            category: Category::Powered,
            duration_s: 60.0,
        };
        let cfg = Configuration {
            name: "unequipped".into(),
            ownship_equipped: false,
            intruder_equipped: false,
            response_delay_s: 0.0,
            noise_position_m: 0.0,
            noise_velocity_m_s: 0.0,
            latency_s: 0.0,
            planner: false,
            protection_radius_m: default_protection(),
        };
        let th = Thresholds {
            well_clear: WellClear::default(),
            well_clear_small: WellClear::default(),
        };
        let mut path = Vec::new();
        fly(&e, &cfg, &DmsConfig::default(), &th, 1, Some(&mut path));
        let (a, b) = (&r.tracks[0].1, &r.tracks[1].1);
        assert_eq!((path.len(), a.len(), b.len()), (301, 301, 301));
        // the standard-rate turns did happen: banks of 0.26 and -0.16 rad
        assert!(a.iter().any(|x| x.bank_rad > 0.25) && b.iter().any(|x| x.bank_rad < -0.15));
        let worst = path
            .iter()
            .zip(a.iter().zip(b))
            .map(|((po, pi), (sa, sb))| (*po - sa.pos_m).norm().max((*pi - sb.pos_m).norm()))
            .fold(0.0, f64::max);
        // only the scenarios' heading wrap into [0, 2 pi) differs, in the last bits
        assert!(worst < 1e-6, "the paths part by {worst} m");
    }

    /// Two aircraft cross at right angles, 283 m/s each (400 m/s relative, 80 m a step), with
    /// a horizontal miss of 148 m (inside the NMAC's 152.4 m) at a CPA exactly between two
    /// samples: the samples, 40 m either side of the CPA, are 153.3 m apart, outside. The
    /// sampled minimum misses the NMAC; the between-samples one finds it, at the right time
    /// and distance. A fine interpolation (10,000 points on the step) is the independent
    /// reference.
    #[test]
    fn a_cpa_between_two_samples_is_found() {
        let th = Thresholds {
            well_clear: WellClear::default(),
            well_clear_small: WellClear {
                horizontal_m: 152.0,
                tau_mod_s: 0.0,
                vertical_m: 50.0,
            },
        };
        let v = 400.0 / 2f64.sqrt();
        // ownship north, intruder east; their relative line passes 148 m from the origin
        let at = |t: f64| {
            let own = AircraftState::new([v * t, 0.0, 1000.0], [v, 0.0, 0.0]);
            let off = 148.0 * 2f64.sqrt();
            let intr = AircraftState::new([off, v * t, 1010.0], [0.0, v, 0.0]);
            (own, intr)
        };
        // the CPA: relative position (off - v t, v t) closest to the origin at t = off / (2 v)
        let t_cpa = 148.0 * 2f64.sqrt() / (2.0 * v);
        let (t0, t1) = (t_cpa - 0.5 * DT_S, t_cpa + 0.5 * DT_S);
        let ((o0, i0), (o1, i1)) = (at(t0), at(t1));
        let mut sampled = Outcome::start();
        sampled.record(t0, &o0, &i0, &th, o0.pos_m, None);
        sampled.record(t1, &o1, &i1, &th, o1.pos_m, None);
        assert!(
            !sampled.nmac,
            "the samples alone: {} m",
            sampled.min_horizontal_m
        );
        assert!(sampled.min_horizontal_m > 153.0);
        let mut exact = Outcome::start();
        exact.record(t0, &o0, &i0, &th, o0.pos_m, None);
        exact.record(t1, &o1, &i1, &th, o1.pos_m, Some((&o0, &i0, DT_S)));
        // the independent reference: a fine interpolation of the positions
        let (mut fine_min, mut fine_t) = (f64::INFINITY, 0.0);
        for k in 0..=10_000 {
            let t = t0 + DT_S * k as f64 / 10_000.0;
            let (o, i) = at(t);
            let h = (i.pos_m - o.pos_m).horizontal_norm();
            if h < fine_min {
                (fine_min, fine_t) = (h, t);
            }
        }
        assert!(fine_min < NMAC_H && (fine_min - 148.0).abs() < 1e-6);
        assert!(exact.nmac);
        assert!((exact.min_horizontal_m - fine_min).abs() < 1e-6);
        assert!((exact.t_min_s - fine_t).abs() < 1e-4);
        assert!((exact.vertical_at_min_m - 10.0).abs() < 1e-9);
        // a small-UAS well clear of 152 m: lost only between the samples
        assert!(!sampled.loss_of_well_clear_small && exact.loss_of_well_clear_small);
        // 40 m higher: no NMAC (the cylinder is 30.5 m high), whatever the horizontal
        let up = |s: &AircraftState| {
            AircraftState::new(
                [s.pos_m.x, s.pos_m.y, s.pos_m.z + 40.0],
                [s.vel_m_s.x, s.vel_m_s.y, 0.0],
            )
        };
        let (i0u, i1u) = (up(&i0), up(&i1));
        let mut high = Outcome::start();
        high.record(t0, &o0, &i0u, &th, o0.pos_m, None);
        high.record(t1, &o1, &i1u, &th, o1.pos_m, Some((&o0, &i0u, DT_S)));
        assert!(!high.nmac);
    }

    const NMAC_H: f64 = vfrcas_core::separation::NMAC_HORIZONTAL_M;

    /// The evaluation flies [`vfrcas_sim::flight`] and has no aircraft dynamics of its own (the
    /// planner configuration's point mass aside, a different aircraft).
    #[test]
    fn the_evaluation_has_no_flight_model_of_its_own() {
        let src = include_str!("engine.rs");
        let code = &src[..src.find("#[cfg(test)]").expect("has tests")];
        assert!(code.contains("self.ac.step("));
        for own in [
            "bank_time_constant_s",
            "max_bank_rate_rad_s",
            "G_M_S2",
            ".tan()",
        ] {
            assert!(!code.contains(own), "engine.rs uses {own}");
        }
    }
}
