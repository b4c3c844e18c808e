//! `etcoop serve-plant`, `etcoop control`, `etcoop keygen`: the two programs of a real
//! deployment over authenticated UDP (crate `etcoop-deploy`, docs/deploy.md).
use crate::{commands, note};
use anyhow::{anyhow, Context, Result};
use etcoop_deploy::{
    control, read_key_file, serve_plant, ControlOptions, ControlOutcome, Impairment, Mode, Outcome,
    PlantOptions, Served,
};
use std::net::{SocketAddr, ToSocketAddrs};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Exit code of a run that ended because the peer was lost or stopped early.
pub const EXIT_PEER: u8 = 4;
/// Exit code after Ctrl-C.
pub const EXIT_INTERRUPTED: u8 = 130;

/// Options shared by both programs.
pub struct Common {
    /// Built-in scenario or TOML file.
    pub scenario: String,
    /// Scenario overrides.
    pub sets: Vec<String>,
    /// Key file.
    pub key_file: PathBuf,
    /// Lockstep mode.
    pub lockstep: bool,
    /// `--impair` specification.
    pub impair: String,
    /// Lost-peer timeout, s.
    pub timeout: f64,
}

fn resolve(flag: &str, addr: &str) -> Result<SocketAddr> {
    addr.to_socket_addrs()
        .with_context(|| format!("{flag} {addr}: not an address (HOST:PORT)"))?
        .next()
        .ok_or_else(|| anyhow!("{flag} {addr}: resolves to no address"))
}

fn seconds(flag: &str, v: f64) -> Result<Duration> {
    if !(v.is_finite() && v > 0.0 && v <= 86400.0) {
        return Err(anyhow!("{flag} {v}: must be in (0, 86400] s"));
    }
    Ok(Duration::from_secs_f64(v))
}

fn ctrl_c() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let _ = ctrlc::set_handler(move || s.store(true, Ordering::SeqCst));
    stop
}

fn mode(lockstep: bool) -> Mode {
    if lockstep {
        Mode::Lockstep
    } else {
        Mode::RealTime
    }
}

fn us(x: Option<&serde_json::Value>) -> String {
    x.and_then(serde_json::Value::as_f64)
        .map(|v| format!("{:.0} µs", v * 1e6))
        .unwrap_or_else(|| "-".into())
}

/// `etcoop serve-plant`.
pub fn serve(
    common: Common,
    listen: &str,
    out: &Path,
    plot: bool,
    wall_time: bool,
    wait: f64,
) -> Result<ExitCode> {
    let c = crate::commands::load(&common.scenario, &common.sets)?;
    crate::out::check_outputs(out, commands::RUN_FILES)?;
    let opts = PlantOptions {
        listen: resolve("--listen", listen)?,
        key: read_key_file(&common.key_file)?,
        mode: mode(common.lockstep),
        impair: Impairment::parse(&common.impair)?,
        timeout: seconds("--timeout", common.timeout)?,
        wait: seconds("--wait", wait)?,
        wall_time,
        stop: ctrl_c(),
        key_log: None,
    };
    let t0 = Instant::now();
    let served = serve_plant(
        &c,
        &opts,
        &mut |a| {
            note!(
                "serve-plant: listening on {a} ({}); waiting for a controller",
                opts.mode.name()
            )
        },
        &mut |m| note!("serve-plant: {m}"),
    )?;
    let run = match served {
        Served::Ran(r) => r,
        Served::NoController => {
            note!(
                "serve-plant: no controller connected within {} s",
                opts.wait.as_secs_f64()
            );
            return Ok(ExitCode::from(EXIT_PEER));
        }
        Served::Interrupted => {
            note!("serve-plant: interrupted before a controller connected; nothing written");
            return Ok(ExitCode::from(EXIT_INTERRUPTED));
        }
    };
    let mut res = run.output;
    if wall_time {
        res.summary.wall_time_s = Some(t0.elapsed().as_secs_f64());
    }
    commands::write_run(out, &res, &c, plot)?;
    let s = &res.summary;
    let d = s.deployment.clone().unwrap_or_default();
    let rejected = s
        .communication
        .as_ref()
        .and_then(|cm| cm.extra.get("rejected").cloned())
        .unwrap_or_default();
    note!(
        "{}: {} samples with the controller at {} ({}), outcome {}; {} torque frames applied, {} datagrams rejected -> {}",
        s.scenario,
        s.samples,
        run.peer,
        opts.mode.name(),
        run.outcome.name(),
        s.communication.as_ref().map_or(0, |cm| cm.applied),
        rejected,
        out.display()
    );
    if opts.mode == Mode::RealTime && wall_time {
        let p = &d["plant"];
        let l = &p["latency_controller_to_plant"];
        note!(
            "real time: one-way latency controller->plant p50 {} p99 {} max {}, jitter {}; round trip p50 {}; deadline misses {}, overruns {}",
            us(l.get("p50_s")),
            us(l.get("p99_s")),
            us(l.get("max_s")),
            us(l.get("jitter_s")),
            us(p["round_trip"].get("p50_s")),
            p["deadline_misses"],
            p["overruns"],
        );
    }
    Ok(match run.outcome {
        Outcome::Finished => ExitCode::SUCCESS,
        Outcome::Diverged => {
            note!("{}", s.divergence_reason.clone().unwrap_or_default());
            ExitCode::from(3)
        }
        Outcome::Interrupted => ExitCode::from(EXIT_INTERRUPTED),
        Outcome::LostPeer => {
            note!(
                "serve-plant: lost the controller (silent for {} s); the files hold the run so far",
                opts.timeout.as_secs_f64()
            );
            ExitCode::from(EXIT_PEER)
        }
        Outcome::PeerStopped(r) => {
            note!("serve-plant: the controller stopped: {r}; the files hold the run so far");
            ExitCode::from(EXIT_PEER)
        }
    })
}

/// `etcoop control`.
pub fn control_cmd(common: Common, connect: &str) -> Result<ExitCode> {
    let c = crate::commands::load(&common.scenario, &common.sets)?;
    let opts = ControlOptions {
        connect: resolve("--connect", connect)?,
        key: read_key_file(&common.key_file)?,
        mode: mode(common.lockstep),
        impair: Impairment::parse(&common.impair)?,
        timeout: seconds("--timeout", common.timeout)?,
        stop: ctrl_c(),
        key_log: None,
    };
    let run = control(&c, &opts, &mut |m| note!("control: {m}"))?;
    let r = &run.report;
    note!(
        "control: {} evaluations, {} torque frames sent by the trigger ({}), {} datagrams rejected; {}",
        r["evaluations"],
        r["transmissions"],
        r["trigger"].as_str().unwrap_or(""),
        r["session_counters"]["rejected"],
        run.outcome.describe()
    );
    Ok(match run.outcome {
        ControlOutcome::Finished => ExitCode::SUCCESS,
        ControlOutcome::Diverged => ExitCode::from(3),
        ControlOutcome::Interrupted => ExitCode::from(EXIT_INTERRUPTED),
        ControlOutcome::PlantStopped | ControlOutcome::LostPeer | ControlOutcome::NoPlant => {
            ExitCode::from(EXIT_PEER)
        }
    })
}

/// `etcoop keygen`: 64 hex digits and a newline, created complete or not at all
/// ([`crate::out::create_new`]: mode 0600 from creation, synced, linked into place; an existing
/// file is exit 2, a write failure such as a full disk exit 1 with nothing left behind).
pub fn keygen(file: &Path) -> Result<ExitCode> {
    let mut k = [0u8; 32];
    getrandom::fill(&mut k).map_err(|e| anyhow!("keygen: the random source failed: {e}"))?;
    let text = format!("{}\n", etcoop_deploy::key::to_hex(&k));
    k.fill(0);
    crate::out::create_new(file, text.as_bytes(), 0o600)?;
    note!(
        "keygen: wrote a 32-byte key to {} (mode 0600)",
        file.display()
    );
    Ok(ExitCode::SUCCESS)
}
