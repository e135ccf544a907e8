//! The `vfrcas._vfrcas` extension module: the Rust side of the `vfrcas` Python package
//! (`python/vfrcas/__init__.py` is the user-facing layer, `_vfrcas.pyi` its types).
//!
//! - [`Session`]: one DMS answering `advise` lines, the same code as `vfrcas advise`
//!   (`vfrcas_formats::advise::Session`), so the output and the error messages are the CLI's.
//! - [`Batch`]: many independent DMSs stepped together over flat arrays of float64 (numpy's
//!   buffers, passed as bytes: the stable ABI has no buffer protocol before Python 3.11),
//!   without the GIL and on several threads.
//! - [`eval`] and [`merge_reports`]: `vfrcas eval` and `vfrcas eval merge`, the report as JSON.
//! - [`simulation`]: `vfrcas simulate` on a shipped scenario or a scenario's text.
//! - [`planner::PlannerSession`]: the Section 7 planner (and its DMS) for a loop of one's own.
//! - [`rules::judge`]: the evaluation's independent judge of the rules of the air.

mod planner;
mod rules;
mod simulation;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;
use vfrcas_core::dms::advise::{Ra, Rule};
use vfrcas_core::dms::assess::Encounter;
use vfrcas_core::dms::{AlertLevel, CycleOutput, Dms, DmsConfig, Phase};
use vfrcas_core::traffic::{AircraftState, Category, Intruder};

/// A configuration from TOML or JSON text (the keys of `vfrcas show config`), validated;
/// `None` gives the defaults.
fn config_from(text: Option<&str>, format: &str) -> PyResult<DmsConfig> {
    let Some(text) = text else {
        return Ok(DmsConfig::default());
    };
    match format {
        "toml" => vfrcas_formats::config::parse_dms_config(text, "config")
            .map_err(|e| PyValueError::new_err(e.to_string())),
        "json" => {
            let cfg: DmsConfig = from_json(text, "config")?;
            cfg.validate()
                .map_err(|e| PyValueError::new_err(format!("config: {e}")))?;
            Ok(cfg)
        }
        other => Err(bad_format(other)),
    }
}

/// A value from JSON text (a dict from Python), its error naming `what`: the position in that
/// text would only confuse, so the message is the parser's without it.
fn from_json<T: serde::de::DeserializeOwned>(text: &str, what: &str) -> PyResult<T> {
    serde_json::from_str(text).map_err(|e| {
        let m = e.to_string();
        let m = m.split(" at line ").next().unwrap_or(&m).to_string();
        PyValueError::new_err(format!("{what}: {m}"))
    })
}

/// A category by its name (`CATEGORIES`), the error naming `what`.
fn category(name: &str, what: &str) -> PyResult<Category> {
    Category::from_name(name)
        .ok_or_else(|| PyValueError::new_err(format!("{what}: unknown category {name:?}")))
}

fn bad_format(format: &str) -> PyErr {
    PyValueError::new_err(format!(
        "config format {format:?}: expected \"toml\" or \"json\""
    ))
}

/// The default configuration as TOML (`vfrcas show config`).
#[pyfunction]
fn default_config_toml() -> PyResult<String> {
    vfrcas_formats::config::to_toml(&DmsConfig::default()).map_err(PyValueError::new_err)
}

/// One ownship's DMS, answering `advise` lines (interface.md): state is kept between lines,
/// and a bad line is answered with an `error` object and changes nothing.
#[pyclass(module = "vfrcas._vfrcas")]
struct Session {
    /// In a mutex only to make the class `Sync` (the DMS keeps a `Cell`); the methods take
    /// `&mut self` and reach it with `get_mut`, without locking.
    inner: Mutex<vfrcas_formats::advise::Session>,
    config: DmsConfig,
}

#[pymethods]
impl Session {
    #[new]
    #[pyo3(signature = (config=None, format="toml"))]
    fn new(config: Option<&str>, format: &str) -> PyResult<Self> {
        let cfg = config_from(config, format)?;
        let inner = vfrcas_formats::advise::Session::new(cfg.clone())
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(Self {
            inner: Mutex::new(inner),
            config: cfg,
        })
    }

    /// The answer to one `advise` line as JSON text; `None` for a blank line.
    fn answer(&mut self, line: &str) -> Option<String> {
        self.inner
            .get_mut()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .answer(line)
            .map(|v| v.to_string())
    }

    /// The configuration in force, as TOML.
    fn config_toml(&self) -> PyResult<String> {
        vfrcas_formats::config::to_toml(&self.config).map_err(PyValueError::new_err)
    }
}

/// The codes of the batch's output columns, in code order: `ra`, `alert_level`, `rule`,
/// `encounter` and `phase` names.
#[pyfunction]
fn codes() -> Vec<(&'static str, Vec<&'static str>)> {
    vec![
        ("ra", RAS.iter().map(|r| r.name()).collect()),
        ("alert_level", LEVELS.iter().map(|l| l.name()).collect()),
        ("rule", RULES.iter().map(|r| r.name()).collect()),
        ("encounter", ENCOUNTERS.iter().map(|e| e.name()).collect()),
        ("phase", PHASES.iter().map(|p| phase_name(*p)).collect()),
    ]
}

const RAS: [Ra; 7] = [
    Ra::None,
    Ra::Hold,
    Ra::LevelOff,
    Ra::Right,
    Ra::RightRight,
    Ra::Left,
    Ra::LeftLeft,
];
const LEVELS: [AlertLevel; 4] = [
    AlertLevel::None,
    AlertLevel::Traffic,
    AlertLevel::Resolution,
    AlertLevel::LastResort,
];
const RULES: [Rule; 15] = [
    Rule::NoConflict,
    Rule::HeadOnRight,
    Rule::HeadOnOffset,
    Rule::HeadOnLevelOff,
    Rule::GiveWayRight,
    Rule::GiveWayLeft,
    Rule::StandOn,
    Rule::LastResort,
    Rule::OvertakeRight,
    Rule::AvoidOther,
    Rule::OppositeSide,
    Rule::Separation,
    Rule::BestEffort,
    Rule::Vertical,
    Rule::Hover,
];
const ENCOUNTERS: [Encounter; 6] = [
    Encounter::None,
    Encounter::HeadOn,
    Encounter::ConvergingRight,
    Encounter::ConvergingLeft,
    Encounter::Overtaking,
    Encounter::Overtaken,
];
const PHASES: [Phase; 6] = [
    Phase::Idle,
    Phase::Avoiding,
    Phase::Holding,
    Phase::AwaitingReturn,
    Phase::Returning,
    Phase::Capturing,
];

fn phase_name(p: Phase) -> &'static str {
    match p {
        Phase::Idle => "idle",
        Phase::Avoiding => "avoiding",
        Phase::Holding => "holding",
        Phase::AwaitingReturn => "awaiting_return",
        Phase::Returning => "returning",
        Phase::Capturing => "capturing",
    }
}

/// The position of `x` in `all` as a float code.
fn code<T: PartialEq>(all: &[T], x: &T) -> f64 {
    all.iter()
        .position(|a| a == x)
        .map_or(f64::NAN, |i| i as f64)
}

/// Columns of one batch element's output row.
const OUTPUT_COLUMNS: usize = 11;

/// Float64 values from native-endian bytes; `what` names the array in errors.
fn floats(bytes: &[u8], want: usize, what: &str) -> PyResult<Vec<f64>> {
    if bytes.len() != want * 8 {
        return Err(PyValueError::new_err(format!(
            "{what}: expected {want} float64 values, got {} bytes",
            bytes.len()
        )));
    }
    Ok(bytes
        .chunks_exact(8)
        .map(|c| f64::from_ne_bytes(c.try_into().expect("8 bytes")))
        .collect())
}

/// One element of a batch: its DMS and the storage of its output.
struct Element {
    dms: Dms,
    out: CycleOutput,
    intruders: Vec<Intruder>,
}

/// Many independent DMSs (one ownship each, up to `slots` intruders each), stepped together.
#[pyclass(module = "vfrcas._vfrcas")]
struct Batch {
    /// In a mutex only to make the class `Sync`, as [`Session::inner`].
    elements: Mutex<Vec<Element>>,
    /// The ids of the slots of a step given none, `"0"`, `"1"`, ...
    ids: Vec<String>,
    /// The configuration of every element (a new one from [`Batch::rearrange`] too).
    config: DmsConfig,
}

impl Batch {
    fn element(cfg: &DmsConfig) -> PyResult<Element> {
        Ok(Element {
            dms: Dms::new(cfg.clone()).map_err(|e| PyValueError::new_err(e.to_string()))?,
            out: CycleOutput::default(),
            intruders: Vec::new(),
        })
    }
}

/// What one element's cycle reads: its time, ownship and intruder rows, categories.
struct Inputs<'a> {
    t_s: &'a [f64],
    own: &'a [f64],
    intr: &'a [f64],
    cat: &'a [u8],
    slots: usize,
}

impl Element {
    /// Steps this element (`i` in the batch) and writes its output row; an error leaves the
    /// DMS as it was and the row NaN.
    fn step(&mut self, i: usize, x: &Inputs, ids: &[String], row: &mut [f64]) -> Option<String> {
        row.fill(f64::NAN);
        let o = &x.own[6 * i..6 * i + 6];
        let own = AircraftState::new([o[0], o[1], o[2]], [o[3], o[4], o[5]]);
        self.intruders.clear();
        for (j, id) in ids.iter().enumerate().take(x.slots) {
            let r = &x.intr[6 * (i * x.slots + j)..6 * (i * x.slots + j) + 6];
            // an empty slot: its position is NaN (a partly NaN row is an error of its own)
            if r[..3].iter().all(|v| v.is_nan()) {
                continue;
            }
            let Some(category) = Category::ALL.get(usize::from(x.cat[i * x.slots + j])) else {
                return Some(format!(
                    "element {i}: categories[{i}, {j}] = {} is not a category code",
                    x.cat[i * x.slots + j]
                ));
            };
            self.intruders.push(Intruder {
                id: id.clone(),
                state: AircraftState::new([r[0], r[1], r[2]], [r[3], r[4], r[5]]),
                category: *category,
            });
        }
        if let Err(e) = self
            .dms
            .step_into(x.t_s[i], &own, &self.intruders, &mut self.out)
        {
            return Some(format!("element {i}: {e}"));
        }
        let out = &self.out;
        let adv = out.advisory;
        row[0] = code(&RAS, &adv.ra);
        row[1] = code(&LEVELS, &out.alert_level());
        row[2] = code(&RULES, &adv.rule);
        row[3] = code(&ENCOUNTERS, &adv.encounter);
        row[4] = adv.intruder.map_or(-1.0, |k| {
            ids.iter()
                .position(|id| *id == self.intruders[k].id)
                .map_or(-1.0, |s| s as f64)
        });
        row[5] = code(&PHASES, &self.dms.phase());
        if let Some(c) = out.command {
            row[6] = c.heading_rad;
            row[7] = c.guidance_rate_rad_s;
            row[8] = c.heading_rate_rad_s;
            row[9] = c.cross_track_m;
            row[10] = c.vertical_speed_m_s.unwrap_or(f64::NAN);
        }
        None
    }
}

#[pymethods]
impl Batch {
    #[new]
    #[pyo3(signature = (n, slots, config=None, format="toml"))]
    fn new(n: usize, slots: usize, config: Option<&str>, format: &str) -> PyResult<Self> {
        let cfg = config_from(config, format)?;
        let elements = (0..n)
            .map(|_| Self::element(&cfg))
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Self {
            elements: Mutex::new(elements),
            ids: (0..slots).map(|j| j.to_string()).collect(),
            config: cfg,
        })
    }

    /// Rearranges the elements: element `k` becomes the old element `order[k]` (its DMS with
    /// its state), or a new DMS where `order[k]` is negative; the others are dropped. For a
    /// traffic set that changes: aircraft created and deleted.
    fn rearrange(&mut self, order: Vec<i64>) -> PyResult<()> {
        let elements = self
            .elements
            .get_mut()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let n = elements.len();
        let mut seen = vec![false; n];
        for &o in &order {
            if o >= 0 {
                let i = usize::try_from(o).unwrap_or(usize::MAX);
                if i >= n || std::mem::replace(&mut seen[i], true) {
                    return Err(PyValueError::new_err(format!(
                        "rearrange: {o} is not an element of the {n}, or comes twice"
                    )));
                }
            }
        }
        let mut old: Vec<Option<Element>> =
            std::mem::take(elements).into_iter().map(Some).collect();
        for &o in &order {
            let e = match usize::try_from(o) {
                Ok(i) => old[i].take().expect("checked above"),
                Err(_) => Self::element(&self.config)?,
            };
            elements.push(e);
        }
        Ok(())
    }

    /// Steps every element: `t_s` (n float64), `own` (n x 6: position m, velocity m/s),
    /// `intruders` (n x slots x 6, a NaN position for an empty slot), `categories` (n x slots
    /// uint8 codes), on `threads` threads; `ids` names the slots (the same aircraft in every
    /// element's slot j; default `"0"`, `"1"`, ... for the batch's `slots`). Returns the output
    /// rows (n x 11 float64, as bytes) and the errors (`element i: ...`) of the elements that
    /// did not step.
    #[pyo3(signature = (t_s, own, intruders, categories, threads=1, ids=None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t_s: &[u8],
        own: &[u8],
        intruders: &[u8],
        categories: &[u8],
        threads: usize,
        ids: Option<Vec<String>>,
    ) -> PyResult<(Bound<'py, PyBytes>, Vec<String>)> {
        let elements = self
            .elements
            .get_mut()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let n = elements.len();
        let ids = ids.as_ref().unwrap_or(&self.ids);
        let slots = ids.len();
        let t = floats(t_s, n, "t_s")?;
        let o = floats(own, n * 6, "own")?;
        let it = floats(intruders, n * slots * 6, "intruders")?;
        if categories.len() != n * slots {
            return Err(PyValueError::new_err(format!(
                "categories: expected {} uint8 codes, got {}",
                n * slots,
                categories.len()
            )));
        }
        let x = Inputs {
            t_s: &t,
            own: &o,
            intr: &it,
            cat: categories,
            slots,
        };
        let mut rows = vec![f64::NAN; n * OUTPUT_COLUMNS];
        let errors = py.detach(|| {
            let chunk = n.div_ceil(threads.clamp(1, 64)).max(1);
            let mut errors = Vec::new();
            std::thread::scope(|s| {
                let handles: Vec<_> = elements
                    .chunks_mut(chunk)
                    .zip(rows.chunks_mut(chunk * OUTPUT_COLUMNS))
                    .enumerate()
                    .map(|(c, (els, out))| {
                        let x = &x;
                        s.spawn(move || {
                            let mut errs = Vec::new();
                            for (k, (e, row)) in els
                                .iter_mut()
                                .zip(out.chunks_mut(OUTPUT_COLUMNS))
                                .enumerate()
                            {
                                if let Some(m) = e.step(c * chunk + k, x, ids, row) {
                                    errs.push(m);
                                }
                            }
                            errs
                        })
                    })
                    .collect();
                for h in handles {
                    errors.extend(
                        h.join()
                            .unwrap_or_else(|_| vec!["a worker panicked".into()]),
                    );
                }
            });
            errors
        });
        let bytes: Vec<u8> = rows.iter().flat_map(|v| v.to_ne_bytes()).collect();
        Ok((PyBytes::new(py, &bytes), errors))
    }

    fn __len__(&mut self) -> usize {
        self.elements
            .get_mut()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .len()
    }
}

/// `vfrcas eval`: the report of one run (or one shard `(k, n)`) as JSON text. `config` is an
/// evaluation configuration (the keys of `eval/example.toml`), TOML or JSON.
#[pyfunction]
#[pyo3(signature = (config=None, format="toml", encounters=None, seed=None, shard=None, threads=None))]
fn eval(
    py: Python<'_>,
    config: Option<&str>,
    format: &str,
    encounters: Option<u64>,
    seed: Option<u64>,
    shard: Option<(u64, u64)>,
    threads: Option<usize>,
) -> PyResult<String> {
    use vfrcas_eval as ev;
    let mut cfg = match (config, format) {
        (None, _) => ev::EvalConfig::default(),
        (Some(t), "toml") => toml::from_str::<ev::EvalConfig>(t)
            .map_err(|e| PyValueError::new_err(format!("config: {}", e.to_string().trim_end())))?,
        (Some(t), "json") => from_json::<ev::EvalConfig>(t, "config")?,
        (Some(_), other) => return Err(bad_format(other)),
    };
    if let Some(n) = encounters {
        cfg.encounters = n;
    }
    if let Some(s) = seed {
        cfg.seed = s;
    }
    cfg.validate()
        .map_err(|e| PyValueError::new_err(format!("eval configuration: {e}")))?;
    let (k, n) = shard.unwrap_or((1, 1));
    if n < 1 || !(1..=n).contains(&k) {
        return Err(PyValueError::new_err(format!(
            "shard ({k}, {n}): need 1 <= k <= n"
        )));
    }
    let threads = threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let report = py.detach(|| {
        let shard = ev::Shard {
            total: cfg.encounters,
            k,
            n,
        };
        let source = ev::generated(&cfg);
        let stop = AtomicBool::new(false);
        let t0 = std::time::Instant::now();
        let results = ev::run(&cfg, &source, shard, threads, &stop, &mut |_, _| {});
        let elapsed = t0.elapsed().as_secs_f64();
        let names: Vec<String> = cfg.configuration.iter().map(|c| c.name.clone()).collect();
        let meta = serde_json::json!({"shard": format!("{k}/{n}"), "threads": threads,
            "runtime_s": elapsed, "source": "generated",
            "encounters_per_second": results.completed as f64 / elapsed.max(1e-9)});
        ev::report_json(&names, &results, cfg.seed, meta)
    });
    Ok(report.to_string())
}

/// `vfrcas eval merge`: the shard reports (JSON texts) of one run merged exactly.
#[pyfunction]
fn merge_reports(reports: Vec<String>) -> PyResult<String> {
    let parsed = reports
        .iter()
        .enumerate()
        .map(|(i, r)| {
            serde_json::from_str(r)
                .map_err(|e| PyValueError::new_err(format!("report {i}: not JSON: {e}")))
        })
        .collect::<PyResult<Vec<serde_json::Value>>>()?;
    vfrcas_eval::merge_reports(&parsed)
        .map(|v| v.to_string())
        .map_err(PyValueError::new_err)
}

/// A report's table, as `vfrcas eval` prints it.
#[pyfunction]
fn report_table(report: &str) -> PyResult<String> {
    let v: serde_json::Value = serde_json::from_str(report)
        .map_err(|e| PyValueError::new_err(format!("report: not JSON: {e}")))?;
    Ok(vfrcas_eval::report_output::table(&v))
}

#[pymodule]
fn _vfrcas(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Session>()?;
    m.add_class::<Batch>()?;
    m.add_function(wrap_pyfunction!(default_config_toml, m)?)?;
    m.add_function(wrap_pyfunction!(codes, m)?)?;
    m.add_function(wrap_pyfunction!(eval, m)?)?;
    m.add_function(wrap_pyfunction!(merge_reports, m)?)?;
    m.add_function(wrap_pyfunction!(report_table, m)?)?;
    m.add_class::<planner::PlannerSession>()?;
    m.add_function(wrap_pyfunction!(rules::judge, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::shipped_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::simulate, m)?)?;
    m.add("CONTRACT_VERSION", vfrcas_formats::advise::CONTRACT_VERSION)?;
    m.add("OUTPUT_COLUMNS", OUTPUT_COLUMNS)?;
    Ok(())
}
