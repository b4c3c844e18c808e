//! The study driver on a small study of real runs: validation before anything runs, results in
//! definition order whatever the schedule, claims from the runs, and byte-identical outputs for
//! identical inputs.
use etcoop_study::claim::{
    evaluate_all, Check, Claim, Cond, Quantity, Source, DOES_NOT_HOLD, HOLDS, TRANSMISSIONS,
};
use etcoop_study::run::{Keep, RunDef, RunResult};
use etcoop_study::table::{claims_table, run_table, status, Column};
use etcoop_study::{run_study, validate, Study, StudyError, StudyOutput};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Two short runs of `paper` (ET and TT) and a claim on each.
struct Small {
    runs: Vec<RunDef>,
}

#[derive(Serialize)]
struct Out {
    runs: Vec<RunResult>,
    claims: Vec<Claim>,
}

const N: Quantity = TRANSMISSIONS;

const COLS: [Column; 3] = [
    Column {
        header: "run",
        cell: |r| r.label.clone(),
    },
    Column {
        header: "N",
        cell: |r| {
            r.metrics
                .as_ref()
                .map(|m| m.transmissions.to_string())
                .unwrap_or_default()
        },
    },
    Column {
        header: "status",
        cell: status,
    },
];

impl StudyOutput for Out {
    fn main_runs(&self) -> &[RunResult] {
        &self.runs
    }
    fn claims(&self) -> &[Claim] {
        &self.claims
    }
}

impl Study for Small {
    type Output = Out;
    fn name(&self) -> &'static str {
        "small"
    }
    fn runs(&self) -> Vec<RunDef> {
        self.runs.clone()
    }
    fn assemble(&self, _: &str, _: &[String], runs: Vec<RunResult>) -> Out {
        let checks = [
            // TT sends at every sample: N = 100 for 1 s at 0.01 s.
            Check::all(
                "tt",
                Source::Target,
                "TT sends 100",
                vec![Cond::at_least("tt", N, 100.0)],
            ),
            // The ET run sends fewer than TT: ratio TT / ET ≥ 1.
            Check::all(
                "fewer",
                Source::Target,
                "ET sends fewer",
                vec![Cond::ratio_at_least("tt", "et", N, 1.0)],
            ),
            // And not fewer than one: a claim that must fail.
            Check::all(
                "none",
                Source::Target,
                "ET sends none",
                vec![Cond::at_most("et", N, 0.0)],
            ),
        ];
        let claims = evaluate_all(&checks, &(), &runs);
        Out { runs, claims }
    }
    fn written<'a>(&self, o: &'a Out) -> Vec<(&'a RunResult, PathBuf)> {
        o.runs.iter().map(|r| (r, PathBuf::from(&r.name))).collect()
    }
    fn markdown(&self, o: &Out) -> String {
        let runs: Vec<&RunResult> = o.runs.iter().collect();
        run_table(&runs, &COLS) + &claims_table(&o.claims)
    }
    fn figure_count(&self) -> u64 {
        0
    }
    fn figures(&self, _: &Out, _: &Path, _: &(dyn Fn() + Sync)) -> etcoop_study::Result<()> {
        Ok(())
    }
}

fn small() -> Small {
    Small {
        runs: vec![
            RunDef::new("et", "ET", &[]).keep(Keep::Summary),
            RunDef::new("tt", "TT", &[r#"trigger={kind="tt"}"#]).keep(Keep::Summary),
        ],
    }
}

const SETS: [&str; 1] = ["duration=1.0"];

#[test]
fn a_small_study_is_deterministic_and_its_claims_follow_the_runs() {
    let s = small();
    let sets: Vec<String> = SETS.iter().map(|s| s.to_string()).collect();
    validate(&s, "paper", &sets).expect("valid");
    let ticks = std::sync::atomic::AtomicUsize::new(0);
    let tick = || {
        ticks.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    };
    let a = run_study(&s, "paper", &sets, &tick);
    assert_eq!(ticks.into_inner(), 2, "one tick per run");
    let names: Vec<&str> = a.runs.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, ["et", "tt"], "results in definition order");
    let v: Vec<(&str, &str)> = a
        .claims
        .iter()
        .map(|c| (c.id.as_str(), c.verdict.as_str()))
        .collect();
    assert_eq!(
        v,
        [("tt", HOLDS), ("fewer", HOLDS), ("none", DOES_NOT_HOLD)],
        "{:?}",
        a.claims
    );
    // Identical inputs, identical outputs (the parallel schedule does not show).
    let b = run_study(&s, "paper", &sets, &|| {});
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    assert_eq!(s.markdown(&a), s.markdown(&b));
    assert!(s.markdown(&a).contains("ET sends fewer (`fewer`)"));
}

#[test]
fn a_run_that_does_not_load_is_an_input_error_before_anything_runs() {
    let mut s = small();
    s.runs.push(RunDef::new("bad", "bad", &["gravity=nan"]));
    match validate(&s, "paper", &[]) {
        Err(StudyError::Input { run, .. }) => assert_eq!(run, "bad"),
        other => panic!("expected an input error, got {other:?}"),
    }
    // Not validated (a sweep seed): loading is left to the run, which is then unavailable.
    s.runs.last_mut().unwrap().validate = false;
    validate(&s, "paper", &[]).expect("the unvalidated run is skipped");
}

#[test]
fn the_paper_studies_define_unique_runs() {
    use etcoop_study::paper::PaperStudy;
    use etcoop_study::paper3d::Paper3dStudy;
    for runs in [PaperStudy.runs(), Paper3dStudy.runs()] {
        let mut names: Vec<&str> = runs.iter().map(|r| r.name.as_str()).collect();
        let n = names.len();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), n, "run names are unique");
    }
    // The planar study: its 12 main runs first, each validated; the proposed run keeps Λ̂.
    let p = PaperStudy.runs();
    assert_eq!(p[0].name, "proposed");
    assert_eq!(p[0].keep, Keep::Estimates);
    assert!(p[..12]
        .iter()
        .all(|r| r.validate && r.keep != Keep::Summary));
    assert!(p[12..].iter().all(|r| r.keep == Keep::Summary));
}
