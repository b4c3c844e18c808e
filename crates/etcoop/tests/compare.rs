//! `etcoop compare paper`: the comparison's outcomes and the paper's claims (docs/compare.md).
//! The command runs once (debug build) and every test reads its comparison.json.
use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("etcoop-compare-test-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn run_compare(tag: &str) -> (PathBuf, String) {
    let d = out_dir(tag);
    let t0 = std::time::Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_etcoop"))
        .args(["compare", "paper", "--out"])
        .arg(&d)
        .output()
        .expect("run etcoop");
    assert!(
        o.status.success(),
        "compare failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    eprintln!("compare paper took {:.1} s", t0.elapsed().as_secs_f64());
    let json = std::fs::read_to_string(d.join("comparison.json")).expect("comparison.json");
    (d, json)
}

fn shared() -> &'static (PathBuf, String, Value) {
    static S: OnceLock<(PathBuf, String, Value)> = OnceLock::new();
    S.get_or_init(|| {
        let (d, json) = run_compare("a");
        let v = serde_json::from_str(&json).expect("valid JSON");
        (d, json, v)
    })
}

fn run<'a>(name: &str) -> &'a Value {
    let v = &shared().2;
    v["runs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["name"] == name)
        .unwrap_or_else(|| panic!("run {name} missing"))
}

fn m(name: &str, key: &str) -> &'static Value {
    &run(name)["metrics"][key]
}

fn claim(id: &str) -> (String, String) {
    let v = &shared().2;
    let c = v["claims"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == id)
        .unwrap_or_else(|| panic!("claim {id} missing"));
    (
        c["verdict"].as_str().unwrap().to_string(),
        c["measured"].as_str().unwrap().to_string(),
    )
}

fn assert_claim(id: &str) {
    let (v, measured) = claim(id);
    assert_eq!(v, "holds", "claim {id}: {measured}");
}

#[test]
fn every_controller_of_the_three_cases_finishes() {
    for n in [
        "proposed", "tt-ab", "tt-auab", "et-ab", "et-auab", "et-smc", "et-ac",
    ] {
        assert_eq!(run(n)["status"], "ok", "{n}: {}", run(n)["message"]);
    }
}

#[test]
fn tt_runs_transmit_628_times() {
    for n in ["tt-ab", "tt-auab"] {
        assert_eq!(m(n, "transmissions").as_u64(), Some(628), "{n}");
    }
}

#[test]
fn proposed_meets_its_targets() {
    let e = m("proposed", "max_error_after_window");
    let e: Vec<f64> = e
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(
        e[0] <= 1e-3 && e[1] <= 1e-3,
        "position errors after 2 s: {e:?} m"
    );
    assert!(e[2] <= 1e-3, "orientation error after 2 s: {} rad", e[2]);
    let fi = m("proposed", "internal_force_rms_after_window")
        .as_f64()
        .unwrap();
    assert!(fi <= 1.0, "internal-force RMS after 2 s: {fi} N");
    let s = m("proposed", "bandwidth_saving").as_f64().unwrap();
    assert!(s >= 0.6, "bandwidth saving {s}");
}

#[test]
fn outputs_are_written() {
    let d = &shared().0;
    for f in [
        "comparison.md",
        "timing.json",
        "case1_path.png",
        "case3_torques.png",
        "iav_errors.png",
        "drop_sweep.png",
        "runs/proposed/trace.csv",
        "runs/et-ac/summary.json",
    ] {
        assert!(d.join(f).exists(), "{f} missing");
    }
    assert!(
        !shared().1.contains("wall_time"),
        "comparison.json must not hold wall times"
    );
}

#[test]
fn same_command_twice_gives_identical_json() {
    let (_, b) = run_compare("b");
    assert!(
        shared().1 == b,
        "comparison.json differs between two identical runs"
    );
}

#[test]
fn builtins_spell_out_the_compared_runs() {
    for n in [
        "tt-ab",
        "tt-auab",
        "et-ab",
        "et-auab",
        "et-smc",
        "et-ac",
        "proposed-wlan",
    ] {
        let r = run(n);
        let b = r["builtin"].as_str().unwrap();
        let file = etcoop_summary(b);
        assert_eq!(
            file["metrics"], r["metrics"],
            "{b} differs from the compared run {n}"
        );
    }
}

fn etcoop_summary(builtin: &str) -> Value {
    let d = out_dir(builtin);
    let o = Command::new(env!("CARGO_BIN_EXE_etcoop"))
        .args(["run", builtin, "--no-plot", "--no-wall-time", "--out"])
        .arg(&d)
        .output()
        .unwrap();
    assert!(
        o.status.code() == Some(0) || o.status.code() == Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn paper_gains_diverge_with_a_message() {
    let d = out_dir("gains");
    let o = Command::new(env!("CARGO_BIN_EXE_etcoop"))
        .args(["run", "paper-gains", "--no-plot", "--out"])
        .arg(&d)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("diverged at t = "),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn claim_iav_case1() {
    assert_claim("iav-case1");
}

#[test]
fn claim_iav_case2() {
    assert_claim("iav-case2");
}

#[test]
#[ignore = "reconstruction disagrees: ET-SMC IAV (3.52 mm·s, 0.220 mm·s, 1.48 mrad·s) < proposed (6.61, 0.328, 2.36)"]
fn claim_iav_case3() {
    assert_claim("iav-case3");
}

#[test]
#[ignore = "reconstruction disagrees: N = 227 (proposed) vs 189 (ET-AB)"]
fn claim_fewer_transmissions_than_et_ab() {
    assert_claim("n-et-ab");
}

#[test]
#[ignore = "reconstruction disagrees: N = 227 (proposed) vs 207 (ET-AUAB)"]
fn claim_fewer_transmissions_than_et_auab() {
    assert_claim("n-et-auab");
}

#[test]
fn claim_fewer_transmissions_than_et_smc() {
    assert_claim("n-et-smc");
}

#[test]
fn claim_fewer_transmissions_than_et_ac() {
    assert_claim("n-et-ac");
}

#[test]
fn claim_et_smc_chatters() {
    assert_claim("smc-chatter");
}

#[test]
#[ignore = "reconstruction disagrees: ET-SMC max errors after 2 s 0.806 mm, 0.110 mm, 0.474 mrad (within 1 mm / 1 mrad)"]
fn claim_et_smc_error_does_not_vanish() {
    assert_claim("smc-error");
}

#[test]
fn claim_stable_at_drop_04() {
    assert_claim("drop40-stable");
}
