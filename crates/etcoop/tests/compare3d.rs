//! `etcoop compare paper-3d` (docs/compare.md): a reduced study (`--set duration=2.5`, every run
//! of the full one on both engines, 0.5 s after the window) writes its files, and its claim rows
//! are computed from the runs.
use serde_json::Value;
use std::process::Command;

#[test]
fn compare_paper_3d_reduced_writes_its_outputs_and_claims() {
    let d = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("etcoop-compare3d-test");
    let _ = std::fs::remove_dir_all(&d);
    let o = Command::new(env!("CARGO_BIN_EXE_etcoop"))
        .args(["compare", "paper-3d", "--set", "duration=2.5", "--out"])
        .arg(&d)
        .output()
        .expect("run etcoop");
    assert!(
        o.status.success(),
        "compare paper-3d failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    for f in [
        "comparison.md",
        "comparison.json",
        "timing.json",
        "scene.png",
        "scene_rapier.png",
        "path.png",
        "path.svg",
        "errors.png",
        "adaptation.png",
        "inter_event.png",
        "events.png",
        "transmissions.png",
        "bandwidth.png",
        "internal_wrench.png",
        "runs/proposed/trace.csv",
        "runs/rapier/summary.json",
        "runs/dt0.01/summary.json",
    ] {
        assert!(d.join(f).exists(), "{f} missing");
    }
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("comparison.json")).unwrap()).unwrap();
    assert_eq!(v["study"], "paper-3d");
    let runs = v["runs"].as_array().unwrap();
    for r in runs {
        assert_eq!(r["status"], "ok", "{}: {}", r["name"], r["message"]);
    }
    let run = |n: &str| runs.iter().find(|r| r["name"] == n).unwrap();
    // 2.5 s at 0.05 s: TT sends every sample, the 0.01 s run has five times the samples.
    assert_eq!(run("tt")["metrics"]["transmissions"], 50);
    assert_eq!(run("proposed")["metrics"]["transmissions_tt"], 50);
    assert_eq!(run("dt0.01")["metrics"]["transmissions_tt"], 250);
    // Every claim row is decided from the runs, and its "measured" text carries the numbers
    // the verdict came from (the claim's own bound beside the measured value).
    let claims = v["claims"].as_array().unwrap();
    assert!(claims.len() >= 10);
    let spatial = v["spatial"].as_array().unwrap();
    for c in claims {
        let verdict = c["verdict"].as_str().unwrap();
        assert!(
            verdict == "holds" || verdict == "does not hold",
            "{}: {verdict}",
            c["id"]
        );
        let m = c["measured"].as_str().unwrap();
        assert!(
            m.contains('≤') || m.contains('≥'),
            "the bound is shown beside the value: {c}"
        );
    }
    // The saving claim is the run's own saving against 80 %.
    let saving = run("proposed")["metrics"]["bandwidth_saving"]
        .as_f64()
        .unwrap();
    let claim = claims.iter().find(|c| c["id"] == "saving").unwrap();
    assert_eq!(
        claim["verdict"],
        if saving >= 0.8 {
            "holds"
        } else {
            "does not hold"
        }
    );
    // The 3-D quantities: the roll error and the whole internal wrench, for every run.
    assert_eq!(spatial.len(), runs.len());
    for s in spatial {
        let e = s["max_error_after_window"].as_array().unwrap();
        assert_eq!(e.len(), 4);
        assert!(e.iter().all(|x| x.as_f64().unwrap().is_finite()));
        assert!(s["internal_force_rms_after_window"].as_f64().unwrap() >= 0.0);
    }
    let md = std::fs::read_to_string(d.join("comparison.md")).unwrap();
    assert!(md.contains("## The paper's figures beside ours") && md.contains("0.210 s"));
    let _ = std::fs::remove_dir_all(&d);
}
