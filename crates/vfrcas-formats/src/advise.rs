//! `vfrcas advise`: one decision cycle per JSON line (interface.md). State is kept between
//! lines; a bad line is answered with an `error` object and changes no state.

use serde_json::{json, Map, Value};
use vfrcas_core::dms::hover::SideFrom;
use vfrcas_core::dms::{CycleOutput, Dms, DmsConfig, DmsError, Guidance, Sense, Side};
use vfrcas_core::traffic::{AircraftState, Category, Intruder};

/// Version of the contract this program speaks, reported by `vfrcas --version` and in `hello`.
pub const CONTRACT_VERSION: &str = "1";

/// One parsed input line.
#[derive(Clone, Debug, PartialEq)]
pub struct CycleInput {
    /// Cycle time, s.
    pub t_s: f64,
    /// The ownship.
    pub ownship: AircraftState,
    /// The ownship's airspeed, m/s (`ownship.airspeed_m_s`, optional: the ground speed stands
    /// in for it in the turn performance of eq. 3-6 when it is absent).
    pub airspeed_m_s: Option<f64>,
    /// The intruders.
    pub intruders: Vec<Intruder>,
    /// The ids of the intruders the ownship flies in formation with (`ownship.formation_with`,
    /// optional): its tug or glider on the rope, a wingman. They are reported but are no
    /// threat and draw no advisory.
    pub formation_with: Vec<String>,
    /// The ownship's heading, its nose, rad from north (`ownship.heading_rad`, optional): the
    /// side of a hovering ownship's move is seen from it (dms/hover.rs).
    pub heading_rad: Option<f64>,
}

/// A line that cannot be used: what is wrong and where, and the time when it is known.
#[derive(Clone, Debug, PartialEq)]
pub struct LineError {
    /// `t_s` of the line, when it could be read.
    pub t_s: Option<f64>,
    /// What is wrong and where.
    pub message: String,
}

fn number(v: &Value, path: &str) -> Result<f64, String> {
    match v {
        Value::Number(n) => n
            .as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("{path}: {n} is not a finite number")),
        Value::Null => Err(format!("{path}: is null, expected a number")),
        other => Err(format!("{path}: expected a number, got {}", kind(other))),
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn field<'a>(obj: &'a Map<String, Value>, key: &str, path: &str) -> Result<&'a Value, String> {
    obj.get(key).ok_or_else(|| format!("{path}{key}: missing"))
}

fn vec3(v: &Value, path: &str) -> Result<[f64; 3], String> {
    let arr = v
        .as_array()
        .ok_or_else(|| format!("{path}: expected an array of 3 numbers, got {}", kind(v)))?;
    if arr.len() != 3 {
        return Err(format!(
            "{path}: expected 3 numbers [x north, y east, z up], got {}",
            arr.len()
        ));
    }
    let mut out = [0.0; 3];
    for (i, x) in arr.iter().enumerate() {
        out[i] = number(x, &format!("{path}[{i}]"))?;
    }
    Ok(out)
}

fn state(v: &Value, path: &str) -> Result<AircraftState, String> {
    let obj = v
        .as_object()
        .ok_or_else(|| format!("{path}: expected an object, got {}", kind(v)))?;
    let pos = vec3(
        field(obj, "pos_m", &format!("{path}."))?,
        &format!("{path}.pos_m"),
    )?;
    let vel = vec3(
        field(obj, "vel_m_s", &format!("{path}."))?,
        &format!("{path}.vel_m_s"),
    )?;
    Ok(AircraftState::new(pos, vel))
}

/// Parses one input line.
pub fn parse_line(line: &str) -> Result<CycleInput, LineError> {
    let err = |t_s: Option<f64>, message: String| LineError { t_s, message };
    let v: Value = serde_json::from_str(line).map_err(|e| err(None, format!("not JSON: {e}")))?;
    let obj = v
        .as_object()
        .ok_or_else(|| err(None, format!("expected a JSON object, got {}", kind(&v))))?;
    let t_s = field(obj, "t_s", "")
        .and_then(|t| number(t, "t_s"))
        .map_err(|m| err(None, m))?;
    let e = |m: String| err(Some(t_s), m);
    let own_v = field(obj, "ownship", "").map_err(e)?;
    let ownship = state(own_v, "ownship").map_err(e)?;
    let airspeed_m_s = match own_v.get("airspeed_m_s") {
        None | Some(Value::Null) => None,
        Some(a) => Some(number(a, "ownship.airspeed_m_s").map_err(e)?),
    };
    let heading_rad = match own_v.get("heading_rad") {
        None | Some(Value::Null) => None,
        Some(h) => Some(number(h, "ownship.heading_rad").map_err(e)?),
    };
    let formation_with = match own_v.get("formation_with") {
        None | Some(Value::Null) => Vec::new(),
        Some(Value::Array(ids)) => ids
            .iter()
            .enumerate()
            .map(|(k, id)| match id.as_str() {
                Some(s) if !s.is_empty() => Ok(s.to_string()),
                _ => Err(e(format!(
                    "ownship.formation_with[{k}]: must be a non-empty intruder id string"
                ))),
            })
            .collect::<Result<_, _>>()?,
        Some(_) => {
            return Err(e(
                "ownship.formation_with: must be a list of intruder ids".to_string()
            ))
        }
    };
    let list = field(obj, "intruders", "").map_err(e)?;
    let list = list
        .as_array()
        .ok_or_else(|| e(format!("intruders: expected an array, got {}", kind(list))))?;
    let mut intruders = Vec::with_capacity(list.len());
    for (k, item) in list.iter().enumerate() {
        let path = format!("intruders[{k}]");
        let st = state(item, &path).map_err(e)?;
        let obj = item.as_object().expect("state() checked it is an object");
        let id = match field(obj, "id", &format!("{path}.")).map_err(e)? {
            Value::String(s) => s.clone(),
            Value::Number(n) => n.to_string(),
            other => {
                return Err(e(format!(
                    "{path}.id: expected a string, got {}",
                    kind(other)
                )))
            }
        };
        let category = match obj.get("category") {
            None | Some(Value::Null) => Category::Powered,
            Some(Value::String(s)) => Category::from_name(s).ok_or_else(|| {
                let names: Vec<&str> = Category::ALL.iter().map(|c| c.name()).collect();
                e(format!(
                    "{path}.category: unknown category '{s}', expected one of {}",
                    names.join(", ")
                ))
            })?,
            Some(other) => {
                return Err(e(format!(
                    "{path}.category: expected a string, got {}",
                    kind(other)
                )))
            }
        };
        intruders.push(Intruder {
            id,
            state: st,
            category,
        });
    }
    Ok(CycleInput {
        t_s,
        ownship,
        airspeed_m_s,
        intruders,
        formation_with,
        heading_rad,
    })
}

fn opt(x: Option<f64>) -> Value {
    x.filter(|v| v.is_finite()).map_or(Value::Null, Value::from)
}

/// The output line of a cycle (interface.md), with the extensions documented in the README.
pub fn output_json(input: &CycleInput, out: &CycleOutput, dms: &Dms) -> Value {
    let intruders: Vec<Value> = out
        .intruders
        .iter()
        .map(|r| {
            let d = r.detection;
            let a = r.assessment;
            json!({
                "id": input.intruders[r.index].id,
                "priority": r.priority,
                "flags": {"af1": d.af1, "af2": d.af2, "cf": d.cf, "nf": a.nf, "rf": a.rf},
                "encounter": a.encounter.name(),
                "range_m": r.relative.range_m,
                "closure_rate_m_s": r.relative.closure_rate_m_s,
                "time_to_collision_s": opt(r.relative.time_to_collision_s()),
                "relative_bearing_rad": r.relative.relative_bearing_rad,
                "relative_altitude_m": r.relative.relative_altitude_m,
                "horizontal_miss_m": r.relative.hmd_m,
                "time_to_cpa_s": r.relative.t_cpa_s,
                "right_of_way": a.right_of_way,
                "ra": r.ra.name(),
                "formation_partner": r.partner,
                "formation_matching": r.matching,
            })
        })
        .collect();
    let adv = out.advisory;
    // a dead-reckoned target (missing from this line) is named too, and said to be coasting
    let advisory = json!({
        "intruder": adv.intruder.map(|i| input.intruders[i].id.clone()).or(out.coasting_target.clone()),
        "intruder_coasting": out.coasting_target.is_some(),
        "ra": adv.ra.name(),
        "encounter": adv.encounter.name(),
        "rule": adv.rule.name(),
        "alert_level": out.alert_level().name(),
        // a vertical escape's sense (dms/vertical.rs): null without one
        "vertical": out
            .command
            .and_then(|c| c.vertical_speed_m_s)
            .and_then(Sense::of)
            .map(Sense::name),
        // and why (`no_turn_keeps`, `late_turn`, `cannot_turn`): null without one
        "vertical_reason": out
            .command
            .filter(|c| c.vertical_speed_m_s.is_some())
            .and(dms.plan())
            .and_then(|p| p.vertical)
            .map(|v| v.reason.name()),
    });
    let manoeuvre = match (out.command, dms.plan()) {
        (Some(c), Some(p)) => json!({
            "kind": p.kind.name(),
            "heading_rate_rad_s": p.heading_rate_rad_s,
            "heading_change_rad": p.heading_change_rad,
            "direction": if p.direction > 0 { "right" } else { "left" },
            "style": p.style,
            "turn_radius_m": p.turn_radius_m,
            "periods_s": p.periods_s,
            "manoeuvre_time_s": p.manoeuvre_time_s,
            "intruder": dms.plan_target().filter(|s| !s.is_empty()),
            "segment": c.segment + 1,
            "elapsed_s": c.elapsed_s,
            "started": c.started,
            "plan_heading_rate_rad_s": c.heading_rate_rad_s,
            "commanded_heading_rate_rad_s": c.guidance_rate_rad_s,
            "commanded_heading_rad": c.heading_rad,
            "commanded_vertical_speed_m_s": c.vertical_speed_m_s,
            "cross_track_m": c.cross_track_m,
        }),
        (Some(c), None) => json!({
            "kind": match c.guidance { Guidance::Capture => "capture", _ => "parallel" },
            "awaiting_return": c.guidance == Guidance::Parallel,
            "plan_heading_rate_rad_s": 0.0,
            "commanded_heading_rate_rad_s": c.guidance_rate_rad_s,
            "commanded_heading_rad": c.heading_rad,
            "cross_track_m": c.cross_track_m,
        }),
        _ => Value::Null,
    };
    let mut answer = json!({"t_s": out.t_s, "intruders": intruders, "advisory": advisory, "manoeuvre": manoeuvre});
    if let Some(m) = &out.hover {
        let v = m.velocity_m_s;
        answer["hover"] = json!({
            "velocity_m_s": [v.x, v.y, v.z],
            "side": match m.side { Side::Right => "right", Side::Left => "left" },
            "side_from": match m.side_from { SideFrom::Heading => "heading", SideFrom::Threat => "threat" },
            "vertical": m.vertical.name(),
            "keeps": m.keeps.name(),
            "min_horizontal_m": m.min_horizontal_m,
        });
    }
    if let Some(e) = &out.plan_error {
        answer["manoeuvre_error"] = Value::from(e.to_string());
    }
    if let Some(n) = &out.not_flown {
        answer["manoeuvre_not_flown"] = json!({
            "guidance": match n.guidance {
                Guidance::Plan => "plan",
                Guidance::Parallel => "parallel",
                Guidance::Capture => "capture",
            },
            "kind": n.kind.map(|k| k.name()),
            "heading_error_rad": n.heading_error_rad,
            "for_s": n.for_s,
        });
    }
    answer
}

/// The report of intruder `id` in an output line, if it is there.
pub fn intruder_report<'a>(line: &'a Value, id: &str) -> Option<&'a Value> {
    line["intruders"]
        .as_array()?
        .iter()
        .find(|r| r["id"].as_str() == Some(id))
}

/// The report of the intruder that an output line's advisory serves (`None` with no
/// advisory).
pub fn advised_report(line: &Value) -> Option<&Value> {
    intruder_report(line, line["advisory"]["intruder"].as_str()?)
}

/// An `advise` session: the state of one ownship's DMS across lines.
pub struct Session {
    dms: Dms,
    out: CycleOutput,
}

impl Session {
    /// A session with the given configuration.
    pub fn new(cfg: DmsConfig) -> Result<Self, DmsError> {
        Ok(Self {
            dms: Dms::new(cfg)?,
            out: CycleOutput::default(),
        })
    }

    /// Answers one line: the cycle's output, or an error object. Blank lines give `None`.
    pub fn answer(&mut self, line: &str) -> Option<Value> {
        if line.trim().is_empty() {
            return None;
        }
        let reply = match parse_line(line) {
            Err(e) => json!({"t_s": opt(e.t_s), "error": e.message}),
            Ok(input) => self.answer_input(&input),
        };
        Some(reply)
    }

    /// Runs one cycle on an input that is already parsed (a live feed's traffic picture) and
    /// answers it as [`Session::answer`] would answer the same line.
    pub fn answer_input(&mut self, input: &CycleInput) -> Value {
        match self.step(input) {
            Ok(()) => output_json(input, &self.out, &self.dms),
            Err(e) => json!({"t_s": input.t_s, "error": e.to_string()}),
        }
    }

    /// Runs one cycle on a parsed input; its output is then [`Session::output`]. After an
    /// error the output and the DMS state are those of the last good cycle.
    pub fn step(&mut self, input: &CycleInput) -> Result<(), DmsError> {
        let before = self.dms.declared_formation();
        let heading_before = self.dms.declared_heading();
        self.dms.declare_formation(&input.formation_with);
        self.dms.declare_heading(input.heading_rad);
        let r = self.dms.step_into_with_airspeed(
            input.t_s,
            &input.ownship,
            input.airspeed_m_s,
            &input.intruders,
            &mut self.out,
        );
        if r.is_err() {
            // a bad line changes nothing
            self.dms.declare_formation(&before);
            self.dms.declare_heading(heading_before);
        }
        r
    }

    /// The last cycle's output (after an error, the output of the last good cycle).
    pub fn output(&self) -> &CycleOutput {
        &self.out
    }

    /// The decision-making system.
    pub fn dms(&self) -> &Dms {
        &self.dms
    }

    /// The decision-making system, to tell it what the input does not carry (that the
    /// ownship can hover, once a service hears the vehicle's type).
    pub fn dms_mut(&mut self) -> &mut Dms {
        &mut self.dms
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn session() -> Session {
        Session::new(DmsConfig::default()).unwrap()
    }

    const HEAD_ON: &str = r#"{"t_s": 12.0, "ownship": {"pos_m": [0, 0, 1000], "vel_m_s": [50, 0, 0]}, "intruders": [{"id": "N123", "pos_m": [3000, 0, 1000], "vel_m_s": [-50, 0, 0], "category": "powered"}]}"#;

    /// Issue 11: 43 cycles gave a turn advisory with `advisory.intruder` null: the target had
    /// dropped out of the input and was being dead-reckoned. The advisory names it, and says it
    /// is coasting.
    #[test]
    fn a_turn_for_a_coasting_target_names_it() {
        let mut s = session();
        let a = s.answer(HEAD_ON).unwrap();
        assert_eq!(a["advisory"]["intruder"], "N123");
        assert_eq!(a["advisory"]["intruder_coasting"], false);
        let gap = r#"{"t_s": 13.0, "ownship": {"pos_m": [50, 0, 1000], "vel_m_s": [50, 0, 0]}, "intruders": []}"#;
        let b = s.answer(gap).unwrap();
        assert_ne!(b["advisory"]["ra"], "none", "{b}");
        assert_eq!(b["advisory"]["intruder"], "N123", "{b}");
        assert_eq!(b["advisory"]["intruder_coasting"], true);
    }

    #[test]
    fn the_contract_example() {
        let a = session().answer(HEAD_ON).unwrap();
        let i = &a["intruders"][0];
        assert_eq!(i["id"], "N123");
        assert_eq!(i["priority"], 1);
        assert_eq!(i["encounter"], "head_on");
        assert_eq!(i["range_m"], 3000.0);
        assert_eq!(i["closure_rate_m_s"], 100.0);
        assert_eq!(i["time_to_collision_s"], 30.0);
        assert_eq!(
            i["flags"],
            json!({"af1": true, "af2": false, "cf": true, "nf": false, "rf": false})
        );
        assert_eq!(a["advisory"]["ra"], "right_right");
        assert_eq!(a["advisory"]["intruder"], "N123");
        assert_eq!(a["manoeuvre"]["kind"], "head_on");
        assert!(
            (a["manoeuvre"]["heading_change_rad"].as_f64().unwrap() - std::f64::consts::PI / 4.0)
                .abs()
                < 1e-12
        );
    }

    #[test]
    fn bad_lines_name_the_field_and_change_nothing() {
        let cases = [
            ("not json", "not JSON"),
            ("{}", "t_s: missing"),
            ("[1]", "expected a JSON object"),
            (
                r#"{"t_s": 13, "ownship": {"pos_m": [0, 0], "vel_m_s": [1, 0, 0]}, "intruders": []}"#,
                "ownship.pos_m: expected 3 numbers",
            ),
            (
                r#"{"t_s": 13, "ownship": {"pos_m": [0, 0, 0], "vel_m_s": [1, 0, "x"]}, "intruders": []}"#,
                "ownship.vel_m_s[2]: expected a number",
            ),
            (
                r#"{"t_s": 13, "ownship": {"pos_m": [0, 0, 0], "vel_m_s": [0, 0, 0]}, "intruders": []}"#,
                "ownship.vel_m_s: ground speed 0",
            ),
            (
                r#"{"t_s": 13, "ownship": {"pos_m": [0, 0, 0], "vel_m_s": [900, 0, 0]}, "intruders": []}"#,
                "above the plausible maximum",
            ),
            (
                r#"{"t_s": 13, "ownship": {"pos_m": [0, 0, 0], "vel_m_s": [50, 0, 0]}, "intruders": [{"id": "A", "pos_m": [1, 2, 3], "vel_m_s": [1, 1, 1], "category": "ufo"}]}"#,
                "intruders[0].category: unknown category 'ufo'",
            ),
            (
                r#"{"t_s": 13, "ownship": {"pos_m": [0, 0, 0], "vel_m_s": [50, 0, 0]}, "intruders": [{"pos_m": [1, 2, 3], "vel_m_s": [1, 1, 1]}]}"#,
                "intruders[0].id: missing",
            ),
            (
                r#"{"t_s": 13, "ownship": {"pos_m": [0, 0, 0], "vel_m_s": [50, 0, 0]}, "intruders": [{"id": "A", "pos_m": [1, 2, 3], "vel_m_s": [1, 1, 1]}, {"id": "A", "pos_m": [1, 2, 3], "vel_m_s": [1, 1, 1]}]}"#,
                "intruders[1].id: 'A' repeats",
            ),
            (
                r#"{"t_s": 1e999, "ownship": {}, "intruders": []}"#,
                "not JSON",
            ),
            (
                r#"{"t_s": 13, "ownship": {"pos_m": [0, 0, 0], "vel_m_s": [50, 0, 0]}, "intruders": {}}"#,
                "intruders: expected an array",
            ),
        ];
        let mut s = session();
        let first = s.answer(HEAD_ON).unwrap();
        for (line, want) in cases {
            let a = s.answer(line).unwrap();
            let msg = a["error"]
                .as_str()
                .unwrap_or_else(|| panic!("no error for {line}: {a}"));
            assert!(msg.contains(want), "{line}: {msg}");
        }
        // time going back is an error too, and the state is as after the first line
        let back = s.answer(&HEAD_ON.replace("12.0", "11.0")).unwrap();
        assert!(back["error"]
            .as_str()
            .unwrap()
            .contains("before the previous"));
        let again = s.answer(HEAD_ON).unwrap();
        assert_eq!(again["advisory"], first["advisory"]);
        assert_eq!(again["manoeuvre"]["kind"], "head_on");
        assert_eq!(again["manoeuvre"]["started"], false);
    }

    #[test]
    fn the_airspeed_is_optional_and_checked() {
        let line = |a: &str| {
            format!(
                r#"{{"t_s": 1, "ownship": {{"pos_m": [0, 0, 0], "vel_m_s": [50, 0, 0]{a}}}, "intruders": []}}"#
            )
        };
        assert_eq!(parse_line(&line("")).unwrap().airspeed_m_s, None);
        assert_eq!(
            parse_line(&line(r#", "airspeed_m_s": null"#))
                .unwrap()
                .airspeed_m_s,
            None
        );
        assert_eq!(
            parse_line(&line(r#", "airspeed_m_s": 42.5"#))
                .unwrap()
                .airspeed_m_s,
            Some(42.5)
        );
        let e = parse_line(&line(r#", "airspeed_m_s": "fast""#)).unwrap_err();
        assert!(
            e.message.starts_with("ownship.airspeed_m_s:"),
            "{}",
            e.message
        );
        // a negative airspeed parses, and the DMS refuses it by name; the session goes on
        let mut s = session();
        let a = s.answer(&line(r#", "airspeed_m_s": -4"#)).unwrap();
        assert!(
            a["error"]
                .as_str()
                .unwrap()
                .starts_with("ownship.airspeed_m_s:"),
            "{a}"
        );
        let a = s.answer(&line(r#", "airspeed_m_s": 45"#)).unwrap();
        assert!(a.get("error").is_none(), "{a}");
    }

    #[test]
    fn an_implausible_time_is_refused_and_leaves_the_session_usable() {
        let mut s = session();
        let first = s.answer(HEAD_ON).unwrap();
        for t in ["1e308", "-1e308", "1.5e10", "-2e10"] {
            let a = s.answer(&HEAD_ON.replace("12.0", t)).unwrap();
            let msg = a["error"]
                .as_str()
                .unwrap_or_else(|| panic!("t_s {t} answered {a}"));
            assert!(
                msg.starts_with("t_s: ") && msg.contains("plausible"),
                "{msg}"
            );
            assert!(a.get("advisory").is_none());
        }
        // the refused lines left no trace: the next good line (a later time) is answered as
        // the second cycle after the first
        let mut fresh = session();
        fresh.answer(HEAD_ON).unwrap();
        let next = HEAD_ON.replace("12.0", "12.2");
        let want = fresh.answer(&next).unwrap();
        let got = s.answer(&next).unwrap();
        assert!(got.get("error").is_none(), "{got}");
        assert_eq!(got, want);
        assert_eq!(first["advisory"], got["advisory"]);
        // a plausible large time still works (a Unix time)
        let unix = session().answer(&HEAD_ON.replace("12.0", "1.7e9")).unwrap();
        assert!(unix.get("error").is_none(), "{unix}");
    }

    #[test]
    fn far_traffic_gets_no_advisory_and_blank_lines_no_answer() {
        let mut s = session();
        assert!(s.answer("   ").is_none());
        let a = s.answer(r#"{"t_s": 0, "ownship": {"pos_m": [0, 0, 500], "vel_m_s": [40, 0, 0]}, "intruders": [{"id": "T1", "pos_m": [-30000, 20000, 500], "vel_m_s": [-40, 20, 0]}]}"#).unwrap();
        assert_eq!(a["advisory"]["ra"], "none");
        assert_eq!(a["advisory"]["intruder"], Value::Null);
        assert_eq!(a["manoeuvre"], Value::Null);
        assert_eq!(a["intruders"][0]["time_to_collision_s"], Value::Null);
    }
}
