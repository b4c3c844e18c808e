//! `etcoop`: the command-line tool. See `etcoop --help` and docs/cli.md.
use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

mod commands;
mod compare;
mod deploy;
mod out;

mod sweep;

/// Networked, event-triggered control of cooperative robot arms carrying a common object.
#[derive(Parser, Debug)]
#[command(name = "etcoop", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Run one scenario: writes DIR/trace.csv, DIR/summary.json and DIR/trace.png (and
    /// DIR/scene.png for a spatial scenario).
    Run {
        /// Built-in scenario name (see `etcoop scenarios`) or path to a TOML file.
        scenario: String,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out/run")]
        out: PathBuf,
        /// Override a scenario field by its dotted path, e.g. `--set gravity=0`,
        /// `--set arms.0.links.1.mass=2`, `--set 'controller={ kind = "none" }'` (a TOML value;
        /// an inline table replaces the whole table). Repeatable. See docs/scenarios.md.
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
        #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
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
        #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
        arm: usize,
        /// Output file (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Scenario overrides, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Monte-Carlo sweep: a Cartesian grid of `--param`s x seeds, run in parallel; writes
    /// DIR/sweep.csv (one row per run), DIR/sweep.json (mean, std, fraction diverged per grid
    /// point) and DIR/sweep.png. Ctrl-C writes the finished runs and exits 130. See docs/network.md.
    Sweep {
        /// Built-in scenario name or TOML file.
        scenario: String,
        /// Swept parameter `PATH=START:STOP:STEP` (stop inclusive), e.g.
        /// `network.loss_prob=0:0.7:0.1`. Repeatable (Cartesian grid, last fastest).
        #[arg(long = "param", value_name = "PATH=START:STOP:STEP", required = true)]
        params: Vec<String>,
        /// Seeds per grid point: seed = 1..=N overrides the scenario's `seed`.
        #[arg(long, default_value_t = 10, allow_negative_numbers = true)]
        seeds: u64,
        /// Worker threads (default: all cores).
        #[arg(long, allow_negative_numbers = true)]
        jobs: Option<usize>,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
        /// Fixed scenario overrides, as for `run`. Repeatable.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Metric of sweep.png: a sweep.csv column or `fraction_diverged`.
        #[arg(long, default_value = sweep::DEFAULT_METRIC)]
        metric: String,
        /// Do not draw sweep.png.
        #[arg(long)]
        no_plot: bool,
    },
    /// A study: the paper's three-case controller comparison (base `paper`), or its 3-D
    /// validation on the exact plant and rapier (base `paper-3d`, any spatial scenario): writes
    /// DIR/comparison.md, comparison.json, timing.json, figures (PNG, SVG) and
    /// `runs/<name>/{trace.csv, summary.json}` (docs/compare.md).
    Compare {
        /// Base scenario: built-in name (`paper`, `paper-3d`) or TOML file; a spatial one runs
        /// the 3-D study.
        #[arg(default_value = "paper")]
        base: String,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out/compare")]
        out: PathBuf,
        /// Overrides applied to every run before the run's own, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Run the plant (with its actuator and sensors) as a UDP server for one `etcoop control`
    /// program: writes the files of `etcoop run`, plus the deployment's counters in
    /// summary.json. Exit 4 when the controller is lost or stops early. See docs/deploy.md.
    ServePlant {
        /// Built-in scenario name or TOML file (the controller must load the same).
        scenario: String,
        /// Address to listen on, e.g. `127.0.0.1:7400` (port 0: any free port, printed).
        #[arg(long, value_name = "ADDR")]
        listen: String,
        /// Pre-shared key: a file of 64 hex digits, not accessible by group or others
        /// (`etcoop keygen FILE` makes one).
        #[arg(long, value_name = "FILE")]
        key_file: PathBuf,
        /// Advance one sample only after the controller's answer: the trace equals `etcoop run`
        /// byte for byte. Default: real time (wall-clock pacing at the sample time).
        #[arg(long)]
        lockstep: bool,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out/plant")]
        out: PathBuf,
        /// Scenario overrides, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Do not draw trace.png.
        #[arg(long)]
        no_plot: bool,
        /// Leave every wall-clock figure (run time, latencies, pacing) out of summary.json.
        #[arg(long)]
        no_wall_time: bool,
        /// Sending-side fault injection, e.g. `loss=0.2,delay=5ms,dup=0.05,reorder=0.05`
        /// (also `jitter=`, `hold=`, `seed=`).
        #[arg(long, value_name = "SPEC", default_value = "")]
        impair: String,
        /// Stop the run when the controller is silent this long, s.
        #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
        timeout: f64,
        /// Wait at most this long for a controller to connect, s.
        #[arg(long, default_value_t = 600.0, allow_negative_numbers = true)]
        wait: f64,
    },
    /// Run the controller node against an `etcoop serve-plant` (same scenario, same mode).
    /// Exit 4 when the plant is lost, stops early or never answers. See docs/deploy.md.
    Control {
        /// Built-in scenario name or TOML file (the plant's).
        scenario: String,
        /// The plant's address, e.g. `127.0.0.1:7400`.
        #[arg(long, value_name = "ADDR")]
        connect: String,
        /// Pre-shared key file (the plant's).
        #[arg(long, value_name = "FILE")]
        key_file: PathBuf,
        /// Lockstep mode (must match the plant's): answer every sample, a hold when the trigger
        /// sends nothing.
        #[arg(long)]
        lockstep: bool,
        /// Scenario overrides (the plant's).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Sending-side fault injection, as for `serve-plant`.
        #[arg(long, value_name = "SPEC", default_value = "")]
        impair: String,
        /// Give up when the plant is silent this long (or does not answer), s.
        #[arg(long, default_value_t = 5.0, allow_negative_numbers = true)]
        timeout: f64,
    },
    /// Write a new random pre-shared key file (64 hex digits, mode 0600; never overwrites).
    Keygen {
        /// The file to create.
        file: PathBuf,
    },
    /// List the built-in scenarios, or print one as a commented TOML file to start from.
    Scenarios {
        /// Print the built-in scenario NAME (its TOML source, with comments) on stdout, e.g.
        /// `etcoop scenarios --print paper > my.toml`.
        #[arg(long, value_name = "NAME")]
        print: Option<String>,
    },
}

/// Exit codes (docs/cli.md): 0 success, 1 an output could not be written, 2 bad input or
/// configuration (found before any run starts or any file is written), 3 a run diverged
/// physically, 4 a deployment's peer lost or stopped early, 130 interrupted by Ctrl-C (a sweep,
/// a deployment).
fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // `--help`, `--version`: printed as clap prints them.
        Err(e) if !e.use_stderr() => e.exit(),
        Err(e) => {
            note!("{}", one_line(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    match dispatch(cli) {
        Ok(code) => code,
        Err(e) => {
            let output = e.chain().find_map(|c| c.downcast_ref::<out::OutputError>());
            match output {
                Some(o) if o.is_broken_pipe() => ExitCode::SUCCESS,
                Some(_) => {
                    note!("error: {e:#}");
                    ExitCode::from(1)
                }
                None => {
                    note!("error: {e:#}");
                    ExitCode::from(2)
                }
            }
        }
    }
}

/// A command-line error of clap on one line (as every other error): its message lines joined,
/// without the usage and help hints that follow it.
fn one_line(rendered: &str) -> String {
    let mut parts = Vec::new();
    for l in rendered.lines() {
        let t = l.trim();
        if t.starts_with("Usage:") || t.starts_with("For more information") {
            break;
        }
        if !t.is_empty() && !t.starts_with("tip:") {
            parts.push(t);
        }
    }
    let line = parts.join(" ");
    if line.starts_with("error:") {
        line
    } else {
        format!("error: {line}")
    }
}

fn dispatch(cli: Cli) -> Result<ExitCode> {
    match cli.cmd {
        Cmd::Run {
            scenario,
            out,
            sets,
            no_wall_time,
            no_plot,
        } => commands::run(&scenario, &out, &sets, !no_wall_time, !no_plot),
        Cmd::Dynamics {
            scenario,
            arm,
            q,
            qd,
            json,
            sets,
        } => commands::dynamics(&scenario, arm, &q, &qd, json, &sets).map(|_| ExitCode::SUCCESS),
        Cmd::ExportUrdf {
            scenario,
            arm,
            out,
            sets,
        } => {
            let c = commands::load(&scenario, &sets)?;
            if let Some(p) = &out {
                out::check_file(p)?;
            }
            let spatial = c.spatial.as_ref().map(|s| &s.model);
            let text = etcoop_scenario::inspect::arm_urdf(
                &c.model,
                spatial,
                arm,
                etcoop_scenario::inspect::CLI_ARGS,
            )?;
            match out {
                Some(p) => out::write(&p, text)?,
                None => out::stdout(&text)?,
            }
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Sweep {
            scenario,
            params,
            seeds,
            jobs,
            out,
            sets,
            metric,
            no_plot,
        } => {
            let params = params
                .iter()
                .map(|p| sweep::parse_param(p))
                .collect::<Result<Vec<_>>>()?;
            let jobs = jobs.unwrap_or_else(|| {
                std::thread::available_parallelism()
                    .map(|n| n.get())
                    .unwrap_or(1)
                    .min(etcoop_scenario::range::MAX_JOBS)
            });
            sweep::run(&sweep::Options {
                scenario,
                params,
                seeds,
                jobs,
                out,
                sets,
                metric,
                plot: !no_plot,
            })
        }
        Cmd::Compare { base, out, sets } => compare::command(&base, &out, &sets),
        Cmd::ServePlant {
            scenario,
            listen,
            key_file,
            lockstep,
            out,
            sets,
            no_plot,
            no_wall_time,
            impair,
            timeout,
            wait,
        } => deploy::serve(
            deploy::Common {
                scenario,
                sets,
                key_file,
                lockstep,
                impair,
                timeout,
            },
            &listen,
            &out,
            !no_plot,
            !no_wall_time,
            wait,
        ),
        Cmd::Control {
            scenario,
            connect,
            key_file,
            lockstep,
            sets,
            impair,
            timeout,
        } => deploy::control_cmd(
            deploy::Common {
                scenario,
                sets,
                key_file,
                lockstep,
                impair,
                timeout,
            },
            &connect,
        ),
        Cmd::Keygen { file } => deploy::keygen(&file),
        Cmd::Scenarios { print: None } => {
            let mut text = String::new();
            for (name, desc, _) in etcoop_scenario::builtins::BUILTINS {
                text += &format!("{name:<20} {desc}\n");
            }
            out::stdout(&text)?;
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Scenarios { print: Some(name) } => {
            let b = etcoop_scenario::builtins::BUILTINS
                .iter()
                .find(|b| b.0 == name)
                .ok_or_else(|| {
                    anyhow::anyhow!(
                        "--print {}: not a built-in scenario (known: {})",
                        etcoop_scenario::decode::clip(&name),
                        etcoop_scenario::builtins::names().join(", ")
                    )
                })?;
            out::stdout(b.2)?;
            Ok(ExitCode::SUCCESS)
        }
    }
}
