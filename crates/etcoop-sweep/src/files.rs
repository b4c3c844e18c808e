//! The files of `etcoop sweep`, as text and values: `sweep.csv` (one row per finished run, in
//! index order), `sweep.json` (the plan and the aggregates per grid point: mean and sample
//! standard deviation over the finished, non-diverged runs) and the points of `sweep.png` (the
//! figure's metric against the first swept parameter). Nothing here writes a file or reads a
//! clock, so the same records give the same bytes.
use crate::Record;
use etcoop_scenario::range::Param;
use serde_json::{json, Map, Value};
use std::collections::{BTreeMap, HashSet};
use std::fmt::Write as _;

/// What the sweep was (the header of `sweep.json`).
#[derive(Clone, Copy, Debug)]
pub struct Meta<'a> {
    /// Scenario name or file.
    pub scenario: &'a str,
    /// Fixed `--set` overrides.
    pub sets: &'a [String],
    /// Swept parameters.
    pub params: &'a [Param],
    /// Seeds per grid point.
    pub seeds: u64,
    /// Runs of the whole plan.
    pub runs_total: usize,
    /// Whether the sweep was interrupted before every run finished.
    pub interrupted: bool,
    /// The figure's metric (a column of `sweep.csv`, or `fraction_diverged`).
    pub metric: &'a str,
}

/// The sweep's outputs.
#[derive(Clone, Debug, PartialEq)]
pub struct Files {
    /// `sweep.csv`.
    pub csv: String,
    /// `sweep.json`.
    pub json: Value,
    /// The figure's points: (first parameter, mean, std) of the metric at the grid points whose
    /// other parameters are at their first value.
    pub figure: Vec<(f64, f64, f64)>,
    /// Whether the metric names a column of `sweep.csv` (or `fraction_diverged`, or is empty,
    /// or nothing finished).
    pub metric_known: bool,
}

/// One finished run: `diverged`, `diverged_at_s`, flattened numeric metrics, error text.
struct Row {
    index: usize,
    diverged: bool,
    diverged_at: Option<f64>,
    metrics: Vec<(String, f64)>,
    error: Option<String>,
}

impl Row {
    fn of(r: &Record) -> Self {
        Row {
            index: r.index,
            diverged: r.diverged(),
            diverged_at: r.diverged_at(),
            metrics: r.summary.as_ref().map(crate::flatten).unwrap_or_default(),
            error: r.error.clone(),
        }
    }
    fn value(&self, c: &str) -> Option<f64> {
        self.metrics.iter().find(|(k, _)| k == c).map(|(_, v)| *v)
    }
}

fn cell(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:?}"),
        _ => String::new(),
    }
}

fn csv_text(t: &str) -> String {
    if t.contains([',', '"', '\n']) {
        format!("\"{}\"", t.replace('"', "\"\"").replace('\n', " "))
    } else {
        t.to_string()
    }
}

fn mean_std(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 {
        xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, var.sqrt())
}

fn num(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// The files of the finished `records` (sorted by index) of a sweep over `grid` (each grid
/// point's value indices, in plan order).
pub fn files(meta: &Meta, grid: &[Vec<usize>], records: &[Record]) -> Files {
    let rows: Vec<Row> = records.iter().map(Row::of).collect();
    let seeds = meta.seeds.max(1) as usize;
    // Columns: union of metric names in run order (first appearance).
    let mut cols: Vec<String> = Vec::new();
    let mut seen = HashSet::new();
    for r in &rows {
        for (k, _) in &r.metrics {
            if seen.insert(k.clone()) {
                cols.push(k.clone());
            }
        }
    }
    let csv = csv(meta, grid, &rows, &cols, seeds);

    // Aggregates per grid point: metrics over the finished runs that did not diverge.
    let mut points = Vec::new();
    let mut figure: Vec<(f64, f64, f64)> = Vec::new();
    for (gi, g) in grid.iter().enumerate() {
        let runs: Vec<&Row> = rows.iter().filter(|r| r.index / seeds == gi).collect();
        let n_div = runs.iter().filter(|r| r.diverged).count();
        let frac = if runs.is_empty() {
            f64::NAN
        } else {
            n_div as f64 / runs.len() as f64
        };
        let mut stats = BTreeMap::new();
        for c in &cols {
            let xs: Vec<f64> = runs
                .iter()
                .filter(|r| !r.diverged)
                .filter_map(|r| r.value(c))
                .filter(|x| x.is_finite())
                .collect();
            if xs.is_empty() {
                stats.insert(c.clone(), json!({"mean": null, "std": null, "n": 0}));
            } else {
                let (m, s) = mean_std(&xs);
                stats.insert(
                    c.clone(),
                    json!({"mean": num(m), "std": num(s), "n": xs.len()}),
                );
            }
        }
        let mut params = Map::new();
        for (p, &i) in meta.params.iter().zip(g) {
            params.insert(
                p.path.clone(),
                json!(p.values[i].parse::<f64>().unwrap_or(f64::NAN)),
            );
        }
        let (fm, fs) = if meta.metric == "fraction_diverged" {
            let ind: Vec<f64> = runs
                .iter()
                .map(|r| if r.diverged { 1.0 } else { 0.0 })
                .collect();
            if ind.is_empty() {
                (f64::NAN, f64::NAN)
            } else {
                mean_std(&ind)
            }
        } else {
            let m = stats.get(meta.metric);
            let get = |k: &str| {
                m.and_then(|v| v.get(k))
                    .and_then(Value::as_f64)
                    .unwrap_or(f64::NAN)
            };
            (get("mean"), get("std"))
        };
        if let (Some(p0), Some(&i0)) = (meta.params.first(), g.first()) {
            let x = p0.values[i0].parse::<f64>().unwrap_or(f64::NAN);
            // The figure shows the first parameter; with several, only the first value of the
            // others.
            if g[1..].iter().all(|&i| i == 0) {
                figure.push((x, fm, fs));
            }
        }
        points.push(json!({
            "params": params,
            "runs": runs.len(),
            "diverged": n_div,
            "fraction_diverged": num(frac),
            "metrics": stats,
        }));
    }
    let metric_known = meta.metric.is_empty()
        || meta.metric == "fraction_diverged"
        || cols.iter().any(|c| c == meta.metric)
        || rows.is_empty();
    let json = json!({
        "scenario": meta.scenario,
        "sets": meta.sets,
        "params": meta.params.iter().map(|p| json!({"path": p.path, "values": p.values})).collect::<Vec<_>>(),
        "seeds": meta.seeds,
        "runs_total": meta.runs_total,
        "runs_finished": rows.len(),
        "interrupted": meta.interrupted,
        "metric": meta.metric,
        "aggregates": "mean and sample std (n-1) over the finished, non-diverged runs of each grid point",
        "points": points,
    });
    Files {
        csv,
        json,
        figure,
        metric_known,
    }
}

/// `sweep.csv`: run, the parameters, seed, diverged, diverged_at_s, every metric column, and an
/// `error` column when a run could not start.
fn csv(meta: &Meta, grid: &[Vec<usize>], rows: &[Row], cols: &[String], seeds: usize) -> String {
    let any_error = rows.iter().any(|r| r.error.is_some());
    let mut csv = String::from("run");
    // Writing to a String cannot fail.
    for p in meta.params {
        let _ = write!(csv, ",{}", csv_text(&p.path));
    }
    csv.push_str(",seed,diverged,diverged_at_s");
    for c in cols {
        let _ = write!(csv, ",{}", csv_text(c));
    }
    if any_error {
        csv.push_str(",error");
    }
    csv.push('\n');
    for r in rows {
        let i = r.index;
        let _ = write!(csv, "{i}");
        if let Some(g) = grid.get(i / seeds) {
            for (p, &gi) in meta.params.iter().zip(g) {
                let _ = write!(csv, ",{}", p.values[gi]);
            }
        }
        let _ = write!(
            csv,
            ",{},{},{}",
            i % seeds + 1,
            r.diverged,
            cell(r.diverged_at)
        );
        for c in cols {
            let _ = write!(csv, ",{}", cell(r.value(c)));
        }
        if any_error {
            let _ = write!(csv, ",{}", csv_text(r.error.as_deref().unwrap_or("")));
        }
        csv.push('\n');
    }
    csv
}

#[cfg(test)]
mod tests {
    use super::*;

    fn param(path: &str, values: &[&str]) -> Param {
        Param {
            path: path.into(),
            values: values.iter().map(|v| v.to_string()).collect(),
        }
    }

    #[test]
    fn failed_runs_get_an_error_column_and_no_aggregate() {
        let params = [param("sample_time", &["0.01", "0.02"])];
        let meta = Meta {
            scenario: "paper",
            sets: &[],
            params: &params,
            seeds: 2,
            runs_total: 4,
            interrupted: true,
            metric: "fraction_diverged",
        };
        let grid = vec![vec![0], vec![1]];
        let rec = |index: usize, error: &str| Record {
            index,
            point: index / 2,
            seed: index as u64 % 2 + 1,
            summary: None,
            error: Some(error.into()),
        };
        // Runs 0, 1 and 3 finished (never started, with an error); run 2 did not.
        let f = files(&meta, &grid, &[rec(0, "a"), rec(1, "b, c"), rec(3, "d")]);
        assert_eq!(
            f.csv,
            "run,sample_time,seed,diverged,diverged_at_s,error\n0,0.01,1,true,,a\n1,0.01,2,true,,\"b, c\"\n3,0.02,2,true,,d\n"
        );
        assert_eq!(f.json["runs_finished"], 3);
        assert_eq!(f.json["points"][0]["fraction_diverged"], 1.0);
        assert_eq!(f.json["points"][1]["runs"], 1);
        assert_eq!(f.figure, vec![(0.01, 1.0, 0.0), (0.02, 1.0, 0.0)]);
        assert!(f.metric_known);
    }
}
