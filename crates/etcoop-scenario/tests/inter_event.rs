//! `metrics.inter_event` against the trace: for every built-in (and a continuous-evaluation
//! run), the histogram, the minimum, mean and maximum in `summary.json` equal what a reader
//! computes from `trace.csv` alone: the rows with `sent > 0`, their sample indices
//! `k = round(t / dt)`, and the gaps between consecutive ones as whole numbers of samples.
use serde_json::Value;
use std::collections::BTreeMap;

/// `(t, sent)` of every row of a CSV trace, parsed from its text.
fn events_from_csv(csv: &str) -> Vec<(f64, f64)> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|c| *c == name)
            .unwrap_or_else(|| panic!("column {name}"))
    };
    let (ct, cs) = (col("t"), col("sent"));
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (
                v[ct].parse::<f64>().expect("t"),
                v[cs].parse::<f64>().expect("sent"),
            )
        })
        .collect()
}

/// Check one run's `metrics.inter_event` against its trace; returns the gap counts.
fn check(label: &str, sets: &[String]) -> BTreeMap<u64, u64> {
    let c = etcoop_scenario::load(label, sets).expect("scenario loads");
    let dt = c.run.sample_time;
    let (out, _) = c.run().expect("run starts");
    let mut csv = Vec::new();
    out.trace.write_csv(&mut csv).expect("in-memory CSV");
    let rows = events_from_csv(std::str::from_utf8(&csv).expect("UTF-8"));
    let summary: Value = serde_json::from_str(&out.summary.to_json()).expect("summary JSON");
    let ie = &summary["metrics"]["inter_event"];
    // Sample indices of the rows with a transmission, and the gaps in samples.
    let ks: Vec<u64> = rows
        .iter()
        .filter(|(_, s)| *s > 0.0)
        .map(|(t, _)| {
            let k = (t / dt).round();
            assert!(
                (t / dt - k).abs() < 1e-9,
                "{label}: row t = {t} off the grid"
            );
            k as u64
        })
        .collect();
    let gaps: Vec<u64> = ks.windows(2).map(|w| w[1] - w[0]).collect();
    let mut counts = BTreeMap::new();
    for g in &gaps {
        *counts.entry(*g).or_insert(0u64) += 1;
    }
    let num = |v: &Value| v.as_f64().unwrap_or_else(|| panic!("{label}: number {v}"));
    let hist: Vec<u64> = ie["hist_counts"]
        .as_array()
        .expect("hist_counts")
        .iter()
        .map(|v| v.as_u64().expect("count"))
        .collect();
    let edges: Vec<f64> = ie["hist_edges_s"]
        .as_array()
        .expect("hist_edges_s")
        .iter()
        .map(num)
        .collect();
    if gaps.is_empty() {
        assert!(hist.is_empty(), "{label}: a histogram without gaps");
        return counts;
    }
    assert_eq!(edges.len(), hist.len() + 1, "{label}: edges and bins");
    // Each bin holds the gaps whose time g·dt lies between its edges (no gap on an edge).
    let mut want = vec![0u64; hist.len()];
    for (&g, &n) in &counts {
        let x = g as f64 * dt;
        let b = edges
            .windows(2)
            .position(|e| e[0] < x && x < e[1])
            .unwrap_or_else(|| panic!("{label}: gap of {g} samples in no bin of {edges:?}"));
        for e in &edges {
            assert!(
                (x - e).abs() > 0.25 * dt,
                "{label}: edge {e} within a quarter sample of the gap {x}"
            );
        }
        want[b] += n;
    }
    assert_eq!(hist, want, "{label}: histogram vs the gaps of trace.csv");
    let (gmin, gmax) = (gaps.iter().min().unwrap(), gaps.iter().max().unwrap());
    let mean = gaps.iter().sum::<u64>() as f64 / gaps.len() as f64;
    assert_eq!(num(&ie["min_s"]), *gmin as f64 * dt, "{label}: min_s");
    assert_eq!(num(&ie["max_s"]), *gmax as f64 * dt, "{label}: max_s");
    assert!(
        (num(&ie["mean_s"]) - mean * dt).abs() <= 1e-12,
        "{label}: mean_s {} vs {}",
        ie["mean_s"],
        mean * dt
    );
    // The loop's own minimum (periodic evaluation: the same whole number of samples).
    let comm_min = num(&summary["communication"]["min_inter_event_s"]);
    if c.run.continuous {
        assert!(comm_min > 0.0 && comm_min <= *gmin as f64 * dt + 1e-12);
    } else if c.run.kernels.is_none() {
        assert_eq!(comm_min, *gmin as f64 * dt, "{label}: min_inter_event_s");
    }
    counts
}

#[test]
fn the_histogram_counts_the_gaps_of_every_builtin_trace() {
    let names = etcoop_scenario::builtins::names();
    let half = names.len() / 2;
    let (a, b) = names.split_at(half);
    let run = |ns: &[&str]| {
        ns.iter()
            .map(|n| (n.to_string(), check(n, &[])))
            .collect::<Vec<_>>()
    };
    let (ra, rb) = std::thread::scope(|s| {
        let ha = s.spawn(|| run(a));
        let rb = run(b);
        (ha.join().expect("runs"), rb)
    });
    let all: BTreeMap<String, BTreeMap<u64, u64>> = ra.into_iter().chain(rb).collect();
    // The paper's proposed run: the gaps of 1 … 8 samples as they are in its trace.
    let paper: Vec<u64> = (1..=8)
        .map(|g| all["paper"].get(&g).copied().unwrap_or(0))
        .collect();
    assert_eq!(paper, [2, 10, 23, 34, 41, 13, 3, 8]);
}

#[test]
fn continuous_evaluation_bins_the_row_gaps() {
    let counts = check(
        "paper",
        &[
            "trigger_evaluation=\"continuous\"".to_string(),
            "duration=2.0".to_string(),
        ],
    );
    assert!(!counts.is_empty());
}
