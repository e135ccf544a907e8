//! The decision-making system (Section 4, Figure 2): four layers, each taking the previous
//! one's output as plain data, and the state that the on-board system keeps between cycles
//! (the manoeuvre in progress and the original track to return to).

pub mod advise;
pub mod alert;
mod arbitrate;
pub mod assess;
mod clearance;
mod climb_only;
mod command;
mod config;
pub mod detect;
mod following;
mod formation;
mod guidance;
pub mod hover;
mod latch;
pub mod manoeuvre;
mod pipeline;
mod planning;
mod prediction;
pub mod prioritise;
pub mod profile;
mod progress;
mod score;
mod side;
pub mod tracking;
mod turn_exposure;
pub mod verify;
pub mod vertical;
pub mod volume;

pub use alert::AlertLevel;
pub use command::{Command, Guidance};
use config::input_err;
pub use config::{
    validate_state, DmsConfig, DmsError, InputLimits, OwnshipConfig, MAX_PLAN_TIME_S,
};
pub use following::NotFlown;
pub use formation::FormationConfig;
use prediction::{min_sep_along, own_path};
use progress::advance;
pub use side::Side;
pub use vertical::{Sense, Vertical, VerticalReason};
pub use volume::{LastResortKeeps, ResolutionConfig, Volume, WellClearDefinition};

use crate::geometry::{right_unit, wrap_pi, Vec3};
use crate::traffic::{AircraftState, Intruder, Relative};
use advise::{advise, Ra, Rule};
use assess::{assess, Assessment, Encounter};
use detect::{detect, Detection};
use latch::Latches;
use manoeuvre::{choose_turn, return_plan, Event, ManoeuvreKind, Plan, PlanError};
use prioritise::prioritise;
use serde::{Deserialize, Serialize};
use tracking::Memory;

/// Layers 1-3 for one intruder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntruderReport {
    /// Index into the cycle's intruder list.
    pub index: usize,
    /// 1 is the most urgent.
    pub priority: usize,
    /// Relative geometry.
    pub relative: Relative,
    /// Layer 1 flags.
    pub detection: Detection,
    /// Layer 2 assessment, with the encounter type and the right of way latched at the first
    /// advisory against this intruder while it is in conflict (until it is resolved).
    pub assessment: Assessment,
    /// Layer 2 from this cycle's geometry alone (equal to `assessment` when nothing is latched).
    pub fresh: Assessment,
    /// Layer 3 advisory for this intruder alone.
    pub ra: Ra,
    /// The rule it follows.
    pub rule: Rule,
    /// A formation partner of the ownship (or its tug or glider on the rope): no threat to it,
    /// no advisory (dms/formation.rs).
    pub partner: bool,
    /// Matched with the ownship as in a formation, not yet confirmed: no advisory meanwhile.
    pub matching: bool,
}

/// The advisory of the cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Advisory {
    /// Index of the intruder it serves, `None` when there is no advisory.
    pub intruder: Option<usize>,
    /// The advisory.
    pub ra: Ra,
    /// The rule it follows.
    pub rule: Rule,
    /// The encounter it resolves.
    pub encounter: Encounter,
}

/// Look-ahead time of the track capture, s.
const CAPTURE_LOOKAHEAD_S: f64 = 8.0;
/// The capture ends once the heading is this close to the track's, rad.
const CAPTURE_HEADING_TOLERANCE_RAD: f64 = 0.002;
/// Up to this many intruders a repeated id is found by scanning the ones before, above it
/// by a set.
const SCAN_IDS_UP_TO: usize = 16;

/// The result of one decision cycle.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CycleOutput {
    /// The cycle time.
    pub t_s: f64,
    /// Every intruder, in priority order.
    pub intruders: Vec<IntruderReport>,
    /// The advisory.
    pub advisory: Advisory,
    /// The manoeuvre command, when one is in progress.
    pub command: Option<Command>,
    /// A manoeuvre ended this cycle (its kind).
    pub finished: Option<ManoeuvreKind>,
    /// The served intruder needed a manoeuvre that could not be planned (the advisory stands).
    pub plan_error: Option<PlanError>,
    /// The plan in progress was dropped this cycle: the ownship did not fly it.
    pub not_flown: Option<NotFlown>,
    /// The id of the intruder the advisory serves when it is missing from the input
    /// (dead-reckoned, or gone while the manoeuvre against it ends): `advisory.intruder`
    /// indexes the input only, so it is `None` then.
    pub coasting_target: Option<String>,
    /// The move of a hovering ownship (dms/hover.rs), when one is asked for.
    pub hover: Option<hover::HoverMove>,
}

/// The phases of the DMS state machine, see [`Dms::phase`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// No advisory in force, no manoeuvre flown, nothing to return to.
    Idle,
    /// An avoidance manoeuvre is flown (its plan is [`Dms::plan`]).
    Avoiding,
    /// An advisory is in force but no manoeuvre is flown and there is nothing to return to:
    /// the ownship holds its heading (a hold for the stand-on aircraft, a level-off, or a turn
    /// not yet due or that cannot be planned).
    Holding,
    /// The avoidance manoeuvre has ended; a heading parallel to the original track is held
    /// until the return is clear of traffic.
    AwaitingReturn,
    /// The return onto the original track is flown (its plan is [`Dms::plan`]).
    Returning,
    /// The return has ended; the original track is being captured.
    Capturing,
}

/// The state machine's state, with the data each phase needs.
#[derive(Clone, Debug)]
enum State {
    Idle,
    Holding,
    Avoiding(Active),
    AwaitingReturn,
    Returning(Active),
    Capturing,
}

impl State {
    fn phase(&self) -> Phase {
        match self {
            State::Idle => Phase::Idle,
            State::Holding => Phase::Holding,
            State::Avoiding(_) => Phase::Avoiding,
            State::AwaitingReturn => Phase::AwaitingReturn,
            State::Returning(_) => Phase::Returning,
            State::Capturing => Phase::Capturing,
        }
    }

    /// The plan in progress (an avoidance manoeuvre or the return).
    fn active(&self) -> Option<&Active> {
        match self {
            State::Avoiding(a) | State::Returning(a) => Some(a),
            _ => None,
        }
    }

    fn active_mut(&mut self) -> Option<&mut Active> {
        match self {
            State::Avoiding(a) | State::Returning(a) => Some(a),
            _ => None,
        }
    }
}

#[derive(Clone, Debug)]
struct Active {
    plan: Plan,
    target_id: String,
    ra: Ra,
    rule: Rule,
    encounter: Encounter,
    start_t_s: f64,
    segment: usize,
    segment_start_t_s: f64,
    segment_start_heading_rad: f64,
    /// The heading the plan starts from, rad.
    start_heading_rad: f64,
}

/// The decision-making system with its state. One instance per ownship.
#[derive(Clone, Debug)]
pub struct Dms {
    cfg: DmsConfig,
    last_t_s: Option<f64>,
    /// The phase of the state machine, with the plan in progress.
    state: State,
    /// The original track: a point on it and its heading.
    track: Option<(Vec3, f64)>,
    det: Vec<Detection>,
    rel: Vec<Relative>,
    order: Vec<usize>,
    path_a: Vec<Vec3>,
    path_b: Vec<Vec3>,
    /// The verification's pipeline of published commands (kept for its allocation).
    pipeline: Vec<manoeuvre::Segment>,
    /// Intruders that count in the multi-intruder check, with their straight-ahead separation.
    near: Vec<(usize, f64)>,
    /// The intruders seen within the coast time.
    memory: Memory,
    /// The encounter type and duty latched for each intruder until it is resolved.
    latches: Latches,
    /// The cycle's picture: the input, then the intruders missing from it, dead-reckoned.
    picture: Vec<Intruder>,
    /// Layers 1-3 for the whole picture, in priority order.
    reports: Vec<IntruderReport>,
    /// The last-resort candidate that kept the volume last cycle (dms/verify.rs).
    last_resort_hint: std::cell::Cell<Option<(Side, usize)>>,
    /// The turn performance at the last speed asked for: speed, usable bank (eq. 6) and
    /// maximum heading rate (eq. 4), computed once per speed instead of twice a cycle.
    performance: std::cell::Cell<(f64, f64, f64)>,
    /// The ownship's airspeed this cycle, when the input gives it (eq. 3-6).
    airspeed_m_s: Option<f64>,
    /// The measured turn rate of each intruder of the picture, rad/s (dms/verify.rs).
    turns: Vec<f64>,
    /// The guidance rates published over the last response delay (the parallel leg's
    /// predictor).
    published: guidance::PublishedRates,
    /// The ownship's heading (its nose) for this cycle, when the input gives it, rad.
    ownship_heading_rad: Option<f64>,
    /// The hovering ownship's move in force and the intruder it avoids (dms/hover.rs).
    hover_move: Option<(String, hover::HoverMove)>,
    /// The altitude where the hovering ownship's move began, m.
    hover_base_altitude_m: Option<f64>,
    /// The velocity the hovering ownship flew when its move began, which it resumes when the
    /// move ends (zero for one that hovered), m/s.
    hover_resume_m_s: Option<Vec3>,
    /// Whether the plan in progress is flown (dms/following.rs).
    follow: following::FollowCheck,
    /// Formation partners and tows (dms/formation.rs).
    formations: formation::Formations,
    /// The cycle's formation picture (its buffers kept from cycle to cycle).
    formation_picture: formation::Picture,
}

impl Dms {
    /// A new system; the configuration is validated.
    pub fn new(mut cfg: DmsConfig) -> Result<Self, DmsError> {
        cfg.validate()?;
        cfg.tracking.validate()?;
        cfg.formation.validate()?;
        // the plans aim outside the named volume (the paper's volume is their own clearance)
        let aim = cfg
            .well_clear
            .volume(cfg.manoeuvre.clearance_m)
            .horizontal_m
            * (1.0 + cfg.resolution.clearance_margin);
        // the verified resolution computes the stand-on aircraft's last-resort point
        // (dms/verify.rs): the fixed time to collision of the paper's last resort is not used
        if cfg.resolution.enabled {
            cfg.advisory.last_resort_time_s = 0.0;
        }
        if cfg.well_clear != WellClearDefinition::Paper {
            let m = &mut cfg.manoeuvre;
            m.clearance_m = m.clearance_m.max(aim);
            m.circle_min_clearance_m = m.circle_min_clearance_m.max(aim);
        }
        Ok(Self {
            cfg,
            last_t_s: None,
            state: State::Idle,
            track: None,
            det: Vec::new(),
            rel: Vec::new(),
            order: Vec::new(),
            path_a: Vec::new(),
            path_b: Vec::new(),
            pipeline: Vec::new(),
            near: Vec::new(),
            memory: Memory::default(),
            latches: Latches::default(),
            picture: Vec::new(),
            reports: Vec::new(),
            last_resort_hint: std::cell::Cell::new(None),
            performance: std::cell::Cell::new((f64::NAN, 0.0, 0.0)),
            airspeed_m_s: None,
            turns: Vec::new(),
            published: guidance::PublishedRates::default(),
            ownship_heading_rad: None,
            hover_move: None,
            hover_base_altitude_m: None,
            hover_resume_m_s: None,
            follow: following::FollowCheck::default(),
            formations: formation::Formations::default(),
            formation_picture: formation::Picture::default(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &DmsConfig {
        &self.cfg
    }

    /// The plan in progress, if any.
    pub fn plan(&self) -> Option<&Plan> {
        self.state.active().map(|a| &a.plan)
    }

    /// The phase of the state machine.
    pub fn phase(&self) -> Phase {
        self.state.phase()
    }

    /// Nothing is held between cycles that is tied to the local frame: no manoeuvre in
    /// progress, no return waiting, no track being captured. Only then may a caller move the
    /// origin of the local frame (a live service re-centring it on the ownship) without
    /// moving the original track the DMS would return to, nor an intruder being dead-reckoned.
    pub fn is_idle(&self) -> bool {
        matches!(self.state, State::Idle | State::Holding)
            && self.track.is_none()
            && !self.memory.coasting(self.last_t_s)
    }

    /// The id of the intruder the plan in progress avoids.
    pub fn plan_target(&self) -> Option<&str> {
        self.state.active().map(|a| a.target_id.as_str())
    }

    /// Runs one cycle and returns a fresh output.
    pub fn step(
        &mut self,
        t_s: f64,
        own: &AircraftState,
        intruders: &[Intruder],
    ) -> Result<CycleOutput, DmsError> {
        let mut out = CycleOutput::default();
        self.step_into(t_s, own, intruders, &mut out)?;
        Ok(out)
    }

    /// Runs one cycle into `out`, reusing its storage. On an error nothing changes, neither the
    /// state nor `out`. The ground speed stands in for the airspeed in eq. 3-6.
    pub fn step_into(
        &mut self,
        t_s: f64,
        own: &AircraftState,
        intruders: &[Intruder],
        out: &mut CycleOutput,
    ) -> Result<(), DmsError> {
        self.step_into_with_airspeed(t_s, own, None, intruders, out)
    }

    /// [`Dms::step_into`] with the ownship's airspeed, m/s: the turn performance (the usable
    /// bank of eq. 6 and the heading rate `g tan(phi) / V` of eq. 4) is the airspeed's, the
    /// planned paths over the ground keep the ground speed. `None`: the ground speed stands in.
    pub fn step_into_with_airspeed(
        &mut self,
        t_s: f64,
        own: &AircraftState,
        airspeed_m_s: Option<f64>,
        intruders: &[Intruder],
        out: &mut CycleOutput,
    ) -> Result<(), DmsError> {
        self.validate(t_s, own, intruders)?;
        self.cfg.input.check_airspeed(airspeed_m_s)?;
        if self.hovering(own) {
            self.hover_step(t_s, own, intruders, out);
            return Ok(());
        }
        self.hover_move = None;
        out.hover = None;
        self.airspeed_m_s = airspeed_m_s;
        let mut picture = std::mem::take(&mut self.picture);
        let mut reports = std::mem::take(&mut self.reports);
        self.memory
            .picture(t_s, intruders, &self.cfg.tracking, &mut picture);
        self.turns.clear();
        let memory = &self.memory;
        self.turns
            .extend(picture.iter().map(|i| memory.turn_rate_rad_s(&i.id)));
        let cfg = &self.cfg;
        // the picture's ids, for the formations and the latches to forget who has gone
        let ids = tracking::Ids::of(&picture);
        let mut fp = std::mem::take(&mut self.formation_picture);
        (self.formations).update(
            t_s,
            own,
            cfg.ownship.category,
            (&picture, &ids),
            &cfg.formation,
            &mut fp,
        );
        self.det.clear();
        self.rel.clear();
        for intr in &picture {
            let rel = Relative::new(own, &intr.state);
            self.det.push(detect(&rel, &cfg.detection));
            self.rel.push(rel);
        }
        prioritise(
            &self.det,
            &self.rel,
            own.vel_m_s.z,
            &cfg.priority,
            &mut self.order,
        );
        out.t_s = t_s;
        out.finished = None;
        out.plan_error = None;
        out.coasting_target = None;
        reports.clear();
        for (rank, &i) in self.order.iter().enumerate() {
            let intr = &picture[i];
            let fresh = assess(
                own,
                fp.ownship_category,
                &intr.state,
                fp.category[i],
                &self.rel[i],
                &cfg.assessment,
            );
            // the encounter being resolved, not the one the swung nose makes of it
            let cats = (fp.ownship_category, fp.category[i]);
            let a = self.latches.assessment(&intr.id, fresh, cats);
            let (ra, rule) = match fp.partner[i] || fp.matching[i] {
                true => (Ra::None, Rule::NoConflict),
                false => advise(&self.det[i], &a, &self.rel[i], own, &cfg.advisory),
            };
            let (ra, rule) = self.latches.advisory(&intr.id, ra, rule, cats);
            reports.push(IntruderReport {
                index: i,
                priority: rank + 1,
                relative: self.rel[i],
                detection: self.det[i],
                assessment: a,
                fresh,
                ra,
                rule,
                partner: fp.partner[i],
                matching: fp.matching[i],
            });
        }
        let seen = intruders.len();
        (self.latches).update(
            (&picture, &ids),
            seen,
            &reports,
            (fp.ownship_category, &fp.category),
        );
        self.formation_picture = fp;
        // the output reports the input's intruders only (their indices are the input's)
        out.intruders.clear();
        out.intruders
            .extend(
                reports
                    .iter()
                    .filter(|r| r.index < seen)
                    .enumerate()
                    .map(|(k, r)| IntruderReport {
                        priority: k + 1,
                        ..*r
                    }),
            );
        self.last_t_s = Some(t_s);
        // formation partners are reported, but judged no further
        reports.retain(|r| !r.partner && !r.matching);
        self.run_manoeuvre(t_s, own, &picture, seen, &reports, out);
        (self.picture, self.reports) = (picture, reports);
        Ok(())
    }

    fn validate(
        &self,
        t_s: f64,
        own: &AircraftState,
        intruders: &[Intruder],
    ) -> Result<(), DmsError> {
        // an implausible time (1e308) is refused before it becomes the previous cycle's time,
        // which every later cycle would then go back from
        self.cfg.input.check_time(t_s)?;
        if let Some(prev) = self.last_t_s {
            if t_s < prev {
                return Err(DmsError::TimeWentBack {
                    t_s,
                    previous_t_s: prev,
                });
            }
        }
        let lim = &self.cfg.input;
        validate_state(&"ownship", own, lim)?;
        let gs = own.ground_speed_m_s();
        if gs < lim.min_ownship_speed_m_s && !self.hovering(own) {
            return Err(input_err("ownship.vel_m_s", format!("ground speed {gs} m/s is below the minimum {} m/s: the ownship has no track to assess against", lim.min_ownship_speed_m_s)));
        }
        // a repeated id: by a scan among a few intruders, by a set among many (nothing is
        // allocated or formatted on a valid cycle of a small picture)
        let mut ids = (intruders.len() > SCAN_IDS_UP_TO)
            .then(|| std::collections::HashSet::with_capacity(intruders.len()));
        for (k, intr) in intruders.iter().enumerate() {
            if intr.id.is_empty() {
                return Err(input_err(format!("intruders[{k}].id"), "is empty"));
            }
            let repeated = match ids.as_mut() {
                Some(set) => !set.insert(intr.id.as_str()),
                None => intruders[..k].iter().any(|o| o.id == intr.id),
            };
            if repeated {
                let j = intruders[..k]
                    .iter()
                    .position(|o| o.id == intr.id)
                    .unwrap_or(0);
                return Err(input_err(
                    format!("intruders[{k}].id"),
                    format!("'{}' repeats intruders[{j}].id", intr.id),
                ));
            }
            validate_state(&format_args!("intruders[{k}]"), &intr.state, lim)?;
        }
        Ok(())
    }

    /// Chooses the cycle's advisory and flies the manoeuvre state machine. `intruders` is the
    /// cycle's picture (its first `seen` are the input) and `reports` its layers 1-3.
    fn run_manoeuvre(
        &mut self,
        t_s: f64,
        own: &AircraftState,
        intruders: &[Intruder],
        seen: usize,
        reports: &[IntruderReport],
        out: &mut CycleOutput,
    ) {
        out.not_flown = self.drop_unflown(t_s, own);
        // A resolution sized by verification ends on RF only once turning back is clear.
        let hold_on = self.state.active().is_some_and(|a| {
            a.plan.kind == ManoeuvreKind::Escape
                && a.segment + 1 == a.plan.segments.len()
                && reports
                    .iter()
                    .any(|r| r.assessment.rf && intruders[r.index].id == a.target_id)
        }) && !self.turn_back_clear(t_s, own, intruders, reports);
        // Advance the manoeuvre in progress.
        if let Some(active) = self.state.active_mut() {
            let target = reports
                .iter()
                .find(|r| intruders[r.index].id == active.target_id)
                .filter(|_| !hold_on)
                .map(|r| (r, r.index < seen));
            if advance(
                active,
                t_s,
                target,
                self.cfg.assessment.nine_oclock_tolerance_rad,
            ) {
                let kind = active.plan.kind;
                out.finished = Some(kind);
                // after the return the track is captured; after any other manoeuvre the return waits
                self.state = if kind == ManoeuvreKind::Return {
                    State::Capturing
                } else {
                    State::AwaitingReturn
                };
            }
        }
        let mut started = false;
        let returning = !matches!(self.state, State::Avoiding(_));
        // On the final parallel leg a renewed conflict (CF with a miss under d_c / 2 inside the
        // trigger time) is planned for afresh, like a new one.
        let m = &self.cfg.manoeuvre;
        let renewed = self.state.active().is_some_and(|a| {
            a.plan.kind != ManoeuvreKind::Escape
                && a.segment + 1 == a.plan.segments.len()
                && a.plan.segments[a.segment].until == Some(Event::Resolved)
        }) && reports.iter().any(|r| {
            r.detection.cf
                && r.relative.hmd_m < 0.5 * m.clearance_m
                && r.relative
                    .time_to_collision_s()
                    .is_some_and(|tc| tc <= m.trigger_time_s)
        });
        let mut choice = None;
        if returning || renewed {
            let c = match self.choose(own, intruders, reports, None) {
                Ok(c) => c,
                // the advisory stands even when its manoeuvre cannot be flown (too slow to turn)
                Err(e) => {
                    let advisory = reports.iter().find(|r| r.ra != Ra::None).map_or(
                        Advisory::default(),
                        |r| Advisory {
                            intruder: Some(r.index),
                            ra: r.ra,
                            rule: r.rule,
                            encounter: r.assessment.encounter,
                        },
                    );
                    out.plan_error = Some(e);
                    arbitrate::Choice {
                        advisory,
                        plan: None,
                        worst_m: f64::INFINITY,
                        unsettled: false,
                    }
                }
            };
            out.advisory = c.advisory;
            choice = Some(c);
        }
        // Every cycle the plan in progress is checked against every intruder over at least
        // 60 s, in any segment: a new threat along it gets a new plan from now.
        // (with the verification on, dms/verify.rs does this against every intruder, the
        // plan's own target included)
        if !self.cfg.resolution.enabled && choice.as_ref().is_none_or(|c| c.plan.is_none()) {
            if let Some(c) = self.revision(t_s, own, intruders, reports) {
                choice = Some(c);
            }
        }
        // a vertical escape in progress goes on with any plan that replaces its own
        // (dms/vertical.rs), and is verified with it
        if let (Some(p), State::Avoiding(a)) =
            (choice.as_mut().and_then(|c| c.plan.as_mut()), &self.state)
        {
            p.vertical = p.vertical.or(a.plan.vertical);
        }
        // The path to be flown, verified against every intruder with the named volume: a
        // resolution sized by verification replaces it when the volume would be lost.
        if let Some(c) = self.verify(t_s, own, intruders, reports, choice.as_mut()) {
            out.advisory = c.advisory;
            choice = Some(c);
        }
        // a plan about to start is guarded against a late turn of its target that its
        // follower could not answer in time (dms/turn_exposure.rs)
        if let Some(c) = choice.as_mut().filter(|c| c.plan.is_some()) {
            self.guard_blind_turn(t_s, own, intruders, reports, c);
        }
        match choice {
            Some(arbitrate::Choice {
                plan: Some(plan),
                advisory:
                    adv @ Advisory {
                        intruder: Some(i), ..
                    },
                unsettled,
                ..
            }) => {
                debug_assert!(!unsettled, "a plan starts unsettled");
                let psi = own.heading_rad();
                self.track.get_or_insert((own.pos_m, psi));
                // behind a delay the plan starts where the commands already published leave
                // the follower's heading (it flies them first)
                let psi =
                    psi + (self.published).pending_rad(t_s, self.cfg.ownship.response_delay_s);
                self.state = State::Avoiding(Active {
                    plan,
                    target_id: intruders[i].id.clone(),
                    ra: adv.ra,
                    rule: adv.rule,
                    encounter: adv.encounter,
                    start_t_s: t_s,
                    segment: 0,
                    segment_start_t_s: t_s,
                    segment_start_heading_rad: psi,
                    start_heading_rad: psi,
                });
                started = true;
            }
            Some(_) if matches!(self.state, State::AwaitingReturn) => {
                started = self.start_return(t_s, own, intruders, reports);
            }
            _ => {}
        }
        self.publish_command(t_s, own, intruders, seen, started, out);
        // an advisory serves an intruder of the input (a dead-reckoned one is not indexed, but
        // named)
        if let Some(i) = out.advisory.intruder.filter(|&i| i >= seen) {
            out.coasting_target = Some(intruders[i].id.clone());
            out.advisory.intruder = None;
        }
        // with no manoeuvre flown and nothing to return to, an advisory in force holds
        if matches!(self.state, State::Idle | State::Holding) {
            self.state = if out.advisory.ra == Ra::None {
                State::Idle
            } else {
                State::Holding
            };
        }
    }

    /// The usable bank (eq. 6) and the maximum heading rate at it (eq. 4) at `speed_m_s`,
    /// rad and rad/s.
    fn performance(&self, speed_m_s: f64) -> (f64, f64) {
        let (v, bank, rate) = self.performance.get();
        if v == speed_m_s {
            return (bank, rate);
        }
        let bank = self.cfg.ownship.limits.usable_bank_rad(speed_m_s);
        let rate = crate::aircraft::max_heading_rate_rad_s(speed_m_s, bank);
        self.performance.set((speed_m_s, bank, rate));
        (bank, rate)
    }

    /// The speed of the turn performance (eq. 3-6): the airspeed when given, else the ground
    /// speed.
    fn turn_speed_m_s(&self, own: &AircraftState) -> f64 {
        self.airspeed_m_s.unwrap_or_else(|| own.ground_speed_m_s())
    }

    /// Starts the return onto the original track (true when it starts). The return waits,
    /// flying parallel to the track, while its path would come within the clearance `d_c` of any
    /// aircraft inside the AF1 volume and closer than flying on parallel would: the aircraft that
    /// gave way does not cut back in front of the one it avoided.
    fn start_return(
        &mut self,
        t_s: f64,
        own: &AircraftState,
        intruders: &[Intruder],
        reports: &[IntruderReport],
    ) -> bool {
        let Some((origin, psi0)) = self.track else {
            self.state = State::Idle;
            return false;
        };
        let e = (own.pos_m - origin).dot(right_unit(psi0));
        let v = own.ground_speed_m_s();
        let m = &self.cfg.manoeuvre;
        // the return is planned from a heading parallel to the track: wait for the roll-out
        if wrap_pi(own.heading_rad() - psi0).abs() > RETURN_HEADING_TOLERANCE_RAD {
            return false;
        }
        let rate = choose_turn(
            self.turn_speed_m_s(own),
            None,
            false,
            &self.cfg.ownship.limits,
            m,
        )
        .map(|t| t.heading_rate_rad_s)
        .unwrap_or(0.0);
        let Some(plan) = return_plan(e, v, rate, m) else {
            // already on the track: capture it (aligns the heading, then hands back)
            self.state = State::Capturing;
            return false;
        };
        let horizon = plan.manoeuvre_time_s + 10.0;
        let (mut path, mut straight) = (
            std::mem::take(&mut self.path_a),
            std::mem::take(&mut self.path_b),
        );
        own_path(Some(&plan), own.pos_m, psi0, v, horizon, &mut path);
        own_path(None, own.pos_m, psi0, v, horizon, &mut straight);
        let unsafe_return = reports.iter().filter(|r| r.detection.af1).any(|r| {
            let st = &intruders[r.index].state;
            let back = min_sep_along(&path, st);
            back < m.clearance_m && back < min_sep_along(&straight, st) - 1.0
        });
        (self.path_a, self.path_b) = (path, straight);
        if unsafe_return {
            return false;
        }
        self.state = State::Returning(Active {
            plan,
            target_id: String::new(),
            ra: Ra::None,
            rule: Rule::NoConflict,
            encounter: Encounter::None,
            start_t_s: t_s,
            segment: 0,
            segment_start_t_s: t_s,
            // the return starts from the original track's heading: the manoeuvre ended parallel to it
            segment_start_heading_rad: psi0,
            start_heading_rad: psi0,
        });
        true
    }
}

/// The return onto the track starts only once the heading is this close to the track's, rad.
const RETURN_HEADING_TOLERANCE_RAD: f64 = 0.035;
