//! `etcoop sweep`: determinism across `--jobs`, CSV shape, bad `--param` errors.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn etcoop(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_etcoop"))
        .args(args)
        .output()
        .expect("the etcoop binary runs")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("etcoop-sweep-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A tiny sweep: 2 grid points x 2 seeds, 0.3 s runs.
fn tiny(out: &Path, jobs: &str) -> Output {
    etcoop(&[
        "sweep",
        "paper-wlan",
        "--param",
        "network.loss_prob=0:0.4:0.4",
        "--seeds",
        "2",
        "--jobs",
        jobs,
        "--set",
        "duration=0.3",
        "--metric",
        "network.delay.mean",
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn sweep_is_deterministic_across_jobs_and_has_one_row_per_run() {
    let d = scratch("det");
    let (a, b) = (d.join("j1"), d.join("j2"));
    let oa = tiny(&a, "1");
    assert!(
        oa.status.success(),
        "{}",
        String::from_utf8_lossy(&oa.stderr)
    );
    let ob = tiny(&b, "2");
    assert!(
        ob.status.success(),
        "{}",
        String::from_utf8_lossy(&ob.stderr)
    );
    let csv = read(&a.join("sweep.csv"));
    assert_eq!(
        csv,
        read(&b.join("sweep.csv")),
        "sweep.csv differs between --jobs 1 and 2"
    );
    assert_eq!(
        read(&a.join("sweep.json")),
        read(&b.join("sweep.json")),
        "sweep.json differs"
    );
    assert!(a.join("sweep.png").exists());

    // Shape: header + 4 rows, all the same width; grid order then seed order.
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 5, "{csv}");
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(
        &header[..5],
        &[
            "run",
            "network.loss_prob",
            "seed",
            "diverged",
            "diverged_at_s"
        ]
    );
    for col in [
        "network.delay.mean",
        "network.lost",
        "communication.transmissions",
        "metrics.bandwidth_saving",
    ] {
        assert!(header.contains(&col), "missing column {col}");
    }
    let rows: Vec<Vec<&str>> = lines[1..].iter().map(|l| l.split(',').collect()).collect();
    for r in &rows {
        assert_eq!(r.len(), header.len());
        assert!(r.iter().all(|c| !c.contains("NaN") && !c.contains("inf")));
    }
    let key: Vec<(&str, &str, &str)> = rows.iter().map(|r| (r[0], r[1], r[2])).collect();
    assert_eq!(
        key,
        vec![
            ("0", "0.0", "1"),
            ("1", "0.0", "2"),
            ("2", "0.4", "1"),
            ("3", "0.4", "2")
        ]
    );

    let j: serde_json::Value = serde_json::from_str(&read(&a.join("sweep.json"))).unwrap();
    let pts = j["points"].as_array().unwrap();
    assert_eq!(pts.len(), 2);
    assert_eq!(pts[0]["runs"], 2);
    assert!(pts[1]["fraction_diverged"].as_f64().is_some());
    assert!(
        pts[0]["metrics"]["network.delay.mean"]["mean"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert_eq!(j["interrupted"], false);
}

fn fails_with(args: &[&str], needle: &str) {
    let o = etcoop(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "should fail: {args:?}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains(needle), "expected `{needle}` in: {err}");
}

#[test]
fn bad_params_give_clear_errors() {
    let d = scratch("bad");
    let out = d.to_str().unwrap();
    let base = |p: &'static str| ["sweep", "paper", "--seeds", "1", "--out", out, "--param", p];
    fails_with(
        &base("network.loss_prob"),
        "--param network.loss_prob: missing `=`",
    );
    fails_with(&base("seed=1:2"), "need three `:`-separated numbers");
    fails_with(&base("duration=a:1:0.1"), "start `a` is not a number");
    fails_with(&base("duration=0:1:0"), "step must be > 0");
    fails_with(&base("duration=1:0:0.1"), "must be >= start");
    // A path the scenario does not have is rejected before any run, naming the field.
    fails_with(&base("controller.nonsense=0:1:1"), "nonsense");
    // A value out of range at one grid point names the field.
    fails_with(
        &[
            "sweep",
            "paper-wlan",
            "--seeds",
            "1",
            "--out",
            out,
            "--param",
            "network.interferers.0.bw_share=0.5:1.5:0.5",
        ],
        "bw_share",
    );
    assert!(
        !d.join("sweep.csv").exists(),
        "no run may start when a grid point is invalid"
    );
}
