//! `vfrcas`: the command. Argument parsing and wiring only; the logic is in the libraries.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use vfrcas_core::dms::DmsConfig;
use vfrcas_io::advise::{Session, CONTRACT_VERSION};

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
    /// Print the default DMS configuration as TOML, or a shipped scenario by name.
    Show {
        /// `config`, or the name of a shipped scenario.
        what: String,
    },
}

fn load_config(path: Option<&PathBuf>) -> Result<DmsConfig> {
    match path {
        Some(p) => Ok(vfrcas_io::config::load_dms_config(p)?),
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
        Command::Simulate { scenario, out } => {
            let text = std::fs::read_to_string(&scenario)
                .with_context(|| format!("{}", scenario.display()))?;
            let origin = scenario.display().to_string();
            if vfrcas_sim::scenario::is_planner(&text) {
                let s = vfrcas_sim::planner_run::parse(&text, &origin)?;
                let r = vfrcas_sim::planner_run::run(&s)?;
                vfrcas_sim::output::write_planner(&s, &r, &out)
                    .with_context(|| format!("writing {}", out.display()))?;
                println!("{}", vfrcas_sim::output::planner_table(&[(&s, &r)]));
                println!("wrote {}", out.display());
                return Ok(());
            }
            let s = vfrcas_sim::scenario::parse(&text, &origin)?;
            let result = vfrcas_sim::run::run(&s)?;
            vfrcas_sim::output::write_all(&s, &result, &out)
                .with_context(|| format!("writing {}", out.display()))?;
            println!("{}", vfrcas_sim::output::table(&[(&s, &result)]));
            println!("wrote {}", out.display());
            Ok(())
        }
        Command::Demo { out } => {
            let mut rows = Vec::new();
            for (name, text) in vfrcas_sim::scenario::SHIPPED {
                let s = vfrcas_sim::scenario::parse(text, name)?;
                let result = vfrcas_sim::run::run(&s)?;
                let dir = out.join(&s.name);
                vfrcas_sim::output::write_all(&s, &result, &dir)
                    .with_context(|| format!("writing {}", dir.display()))?;
                rows.push((s, result));
            }
            let refs: Vec<_> = rows.iter().map(|(s, r)| (s, r)).collect();
            println!("{}", vfrcas_sim::output::table(&refs));
            let mut prow = Vec::new();
            for (name, text) in vfrcas_sim::scenario::SHIPPED_PLANNER {
                let s = vfrcas_sim::planner_run::parse(text, name)?;
                let r = vfrcas_sim::planner_run::run(&s)?;
                let dir = out.join(&s.name);
                vfrcas_sim::output::write_planner(&s, &r, &dir)
                    .with_context(|| format!("writing {}", dir.display()))?;
                prow.push((s, r));
            }
            let prefs: Vec<_> = prow.iter().map(|(s, r)| (s, r)).collect();
            println!("{}", vfrcas_sim::output::planner_table(&prefs));
            println!("plots, histories and summaries in {}", out.display());
            Ok(())
        }
        Command::Show { what } => {
            if what == "config" {
                println!("# vfrcas DMS configuration (contract version {CONTRACT_VERSION}); every key is optional");
                println!(
                    "{}",
                    vfrcas_io::config::to_toml(&DmsConfig::default())
                        .map_err(anyhow::Error::msg)?
                );
                return Ok(());
            }
            let found = vfrcas_sim::scenario::SHIPPED
                .iter()
                .find(|(n, _)| *n == what || n.trim_end_matches(".toml") == what);
            match found {
                Some((_, text)) => {
                    print!("{text}");
                    Ok(())
                }
                None => {
                    let names: Vec<&str> = vfrcas_sim::scenario::SHIPPED
                        .iter()
                        .map(|(n, _)| n.trim_end_matches(".toml"))
                        .collect();
                    anyhow::bail!(
                        "no shipped scenario '{what}'; try `config` or one of: {}",
                        names.join(", ")
                    )
                }
            }
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("vfrcas: error: {e:#}");
            ExitCode::from(2)
        }
    }
}
