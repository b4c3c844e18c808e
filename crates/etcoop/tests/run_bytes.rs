//! `etcoop run NAME --no-wall-time` writes exactly the bytes of an in-process run of the same
//! scenario (`Compiled::run`, `Trace::write_csv`, `Summary::to_json`), so the golden digests
//! of `crates/etcoop-scenario/tests/golden.rs` (computed in process) hold for the CLI's files.
use std::process::Command;

#[test]
fn cli_run_writes_the_in_process_bytes() {
    for name in ["paper-wlan", "paper-passive"] {
        let dir =
            std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("etcoop-bytes-{name}"));
        let _ = std::fs::remove_dir_all(&dir);
        let o = Command::new(env!("CARGO_BIN_EXE_etcoop"))
            .args(["run", name, "--no-wall-time", "--no-plot", "--out"])
            .arg(&dir)
            .output()
            .expect("the etcoop binary runs");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let (out, _) = etcoop_scenario::load(name, &[]).unwrap().run().unwrap();
        let mut csv = Vec::new();
        out.trace.write_csv(&mut csv).unwrap();
        assert!(
            std::fs::read(dir.join("trace.csv")).unwrap() == csv,
            "{name}: trace.csv"
        );
        assert_eq!(
            std::fs::read_to_string(dir.join("summary.json")).unwrap(),
            out.summary.to_json(),
            "{name}: summary.json"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// A run with `[kernels]` also writes `schedule.csv` (the in-process log's bytes) and
/// `schedule.png`; a run without kernels writes neither.
#[test]
fn kernel_runs_write_the_schedule() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("etcoop-sched");
    let _ = std::fs::remove_dir_all(&dir);
    let o = Command::new(env!("CARGO_BIN_EXE_etcoop"))
        .args([
            "run",
            "paper-truetime",
            "--no-wall-time",
            "--set",
            "duration=0.2",
            "--out",
        ])
        .arg(&dir)
        .output()
        .expect("the etcoop binary runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(dir.join("schedule.csv")).unwrap();
    assert!(csv.starts_with("resource,task,state,start,end\nsensor,sensor,running,0,0.0001\n"));
    assert!(csv.contains("\nnet:control,frame 1,transit,0.0011,"));
    let (out, _) = etcoop_scenario::load("paper-truetime", &["duration=0.2".into()])
        .unwrap()
        .run()
        .unwrap();
    let mut mine = Vec::new();
    out.schedule.unwrap().write_csv(&mut mine).unwrap();
    assert_eq!(csv.as_bytes(), &mine[..]);
    let png = std::fs::read(dir.join("schedule.png")).unwrap();
    assert_eq!(&png[..4], b"\x89PNG");
    let plain = dir.join("plain");
    let o = Command::new(env!("CARGO_BIN_EXE_etcoop"))
        .args(["run", "paper-passive", "--set", "duration=0.1", "--out"])
        .arg(&plain)
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(!plain.join("schedule.csv").exists() && !plain.join("schedule.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
