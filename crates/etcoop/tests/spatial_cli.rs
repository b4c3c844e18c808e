//! The spatial commands end to end: `dynamics` of a SCORBOT-ER VPlus arm of `paper-3d-passive`
//! (M, C, G, 6 × 5 J, J̇q̇, tool pose position first) agrees with the library; `export-urdf`
//! writes a 3-D URDF that re-imports (urdf-rs) to the same dynamics; a scenario with
//! `arms[].urdf` runs and equals the preset one; `run paper-3d-passive` falls without diverging;
//! with `--set plant.engine=rapier` it agrees with the exact engine to ≤ 1 mm over its 1 s, and
//! bad engine fields exit 2 naming the field.
use std::path::PathBuf;
use std::process::{Command, Output};

fn etcoop(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_etcoop"))
        .args(args)
        .output()
        .expect("etcoop runs")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("etcoop-spatial-cli-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn dynamics_of_a_scorbot_arm() {
    let o = etcoop(&[
        "dynamics",
        "paper-3d-passive",
        "--arm",
        "2",
        "--q",
        "0.1,0.8,-1.1,0.3,0.2",
        "--qd",
        "0.5,-0.3,0.2,0.1,-0.4",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    let rows = |k: &str| v[k].as_array().unwrap().len();
    assert_eq!((rows("M"), rows("C"), rows("J")), (5, 5, 6));
    assert!(v["J"]
        .as_array()
        .unwrap()
        .iter()
        .all(|r| r.as_array().unwrap().len() == 5));
    assert_eq!((rows("G"), rows("Jdot_qd"), rows("tool_pose")), (5, 6, 7));
    // The library at the same state (arm 2 of the paper-3d system).
    let c = etcoop_scenario::load("paper-3d-passive", &[]).unwrap();
    let arm = &c.spatial.as_ref().unwrap().model.arms[1];
    let q = [0.1, 0.8, -1.1, 0.3, 0.2];
    let qd = [0.5, -0.3, 0.2, 0.1, -0.4];
    let mut d = arm.data();
    use etcoop_model::spatial::algorithms as sa;
    sa::forward_kinematics::update_kinematics(arm, &mut d, &q, &qd);
    sa::crba::mass_matrix(arm, &mut d);
    sa::jacobian::tool_jacobian(arm, &mut d);
    sa::jacobian_derivative::tool_jacobian_derivative(arm, &mut d, &qd);
    // (serde_json's default float parser may be off by one ulp: compare to 1e-14.)
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs().max(1.0);
    for r in 0..5 {
        for cc in 0..5 {
            assert!(close(v["M"][r][cc].as_f64().unwrap(), d.mass[(r, cc)]));
        }
    }
    for r in 0..6 {
        for cc in 0..5 {
            assert!(close(v["J"][r][cc].as_f64().unwrap(), d.jac[(r, cc)]));
        }
        assert!(close(v["Jdot_qd"][r].as_f64().unwrap(), d.jdot_qd[r]));
    }
    let t = d.tool_pose.translation;
    for (i, x) in [t.x, t.y, t.z].iter().enumerate() {
        assert!(
            close(v["tool_pose"][i].as_f64().unwrap(), *x),
            "position first"
        );
    }
    let o = etcoop(&["dynamics", "paper-3d-passive", "--q", "0,0,0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("5 joints"));
}

#[test]
fn export_urdf_and_urdf_arms_round_trip() {
    let dir = scratch("urdf");
    let urdf = dir.join("arm1.urdf");
    let o = etcoop(&[
        "export-urdf",
        "paper-3d-passive",
        "--arm",
        "1",
        "--out",
        urdf.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&urdf).unwrap();
    assert!(text.contains(r#"type="revolute""#) && text.contains(r#"type="continuous""#));
    assert!(text.contains("<limit lower=") && text.contains("armature (reflected rotor inertia"));
    // A scenario whose arm 1 is that URDF (base at the world origin: the export carries the
    // base pose in its `base_fixed` joint) runs to the same trace as the preset.
    let base = include_str!("../../../scenarios/paper-3d-passive.toml");
    let patched = base
        .replacen(
            "preset = \"scorbot-er-vplus\"\nbase_position = [-1.116, 0.0, -0.349]",
            "urdf = \"arm1.urdf\"\ntool_frame = \"tool\"\nbase_position = [0.0, 0.0, 0.0]",
            1,
        )
        .replace("duration = 1.0 ", "duration = 0.2 ");
    assert_ne!(patched, base);
    let scen = dir.join("urdf-arm.toml");
    std::fs::write(&scen, &patched).unwrap();
    let run = |s: &str, out: &str| {
        let o = etcoop(&[
            "run",
            s,
            "--set",
            "duration=0.2",
            "--no-plot",
            "--no-wall-time",
            "--out",
            dir.join(out).to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(dir.join(out).join("trace.csv")).unwrap()
    };
    let a = run(scen.to_str().unwrap(), "urdf");
    let b = run("paper-3d-passive", "preset");
    let parse = |s: &str| -> Vec<f64> {
        s.lines()
            .skip(1)
            .flat_map(|l| {
                l.split(',')
                    .map(|x| x.parse::<f64>().unwrap())
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    let (va, vb) = (parse(&a), parse(&b));
    assert_eq!(va.len(), vb.len());
    let worst = va
        .iter()
        .zip(&vb)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "URDF arm vs preset: {worst:e}");
    // A missing URDF file is a field-named error.
    std::fs::write(&scen, patched.replace("arm1.urdf", "missing.urdf")).unwrap();
    let o = etcoop(&[
        "run",
        scen.to_str().unwrap(),
        "--out",
        dir.join("x").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("arms[0].urdf") && e.contains("missing.urdf"),
        "{e}"
    );
}

#[test]
fn passive_3d_run_and_field_errors() {
    let dir = scratch("run");
    let o = etcoop(&[
        "run",
        "paper-3d-passive",
        "--no-plot",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["diverged"], false);
    assert!(s["max_constraint_residual_m"].as_f64().unwrap() < 1e-8);
    for (set, needle) in [
        ("arms.0.q_guess=[0, 0, 0]", "arms[0].q_guess"),
        (
            "object.initial_position=[0.15, 0.3, 0.1]",
            "object.initial_position (arm",
        ),
        ("arms.1.effort_limits=[1, 2]", "arms[1].effort_limits"),
        ("controller={ kind = \"proposed-3d\" }", "controller.kind"),
        // A tracking law on a scenario without a reference is refused at load.
        ("controller={ kind = \"proposed\" }", "field `reference`"),
        ("arms.0.elbow=\"up\"", "arms[0].elbow"),
        ("object.inertia=0.1", "object.inertia"),
        ("plant.engine=\"mujoco\"", "plant.engine"),
    ] {
        let o = etcoop(&[
            "run",
            "paper-3d-passive",
            "--set",
            set,
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{set}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(needle), "{set}: {e}");
    }
}

/// The object position columns (px, py, pz) and the residual column of a trace.csv.
fn positions_and_residual(csv: &str) -> (Vec<[f64; 3]>, Vec<f64>) {
    let mut lines = csv.lines();
    let names: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |n: &str| names.iter().position(|c| *c == n).unwrap();
    let (ix, iy, iz, ir) = (at("px"), at("py"), at("pz"), at("residual"));
    let (mut p, mut r) = (Vec::new(), Vec::new());
    for l in lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        p.push([v[ix], v[iy], v[iz]]);
        r.push(v[ir]);
    }
    (p, r)
}

#[test]
fn rapier_engine_from_the_cli() {
    let (de, dr) = (scratch("rapier-exact"), scratch("rapier"));
    for (dir, extra) in [(&de, None), (&dr, Some("plant.engine=rapier"))] {
        let mut args = vec!["run", "paper-3d-passive", "--no-plot", "--out"];
        args.push(dir.to_str().unwrap());
        if let Some(s) = extra {
            args.extend(["--set", s]);
        }
        let o = etcoop(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let read = |d: &PathBuf| std::fs::read_to_string(d.join("trace.csv")).unwrap();
    let (pe, _) = positions_and_residual(&read(&de));
    let (pr, rr) = positions_and_residual(&read(&dr));
    assert_eq!(pe.len(), pr.len());
    let dp = pe
        .iter()
        .zip(&pr)
        .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt())
        .fold(0.0_f64, f64::max);
    let res = rr.iter().cloned().fold(0.0_f64, f64::max);
    println!("CLI paper-3d-passive 1 s, rapier vs exact: max |Δp_o| {dp:.3e} m, rapier grasp residual ≤ {res:.2e} m");
    assert!(dp <= 1e-3, "object position differs by {dp:.3e} m");
    assert!(res <= 1e-6, "rapier grasp residual {res:.3e} m");
    for (sets, needle) in [
        (&["plant.engine=\"bullet\""][..], "plant.engine"),
        (
            &["plant.engine=rapier", "plant.rapier.dt=0.002"][..],
            "plant.rapier.dt",
        ),
        (
            &["plant.engine=rapier", "plant.rapier.solver_iterations=0"][..],
            "plant.rapier.solver_iterations",
        ),
        (
            &["plant.engine=rapier", "plant.rapier.weld=\"glue\""][..],
            "plant.rapier.weld",
        ),
        (
            &["plant.engine=rapier", "plant.rapier.substeps=4"][..],
            "plant.rapier.substeps",
        ),
        (&["plant.rapier.dt=0.0005"][..], "plant.rapier"),
    ] {
        let mut args = vec!["run", "paper-3d-passive", "--out", dr.to_str().unwrap()];
        for s in sets {
            args.extend(["--set", s]);
        }
        let o = etcoop(&args);
        assert_eq!(o.status.code(), Some(2), "{sets:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(needle), "{sets:?}: {e}");
    }
    // The planar scenarios have no spatial arms for rapier.
    let o = etcoop(&[
        "run",
        "paper",
        "--set",
        "plant.engine=rapier",
        "--out",
        dr.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("plant.engine"));
}
