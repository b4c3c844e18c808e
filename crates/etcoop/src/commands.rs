//! The subcommands' bodies.
use crate::{note, out};
use anyhow::{bail, Result};
use etcoop_model::algorithms::{
    coriolis::coriolis_matrix, crba::mass_matrix, forward_kinematics::update_kinematics,
    gravity::gravity_torque, jacobian::tool_jacobian,
    jacobian_derivative::tool_jacobian_derivative,
};
use nalgebra::DMatrix;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// `etcoop run`.
pub fn run(
    scenario: &str,
    out: &Path,
    sets: &[String],
    wall_time: bool,
    plot: bool,
) -> Result<ExitCode> {
    let c = etcoop_scenario::load(scenario, sets)?;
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
                crate::plots::plot_schedule(log, title, c.run.sample_time, c.run.duration, p)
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
    crate::plots::plot_trace(trace, title, path)
}

fn mat_rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect())
        .collect()
}

/// The 1-based `--arm` of a model, or a clear error.
pub fn arm_of(model: &etcoop_model::SystemModel, arm: usize) -> Result<&etcoop_model::ArmModel> {
    if arm == 0 || arm > model.n_arms() {
        bail!("--arm {arm}: the scenario has arms 1..={}", model.n_arms());
    }
    Ok(&model.arms[arm - 1])
}

/// `etcoop dynamics`.
pub fn dynamics(
    scenario: &str,
    arm: usize,
    q: &[f64],
    qd: &[f64],
    json: bool,
    sets: &[String],
) -> Result<()> {
    let c = etcoop_scenario::load(scenario, sets)?;
    if let Some(sp) = &c.spatial {
        return dynamics_spatial(&sp.model, arm, q, qd, json);
    }
    let a = arm_of(&c.model, arm)?;
    let n = a.dof();
    if q.len() != n {
        bail!("--q: arm {arm} has {n} joints, got {} values", q.len());
    }
    let qd: Vec<f64> = if qd.is_empty() {
        vec![0.0; n]
    } else {
        qd.to_vec()
    };
    if qd.len() != n {
        bail!("--qd: arm {arm} has {n} joints, got {} values", qd.len());
    }
    if let Some(v) = q.iter().chain(&qd).find(|v| !v.is_finite()) {
        bail!("--q/--qd: values must be finite, got {v}");
    }
    let mut d = a.data();
    update_kinematics(a, &mut d, q, &qd);
    tool_jacobian(a, &mut d);
    tool_jacobian_derivative(a, &mut d, &qd);
    mass_matrix(a, &mut d);
    coriolis_matrix(a, &mut d);
    gravity_torque(a, &mut d, c.model.gravity);
    let value = serde_json::json!({
        "arm": arm,
        "q": q,
        "qd": qd,
        "tool_pose": d.tool_pose,
        "M": mat_rows(&d.mass),
        "C": mat_rows(&d.coriolis),
        "G": d.gravity.as_slice(),
        "J": mat_rows(&d.jac),
        "Jdot_qd": d.jdot_qd,
    });
    let text = if json {
        serde_json::to_string_pretty(&value)? + "\n"
    } else {
        use std::fmt::Write as _;
        let mut t = String::new();
        writeln!(t, "arm {arm} ({}) at q = {q:?}, qd = {qd:?}", a.name)?;
        writeln!(t, "tool pose (x, z, phi) = {:?}", d.tool_pose)?;
        writeln!(t, "M ={}", d.mass)?;
        writeln!(t, "C ={}", d.coriolis)?;
        writeln!(t, "G = {:?}", d.gravity.as_slice())?;
        writeln!(t, "J ={}", d.jac)?;
        writeln!(t, "Jdot*qd = {:?}", d.jdot_qd)?;
        t
    };
    out::stdout(&text)?;
    Ok(())
}

/// The 1-based `--arm` of a spatial model, or a clear error.
pub fn spatial_arm_of(
    model: &etcoop_model::spatial::SpatialSystem,
    arm: usize,
) -> Result<&etcoop_model::spatial::SpatialArm> {
    if arm == 0 || arm > model.n_arms() {
        bail!("--arm {arm}: the scenario has arms 1..={}", model.n_arms());
    }
    Ok(&model.arms[arm - 1])
}

/// `etcoop dynamics` for a spatial arm: M, C, G, the 6 × n tool Jacobian (rows v_x, v_y, v_z,
/// ω_x, ω_y, ω_z, world axes at the tool point), J̇q̇ and the tool pose (position first, then
/// the unit quaternion (w, x, y, z); also the rotation matrix).
fn dynamics_spatial(
    model: &etcoop_model::spatial::SpatialSystem,
    arm: usize,
    q: &[f64],
    qd: &[f64],
    json: bool,
) -> Result<()> {
    use etcoop_model::spatial::algorithms as sa;
    let a = spatial_arm_of(model, arm)?;
    let n = a.dof();
    if q.len() != n {
        bail!("--q: arm {arm} has {n} joints, got {} values", q.len());
    }
    let qd: Vec<f64> = if qd.is_empty() {
        vec![0.0; n]
    } else {
        qd.to_vec()
    };
    if qd.len() != n {
        bail!("--qd: arm {arm} has {n} joints, got {} values", qd.len());
    }
    if let Some(v) = q.iter().chain(&qd).find(|v| !v.is_finite()) {
        bail!("--q/--qd: values must be finite, got {v}");
    }
    let mut d = a.data();
    sa::forward_kinematics::update_kinematics(a, &mut d, q, &qd);
    sa::jacobian::tool_jacobian(a, &mut d);
    sa::jacobian_derivative::tool_jacobian_derivative(a, &mut d, &qd);
    sa::crba::mass_matrix(a, &mut d);
    sa::coriolis::coriolis_matrix(a, &mut d);
    sa::gravity::gravity_torque(a, &mut d, model.gravity);
    let t = d.tool_pose.translation;
    let quat = etcoop_model::spatial::se3::rotation_to_quat(&d.tool_pose.rotation);
    let pose: Vec<f64> = [t.x, t.y, t.z].iter().chain(quat.iter()).copied().collect();
    let r = d.tool_pose.rotation;
    let rot: Vec<Vec<f64>> = (0..3)
        .map(|i| (0..3).map(|j| r[(i, j)]).collect())
        .collect();
    let value = serde_json::json!({
        "arm": arm,
        "q": q,
        "qd": qd,
        "tool_pose": pose,
        "tool_rotation": rot,
        "M": mat_rows(&d.mass),
        "C": mat_rows(&d.coriolis),
        "G": d.gravity.as_slice(),
        "J": mat_rows(&d.jac),
        "Jdot_qd": d.jdot_qd,
    });
    let text = if json {
        serde_json::to_string_pretty(&value)? + "\n"
    } else {
        use std::fmt::Write as _;
        let mut s = String::new();
        writeln!(s, "arm {arm} ({}) at q = {q:?}, qd = {qd:?}", a.name)?;
        writeln!(s, "tool pose (x, y, z, qw, qx, qy, qz) = {pose:?}")?;
        writeln!(s, "M ={}", d.mass)?;
        writeln!(s, "C ={}", d.coriolis)?;
        writeln!(s, "G = {:?}", d.gravity.as_slice())?;
        writeln!(s, "J (rows v_x v_y v_z w_x w_y w_z) ={}", d.jac)?;
        writeln!(s, "Jdot*qd = {:?}", d.jdot_qd)?;
        s
    };
    out::stdout(&text)?;
    Ok(())
}
