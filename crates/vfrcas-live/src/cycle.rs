//! One DMS cycle over a track table, shared by `serve` and `replay`: the tracks at `t` become
//! the DMS's input in its local frame ([`cycle_input`]), the DMS runs ([`Engine::run`]), and
//! the cycle's typed result ([`Advice`]) and its `advise` output line (interface.md) come out
//! of the same [`CycleOutput`] ([`Answer`]). Every output that is not the line itself (the
//! MAVLink announcements and setpoints, the status lines, the replay's events and tables) is
//! made from the typed result, never by reading the line back.

use serde_json::{json, Value};
use vfrcas_core::dms::advise::Ra;
use vfrcas_core::dms::assess::Encounter;
use vfrcas_core::dms::hover::HoverMove;
use vfrcas_core::dms::{
    validate_state, AlertLevel, Command, CycleOutput, Dms, DmsConfig, DmsError, Guidance,
    InputLimits, IntruderReport,
};
use vfrcas_core::traffic::AircraftState;
use vfrcas_formats::advise::{output_json, CycleInput, Session};

use crate::frame::{Anchored, Frame};
use crate::geodesy::Geodetic;
use crate::track::TrackTable;

/// The DMS's input for a cycle at `t_s`: the ownship at `ownship` with velocity `vel_m_s`,
/// and every intruder the table gives about the frame's origin (with `pressure_offset_m` on
/// their barometric altitudes, see [`TrackTable::intruders_with`]) that the DMS's input limits
/// accept, all in the DMS's frame. Also the number of intruders the limits rejected.
pub fn cycle_input(
    table: &TrackTable,
    t_s: f64,
    frame: Frame<Anchored>,
    ownship: Geodetic,
    vel_m_s: [f64; 3],
    pressure_offset_m: f64,
    limits: &InputLimits,
) -> (CycleInput, u64) {
    cycle_input_with_heading(
        table,
        t_s,
        frame,
        (ownship, vel_m_s, None),
        pressure_offset_m,
        limits,
    )
}

/// [`cycle_input`] with the ownship's heading (its nose, rad), when the autopilot tells it:
/// the side of a hovering ownship's move is seen from it.
pub fn cycle_input_with_heading(
    table: &TrackTable,
    t_s: f64,
    frame: Frame<Anchored>,
    (ownship, vel_m_s, heading_rad): (Geodetic, [f64; 3], Option<f64>),
    pressure_offset_m: f64,
    limits: &InputLimits,
) -> (CycleInput, u64) {
    let own = AircraftState::new(frame.to_local(ownship).to_array(), vel_m_s);
    let mut intruders = table.intruders_near(t_s, frame.origin(), own.pos_m, pressure_offset_m);
    let before = intruders.len();
    intruders.retain(|x| validate_state(&x.id, &x.state, limits).is_ok());
    let implausible = (before - intruders.len()) as u64;
    (
        CycleInput {
            t_s,
            ownship: own,
            // the live feeds give the ground track; the airspeed is not read yet
            airspeed_m_s: None,
            intruders,
            formation_with: Vec::new(),
            heading_rad,
        },
        implausible,
    )
}

/// Traffic information on an aircraft that reports no altitude: horizontal only, as TCAS
/// gives a traffic advisory (never a resolution) on traffic without Mode C. It is an alert
/// (`alert`) when its horizontal closest approach, on both straight paths, falls inside the
/// protection volume's radius within the alerting time, or it is inside that radius now.
#[derive(Clone, Debug, PartialEq)]
pub struct HorizontalTraffic {
    /// The intruder's id.
    pub id: String,
    /// Horizontal range, m.
    pub range_m: f64,
    /// Bearing relative to the ownship's track, rad in (-pi, pi], positive right.
    pub relative_bearing_rad: f64,
    /// Horizontal closure rate, m/s (positive closing).
    pub closure_rate_m_s: f64,
    /// Time to the horizontal closest approach, s (0 when it is past).
    pub time_to_cpa_s: f64,
    /// Horizontal miss distance at it, m.
    pub horizontal_miss_m: f64,
    /// Traffic information is given: the horizontal protection radius may be lost.
    pub alert: bool,
}

/// The horizontal traffic information on `traffic` (id, position and velocity north and east)
/// for an ownship at `own` (its nose `heading_rad` when known, else its track, for the relative
/// bearing), with the protection radius `radius_m` and the alerting time `alerting_s`.
pub fn horizontal_traffic(
    own: &AircraftState,
    heading_rad: Option<f64>,
    traffic: &[(String, [f64; 2], [f64; 2])],
    radius_m: f64,
    alerting_s: f64,
) -> Vec<HorizontalTraffic> {
    traffic
        .iter()
        .map(|(id, p, v)| {
            let dp = [p[0] - own.pos_m.x, p[1] - own.pos_m.y];
            let dv = [v[0] - own.vel_m_s.x, v[1] - own.vel_m_s.y];
            let range = dp[0].hypot(dp[1]);
            let vv = dv[0] * dv[0] + dv[1] * dv[1];
            let t_cpa = if vv > 1e-9 {
                (-(dp[0] * dv[0] + dp[1] * dv[1]) / vv).max(0.0)
            } else {
                0.0
            };
            let miss = (dp[0] + dv[0] * t_cpa).hypot(dp[1] + dv[1] * t_cpa);
            let closure = if range > 0.0 {
                -(dp[0] * dv[0] + dp[1] * dv[1]) / range
            } else {
                0.0
            };
            let bearing = dp[1].atan2(dp[0]);
            // from the nose when it is known (a hovering ownship's track is noise)
            let track = heading_rad.unwrap_or(own.vel_m_s.y.atan2(own.vel_m_s.x));
            HorizontalTraffic {
                id: id.clone(),
                range_m: range,
                relative_bearing_rad: vfrcas_core::geometry::wrap_pi(bearing - track),
                closure_rate_m_s: closure,
                time_to_cpa_s: t_cpa,
                horizontal_miss_m: miss,
                alert: range < radius_m || (miss < radius_m && t_cpa <= alerting_s),
            }
        })
        .collect()
}

impl HorizontalTraffic {
    /// As in the output line's `traffic_without_altitude`.
    pub fn json(&self) -> Value {
        json!({
            "id": self.id,
            "range_m": self.range_m,
            "relative_bearing_rad": self.relative_bearing_rad,
            "closure_rate_m_s": self.closure_rate_m_s,
            "time_to_cpa_s": self.time_to_cpa_s,
            "horizontal_miss_m": self.horizontal_miss_m,
            "alert_level": if self.alert { "traffic" } else { "none" },
            "altitude": "unknown",
        })
    }
}

/// The output line of a cycle that could not run: `{"t_s": .., "error": ..}`.
pub fn error_line(t_s: f64, message: &str) -> Value {
    json!({"t_s": t_s, "error": message})
}

/// One intruder's report, with its id.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// The intruder's id, as in the cycle's input.
    pub id: String,
    /// Layers 1-3 for it.
    pub report: IntruderReport,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl Report {
    /// The encounter it was classified as.
    pub fn encounter(&self) -> Encounter {
        self.report.assessment.encounter
    }

    /// Slant range, m (`None` when not a finite number, as the line's `null`).
    pub fn range_m(&self) -> Option<f64> {
        finite(self.report.relative.range_m)
    }

    /// Closure rate, m/s.
    pub fn closure_rate_m_s(&self) -> Option<f64> {
        finite(self.report.relative.closure_rate_m_s)
    }

    /// Time to collision at the present closure rate, s (`None` while not closing).
    pub fn time_to_collision_s(&self) -> Option<f64> {
        self.report.relative.time_to_collision_s().and_then(finite)
    }

    /// Time to the horizontal closest point of approach, s.
    pub fn time_to_cpa_s(&self) -> Option<f64> {
        finite(self.report.relative.t_cpa_s)
    }

    /// Intruder altitude less the ownship's, m.
    pub fn relative_altitude_m(&self) -> Option<f64> {
        finite(self.report.relative.relative_altitude_m)
    }

    /// Horizontal miss distance at the closest point of approach, m.
    pub fn horizontal_miss_m(&self) -> Option<f64> {
        finite(self.report.relative.hmd_m)
    }
}

/// What a cycle that ran advises, typed: the same values as its output line.
#[derive(Clone, Debug, PartialEq)]
pub struct Advice {
    /// Cycle time, s.
    pub t_s: f64,
    /// The advisory.
    pub ra: Ra,
    /// The id of the intruder it serves (`None` with no advisory).
    pub intruder: Option<String>,
    /// Every intruder's report, in priority order.
    pub reports: Vec<Report>,
    /// The manoeuvre command of the cycle, when one is flown.
    pub command: Option<Command>,
    /// What is flown: the plan's kind, `parallel` or `capture` (the line's `manoeuvre.kind`).
    pub manoeuvre: Option<&'static str>,
    /// A hovering ownship's move (the line's `hover`).
    pub hover: Option<HoverMove>,
    /// The alert level (the line's `advisory.alert_level`).
    pub alert_level: AlertLevel,
}

impl Advice {
    /// From a cycle's input and the output the DMS gave for it.
    pub fn new(input: &CycleInput, out: &CycleOutput, dms: &Dms) -> Self {
        let reports = out
            .intruders
            .iter()
            .map(|r| Report {
                id: input.intruders[r.index].id.clone(),
                report: *r,
            })
            .collect();
        let manoeuvre = match (out.command, dms.plan()) {
            (Some(_), Some(p)) => Some(p.kind.name()),
            (Some(c), None) => Some(match c.guidance {
                Guidance::Capture => "capture",
                _ => "parallel",
            }),
            _ => None,
        };
        Self {
            t_s: out.t_s,
            ra: out.advisory.ra,
            intruder: out
                .advisory
                .intruder
                .map(|i| input.intruders[i].id.clone())
                .or(out.coasting_target.clone()),
            reports,
            command: out.command,
            manoeuvre,
            hover: out.hover,
            alert_level: out.alert_level(),
        }
    }

    /// The report of intruder `id`, if it is in the cycle.
    pub fn report(&self, id: &str) -> Option<&Report> {
        self.reports.iter().find(|r| r.id == id)
    }

    /// The report of the intruder the advisory serves (`None` with no advisory).
    pub fn advised(&self) -> Option<&Report> {
        self.report(self.intruder.as_deref()?)
    }

    /// The advisory and its intruder: what an advisory change is a change of.
    pub fn key(&self) -> (Ra, Option<String>) {
        (self.ra, self.intruder.clone())
    }
}

/// A cycle's answer: the typed result and the output line, made from the same DMS output.
#[derive(Clone, Debug, PartialEq)]
pub struct Answer {
    /// Cycle time, s.
    pub t_s: f64,
    /// What the DMS advised, or why it refused the cycle.
    pub result: Result<Advice, DmsError>,
    /// The `advise` output line (interface.md).
    pub line: Value,
}

/// One ownship's DMS across cycles, answering each cycle with its typed result and its
/// output line (the same line as `vfrcas_formats::advise::Session` gives).
pub struct Engine {
    session: Session,
}

impl Engine {
    /// An engine with the given configuration.
    pub fn new(cfg: DmsConfig) -> Result<Self, DmsError> {
        Ok(Self {
            session: Session::new(cfg)?,
        })
    }

    /// Runs one cycle.
    pub fn run(&mut self, input: &CycleInput) -> Answer {
        match self.session.step(input) {
            Ok(()) => {
                let (out, dms) = (self.session.output(), self.session.dms());
                Answer {
                    t_s: input.t_s,
                    result: Ok(Advice::new(input, out, dms)),
                    line: output_json(input, out, dms),
                }
            }
            Err(e) => Answer {
                t_s: input.t_s,
                line: error_line(input.t_s, &e.to_string()),
                result: Err(e),
            },
        }
    }

    /// The last cycle's output (after an error, the output of the last good cycle).
    pub fn output(&self) -> &CycleOutput {
        self.session.output()
    }

    /// The decision-making system.
    pub fn dms(&self) -> &Dms {
        self.session.dms()
    }

    /// The decision-making system, to tell it what the input does not carry.
    pub fn dms_mut(&mut self) -> &mut Dms {
        self.session.dms_mut()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vfrcas_core::traffic::{Category, Intruder};

    fn head_on(t_s: f64) -> CycleInput {
        CycleInput {
            t_s,
            ownship: AircraftState::new([0.0, 0.0, 1000.0], [50.0, 0.0, 0.0]),
            airspeed_m_s: None,
            intruders: vec![Intruder {
                id: "4840D6".into(),
                state: AircraftState::new([3000.0, 0.0, 1000.0], [-50.0, 0.0, 0.0]),
                category: Category::Powered,
            }],
            formation_with: Vec::new(),
            heading_rad: None,
        }
    }

    /// The typed result says what the line says, field by field, and the line is the one
    /// `advise` would write.
    #[test]
    fn the_typed_result_and_the_line_agree() {
        let mut engine = Engine::new(DmsConfig::default()).unwrap();
        let mut session = Session::new(DmsConfig::default()).unwrap();
        for k in 0..40 {
            let input = head_on(f64::from(k) * 0.2);
            let a = engine.run(&input);
            assert_eq!(a.line, session.answer_input(&input));
            let advice = a.result.as_ref().unwrap();
            let v = &a.line;
            assert_eq!(v["advisory"]["ra"], advice.ra.name());
            assert_eq!(
                v["advisory"]["intruder"].as_str(),
                advice.intruder.as_deref()
            );
            assert_eq!(v["manoeuvre"]["kind"].as_str(), advice.manoeuvre);
            assert_eq!(
                v["intruders"].as_array().unwrap().len(),
                advice.reports.len()
            );
            let r = advice.report("4840D6").unwrap();
            let j = vfrcas_formats::advise::intruder_report(v, "4840D6").unwrap();
            assert_eq!(j["encounter"], r.encounter().name());
            assert_eq!(j["range_m"].as_f64(), r.range_m());
            assert_eq!(j["closure_rate_m_s"].as_f64(), r.closure_rate_m_s());
            assert_eq!(j["time_to_collision_s"].as_f64(), r.time_to_collision_s());
            assert_eq!(j["time_to_cpa_s"].as_f64(), r.time_to_cpa_s());
            assert_eq!(j["relative_altitude_m"].as_f64(), r.relative_altitude_m());
            assert_eq!(j["horizontal_miss_m"].as_f64(), r.horizontal_miss_m());
        }
        assert_eq!(engine.output(), session.output());
        // A refused cycle: the same error line, and the last good output kept.
        let refused = engine.run(&head_on(1.0));
        assert_eq!(refused.line, session.answer_input(&head_on(1.0)));
        assert!(refused.result.is_err());
        assert_eq!(engine.output(), session.output());
    }
}
