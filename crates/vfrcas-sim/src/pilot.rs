//! The autonomous pilot of a planner-flown UAV: the local trajectory planner, and optionally
//! the DMS whose manoeuvre profiles become the planner's reference (the paper's conclusion).
//! Used by the planner scenarios and by `vfrcas eval`'s planner configuration.

use vfrcas_core::dms::advise::{side_allowed, Ra};
use vfrcas_core::dms::manoeuvre::ManoeuvreKind;
use vfrcas_core::dms::profile::ProfileGenerator;
use vfrcas_core::dms::{CycleOutput, Dms, DmsConfig};
use vfrcas_core::geometry::Vec3;
use vfrcas_core::pointmass::{trim_input, PmInput, PmState, PointMassParams};
use vfrcas_core::traffic::{AircraftState, Intruder};
use vfrcas_planner::cost::Obstacle;
use vfrcas_planner::planner::{
    velocity, Line, PlanReport, PlanStart, Planner, PlannerConfig, PlannerError, Reference, Sampled,
};

/// The planner, the DMS and what they have decided.
pub struct Pilot {
    planner: Planner,
    dms: Option<Dms>,
    profiles: ProfileGenerator,
    sample_time_s: f64,
    reference: Option<Sampled>,
    input: PmInput,
    jerk: Vec3,
    last_ra: Ra,
    out: CycleOutput,
    /// Advisory changes: (time, intruder, encounter, advisory).
    pub advisories: Vec<(f64, String, String, String)>,
    /// DMS manoeuvres started and handed to the planner: (time, kind, intruder).
    pub manoeuvres: Vec<(f64, String, String)>,
    /// Of the advisory changes to a turn, hold or level-off, those that keep to the rules of
    /// the air for their encounter type.
    pub compliant: u32,
}

impl Pilot {
    /// A pilot for an aircraft starting in `initial`; with `dms` the DMS runs too, with the
    /// aircraft's own bank, bank-rate and stall limits.
    pub fn new(
        cfg: PlannerConfig,
        params: PointMassParams,
        dms: Option<&DmsConfig>,
        initial: &PmState,
    ) -> Result<Self, String> {
        let input = trim_input(&params, initial);
        let (dms, sample_time_s) = match dms {
            Some(c) => {
                let mut c = c.clone();
                c.ownship.limits.max_bank_rad = params.bank_max_rad;
                c.ownship.limits.max_bank_rate_rad_s = params.bank_rate_max_rad_s;
                c.ownship.limits.stall_speed_m_s = params.stall_speed_m_s();
                // the planner flies the DMS's manoeuvre as a path to track around its own
                // obstacles, not as a heading to hold: its heading departs from the plan's
                // by design, so the check for a plan nobody flies (dms/following.rs) waits as
                // long as a plan may last
                c.manoeuvre.not_flown_time_s = vfrcas_core::dms::MAX_PLAN_TIME_S;
                let ts = c.manoeuvre.sample_time_s;
                (Some(Dms::new(c).map_err(|e| format!("dms: {e}"))?), ts)
            }
            None => (None, 0.2),
        };
        let planner = Planner::new(cfg, params).map_err(|e| e.to_string())?;
        Ok(Self {
            planner,
            dms,
            profiles: ProfileGenerator::new(),
            sample_time_s,
            reference: None,
            input,
            jerk: Vec3::ZERO,
            last_ra: Ra::None,
            out: CycleOutput::default(),
            advisories: Vec::new(),
            manoeuvres: Vec::new(),
            compliant: 0,
        })
    }

    /// The planner.
    pub fn planner(&self) -> &Planner {
        &self.planner
    }

    /// The inputs in force.
    pub fn input(&self) -> PmInput {
        self.input
    }

    /// The DMS's latest advisory.
    pub fn last_ra(&self) -> Ra {
        self.last_ra
    }

    /// True while a DMS manoeuvre is the planner's reference.
    pub fn following_manoeuvre(&self) -> bool {
        self.reference.is_some()
    }

    /// One DMS cycle (nothing without a DMS): records advisory changes; a manoeuvre the DMS
    /// starts becomes the planner's reference (its eq. 13 profile at the aircraft's altitude)
    /// until its avoidance part is over.
    pub fn dms_cycle(
        &mut self,
        t: f64,
        state: &PmState,
        traffic: &[Intruder],
    ) -> Result<(), String> {
        let Some(d) = self.dms.as_mut() else {
            return Ok(());
        };
        let own = AircraftState {
            pos_m: state.pos_m,
            vel_m_s: velocity(state),
        };
        d.step_into(t, &own, traffic, &mut self.out)
            .map_err(|e| format!("dms at t = {t:.1} s: {e}"))?;
        let adv = self.out.advisory;
        if adv.ra != self.last_ra {
            self.last_ra = adv.ra;
            let who = adv
                .intruder
                .map_or(String::new(), |i| traffic[i].id.clone());
            let typed =
                adv.ra != Ra::None && adv.encounter != vfrcas_core::dms::assess::Encounter::None;
            self.compliant += u32::from(typed && side_allowed(adv.encounter, adv.rule, adv.ra));
            self.advisories
                .push((t, who, adv.encounter.name().into(), adv.ra.name().into()));
        }
        let avoiding = d.plan().filter(|p| p.kind != ManoeuvreKind::Return);
        match (self.out.command, avoiding) {
            (Some(c), Some(plan)) if c.started => {
                let prof = self
                    .profiles
                    .generate(plan, own.pos_m, own.heading_rad(), self.sample_time_s)
                    .map_err(|e| format!("dms profile: {e}"))?;
                let z = state.pos_m.z;
                self.reference = Some(Sampled {
                    t0_s: t,
                    dt_s: prof.t_s.get(1).copied().unwrap_or(self.sample_time_s),
                    pos_m: prof
                        .euler_pos_m
                        .iter()
                        .map(|q| Vec3::new(q[0], q[1], z))
                        .collect(),
                    vel_m_s: prof
                        .euler_vel_m_s
                        .iter()
                        .map(|v| Vec3::from_array(*v))
                        .collect(),
                });
                self.manoeuvres.push((
                    t,
                    plan.kind.name().into(),
                    d.plan_target().unwrap_or("").into(),
                ));
            }
            (_, None) => self.reference = None,
            _ => {}
        }
        Ok(())
    }

    /// One re-planning cycle from `state`: the DMS manoeuvre's profile when one is followed,
    /// else the mission line.
    pub fn replan(
        &mut self,
        t: f64,
        state: &PmState,
        mission: &Line,
        obstacles: &[Obstacle],
    ) -> Result<PlanReport, PlannerError> {
        let reference: &dyn Reference = match &self.reference {
            Some(r) => r,
            None => mission,
        };
        self.planner.replan(
            &PlanStart {
                t_s: t,
                state: *state,
                input: self.input,
                jerk_m_s3: self.jerk,
            },
            reference,
            obstacles,
        )
    }

    /// The inputs for the next `dt_s`: the plan's inverse dynamics, the bank moved towards its
    /// command within the bank-rate limit.
    pub fn command(&mut self, t: f64, dt_s: f64) -> PmInput {
        if let Some((u, j)) = self.planner.command(t) {
            let p = self.planner.aircraft();
            let max_step = p.bank_rate_max_rad_s * dt_s;
            let bank =
                self.input.bank_rad + (u.bank_rad - self.input.bank_rad).clamp(-max_step, max_step);
            self.input = PmInput {
                bank_rad: bank,
                ..u
            };
            self.jerk = j;
        }
        self.input
    }
}
