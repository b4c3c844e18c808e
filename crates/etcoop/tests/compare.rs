//! `etcoop compare paper`: the comparison's outcomes and the paper's claims (docs/compare.md).
//! The command runs once (debug build) and every test reads its comparison.json.
use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

fn out_dir(tag: &str) -> PathBuf {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("etcoop-compare-test-{tag}"));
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
fn every_main_run_finishes() {
    for n in [
        "proposed",
        "tt-ab",
        "tt-auab",
        "et-ab",
        "et-auab",
        "proposed-drop40",
        "proposed-wlan",
        "proposed-wlan-sensors",
        "proposed-delay10",
        "proposed-frozen",
        "et-smc",
        "et-ac",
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
fn outputs_are_written() {
    let d = &shared().0;
    for f in [
        "comparison.md",
        "timing.json",
        "case1_path.png",
        "case1_path.svg",
        "case3_errors.png",
        "case3_errors.svg",
        "case3_torques.png",
        "iav_errors.png",
        "drop_sweep.png",
        "drop_sweep.svg",
        "delay_sweep.png",
        "pareto.png",
        "pareto.svg",
        "lambda_hat.png",
        "lambda_hat.svg",
        "runs/proposed/trace.csv",
        "runs/et-ac/summary.json",
        "runs/sweep/p0.4-s20/summary.json",
        "runs/sweep/delay20ms/summary.json",
    ] {
        assert!(d.join(f).exists(), "{f} missing");
    }
    assert!(
        !shared().1.contains("wall_time"),
        "comparison.json must not hold wall times"
    );
}

/// `comparison.json` and `comparison.md` against `tests/golden/compare-paper.sha256`: the study
/// refactor (crate etcoop-study) left them byte-identical to the binary's own compare code, and
/// any later change of the paper study's numbers or tables shows here. **Re-bless** after an
/// intended change: `ETCOOP_BLESS=1 cargo test -p etcoop --test compare golden`, and say in the
/// commit message why the outputs moved. (`sha256sum -c` in the output directory checks a CLI
/// run by hand.)
#[test]
fn comparison_matches_the_golden_digest() {
    use sha2::{Digest, Sha256};
    use std::fmt::Write as _;
    let d = &shared().0;
    let mut got = String::new();
    for f in ["comparison.json", "comparison.md"] {
        let bytes = std::fs::read(d.join(f)).expect(f);
        let hex = Sha256::digest(&bytes)
            .iter()
            .fold(String::new(), |mut s, b| {
                let _ = write!(s, "{b:02x}");
                s
            });
        let _ = writeln!(got, "{hex}  {f}");
    }
    let golden =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/compare-paper.sha256");
    if std::env::var_os("ETCOOP_BLESS").is_some() {
        std::fs::create_dir_all(golden.parent().unwrap()).unwrap();
        std::fs::write(&golden, &got).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&golden).expect("tests/golden/compare-paper.sha256");
    assert_eq!(
        got, want,
        "compare paper's outputs moved (re-bless with ETCOOP_BLESS=1 if intended)"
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

/// The drop sweep has 20 seeds per probability and a Wilson interval that contains the
/// observed share.
#[test]
fn drop_sweep_has_20_seeds_and_wilson_intervals() {
    let pts = shared().2["drop"]["points"].as_array().unwrap();
    assert!(pts.len() >= 5);
    for p in pts {
        assert_eq!(p["seeds"].as_array().unwrap().len(), 20);
        let f = p["unstable_fraction"].as_f64().unwrap();
        let w = p["wilson_95"].as_array().unwrap();
        let (lo, hi) = (w[0].as_f64().unwrap(), w[1].as_f64().unwrap());
        assert!(lo <= f && f <= hi && hi > lo, "{p}");
    }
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
        "proposed-drop40",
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

// The paper's claims under the uncertain default (docs/compare.md). Those our reconstruction
// contradicts are ignored with the measured numbers in the reason.

#[test]
fn claim_iav_case1() {
    assert_claim("iav-case1");
}

#[test]
fn claim_iav_case2() {
    assert_claim("iav-case2");
}

#[test]
#[ignore = "reconstruction disagrees: IAV (e_px, e_pz, e_φ) of ET-SMC (2.80, 5.61, 1.02) and of ET-AC (9.48, 3.68, 3.99) are smaller than the proposed law's (10.3, 2.46, 1.41) in e_px (and e_φ for ET-SMC): both converge faster from the 5 cm start (ET-SMC's c = 150 1/s joint surface; ET-AC has no integral state)"]
fn claim_iav_case3() {
    assert_claim("iav-case3");
}

#[test]
fn claim_fewer_transmissions_than_et_ab() {
    assert_claim("n-et-ab");
}

#[test]
fn claim_fewer_transmissions_than_et_auab() {
    assert_claim("n-et-auab");
}

#[test]
fn claim_fewer_transmissions_than_et_smc() {
    assert_claim("n-et-smc");
}

#[test]
#[ignore = "reconstruction disagrees at default thresholds: N = 138 (proposed, IAV_Σ 14.1) vs 70 (ET-AC, IAV_Σ 17.1); at matched accuracy it holds (n-matched-et-ac)"]
fn claim_fewer_transmissions_than_et_ac() {
    assert_claim("n-et-ac");
}

#[test]
fn claim_fewer_transmissions_at_matched_accuracy() {
    for id in [
        "n-matched-et-ab",
        "n-matched-et-auab",
        "n-matched-et-smc",
        "n-matched-et-ac",
    ] {
        assert_claim(id);
    }
}

#[test]
fn claim_et_smc_chatters() {
    assert_claim("smc-chatter");
}

#[test]
fn claim_et_smc_error_does_not_vanish() {
    assert_claim("smc-error");
}

#[test]
fn claim_stable_at_drop_04() {
    assert_claim("drop40-stable");
}

#[test]
#[ignore = "reconstruction disagrees: stable (20/20 seeds within 5 mm / 5 mrad) up to p = 0.6; first unstable seeds at p = 0.7 (2/20, Wilson [0.028, 0.30]); 0.8: 14/20; 0.9: 20/20"]
fn claim_unstable_above_drop_04() {
    assert_claim("drop-unstable-above-0.4");
}

#[test]
fn claim_remark4_xi_trend() {
    assert_claim("remark4");
}

// The targets of the default law.

#[test]
fn default_law_meets_its_targets() {
    assert_claim("targets");
}

#[test]
fn adaptation_matters() {
    assert_claim("adaptation-matters");
}

#[test]
fn estimates_converge_in_the_identifiable_directions() {
    assert_claim("identified");
}

#[test]
fn margins_delay_and_wlan_with_networked_sensors() {
    for id in ["delay10", "wlan-sensors", "delay-margin"] {
        assert_claim(id);
    }
}
