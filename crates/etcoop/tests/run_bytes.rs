//! `etcoop run NAME --no-wall-time` writes exactly the bytes of an in-process run of the same
//! scenario (`Compiled::run`, `Trace::write_csv`, `Summary::to_json`), so the golden digests
//! of `crates/etcoop-scenario/tests/golden.rs` (computed in process) hold for the CLI's files.
use std::process::Command;

#[test]
fn cli_run_writes_the_in_process_bytes() {
    for name in ["paper-wlan", "paper-passive"] {
        let dir = std::env::temp_dir().join(format!("etcoop-bytes-{}-{name}", std::process::id()));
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
