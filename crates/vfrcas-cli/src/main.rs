//! `vfrcas`: the command. Argument parsing and wiring only; the logic is in the libraries.
#![forbid(unsafe_code)]

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use vfrcas_core::dms::DmsConfig;
use vfrcas_formats::advise::{Session, CONTRACT_VERSION};
use vfrcas_sim::simulation::simulate;

/// `println!` that returns an error instead of panicking when standard output is gone (a
/// closed pipe: `vfrcas demo | head`); `main` ends such a run quietly, as Unix tools do.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($t)*)?;
    }};
}

/// A flag that SIGINT (Ctrl-C) and SIGTERM (how systemd, containers and `kill` stop a
/// service) set instead of ending the process, so that `serve` and `eval` stop at their next
/// cycle or block and write what they have. A second signal while the first is being handled
/// ends the process at once (exit code 1), so that a stuck run can still be stopped.
fn stop_on_signals() -> Result<Arc<AtomicBool>> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        // Registered first, so it sees the flag as it was before this signal set it.
        signal_hook::flag::register_conditional_shutdown(sig, 1, Arc::clone(&stop))
            .context("installing the signal handlers")?;
        signal_hook::flag::register(sig, Arc::clone(&stop))
            .context("installing the signal handlers")?;
    }
    Ok(stop)
}

/// `print!` with the same behaviour as [`say!`].
macro_rules! say_inline {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($t)*)?;
    }};
}

#[derive(Parser)]
#[command(name = "vfrcas", version, about = "A rules-of-the-air collision avoidance system for VFR aircraft and UAVs", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// One decision cycle per JSON line on standard input, one JSON answer per line on standard output.
    Advise {
        /// TOML file overriding the DMS defaults.
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Run a closed-loop encounter from a scenario file; write CSV histories, summary.json and SVG plots.
    Simulate {
        /// The scenario (TOML).
        scenario: PathBuf,
        /// Output folder (created if missing).
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// Run every shipped scenario (built into the binary) and print a table of the results.
    Demo {
        /// Output folder; one sub-folder per scenario.
        #[arg(long, default_value = "out/demo")]
        out: PathBuf,
    },
    /// Monte Carlo safety evaluation over generated or recorded encounters; `eval merge` joins shard reports.
    Eval(EvalArgs),
    /// Live service: MAVLink (UDP), SBS-1 and Beast (TCP) traffic in, the DMS at a fixed rate, advisories out as JSON Lines and MAVLink.
    Serve(ServeArgs),
    /// Run the DMS over recorded traffic (ADS-B JSON rows, gzipped or not, an SBS-1 log, a Beast capture or a DAIDALUS .daa file); `--pairs` finds close pairs and what each would have been advised.
    Replay(ReplayArgs),
    /// Print the default DMS configuration as TOML, or a shipped scenario by name.
    Show {
        /// `config`, or the name of a shipped scenario.
        what: String,
    },
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
struct EvalArgs {
    #[command(subcommand)]
    merge: Option<EvalCommand>,
    /// TOML file: seed, encounters, [model] distributions, [[configuration]], [dms].
    #[arg(long)]
    config: Option<PathBuf>,
    /// Number of generated encounters (overrides the file).
    #[arg(long)]
    encounters: Option<u64>,
    /// Seed of the encounter set (overrides the file).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Run shard K of N (1-based), for a cluster job array; join the reports with `eval merge`.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Evaluate these recorded encounter files instead of generated ones.
    #[arg(long, num_args = 1..)]
    recorded: Vec<PathBuf>,
    /// Output folder for report.json and the plots.
    #[arg(long, default_value = "out/eval")]
    out: PathBuf,
    /// No progress line.
    #[arg(long)]
    quiet: bool,
}

#[derive(clap::Args)]
struct ServeArgs {
    /// A MAVLink link (repeatable; GLOBAL_POSITION_INT = ownship, ADSB_VEHICLE = traffic; advisories go back to every peer), as mavutil and MAVProxy write them: udpin:HOST:PORT (listen; a bare HOST:PORT and udp: are the same), udpout:HOST:PORT (send to it), tcp:HOST:PORT (connect, reconnecting: SITL's 5760, mavlink-router), tcpin:HOST:PORT (accept clients), or a serial device: /dev/ttyACM0,57600, /dev/ttyUSB0:921600, serial:/dev/ttyS0:57600 (57600 baud when not given).
    #[arg(long, value_name = "ADDR", value_parser = vfrcas_live::serve::LinkSpec::parse)]
    mavlink: Vec<vfrcas_live::serve::LinkSpec>,
    /// The autopilot's MAVLink system id: only its GLOBAL_POSITION_INT is the ownship, and guidance is addressed to it.
    #[arg(long, default_value_t = 1)]
    autopilot_system: u8,
    /// The autopilot's MAVLink component id, for guidance.
    #[arg(long, default_value_t = 1)]
    autopilot_component: u8,
    /// QNH, hPa: with an autopilot's GNSS altitude and no --ownship-icao transponder to calibrate against, puts the traffic's pressure altitudes on MSL.
    #[arg(long)]
    qnh_hpa: Option<f64>,
    /// Also send MAVLink advisories to this UDP address, from the first UDP --mavlink link (repeatable).
    #[arg(long, value_name = "ADDR")]
    mavlink_to: Vec<std::net::SocketAddr>,
    /// MAVLink 2 signing key: 64 hex digits (as pymavlink's setup_signing and SETUP_SIGNING take it) or passphrase:TEXT (MAVProxy's `signing setup TEXT`). Incoming frames are verified and unsigned ones refused (counted per link), and everything sent is signed. A key on the command line is visible to other users: prefer --mavlink-key-file.
    #[arg(long, value_name = "KEY", conflicts_with = "mavlink_key_file")]
    mavlink_key: Option<String>,
    /// Read the MAVLink signing key (as --mavlink-key) from this file's first line.
    #[arg(long, value_name = "PATH")]
    mavlink_key_file: Option<PathBuf>,
    /// The link id in our MAVLink signatures (0-255).
    #[arg(long, value_name = "N", default_value_t = 0)]
    mavlink_link_id: u8,
    /// Connect to an SBS-1 BaseStation feed, e.g. localhost:30003 (repeatable).
    #[arg(long, value_name = "HOST:PORT")]
    sbs: Vec<String>,
    /// Connect to a Beast binary feed, e.g. localhost:30005 (repeatable).
    #[arg(long, value_name = "HOST:PORT")]
    beast: Vec<String>,
    /// Poll a readsb / tar1090 / dump1090-fa aircraft.json (repeatable): an http:// URL (tar1090 and dump1090-fa serve http://HOST/data/aircraft.json, SkyAware http://HOST/skyaware/data/aircraft.json; plain HTTP, redirects not followed) or a file (readsb --write-json DIR writes DIR/aircraft.json), re-read when it changes. Each position is taken once, aged by its seen_pos.
    #[arg(long, value_name = "URL_OR_PATH")]
    aircraft_json: Vec<String>,
    /// How often to poll each --aircraft-json, s.
    #[arg(long, default_value_t = 1.0)]
    aircraft_json_every_s: f64,
    /// The ownship's 24-bit ICAO address in hex: never an intruder; the ownship itself when there is no MAVLink position.
    #[arg(long, value_name = "HEX")]
    ownship_icao: Option<String>,
    /// `advisory` (STATUSTEXT for a pilot) or `guidance` (also SET_POSITION_TARGET_GLOBAL_INT for an autopilot in guided mode).
    #[arg(long, default_value = "advisory")]
    mode: String,
    /// DMS cycles per second.
    #[arg(long, default_value_t = 5.0)]
    rate_hz: f64,
    /// A track (or the ownship) not heard for this long is stale: never used, then removed, s.
    #[arg(long, default_value_t = 6.0)]
    stale_s: f64,
    /// Elevation of the field the traffic flies from, m, in the altitudes' datum (for
    /// barometric altitudes, the field's pressure altitude of the day): traffic that never
    /// reports whether it is on the ground counts as on the ground while within 15 m of it and
    /// slower than 25 m/s (FLARM, MAVLink and many JSON sources have no flag).
    #[arg(long)]
    field_elevation_m: Option<f64>,
    /// The most tracks held; new aircraft beyond it are refused and counted.
    #[arg(long, default_value_t = 4096)]
    max_tracks: usize,
    /// A status line on standard error this often, s (0: never).
    #[arg(long, default_value_t = 10.0)]
    status_s: f64,
    /// Stop after this long, s (default: run until Ctrl-C).
    #[arg(long)]
    duration_s: Option<f64>,
    /// Write the advisory JSON Lines here instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
    /// TOML file overriding the DMS defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Take ADSB_VEHICLE reports flagged SIMULATED as traffic (a simulator, SITL); by default they are counted and ignored.
    #[arg(long)]
    simulated_traffic: bool,
}

#[derive(clap::Args)]
struct ReplayArgs {
    /// The recording: ADS-B JSON rows (the traffic library's, jet1090 / rs1090's, OpenSky state vectors; a list or JSON Lines, .gz or not), CSV rows with a header (OpenSky state vectors), an SBS-1 log (nc host 30003 > log), a Beast capture (nc host 30005 > capture) or a DAIDALUS .daa file.
    file: PathBuf,
    /// A Beast capture's first frame was received at this UTC time (ISO 8601 or s since the epoch): its rows are then timed since the epoch like the other formats'. Without it a Beast capture is timed in s on the receiver's 12 MHz clock, which has no date.
    #[arg(long, value_name = "TIME")]
    beast_start: Option<String>,
    /// The equipped aircraft: ICAO address (hex), callsign, or .daa name (default for .daa: its first aircraft).
    #[arg(long, value_name = "ID")]
    ownship: Option<String>,
    /// List every airborne encounter episode of a pair (within --horizontal-m and --vertical-m, both included; a new episode after --apart-s apart), what each aircraft's DMS would have advised, and one plot per episode.
    #[arg(long)]
    pairs: bool,
    /// Pair search: a pair within the distances again after this long apart is a new episode, s.
    #[arg(long, default_value_t = 120.0)]
    apart_s: f64,
    /// Replay only from this time: seconds on the recording's clock (since the epoch for JSON and CSV rows, SBS-1 logs and a Beast capture with --beast-start; on the receiver's clock for a Beast capture without) or an ISO 8601 UTC time (2021-10-07T12:00:00Z).
    #[arg(long, value_name = "TIME")]
    from: Option<String>,
    /// Replay only up to this time (as --from).
    #[arg(long, value_name = "TIME")]
    to: Option<String>,
    /// Plots: a path breaks where its aircraft was not heard for longer than this, s.
    #[arg(long, default_value_t = 20.0)]
    gap_s: f64,
    /// Pair search: horizontal distance, m (default 3 NM).
    #[arg(long, default_value_t = 5556.0)]
    horizontal_m: f64,
    /// Pair search: vertical distance, m (default 1500 ft).
    #[arg(long, default_value_t = 457.2)]
    vertical_m: f64,
    /// Pair search: replay each DMS from this long before the closest approach, s.
    #[arg(long, default_value_t = 180.0)]
    before_s: f64,
    /// A track not heard for this long is stale and not used, s.
    #[arg(long, default_value_t = 6.0)]
    stale_s: f64,
    /// Elevation of the field the traffic flies from, m, in the altitudes' datum (for
    /// barometric altitudes, the field's pressure altitude of the day): traffic that never
    /// reports whether it is on the ground counts as on the ground while within 15 m of it and
    /// slower than 25 m/s (FLARM, MAVLink and many JSON sources have no flag).
    #[arg(long)]
    field_elevation_m: Option<f64>,
    /// Output folder.
    #[arg(long, default_value = "out/replay")]
    out: PathBuf,
    /// TOML file overriding the DMS defaults.
    #[arg(long)]
    config: Option<PathBuf>,
}

fn replay(a: ReplayArgs) -> Result<()> {
    use std::collections::HashMap;
    use vfrcas_live::replay::{self, PairConfig, ReplayConfig};
    for (name, v) in [
        ("--horizontal-m", a.horizontal_m),
        ("--vertical-m", a.vertical_m),
        ("--before-s", a.before_s),
        ("--stale-s", a.stale_s),
        ("--apart-s", a.apart_s),
        ("--gap-s", a.gap_s),
    ] {
        anyhow::ensure!(
            v.is_finite() && v > 0.0,
            "{name}: {v} is not a positive number"
        );
    }
    let path = a.file.display().to_string();
    let beast_start_s = a
        .beast_start
        .as_deref()
        .map(replay::parse_time)
        .transpose()
        .map_err(|e| anyhow::anyhow!("--beast-start: {e}"))?;
    // Only a .daa file names a default ownship: say so before reading a whole recording.
    if a.ownship.is_none() && !a.pairs {
        use std::io::Read;
        let mut head = Vec::new();
        std::fs::File::open(&a.file)
            .and_then(|f| f.take(4096).read_to_end(&mut head))
            .with_context(|| path.clone())?;
        anyhow::ensure!(
            vfrcas_formats::recording::sniff(&head).is_none(),
            "{path}: give --ownship ID (ICAO hex or callsign) or --pairs: a recording has no default ownship"
        );
    }
    let bytes = std::fs::read(&a.file).with_context(|| path.clone())?;
    let (all_rows, names, default_ownship) = if vfrcas_formats::recording::sniff(&bytes).is_some() {
        let options = vfrcas_formats::recording::ReadOptions { beast_start_s };
        let (format, rec) = vfrcas_formats::recording::read_any_with(&bytes, &path, &options)?;
        let s = rec.stats;
        eprintln!(
            "{path} ({format:?}): {} rows, {} used ({} without a position), {} carrying nothing used, {} with an impossible value, {} tracks wrapped into [0, 360), {} not decoded",
            s.rows, s.used, s.without_position, s.no_position, s.impossible, s.tracks_wrapped, s.undecoded
        );
        match (format, beast_start_s) {
            (vfrcas_formats::recording::Format::Beast, None) => eprintln!(
                "{path}: the Beast clock has no date: times are s on the receiver's 12 MHz clock (give --beast-start TIME for UTC)"
            ),
            (vfrcas_formats::recording::Format::Beast, Some(_)) | (_, None) => {}
            (f, Some(_)) => anyhow::bail!("--beast-start: {path} is not a Beast capture ({f:?})"),
        }
        (rec.rows, HashMap::new(), None)
    } else {
        let file = vfrcas_formats::daa::read_bytes(&bytes, &path)?;
        let first = file.ownship().map(|t| t.name.clone());
        let (rows, names) = replay::daa_rows(&file);
        (rows, names, first)
    };
    let time = |flag: &str, v: &Option<String>| {
        v.as_deref()
            .map(replay::parse_time)
            .transpose()
            .map_err(|e| anyhow::anyhow!("{flag}: {e}"))
    };
    let (from, to) = (time("--from", &a.from)?, time("--to", &a.to)?);
    let rows = replay::cut(&all_rows, from, to).map_err(|e| anyhow::anyhow!("{path}: {e}"))?;
    let plots = replay::PlotConfig {
        gap_s: a.gap_s,
        apart_s: a.apart_s,
        ..replay::PlotConfig::default()
    };
    let cfg = ReplayConfig {
        tracks: vfrcas_live::track::TrackConfig {
            stale_after_s: a.stale_s,
            field_elevation_m: field_elevation(a.field_elevation_m)?,
            ..Default::default()
        },
        dms: load_config(a.config.as_ref())?,
        ..ReplayConfig::default()
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("{}", a.out.display()))?;
    if a.pairs {
        let pc = PairConfig {
            horizontal_m: a.horizontal_m,
            vertical_m: a.vertical_m,
            before_s: a.before_s,
            apart_s: a.apart_s,
            ..PairConfig::default()
        };
        let mut pairs = replay::find_pairs(rows, &pc, &names);
        replay::advise_pairs(rows, &mut pairs, &pc, &cfg, &names)?;
        let file = a.out.join("pairs.json");
        std::fs::write(&file, serde_json::to_string_pretty(&pairs)? + "\n")?;
        let plot_dir = a.out.join("pairs");
        std::fs::create_dir_all(&plot_dir).with_context(|| format!("{}", plot_dir.display()))?;
        for (k, p) in pairs.iter().enumerate() {
            let svg = replay::pair_svg(rows, p, &pc, &cfg, &names, &plots)?;
            let name = format!("{:03}-{}-{}-{}.svg", k + 1, p.a, p.b, p.episode);
            std::fs::write(plot_dir.join(&name), svg)
                .with_context(|| format!("writing {}", plot_dir.join(&name).display()))?;
        }
        say_inline!("{}", replay::pairs_table(&pairs));
        let distinct: std::collections::HashSet<_> = pairs.iter().map(|p| (&p.a, &p.b)).collect();
        say!(
            "{} encounter episodes of {} pairs within {:.0} m and {:.0} m; wrote {} and {} plots in {}",
            pairs.len(),
            distinct.len(),
            a.horizontal_m,
            a.vertical_m,
            file.display(),
            pairs.len(),
            plot_dir.display()
        );
        return Ok(());
    }
    let wanted = a
        .ownship
        .or(default_ownship)
        .context("give --ownship ID (ICAO hex, callsign or .daa name) or --pairs")?;
    let own = replay::find_aircraft(rows, &wanted, &names)?;
    let tl = replay::replay(rows, own, &names, &cfg)?;
    let episodes = replay::write_timeline(&tl, &path, &a.out, &plots)
        .with_context(|| format!("writing {}", a.out.display()))?;
    say!(
        "{}: {} cycles ({} on the ground, {} without a fresh state, {} refused), {} advisory changes in {} episodes (episode-NN.svg)",
        tl.ownship,
        tl.cycles,
        tl.skipped.on_ground,
        tl.skipped.incomplete,
        tl.skipped.dms_error,
        tl.events.len(),
        episodes
    );
    for e in &tl.events {
        say!(
            "  t {:>14.1} s  {:<12} {:<8} {:<17} range {}",
            e.t_s,
            e.ra,
            e.intruder.as_deref().unwrap_or("-"),
            e.encounter.as_deref().unwrap_or(""),
            e.range_m.map_or("-".into(), |r| format!("{r:.0} m"))
        );
    }
    say!(
        "wrote advisories.jsonl, advisories.csv, traffic.svg, episode-NN.svg and summary.json in {}",
        a.out.display()
    );
    Ok(())
}

fn serve(a: ServeArgs) -> Result<()> {
    use vfrcas_live::serve::{self, Mode, ServeConfig};
    let mode = match a.mode.as_str() {
        "advisory" => Mode::Advisory,
        "guidance" => Mode::Guidance,
        other => anyhow::bail!("--mode: '{other}' is not advisory or guidance"),
    };
    let ownship_icao = match &a.ownship_icao {
        None => None,
        Some(h) => Some(
            u32::from_str_radix(h.trim_start_matches("0x"), 16)
                .ok()
                .filter(|x| *x <= 0xff_ffff)
                .with_context(|| format!("--ownship-icao: '{h}' is not a 24-bit hex address"))?,
        ),
    };
    let mavlink_key = match (&a.mavlink_key, &a.mavlink_key_file) {
        (Some(k), _) => Some(
            k.parse::<vfrcas_formats::mavlink::SigningKey>()
                .map_err(|e| anyhow::anyhow!("--mavlink-key: {e}"))?,
        ),
        (None, Some(p)) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("--mavlink-key-file {}", p.display()))?;
            let line = text.lines().next().unwrap_or("").trim();
            Some(
                line.parse::<vfrcas_formats::mavlink::SigningKey>()
                    .map_err(|e| anyhow::anyhow!("--mavlink-key-file {}: {e}", p.display()))?,
            )
        }
        (None, None) => None,
    };
    let cfg = ServeConfig {
        mavlink: a.mavlink,
        mavlink_to: a.mavlink_to,
        mavlink_key,
        mavlink_link_id: a.mavlink_link_id,
        sbs: a.sbs,
        beast: a.beast,
        aircraft_json: a.aircraft_json,
        aircraft_json_every_s: a.aircraft_json_every_s,
        rate_hz: a.rate_hz,
        mode,
        tracks: vfrcas_live::track::TrackConfig {
            stale_after_s: a.stale_s,
            max_tracks: a.max_tracks,
            ownship_icao,
            field_elevation_m: field_elevation(a.field_elevation_m)?,
            ..Default::default()
        },
        dms: load_config(a.config.as_ref())?,
        duration_s: a.duration_s,
        status_every_s: a.status_s,
        target_system: a.autopilot_system,
        target_component: a.autopilot_component,
        qnh_hpa: a.qnh_hpa,
        accept_simulated_traffic: a.simulated_traffic,
        ..ServeConfig::default()
    };
    let stop = stop_on_signals()?;
    let mut out: Box<dyn Write> = match &a.out {
        Some(p) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("{}", p.display()))?,
        )),
        None => Box::new(std::io::stdout()),
    };
    let summary = serve::run(&cfg, &mut out, &mut std::io::stderr(), &stop)?;
    out.flush()?;
    eprintln!(
        "vfrcas serve: stopped after {} cycles ({} without ownship), {} advisory changes, {} tracks at most, {} stale tracks removed",
        summary.cycles,
        summary.cycles_without_ownship,
        summary.advisory_changes,
        summary.max_tracks,
        summary.expired_tracks
    );
    Ok(())
}

#[derive(Subcommand)]
enum EvalCommand {
    /// Merge shard reports of one run into one report (exact).
    Merge {
        /// The shards' report.json files.
        #[arg(required = true)]
        reports: Vec<PathBuf>,
        /// The merged report.
        #[arg(long, default_value = "out/eval/report.json")]
        out: PathBuf,
    },
}

fn eval(a: EvalArgs) -> Result<()> {
    use vfrcas_eval as eval;
    let stop = stop_on_signals()?;
    if let Some(EvalCommand::Merge { reports, out }) = a.merge {
        let mut parsed = Vec::new();
        for p in &reports {
            let text = std::fs::read_to_string(p).with_context(|| format!("{}", p.display()))?;
            parsed.push(
                serde_json::from_str(&text)
                    .with_context(|| format!("{}: not a report", p.display()))?,
            );
        }
        let merged = eval::merge_reports(&parsed).map_err(anyhow::Error::msg)?;
        if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        std::fs::write(&out, serde_json::to_string_pretty(&merged)? + "\n")?;
        say_inline!("{}", vfrcas_eval::report_output::table(&merged));
        say!("wrote {}", out.display());
        return Ok(());
    }
    let mut cfg = match &a.config {
        Some(p) => {
            let text = std::fs::read_to_string(p).with_context(|| format!("{}", p.display()))?;
            toml::from_str::<eval::EvalConfig>(&text)
                .map_err(|e| anyhow::anyhow!("{}: {}", p.display(), e.to_string().trim_end()))?
        }
        None => eval::EvalConfig::default(),
    };
    if let Some(n) = a.encounters {
        cfg.encounters = n;
    }
    if let Some(s) = a.seed {
        cfg.seed = s;
    }
    cfg.validate().map_err(|e| {
        anyhow::anyhow!(
            "{}: {e}",
            a.config
                .as_ref()
                .map_or("eval configuration".into(), |p| p.display().to_string())
        )
    })?;
    let recorded: Vec<eval::encounter::Encounter> = a
        .recorded
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let text = std::fs::read_to_string(p).with_context(|| format!("{}", p.display()))?;
            eval::encounter::read_recorded(&text, &p.display().to_string(), k as u64)
                .map_err(anyhow::Error::from)
        })
        .collect::<Result<_>>()?;
    let total = if recorded.is_empty() {
        cfg.encounters
    } else {
        recorded.len() as u64
    };
    let (k, n) = match &a.shard {
        Some(s) => {
            let (k, n) = s
                .split_once('/')
                .ok_or_else(|| anyhow::anyhow!("--shard {s}: expected K/N, e.g. 3/100"))?;
            let (k, n): (u64, u64) = (
                k.trim().parse().context("--shard K")?,
                n.trim().parse().context("--shard N")?,
            );
            anyhow::ensure!(
                n >= 1 && (1..=n).contains(&k),
                "--shard {s}: need 1 <= K <= N"
            );
            (k, n)
        }
        None => (1, 1),
    };
    let shard = eval::Shard { total, k, n };
    let threads = a
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let generated = eval::generated(&cfg);
    let source: Box<dyn Fn(u64) -> eval::encounter::Encounter + Sync> = if recorded.is_empty() {
        Box::new(generated)
    } else {
        Box::new(|i: u64| recorded[i as usize].clone())
    };
    let t0 = std::time::Instant::now();
    let show = !a.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr());
    let mut last = 0u64;
    let mut progress = |done: u64, all: u64| {
        if !show || (done == last && done != all) {
            return;
        }
        last = done;
        let el = t0.elapsed().as_secs_f64();
        let rate = done as f64 / el.max(1e-9);
        let eta = if rate > 0.0 {
            (all - done) as f64 / rate
        } else {
            f64::INFINITY
        };
        let width = 30usize;
        let filled = (done as usize * width)
            .checked_div(all as usize)
            .unwrap_or(width);
        eprint!(
            "\r[{}{}] {done}/{all} encounters, {rate:.0}/s, {eta:.0} s left   ",
            "#".repeat(filled),
            ".".repeat(width - filled)
        );
    };
    let results = eval::run(&cfg, &*source, shard, threads, &stop, &mut progress);
    if show {
        eprintln!();
    }
    let elapsed = t0.elapsed().as_secs_f64();
    let names: Vec<String> = cfg.configuration.iter().map(|c| c.name.clone()).collect();
    let meta = serde_json::json!({"shard": format!("{k}/{n}"), "threads": threads, "runtime_s": elapsed,
        "encounters_per_second": results.completed as f64 / elapsed.max(1e-9),
        "source": if recorded.is_empty() { "generated".to_string() } else { format!("{} recorded files", recorded.len()) }});
    let report = eval::report_json(&names, &results, cfg.seed, meta);
    std::fs::create_dir_all(&a.out).with_context(|| format!("{}", a.out.display()))?;
    std::fs::write(
        a.out.join("report.json"),
        serde_json::to_string_pretty(&report)? + "\n",
    )?;
    vfrcas_eval::report_output::write_plots(&report, &cfg, &*source, &a.out)?;
    say_inline!("{}", vfrcas_eval::report_output::table(&report));
    say!(
        "{:.1} s, {:.0} encounters/s ({} configurations each); wrote {}",
        elapsed,
        results.completed as f64 / elapsed.max(1e-9),
        names.len(),
        a.out.display()
    );
    if results.partial {
        say!(
            "stopped early: the report is partial ({} of {} encounters)",
            results.completed,
            results.requested
        );
    }
    Ok(())
}

fn load_config(path: Option<&PathBuf>) -> Result<DmsConfig> {
    match path {
        Some(p) => Ok(vfrcas_formats::config::load_dms_config(p)?),
        None => Ok(DmsConfig::default()),
    }
}

fn advise(config: Option<&PathBuf>) -> Result<()> {
    let mut session = Session::new(load_config(config)?)?;
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    for (n, line) in stdin.lock().lines().enumerate() {
        let line = match line {
            Ok(l) => l,
            Err(e) => {
                // not UTF-8, for one: answer the line, go on
                writeln!(
                    out,
                    "{}",
                    serde_json::json!({"t_s": null, "error": format!("line {}: cannot be read: {e}", n + 1)})
                )?;
                continue;
            }
        };
        if let Some(answer) = session.answer(&line) {
            writeln!(out, "{answer}")?;
            out.flush()?;
        }
    }
    Ok(())
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Advise { config } => advise(config.as_ref()),
        Command::Eval(a) => eval(a),
        Command::Serve(a) => serve(a),
        Command::Replay(a) => replay(a),
        Command::Simulate { scenario, out } => {
            let text = std::fs::read_to_string(&scenario)
                .with_context(|| format!("{}", scenario.display()))?;
            let run = simulate(&text, &scenario.display().to_string())?;
            run.write(&out)
                .with_context(|| format!("writing {}", out.display()))?;
            say!(
                "{}",
                vfrcas_sim::simulation::table(std::slice::from_ref(&run))
            );
            say!("wrote {}", out.display());
            Ok(())
        }
        Command::Demo { out } => {
            let mut runs = Vec::new();
            for (name, text) in vfrcas_sim::simulation::shipped() {
                let run = simulate(text, name)?;
                let dir = out.join(run.name());
                run.write(&dir)
                    .with_context(|| format!("writing {}", dir.display()))?;
                runs.push(run);
            }
            say!("{}", vfrcas_sim::simulation::table(&runs));
            say!("plots, histories and summaries in {}", out.display());
            Ok(())
        }
        Command::Show { what } => {
            if what == "config" {
                say!("# vfrcas DMS configuration (contract version {CONTRACT_VERSION}); every key is optional");
                say!(
                    "{}",
                    vfrcas_formats::config::to_toml(&DmsConfig::default())
                        .map_err(anyhow::Error::msg)?
                );
                return Ok(());
            }
            match vfrcas_sim::simulation::find_shipped(&what) {
                Some(text) => {
                    say_inline!("{text}");
                    Ok(())
                }
                None => anyhow::bail!(
                    "no shipped scenario '{what}'; try `config` or one of: {}",
                    vfrcas_sim::simulation::shipped_names().join(", ")
                ),
            }
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // the reader of our output went away: nothing more to say to anyone
        Err(e)
            if e.chain().any(|c| {
                c.downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            }) =>
        {
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("vfrcas: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// `--field-elevation-m`, checked: a finite height between the Dead Sea shore and the highest
/// airfields.
fn field_elevation(v: Option<f64>) -> anyhow::Result<Option<f64>> {
    match v {
        Some(h) if !(h.is_finite() && (-500.0..=6000.0).contains(&h)) => {
            anyhow::bail!("--field-elevation-m: must be a height in [-500, 6000] m, got {h}")
        }
        v => Ok(v),
    }
}
