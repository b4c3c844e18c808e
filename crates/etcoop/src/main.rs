//! `etcoop`: the command-line tool. See `etcoop --help` and docs/cli.md.
use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

mod commands;
mod plots;

/// Networked, event-triggered control of cooperative robot arms carrying a common object.
#[derive(Parser, Debug)]
#[command(name = "etcoop", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Run one scenario: writes DIR/trace.csv, DIR/summary.json and DIR/trace.png.
    Run {
        /// Built-in scenario name (see `etcoop scenarios`) or path to a TOML file.
        scenario: String,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out/run")]
        out: PathBuf,
        /// Override a scenario field by its dotted path, e.g. `--set gravity=0`,
        /// `--set arms.0.links.1.mass=2`, `--set controller.kind=none`. Repeatable.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Leave the wall-clock time out of summary.json (so identical runs give identical files).
        #[arg(long)]
        no_wall_time: bool,
        /// Do not draw trace.png.
        #[arg(long)]
        no_plot: bool,
    },
    /// Print one arm's dynamics at a configuration: M, C, G, J, J̇q̇ and the tool pose.
    Dynamics {
        /// Built-in scenario name or TOML file.
        scenario: String,
        /// Arm number (1-based).
        #[arg(long, default_value_t = 1)]
        arm: usize,
        /// Joint positions, comma-separated (rad).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        q: Vec<f64>,
        /// Joint velocities, comma-separated (rad/s); default zeros.
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        qd: Vec<f64>,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
        /// Scenario overrides, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Write a URDF of one arm (links, joints, inertials) to stdout or a file.
    ExportUrdf {
        /// Built-in scenario name or TOML file.
        scenario: String,
        /// Arm number (1-based).
        #[arg(long, default_value_t = 1)]
        arm: usize,
        /// Output file (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Scenario overrides, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// List the built-in scenarios.
    Scenarios,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn dispatch(cli: Cli) -> Result<ExitCode> {
    match cli.cmd {
        Cmd::Run { scenario, out, sets, no_wall_time, no_plot } => commands::run(&scenario, &out, &sets, !no_wall_time, !no_plot),
        Cmd::Dynamics { scenario, arm, q, qd, json, sets } => commands::dynamics(&scenario, arm, &q, &qd, json, &sets).map(|_| ExitCode::SUCCESS),
        Cmd::ExportUrdf { scenario, arm, out, sets } => {
            let c = etcoop_scenario::load(&scenario, &sets)?;
            if arm == 0 || arm > c.model.n_arms() {
                bail!("--arm {arm}: the scenario has arms 1..={}", c.model.n_arms());
            }
            let text = etcoop_model::urdf::arm_to_urdf(&c.model.arms[arm - 1]);
            match out {
                Some(p) => std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))?,
                None => print!("{text}"),
            }
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Scenarios => {
            for (name, desc, _) in etcoop_scenario::builtins::BUILTINS {
                println!("{name:<20} {desc}");
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
