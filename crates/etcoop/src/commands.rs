//! The subcommands' bodies.
use crate::{note, out};
use anyhow::{Context, Result};
use nalgebra::DMatrix;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// Load a scenario with its `--set` overrides ([`etcoop_scenario::load`]) and print the
/// notes of the overrides (a section's kind changed, fields of the old kind dropped) on stderr.
pub fn load(
    scenario: &str,
    sets: &[String],
) -> Result<etcoop_scenario::Compiled, etcoop_scenario::ScenarioError> {
    let c = etcoop_scenario::load(scenario, sets)?;
    for n in &c.notes {
        note!("note: {n}");
    }
    Ok(c)
}

/// `etcoop run`.
pub fn run(
    scenario: &str,
    out: &Path,
    sets: &[String],
    wall_time: bool,
    plot: bool,
) -> Result<ExitCode> {
    let c = load(scenario, sets)?;
    out::check_outputs(out, RUN_FILES)?;
    let t0 = Instant::now();
    let (mut res, _comm) = c.run()?;
    let wall = t0.elapsed().as_secs_f64();
    if wall_time {
        res.summary.wall_time_s = Some(wall);
    }
    write_run(out, &res, &c, plot)?;
    let s = &res.summary;
    note!(
        "{}: {} samples, {} plant steps in {:.1} ms; max constraint residual {:.2e} m -> {}",
        s.scenario,
        s.samples,
        s.plant_steps,
        wall * 1e3,
        s.max_constraint_residual_m,
        out.display()
    );
    if s.diverged {
        note!("{}", s.divergence_reason.clone().unwrap_or_default());
        return Ok(ExitCode::from(3));
    }
    Ok(ExitCode::SUCCESS)
}

/// Every file [`write_run`] writes or removes in its directory.
pub const RUN_FILES: &[&str] = &[
    "trace.csv",
    "schedule.csv",
    "trace.png",
    "schedule.png",
    "scene.png",
    "summary.json",
];

/// Write a run's files into `out`: trace.csv, schedule.csv (runs with kernels), trace.png and
/// schedule.png (with `plot`), summary.json. Each file is renamed into place when complete;
/// summary.json last (it marks a complete set); a trace.png (schedule.csv/.png) of an earlier
/// run is removed when this one draws none.
pub fn write_run(
    out: &Path,
    res: &etcoop_sim::RunOutput,
    c: &etcoop_scenario::Compiled,
    plot: bool,
) -> Result<()> {
    out::check_outputs(out, RUN_FILES)?;
    out::create_dir(out)?;
    out::write_with(&out.join("trace.csv"), |w| res.trace.write_csv(w))?;
    match &res.schedule {
        Some(log) => out::write_with(&out.join("schedule.csv"), |w| log.write_csv(w))?,
        None => out::remove_stale(out, &["schedule.csv"])?,
    }
    if plot {
        let title = &c.spec.name;
        out::atomic(&out.join("trace.png"), |p| plot_trace(&res.trace, title, p))?;
        match &res.schedule {
            Some(log) => out::atomic(&out.join("schedule.png"), |p| {
                etcoop_study::figure::run::plot_schedule(
                    log,
                    title,
                    c.run.sample_time,
                    c.run.duration,
                    p,
                )
                .with_context(|| format!("drawing {}", p.display()))
            })?,
            None => out::remove_stale(out, &["schedule.png"])?,
        }
        match &c.spatial {
            Some(sp) => out::atomic(&out.join("scene.png"), |p| {
                etcoop_study::scene::plot_scene(&res.trace, &sp.model, title, p)
                    .map_err(anyhow::Error::from)
            })?,
            None => out::remove_stale(out, &["scene.png"])?,
        }
    } else {
        out::remove_stale(out, &["trace.png", "schedule.png", "scene.png"])?;
    }
    out::write(&out.join("summary.json"), res.summary.to_json())?;
    Ok(())
}

/// Draw the standard trace figure (object pose, joint angles, wrenches, internal wrenches).
pub fn plot_trace(trace: &etcoop_sim::trace::Trace, title: &str, path: &Path) -> Result<()> {
    etcoop_study::figure::run::plot_trace(trace, title, path)
        .with_context(|| format!("drawing {}", path.display()))
}

fn mat_rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
        .collect()
}

/// `etcoop dynamics`: one arm's M, C, G, tool Jacobian (planar 3 × n; spatial 6 × n, rows v_x,
/// v_y, v_z, ω_x, ω_y, ω_z, world axes at the tool point), J̇q̇ and tool pose (planar (x, z, φ);
/// spatial position first, then the unit quaternion (w, x, y, z), and the rotation matrix).
pub fn dynamics(
    scenario: &str,
    arm: usize,
    q: &[f64],
    qd: &[f64],
    json: bool,
    sets: &[String],
) -> Result<()> {
    use etcoop_scenario::inspect::{arm_dynamics, CLI_ARGS};
    let c = load(scenario, sets)?;
    let spatial = c.spatial.as_ref().map(|s| &s.model);
    let qd = (!qd.is_empty()).then_some(qd);
    let d = arm_dynamics(&c.model, spatial, arm, q, qd, CLI_ARGS)?;
    let text = if json {
        let mut value = serde_json::json!({
            "arm": d.arm,
            "q": d.q,
            "qd": d.qd,
            "tool_pose": d.tool_pose,
            "M": mat_rows(&d.mass),
            "C": mat_rows(&d.coriolis),
            "G": d.gravity,
            "J": mat_rows(&d.jac),
            "Jdot_qd": d.jdot_qd,
        });
        if let Some(r) = &d.tool_rotation {
            value["tool_rotation"] = serde_json::json!(mat_rows(r));
        }
        serde_json::to_string_pretty(&value)? + "\n"
    } else {
        use std::fmt::Write as _;
        let mut t = String::new();
        writeln!(
            t,
            "arm {arm} ({}) at q = {:?}, qd = {:?}",
            d.name, d.q, d.qd
        )?;
        if d.tool_rotation.is_some() {
            writeln!(t, "tool pose (x, y, z, qw, qx, qy, qz) = {:?}", d.tool_pose)?;
        } else {
            writeln!(t, "tool pose (x, z, phi) = {:?}", d.tool_pose)?;
        }
        writeln!(t, "M ={}", d.mass)?;
        writeln!(t, "C ={}", d.coriolis)?;
        writeln!(t, "G = {:?}", d.gravity)?;
        if d.tool_rotation.is_some() {
            writeln!(t, "J (rows v_x v_y v_z w_x w_y w_z) ={}", d.jac)?;
        } else {
            writeln!(t, "J ={}", d.jac)?;
        }
        writeln!(t, "Jdot*qd = {:?}", d.jdot_qd)?;
        t
    };
    out::stdout(&text)?;
    Ok(())
}
