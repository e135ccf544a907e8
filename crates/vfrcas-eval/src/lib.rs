//! `vfrcas eval`: Monte Carlo safety evaluation. Every encounter is flown under every
//! configuration (unequipped first, the reference of the risk ratios); the tallies are integers
//! (distances in millimetres, times in milliseconds), so a run gives the same report on any
//! thread count and shards merge exactly.

#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod encounter;
pub mod engine;
pub mod report_output;
pub mod rng;
pub mod rules;
pub mod stats;

use encounter::{generate, Encounter, EncounterModel};
use engine::{fly, Configuration, Outcome, Thresholds};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;
use vfrcas_core::dms::advise::{Ra, Rule};
use vfrcas_core::dms::assess::{assess, AssessmentConfig, Encounter as Kind};
use vfrcas_core::dms::DmsConfig;
use vfrcas_core::geometry::{heading_unit, Vec3};
use vfrcas_core::separation::WellClear;
use vfrcas_core::traffic::{AircraftState, Category, Relative};

/// The settings of an evaluation (`vfrcas eval --config FILE`); every key is optional.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvalConfig {
    /// Seed of the encounter set.
    pub seed: u64,
    /// Number of generated encounters.
    pub encounters: u64,
    /// The encounter model.
    pub model: EncounterModel,
    /// The configurations; the first must be unequipped (the reference).
    pub configuration: Vec<Configuration>,
    /// The DMS settings of every equipped aircraft.
    pub dms: DmsConfig,
    /// The small-UAS well-clear thresholds (defaults 2000 ft, 0 s modified tau, 250 ft).
    pub small_uas_well_clear: WellClear,
    /// How many of the worst encounters (smallest separation, equipped) to plot.
    pub worst: usize,
}

impl Default for EvalConfig {
    fn default() -> Self {
        let c =
            |name: &str, own: bool, both: bool, delay: f64, noise: (f64, f64, f64)| Configuration {
                name: name.into(),
                ownship_equipped: own,
                intruder_equipped: both,
                response_delay_s: delay,
                noise_position_m: noise.0,
                noise_velocity_m_s: noise.1,
                latency_s: noise.2,
                planner: false,
                protection_radius_m: 150.0,
            };
        Self {
            seed: 1,
            encounters: 10_000,
            model: EncounterModel::default(),
            configuration: vec![
                c("unequipped", false, false, 0.0, (0.0, 0.0, 0.0)),
                c("autonomous", true, false, 0.0, (0.0, 0.0, 0.0)),
                c("remote_pilot_5s", true, false, 5.0, (0.0, 0.0, 0.0)),
                c("pilot_12.5s", true, false, 12.5, (0.0, 0.0, 0.0)),
                c("both_equipped", true, true, 0.0, (0.0, 0.0, 0.0)),
                c("autonomous_noisy", true, false, 0.0, (30.0, 2.0, 1.0)),
            ],
            dms: DmsConfig::default(),
            small_uas_well_clear: WellClear {
                horizontal_m: 2000.0 * vfrcas_core::geometry::FT_M,
                tau_mod_s: 0.0,
                vertical_m: 250.0 * vfrcas_core::geometry::FT_M,
            },
            worst: 3,
        }
    }
}

impl EvalConfig {
    /// Checks everything; the error names the setting.
    pub fn validate(&self) -> Result<(), String> {
        self.model.validate().map_err(|e| format!("model.{e}"))?;
        self.dms.validate().map_err(|e| e.to_string())?;
        if self.configuration.is_empty()
            || self.configuration[0].ownship_equipped
            || self.configuration[0].intruder_equipped
        {
            return Err(
                "configuration: the first configuration must be the unequipped reference".into(),
            );
        }
        for c in &self.configuration {
            c.validate()?;
        }
        let names: std::collections::BTreeSet<&str> =
            self.configuration.iter().map(|c| c.name.as_str()).collect();
        if names.len() != self.configuration.len() {
            return Err("configuration: names must be unique".into());
        }
        let w = self.small_uas_well_clear;
        if !(w.horizontal_m > 0.0
            && w.vertical_m > 0.0
            && w.tau_mod_s >= 0.0
            && w.horizontal_m.is_finite()
            && w.vertical_m.is_finite()
            && w.tau_mod_s.is_finite())
        {
            return Err("small_uas_well_clear: thresholds must be positive and finite".into());
        }
        Ok(())
    }
}

/// Encounter types, in report order.
pub const KINDS: [Kind; 6] = [
    Kind::HeadOn,
    Kind::ConvergingRight,
    Kind::ConvergingLeft,
    Kind::Overtaking,
    Kind::Overtaken,
    Kind::None,
];

/// Bins of the minimum-separation histogram: 25 m wide up to 1000 m, then one overflow bin.
pub const HIST_BIN_M: f64 = 25.0;
/// Number of bins (the last is the overflow).
pub const HIST_BINS: usize = 41;

/// Integer tallies of one configuration (exact to add, in any order).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Tally {
    /// Encounters.
    pub n: u64,
    /// NMACs.
    pub nmac: u64,
    /// Losses of DO-365 well clear.
    pub lowc: u64,
    /// Losses of the small-UAS well clear.
    pub lowc_small: u64,
    /// NMACs in encounters that had none unequipped.
    pub induced_nmac: u64,
    /// Encounters with an advisory.
    pub alerted: u64,
    /// Sum over alerted encounters of the first alert's lead on the closest approach, ms.
    pub alert_lead_ms: i64,
    /// Advisories given.
    pub advisories: u64,
    /// Of those, keeping to the rules of the air.
    pub compliant: u64,
    /// Encounters with an avoidance manoeuvre.
    pub manoeuvred: u64,
    /// Sum of the largest deviations from the mission path, mm.
    pub deviation_mm: u64,
    /// Largest deviation, mm.
    pub max_deviation_mm: u64,
    /// Sum of the minimum horizontal separations, mm.
    pub min_separation_mm: u64,
    /// Histogram of the minimum horizontal separation.
    pub histogram: Vec<u64>,
    /// Per encounter type (see [`KINDS`]): encounters, NMACs, losses of well clear.
    pub by_type: Vec<[u64; 3]>,
    /// Encounters with a resolution (not only traffic information).
    #[serde(default)]
    pub resolutions: u64,
    /// The first advisory judged by [`rules::judge`] (not by the DMS): the encounters whose
    /// first advisory came when the ownship had to give way (head-on, give way, overtaking)...
    #[serde(default)]
    pub give_way_first: u64,
    /// ... of those, the ones whose first advisory turned right ...
    #[serde(default)]
    pub give_way_first_right: u64,
    /// ... and the ones that turned left by the DMS's head-on offset rule (counted apart) ...
    #[serde(default)]
    pub give_way_first_head_on_offset: u64,
    /// ... and the ones that turned left to pass behind traffic from the left that has the
    /// right of way by category (the DMS's `give_way_left`, counted apart).
    #[serde(default)]
    pub give_way_first_behind_left: u64,
    /// The encounters whose first advisory came when the ownship stood on ...
    #[serde(default)]
    pub stand_on_first: u64,
    /// ... of those, the ones whose first advisory was to hold ...
    #[serde(default)]
    pub stand_on_first_hold: u64,
    /// ... and the ones whose first advisory was the stand-on aircraft's last resort.
    #[serde(default)]
    pub stand_on_first_last_resort: u64,
    /// Encounters in which the ownship was commanded a vertical escape.
    #[serde(default)]
    pub vertical_escapes: u64,
    /// ... of those, with a climb or descent that guarded a turn against a late turn of the
    /// traffic (`vertical_reason` `late_turn`).
    #[serde(default)]
    pub late_turn_verticals: u64,
}

impl Tally {
    fn add_outcome(&mut self, o: &Outcome, kind: usize, unequipped_nmac: bool) {
        if self.histogram.is_empty() {
            self.histogram = vec![0; HIST_BINS];
            self.by_type = vec![[0; 3]; KINDS.len()];
        }
        self.n += 1;
        self.nmac += u64::from(o.nmac);
        self.lowc += u64::from(o.loss_of_well_clear);
        self.lowc_small += u64::from(o.loss_of_well_clear_small);
        self.induced_nmac += u64::from(o.nmac && !unequipped_nmac);
        if let Some(t) = o.first_alert_s {
            self.alerted += 1;
            self.alert_lead_ms += ((o.t_min_s - t) * 1000.0).round() as i64;
        }
        self.advisories += u64::from(o.advisories);
        self.compliant += u64::from(o.compliant);
        self.manoeuvred += u64::from(o.manoeuvred);
        let dev = (o.max_deviation_m * 1000.0).round() as u64;
        self.deviation_mm += dev;
        self.max_deviation_mm = self.max_deviation_mm.max(dev);
        self.min_separation_mm += (o.min_horizontal_m.min(1e9) * 1000.0).round() as u64;
        self.histogram[((o.min_horizontal_m / HIST_BIN_M) as usize).min(HIST_BINS - 1)] += 1;
        let t = &mut self.by_type[kind];
        t[0] += 1;
        t[1] += u64::from(o.nmac);
        t[2] += u64::from(o.loss_of_well_clear);
        self.resolutions += u64::from(o.resolution);
        self.vertical_escapes += u64::from(o.vertical_escape);
        self.late_turn_verticals += u64::from(o.late_turn_vertical);
        if let Some(f) = o.first {
            let right = matches!(f.ra, Ra::Right | Ra::RightRight);
            if f.judged.gives_way() {
                self.give_way_first += 1;
                self.give_way_first_right += u64::from(right);
                self.give_way_first_head_on_offset +=
                    u64::from(!right && f.rule == Rule::HeadOnOffset);
                self.give_way_first_behind_left += u64::from(
                    !right && f.rule == Rule::GiveWayLeft && f.judged == rules::Judged::GiveWay,
                );
            } else if f.judged.stands_on() {
                self.stand_on_first += 1;
                self.stand_on_first_hold += u64::from(f.ra == Ra::Hold);
                self.stand_on_first_last_resort += u64::from(f.rule == Rule::LastResort);
            }
        }
    }

    /// Adds another tally.
    pub fn merge(&mut self, o: &Tally) {
        if self.histogram.is_empty() {
            *self = o.clone();
            return;
        }
        if o.histogram.is_empty() {
            return;
        }
        self.n += o.n;
        self.nmac += o.nmac;
        self.lowc += o.lowc;
        self.lowc_small += o.lowc_small;
        self.induced_nmac += o.induced_nmac;
        self.alerted += o.alerted;
        self.alert_lead_ms += o.alert_lead_ms;
        self.advisories += o.advisories;
        self.compliant += o.compliant;
        self.manoeuvred += o.manoeuvred;
        self.deviation_mm += o.deviation_mm;
        self.max_deviation_mm = self.max_deviation_mm.max(o.max_deviation_mm);
        self.min_separation_mm += o.min_separation_mm;
        for (a, b) in self.histogram.iter_mut().zip(&o.histogram) {
            *a += b;
        }
        for (a, b) in self.by_type.iter_mut().zip(&o.by_type) {
            for k in 0..3 {
                a[k] += b[k];
            }
        }
        self.resolutions += o.resolutions;
        self.give_way_first += o.give_way_first;
        self.give_way_first_right += o.give_way_first_right;
        self.give_way_first_head_on_offset += o.give_way_first_head_on_offset;
        self.give_way_first_behind_left += o.give_way_first_behind_left;
        self.stand_on_first += o.stand_on_first;
        self.stand_on_first_hold += o.stand_on_first_hold;
        self.stand_on_first_last_resort += o.stand_on_first_last_resort;
        self.vertical_escapes += o.vertical_escapes;
        self.late_turn_verticals += o.late_turn_verticals;
    }
}

/// A worst encounter: configuration, encounter index, minimum 3-D distance in mm.
pub type Worst = (String, u64, u64);

/// What a run produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Results {
    /// Tallies per configuration, in configuration order.
    pub tallies: Vec<Tally>,
    /// Encounters finished.
    pub completed: u64,
    /// Encounters asked for.
    pub requested: u64,
    /// Stopped early (Ctrl-C): a partial report.
    pub partial: bool,
    /// The worst encounters of the equipped configurations (smallest 3-D distance).
    pub worst: Vec<Worst>,
}

/// The encounter type at the start, from the ownship's view (closing only).
fn kind_of(e: &Encounter) -> usize {
    let s = |a: &encounter::Start| AircraftState {
        pos_m: a.pos_m,
        vel_m_s: heading_unit(a.heading_rad) * a.speed_m_s
            + Vec3::new(0.0, 0.0, a.vertical_speed_m_s),
    };
    let (o, i) = (s(&e.own), s(&e.intruder));
    let rel = Relative::new(&o, &i);
    let k = assess(
        &o,
        Category::Powered,
        &i,
        e.category,
        &rel,
        &AssessmentConfig::default(),
    )
    .encounter;
    KINDS
        .iter()
        .position(|x| *x == k)
        .unwrap_or(KINDS.len() - 1)
}

/// The encounters of shard `k` of `n` (1-based `k`) among `total`: every `n`-th index from
/// `k - 1`, so shards are alike in their mix and any `n` splits a set exactly.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// Encounters in the whole set.
    pub total: u64,
    /// This shard, 1-based.
    pub k: u64,
    /// Number of shards.
    pub n: u64,
}

impl Shard {
    /// The whole set as one shard.
    pub fn all(total: u64) -> Self {
        Self { total, k: 1, n: 1 }
    }

    /// Encounters in this shard.
    pub fn len(&self) -> u64 {
        if self.k > self.total {
            0
        } else {
            (self.total - (self.k - 1)).div_ceil(self.n)
        }
    }

    /// True for an empty shard.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The encounter index of this shard's `j`-th encounter.
    pub fn index(&self, j: u64) -> u64 {
        self.k - 1 + j * self.n
    }
}

/// Flies every encounter of `shard` under every configuration on `threads` threads. `source`
/// gives encounter `i`. `progress` is called from the main thread about five times a second
/// with (done, total). When `stop` becomes true (the binary sets it on SIGINT or SIGTERM) the
/// workers stop at their next block of 64 encounters and the results are marked partial.
pub fn run(
    cfg: &EvalConfig,
    source: &(dyn Fn(u64) -> Encounter + Sync),
    shard: Shard,
    threads: usize,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(u64, u64),
) -> Results {
    let th = Thresholds {
        well_clear: WellClear::default(),
        well_clear_small: cfg.small_uas_well_clear,
    };
    let block = 64usize;
    let next = AtomicU64::new(0);
    let done = AtomicU64::new(0);
    let count = shard.len();
    let n_blocks = count.div_ceil(block as u64);
    let total: Mutex<(Vec<Tally>, Vec<Worst>)> =
        Mutex::new((vec![Tally::default(); cfg.configuration.len()], Vec::new()));
    let keep = cfg.worst;
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1) {
            scope.spawn(|| loop {
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                let b = next.fetch_add(1, Ordering::Relaxed);
                if b >= n_blocks {
                    break;
                }
                let mut local = vec![Tally::default(); cfg.configuration.len()];
                let mut worst: Vec<Worst> = Vec::new();
                let lo = b * block as u64;
                let hi = (lo + block as u64).min(count);
                for j in lo..hi {
                    let i = shard.index(j);
                    let e = source(i);
                    let kind = kind_of(&e);
                    let mut unequipped_nmac = false;
                    for (c, conf) in cfg.configuration.iter().enumerate() {
                        let o = fly(&e, conf, &cfg.dms, &th, cfg.seed ^ 0x5EED, None);
                        if c == 0 {
                            unequipped_nmac = o.nmac;
                        } else if keep > 0 {
                            worst.push((
                                conf.name.clone(),
                                i,
                                (o.min_distance_m * 1000.0).round() as u64,
                            ));
                        }
                        local[c].add_outcome(&o, kind, unequipped_nmac);
                    }
                    worst.sort_by(|a, b| a.2.cmp(&b.2).then(a.1.cmp(&b.1)).then(a.0.cmp(&b.0)));
                    worst.truncate(keep);
                }
                let mut t = total.lock().expect("no worker panics");
                for (a, b) in t.0.iter_mut().zip(&local) {
                    a.merge(b);
                }
                t.1.extend(worst);
                t.1.sort_by(|a, b| a.2.cmp(&b.2).then(a.1.cmp(&b.1)).then(a.0.cmp(&b.0)));
                t.1.truncate(keep);
                done.fetch_add(hi - lo, Ordering::Relaxed);
            });
        }
        loop {
            let d = done.load(Ordering::Relaxed);
            progress(d, count);
            if d >= count || stop.load(Ordering::Relaxed) {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(200));
        }
    });
    let (tallies, worst) = total.into_inner().expect("no worker panics");
    let completed = tallies.first().map_or(0, |t| t.n);
    Results {
        partial: completed < count,
        tallies,
        completed,
        requested: count,
        worst,
    }
}

/// `part / whole`, or `None` when there is no whole.
fn share(part: u64, whole: u64) -> Option<f64> {
    (whole > 0).then(|| part as f64 / whole as f64)
}

/// The `report.json` of a run (interface.md): tallies (exact, for `merge`) and what follows
/// from them: probabilities, risk ratios with 95 % intervals against the first configuration,
/// alert rate and lead, rules-of-the-air compliance, deviation, per encounter type.
pub fn report_json(cfg_names: &[String], r: &Results, seed: u64, meta: Value) -> Value {
    let reference = &r.tallies[0];
    let configs: Vec<Value> = cfg_names
        .iter()
        .zip(&r.tallies)
        .map(|(name, t)| {
            let n = t.n.max(1) as f64;
            let rr_nmac = stats::risk_ratio(t.nmac, t.n, reference.nmac, reference.n);
            let rr_lowc = stats::risk_ratio(t.lowc, t.n, reference.lowc, reference.n);
            let rr_lowc_small =
                stats::risk_ratio(t.lowc_small, t.n, reference.lowc_small, reference.n);
            let by_type: serde_json::Map<String, Value> = KINDS
                .iter()
                .zip(t.by_type.iter().chain(std::iter::repeat(&[0u64; 3])))
                .zip(reference.by_type.iter().chain(std::iter::repeat(&[0u64; 3])))
                .map(|((k, c), rf)| {
                    (k.name().to_string(), json!({"encounters": c[0], "nmac": c[1], "loss_of_well_clear": c[2],
                        "risk_ratio_nmac": stats::risk_ratio(c[1], c[0], rf[1], rf[0]), "risk_ratio_lowc": stats::risk_ratio(c[2], c[0], rf[2], rf[0])}))
                })
                .collect();
            json!({
                "name": name,
                "encounters": t.n,
                "nmac_count": t.nmac, "nmac_probability": t.nmac as f64 / n,
                "loss_of_well_clear_count": t.lowc, "loss_of_well_clear_probability": t.lowc as f64 / n,
                "loss_of_small_uas_well_clear_count": t.lowc_small, "loss_of_small_uas_well_clear_probability": t.lowc_small as f64 / n,
                "risk_ratio_nmac": rr_nmac, "risk_ratio_loss_of_well_clear": rr_lowc,
                "risk_ratio_loss_of_small_uas_well_clear": rr_lowc_small,
                "induced_nmac": t.induced_nmac,
                "alert_rate": t.alerted as f64 / n,
                "mean_alert_lead_s": if t.alerted > 0 { Some(t.alert_lead_ms as f64 / 1000.0 / t.alerted as f64) } else { None },
                "manoeuvre_rate": t.manoeuvred as f64 / n,
                "advisories": t.advisories,
                "rules_of_the_air_compliance": if t.advisories > 0 { Some(t.compliant as f64 / t.advisories as f64) } else { None },
                "resolution_rate": t.resolutions as f64 / n,
                "vertical_escapes": t.vertical_escapes,
                "late_turn_verticals": t.late_turn_verticals,
                "rules_judged": {
                    "give_way_first": t.give_way_first,
                    "give_way_first_right": t.give_way_first_right,
                    "give_way_first_head_on_offset": t.give_way_first_head_on_offset,
                    "give_way_first_behind_left": t.give_way_first_behind_left,
                    "give_way_right_share": share(t.give_way_first_right, t.give_way_first),
                    "give_way_rules_share": share(
                        t.give_way_first_right + t.give_way_first_head_on_offset + t.give_way_first_behind_left,
                        t.give_way_first,
                    ),
                    "stand_on_first": t.stand_on_first,
                    "stand_on_first_hold": t.stand_on_first_hold,
                    "stand_on_first_last_resort": t.stand_on_first_last_resort,
                    "stand_on_hold_share": share(t.stand_on_first_hold, t.stand_on_first),
                },
                "mean_min_separation_m": t.min_separation_mm as f64 / 1000.0 / n,
                "mean_deviation_m": t.deviation_mm as f64 / 1000.0 / n,
                "max_deviation_m": t.max_deviation_mm as f64 / 1000.0,
                "by_encounter_type": by_type,
                "tally": t,
            })
        })
        .collect();
    json!({
        "report_version": 1,
        "encounters": r.completed,
        "requested": r.requested,
        "partial": r.partial,
        "seed": seed,
        "configurations": configs,
        "worst": r.worst.iter().map(|(c, i, mm)| json!({"configuration": c, "encounter": i, "min_distance_m": *mm as f64 / 1000.0})).collect::<Vec<_>>(),
        "meta": meta,
    })
}

/// Merges shard reports of one run into one (the tallies add exactly).
pub fn merge_reports(reports: &[Value]) -> Result<Value, String> {
    let first = reports.first().ok_or("nothing to merge")?;
    let names: Vec<String> = first["configurations"]
        .as_array()
        .ok_or("report has no configurations")?
        .iter()
        .map(|c| c["name"].as_str().unwrap_or("").to_string())
        .collect();
    let seed = first["seed"].as_u64().ok_or("report has no seed")?;
    let mut tallies = vec![Tally::default(); names.len()];
    let (mut completed, mut requested, mut partial) = (0, 0, false);
    let mut worst: Vec<Worst> = Vec::new();
    for (k, r) in reports.iter().enumerate() {
        if r["seed"].as_u64() != Some(seed) {
            return Err(format!(
                "report {}: seed {} differs from the first report's {seed}",
                k + 1,
                r["seed"]
            ));
        }
        let cs = r["configurations"]
            .as_array()
            .ok_or(format!("report {}: no configurations", k + 1))?;
        let these: Vec<&str> = cs
            .iter()
            .map(|c| c["name"].as_str().unwrap_or(""))
            .collect();
        if these != names.iter().map(String::as_str).collect::<Vec<_>>() {
            return Err(format!(
                "report {}: configurations {these:?} differ from {names:?}",
                k + 1
            ));
        }
        for (t, c) in tallies.iter_mut().zip(cs) {
            let other: Tally = serde_json::from_value(c["tally"].clone())
                .map_err(|e| format!("report {}: tally: {e}", k + 1))?;
            t.merge(&other);
        }
        completed += r["encounters"].as_u64().unwrap_or(0);
        requested += r["requested"].as_u64().unwrap_or(0);
        partial |= r["partial"].as_bool().unwrap_or(true);
        for w in r["worst"].as_array().into_iter().flatten() {
            worst.push((
                w["configuration"].as_str().unwrap_or("").into(),
                w["encounter"].as_u64().unwrap_or(0),
                (w["min_distance_m"].as_f64().unwrap_or(0.0) * 1000.0).round() as u64,
            ));
        }
    }
    worst.sort_by(|a, b| a.2.cmp(&b.2).then(a.1.cmp(&b.1)).then(a.0.cmp(&b.0)));
    worst.truncate(first["worst"].as_array().map_or(0, Vec::len));
    let results = Results {
        tallies,
        completed,
        requested,
        partial,
        worst,
    };
    Ok(report_json(
        &names,
        &results,
        seed,
        json!({"merged_from": reports.len()}),
    ))
}

/// Generated encounter `i` of a configuration's model.
pub fn generated(cfg: &EvalConfig) -> impl Fn(u64) -> Encounter + Sync + '_ {
    move |i| generate(&cfg.model, cfg.seed, i)
}
