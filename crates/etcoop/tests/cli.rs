//! End-to-end tests of the `etcoop` binary: every subcommand once, and every kind of bad input
//! (each must give a one-line error naming the field, a non-zero exit and no panic).
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn etcoop(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_etcoop"))
        .args(args)
        .output()
        .expect("the etcoop binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("etcoop-cli-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Assert a failing invocation: non-zero exit, no panic, exactly one line on stderr that
/// contains every one of `needles`.
fn assert_clean_error(args: &[&str], needles: &[&str]) {
    let o = etcoop(args);
    let err = stderr(&o);
    assert!(!o.status.success(), "{args:?} should fail; stderr: {err}");
    assert_eq!(
        o.status.code(),
        Some(2),
        "{args:?}: exit code; stderr: {err}"
    );
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(
        lines.len(),
        1,
        "{args:?}: expected a one-line error, got:\n{err}"
    );
    assert!(lines[0].starts_with("error: "), "{args:?}: {err}");
    for n in needles {
        assert!(
            lines[0].contains(n),
            "{args:?}: error should mention `{n}`: {err}"
        );
    }
}

#[test]
fn scenarios_lists_the_builtins() {
    let o = etcoop(&["scenarios"]);
    assert!(o.status.success());
    let s = stdout(&o);
    for name in ["paper", "paper-passive"] {
        assert!(
            s.lines().any(|l| l.split_whitespace().next() == Some(name)),
            "missing {name} in:\n{s}"
        );
    }
}

#[test]
fn run_writes_trace_summary_and_figure() {
    let dir = scratch("run");
    let o = etcoop(&["run", "paper-passive", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["trace.csv", "summary.json", "trace.png"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let png = std::fs::read(dir.join("trace.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 10_000);

    let summary: serde_json::Value =
        serde_json::from_str(&read(&dir.join("summary.json"))).unwrap();
    assert_eq!(summary["scenario"], "paper-passive");
    assert_eq!(summary["controller"], "none");
    assert_eq!(summary["duration_s"], 1.0);
    assert_eq!(summary["samples"], 101);
    assert!(summary["wall_time_s"].as_f64().is_some_and(|w| w > 0.0));
    assert_eq!(summary["diverged"], false);
    let r = summary["max_constraint_residual_m"].as_f64().unwrap();
    // The default step policy's 2.5 ms (measured 3.5e-7 m; 9.2e-9 m at plant_step = 0.001).
    assert!((0.0..=1e-6).contains(&r), "residual {r}");

    let csv = read(&dir.join("trace.csv"));
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut want: Vec<String> = ["t", "px", "pz", "phi", "vx", "vz", "wphi"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for p in ["q", "qd", "tau"] {
        for a in 1..=2 {
            for j in 1..=3 {
                want.push(format!("{p}{a}_{j}"));
            }
        }
    }
    for p in ["F", "FI"] {
        for a in 1..=2 {
            for c in ["x", "z", "m"] {
                want.push(format!("{p}{a}_{c}"));
            }
        }
    }
    for w in &want {
        assert!(
            header.contains(&w.as_str()),
            "column {w} missing from {header:?}"
        );
    }
    assert_eq!(&header[..7], &want[..7]);
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 101);
    for row in &rows {
        let vals: Vec<f64> = row.split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(vals.len(), header.len());
        assert!(vals.iter().all(|v| v.is_finite()));
    }
}

#[test]
fn no_wall_time_makes_outputs_reproducible() {
    let (a, b) = (scratch("repro-a"), scratch("repro-b"));
    for d in [&a, &b] {
        let o = etcoop(&[
            "run",
            "paper-passive",
            "--no-wall-time",
            "--no-plot",
            "--out",
            d.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    for f in ["trace.csv", "summary.json"] {
        assert_eq!(
            read(&a.join(f)),
            read(&b.join(f)),
            "{f} differs between identical runs"
        );
    }
    assert!(!read(&a.join("summary.json")).contains("wall_time_s"));
    assert!(!a.join("trace.png").exists());
}

#[test]
fn set_gravity_zero_keeps_the_chain_at_rest() {
    let dir = scratch("g0");
    let o = etcoop(&[
        "run",
        "paper-passive",
        "--set",
        "gravity=0",
        "--no-plot",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = read(&dir.join("trace.csv"));
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let ipz = header.iter().position(|h| *h == "pz").unwrap();
    let pz: Vec<f64> = lines
        .map(|l| l.split(',').nth(ipz).unwrap().parse().unwrap())
        .collect();
    // Zero gravity, zero torque, zero initial velocity: nothing moves (1e-9 m over 1 s).
    assert!(
        pz.iter().all(|z| (z - 0.1).abs() < 1e-9),
        "pz moved: {:?}",
        &pz[pz.len() - 3..]
    );
}

#[test]
fn dynamics_json_has_every_term() {
    let o = etcoop(&[
        "dynamics",
        "paper",
        "--arm",
        "1",
        "--q",
        "0.1,0.2,0.3",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("valid JSON");
    for (key, rows) in [("M", 3), ("C", 3), ("J", 3)] {
        let m = v[key].as_array().unwrap_or_else(|| panic!("{key} missing"));
        assert_eq!(m.len(), rows, "{key}");
        assert!(m.iter().all(|r| r.as_array().unwrap().len() == 3), "{key}");
    }
    for key in ["G", "Jdot_qd", "tool_pose"] {
        assert_eq!(
            v[key]
                .as_array()
                .unwrap_or_else(|| panic!("{key} missing"))
                .len(),
            3,
            "{key}"
        );
    }
    // M is symmetric positive (diagonal), and with q̇ = 0 (default) C = 0 and J̇q̇ = 0.
    let m = |r: usize, c: usize| v["M"][r][c].as_f64().unwrap();
    for r in 0..3 {
        assert!(m(r, r) > 0.0);
        for c in 0..3 {
            assert!((m(r, c) - m(c, r)).abs() < 1e-12);
            assert_eq!(v["C"][r][c].as_f64().unwrap(), 0.0);
        }
        assert_eq!(v["Jdot_qd"][r].as_f64().unwrap(), 0.0);
    }
    // Tool pose angle = q1 + q2 + q3 (tool along the last link).
    assert!((v["tool_pose"][2].as_f64().unwrap() - 0.6).abs() < 1e-12);
}

#[test]
fn export_urdf_gives_xml() {
    let o = etcoop(&["export-urdf", "paper", "--arm", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    assert!(
        s.trim_start().starts_with("<?xml") || s.trim_start().starts_with("<robot"),
        "{}",
        &s[..s.len().min(200)]
    );
    assert!(s.contains("<robot") && s.contains("</robot>"));
    assert!(s.matches("<joint ").count() >= 3);
    assert!(s.contains("<inertial>"));
}

#[test]
fn bad_inputs_give_one_line_errors() {
    let dir = scratch("bad");
    let out = dir.join("out");
    let out = out.to_str().unwrap();

    // Unknown field at the top of a file.
    let unknown = dir.join("unknown.toml");
    std::fs::write(
        &unknown,
        format!(
            "colour = 3\n{}",
            read(Path::new(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../scenarios/paper-passive.toml"
            )))
        ),
    )
    .unwrap();
    assert_clean_error(
        &["run", unknown.to_str().unwrap(), "--out", out],
        &["unknown.toml", "colour"],
    );
    // Unknown field through --set.
    assert_clean_error(
        &[
            "run",
            "paper-passive",
            "--set",
            "object.colour=3",
            "--out",
            out,
        ],
        &["object.colour", "unknown field"],
    );
    // Wrong type.
    assert_clean_error(
        &[
            "run",
            "paper-passive",
            "--set",
            "duration=\"abc\"",
            "--out",
            out,
        ],
        &["duration", "abc"],
    );
    assert_clean_error(
        &[
            "run",
            "paper-passive",
            "--set",
            "arms.0.base=3",
            "--out",
            out,
        ],
        &["arms[0].base"],
    );
    // Negative mass.
    assert_clean_error(
        &[
            "run",
            "paper-passive",
            "--set",
            "arms.0.links.1.mass=-1",
            "--out",
            out,
        ],
        &["arms[0].links[1].mass", "-1"],
    );
    assert_clean_error(
        &[
            "run",
            "paper-passive",
            "--set",
            "object.mass=-5",
            "--out",
            out,
        ],
        &["object.mass", "-5"],
    );
    // Unreachable grasp.
    assert_clean_error(
        &[
            "run",
            "paper-passive",
            "--set",
            "object.initial_pose=[5.0,0.1,0.0]",
            "--out",
            out,
        ],
        &["object.initial_pose", "unreachable"],
    );
    // Singular start. Arm 1 grasps the bar's left end pointing +x: tool = (p_x − 0.75, p_z), wrist
    // = tool − (0.145, 0) = (p_x − 0.895, p_z), base (−1, 0), l1 = l2 = 0.221 m.
    // Folded (wrist on the shoulder, q2 = π, σ_min = 0): p_x = −0.105.
    assert_clean_error(
        &[
            "run",
            "paper-passive",
            "--set",
            "object.initial_pose=[-0.105,0.0,0.0]",
            "--out",
            out,
        ],
        &["object.initial_pose", "singular"],
    );
    // Stretched (wrist at l1 + l2 = 0.442 m): p_x = 0.337 is the boundary (rounding makes it
    // unreachable), 1e-7 m inside it σ_min ≈ 1.2e-4 < 1e-3.
    assert_clean_error(
        &[
            "run",
            "paper-passive",
            "--set",
            "object.initial_pose=[0.3369999,0.0,0.0]",
            "--out",
            out,
        ],
        &["object.initial_pose", "singular"],
    );
    // Non-finite values.
    assert_clean_error(
        &["run", "paper-passive", "--set", "gravity=nan", "--out", out],
        &["gravity", "NaN"],
    );
    assert_clean_error(
        &[
            "run",
            "paper-passive",
            "--set",
            "object.inertia=inf",
            "--out",
            out,
        ],
        &["object.inertia", "inf"],
    );
    assert_clean_error(
        &[
            "run",
            "paper-passive",
            "--set",
            "object.initial_pose=[0.15,nan,0.0]",
            "--out",
            out,
        ],
        &["object.initial_pose"],
    );
    // Missing file.
    let missing = dir.join("does-not-exist.toml");
    assert_clean_error(
        &["run", missing.to_str().unwrap(), "--out", out],
        &["does-not-exist.toml", "not a built-in"],
    );
    // TOML syntax error (with its line).
    let syntax = dir.join("syntax.toml");
    std::fs::write(&syntax, "name = \"x\"\nduration = [1\n").unwrap();
    assert_clean_error(
        &["run", syntax.to_str().unwrap(), "--out", out],
        &["syntax.toml:2"],
    );
    // Malformed overrides.
    assert_clean_error(
        &["run", "paper-passive", "--set", "gravity", "--out", out],
        &["--set gravity", "key=value"],
    );
    assert_clean_error(
        &[
            "run",
            "paper-passive",
            "--set",
            "arms.7.base=[0,0]",
            "--out",
            out,
        ],
        &["arms.7", "out of range"],
    );
    // Out-of-range numerics.
    assert_clean_error(
        &[
            "run",
            "paper-passive",
            "--set",
            "sample_time=0",
            "--out",
            out,
        ],
        &["sample_time"],
    );
    assert_clean_error(
        &[
            "run",
            "paper-passive",
            "--set",
            "controller.kind=foo",
            "--out",
            out,
        ],
        &["controller.kind", "foo"],
    );
    // Other subcommands.
    assert_clean_error(
        &["dynamics", "paper", "--arm", "3", "--q", "0,0,0"],
        &["--arm 3"],
    );
    assert_clean_error(&["dynamics", "paper", "--q", "0,0"], &["--q", "3 joints"]);
    assert_clean_error(&["dynamics", "paper", "--q", "nan,0,0"], &["finite"]);
    assert_clean_error(&["export-urdf", "paper", "--arm", "0"], &["--arm 0"]);
    assert!(
        !Path::new(out).join("trace.csv").exists(),
        "a failed run must not write a trace"
    );
}

#[test]
fn a_diverging_run_exits_non_zero_without_nan() {
    let dir = scratch("diverge");
    let o = etcoop(&[
        "run",
        "paper-passive",
        "--set",
        "gravity=1e4",
        "--no-plot",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"));
    let summary: serde_json::Value =
        serde_json::from_str(&read(&dir.join("summary.json"))).unwrap();
    assert_eq!(summary["diverged"], true);
    assert!(summary["divergence_reason"]
        .as_str()
        .is_some_and(|r| !r.is_empty()));
    let csv = read(&dir.join("trace.csv"));
    assert!(!csv.to_lowercase().contains("nan") && !csv.contains("inf"));
}
