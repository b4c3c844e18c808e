//! # etcoop-sweep
//!
//! A sweep is a Cartesian grid of scenario field values × seeds. This crate holds what every
//! front end of a sweep shares: the [`Plan`] (the base scenario tree, the swept [`Axis`]es, the
//! seeds), the order of the runs, one run ([`Plan::run`] → a [`Record`]), the parallel runner
//! ([`Plan::run_range`], rayon), and the flattening of a summary into named numbers
//! ([`flatten`]) and the contents of `sweep.csv`/`sweep.json` made from the records
//! ([`files`]). `etcoop sweep` writes those files; the Python package returns the records as
//! dicts, locally or from the workers of a Dask or Ray cluster, which each run a range of
//! indices of the same plan.
//!
//! ## Order
//! Run `i = g · seeds + (s − 1)` for grid point `g` (row-major over the axes, the last one
//! fastest) and seed `s = 1..=seeds`. A run is a pure function of the plan and `i`, so records
//! are identical whatever the number of threads, processes or machines that ran them.
//!
//! ## One run
//! The base tree, then each axis value at its path, then `seed = s`, is validated like
//! `etcoop run` (same field-path errors) and run to the end. Its record keeps the summary
//! without the wall-clock time.
#![warn(missing_docs)]

pub mod files;

use etcoop_scenario::range::{RangeError, MAX_GRID_POINTS, MAX_RUNS, MAX_SEEDS, MAX_VALUES};
use etcoop_scenario::{Compiled, ScenarioError};
use etcoop_sim::summary::Summary;
use rayon::prelude::*;
use serde_json::Value;
use std::sync::atomic::{AtomicBool, Ordering};
use thiserror::Error;

/// Name of the extra column of [`flatten`]: the Euclidean norm of the max (e_px, e_pz, e_φ)
/// after the transient window (the default metric of `etcoop sweep`'s figure).
pub const DEFAULT_METRIC: &str = "metrics.max_error_after_window.norm";

/// Why a sweep cannot start.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SweepError {
    /// A bad size (no values, too many runs, seeds out of range).
    #[error(transparent)]
    Range(#[from] RangeError),
    /// The base scenario does not load.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// One grid point does not validate.
    #[error("sweep grid point {point}")]
    GridPoint {
        /// `path=value, …` of the point.
        point: String,
        /// What is wrong there.
        #[source]
        source: ScenarioError,
    },
}

impl SweepError {
    /// The scenario error inside, if any (for front ends that report the field).
    pub fn scenario_error(&self) -> Option<&ScenarioError> {
        match self {
            SweepError::Range(_) => None,
            SweepError::Scenario(e) | SweepError::GridPoint { source: e, .. } => Some(e),
        }
    }
}

/// One swept field: its dotted path (as for `--set`) and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// Dotted scenario path, e.g. `network.loss_prob`, `arms.0.links.1.mass`.
    pub path: String,
    /// The values, in sweep order.
    pub values: Vec<toml::Value>,
    /// How each value is shown in errors (and by the CLI in `sweep.csv`).
    pub labels: Vec<String>,
}

impl Axis {
    /// An axis of these values (labels: their TOML text).
    pub fn new(path: impl Into<String>, values: Vec<toml::Value>) -> Self {
        let labels = values.iter().map(|v| v.to_string()).collect();
        Axis {
            path: path.into(),
            values,
            labels,
        }
    }

    /// The axis of a `--param PATH=START:STOP:STEP`: each value is parsed as a `--set` value,
    /// and labelled by its text.
    pub fn from_param(p: &etcoop_scenario::range::Param) -> Self {
        Axis {
            path: p.path.clone(),
            values: p
                .values
                .iter()
                .map(|v| etcoop_scenario::overrides::parse_value(v))
                .collect(),
            labels: p.values.clone(),
        }
    }
}

/// A sweep: base scenario tree, axes, seeds.
#[derive(Clone, Debug)]
pub struct Plan {
    origin: String,
    base: toml::Value,
    axes: Vec<Axis>,
    seeds: u64,
    points: usize,
}

/// The outcome of one run.
#[derive(Clone, Debug)]
pub struct Record {
    /// Run index `i` (see the crate doc).
    pub index: usize,
    /// Grid point `g`.
    pub point: usize,
    /// Seed `s` (1-based).
    pub seed: u64,
    /// The run's summary (communication, metrics, network), without `wall_time_s`; `None`
    /// when the run could not start.
    pub summary: Option<Summary>,
    /// Why the run could not start (bad configuration at this point, unreachable start).
    pub error: Option<String>,
}

impl Record {
    /// The run stopped early or never started.
    pub fn diverged(&self) -> bool {
        self.summary.as_ref().map(|s| s.diverged).unwrap_or(true)
    }

    /// Time of the divergence, s.
    pub fn diverged_at(&self) -> Option<f64> {
        self.summary.as_ref().and_then(|s| s.diverged_at_s)
    }
}

impl Plan {
    /// A plan over the tree `base` (a scenario after its fixed overrides; `origin` names it in
    /// errors). Checks the sizes only; [`Plan::validate`] checks every grid point.
    pub fn new(
        origin: impl Into<String>,
        base: toml::Value,
        axes: Vec<Axis>,
        seeds: u64,
    ) -> Result<Self, SweepError> {
        if seeds == 0 || seeds > MAX_SEEDS {
            return Err(RangeError(format!("seeds {seeds}: must be in 1..={MAX_SEEDS}")).into());
        }
        let mut points: usize = 1;
        for a in &axes {
            if a.values.is_empty() || a.values.len() > MAX_VALUES {
                return Err(RangeError(format!(
                    "`{}`: {} values, must be in 1..={MAX_VALUES}",
                    a.path,
                    a.values.len()
                ))
                .into());
            }
            if a.labels.len() != a.values.len() {
                return Err(RangeError(format!("`{}`: one label per value", a.path)).into());
            }
            points = points
                .checked_mul(a.values.len())
                .filter(|&n| n <= MAX_GRID_POINTS)
                .ok_or_else(|| {
                    RangeError(format!(
                        "the grid exceeds the limit of {MAX_GRID_POINTS} grid points"
                    ))
                })?;
        }
        let runs = points as u64 * seeds;
        if runs > MAX_RUNS {
            return Err(RangeError(format!(
                "{points} grid points x {seeds} seeds = {runs} runs exceed the limit of {MAX_RUNS} runs"
            ))
            .into());
        }
        Ok(Plan {
            origin: origin.into(),
            base,
            axes,
            seeds,
            points,
        })
    }

    /// A plan over a built-in or a file with `key=value` overrides (the CLI's arguments).
    pub fn from_source(
        name_or_path: &str,
        sets: &[String],
        axes: Vec<Axis>,
        seeds: u64,
    ) -> Result<Self, SweepError> {
        let (origin, base) = etcoop_scenario::tree(name_or_path, sets)?;
        Plan::new(origin, base, axes, seeds)
    }

    /// The swept axes.
    pub fn axes(&self) -> &[Axis] {
        &self.axes
    }

    /// Seeds per grid point.
    pub fn seeds(&self) -> u64 {
        self.seeds
    }

    /// Number of grid points.
    pub fn points(&self) -> usize {
        self.points
    }

    /// Number of runs (grid points × seeds).
    pub fn runs(&self) -> usize {
        self.points * self.seeds as usize
    }

    /// The base tree.
    pub fn base(&self) -> &toml::Value {
        &self.base
    }

    /// Where the base came from (for errors).
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// Grid point and seed of run `i`.
    pub fn point_seed(&self, i: usize) -> (usize, u64) {
        let s = self.seeds as usize;
        (i / s, (i % s) as u64 + 1)
    }

    /// Value index per axis of grid point `g` (row-major, last axis fastest).
    pub fn coordinates(&self, g: usize) -> Vec<usize> {
        let mut c = vec![0; self.axes.len()];
        let mut r = g;
        for (k, a) in self.axes.iter().enumerate().rev() {
            c[k] = r % a.values.len();
            r /= a.values.len();
        }
        c
    }

    /// `path=label, …` of grid point `g`.
    pub fn label(&self, g: usize) -> String {
        self.axes
            .iter()
            .zip(self.coordinates(g))
            .map(|(a, i)| format!("{}={}", a.path, a.labels[i]))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The tree of grid point `g` with `seed` (if given) set.
    pub fn tree(&self, g: usize, seed: Option<u64>) -> Result<toml::Value, ScenarioError> {
        let mut v = self.base.clone();
        for (a, i) in self.axes.iter().zip(self.coordinates(g)) {
            etcoop_scenario::overrides::apply_value(&mut v, &a.path, a.values[i].clone()).map_err(
                |m| etcoop_scenario::override_error(&format!("{}={}", a.path, a.labels[i]), &m),
            )?;
        }
        if let Some(s) = seed {
            let seed = toml::Value::Integer(s as i64);
            etcoop_scenario::overrides::apply_value(&mut v, "seed", seed)
                .map_err(|m| etcoop_scenario::override_error(&format!("seed={s}"), &m))?;
        }
        Ok(v)
    }

    /// Validate every grid point (before any run starts); the first bad one is the error.
    pub fn validate(&self) -> Result<(), SweepError> {
        for g in 0..self.points {
            self.tree(g, None)
                .and_then(|v| etcoop_scenario::load_value(&self.origin, v))
                .map_err(|source| SweepError::GridPoint {
                    point: self.label(g),
                    source,
                })?;
        }
        Ok(())
    }

    /// The compiled scenario of run `i`.
    pub fn compiled(&self, i: usize) -> Result<Compiled, ScenarioError> {
        let (g, s) = self.point_seed(i);
        etcoop_scenario::load_value(&self.origin, self.tree(g, Some(s))?)
    }

    /// Run `i` to the end.
    pub fn run(&self, i: usize) -> Record {
        let (point, seed) = self.point_seed(i);
        let outcome = self
            .compiled(i)
            .map_err(|e| e.to_string())
            .and_then(|c| c.run().map_err(|e| e.to_string()));
        let (summary, error) = match outcome {
            Ok((out, _)) => (Some(out.summary), None),
            Err(e) => (None, Some(e)),
        };
        Record {
            index: i,
            point,
            seed,
            summary,
            error,
        }
    }

    /// Run the indices `range` on `jobs` threads (0: rayon's global pool) and return the
    /// records in index order. Once `stop` is set no new run starts (the finished ones are
    /// returned); `done` is called after each run.
    pub fn run_range(
        &self,
        range: std::ops::Range<usize>,
        jobs: usize,
        stop: &AtomicBool,
        done: &(dyn Fn(&Record) + Sync),
    ) -> Result<Vec<Record>, rayon::ThreadPoolBuildError> {
        let end = range.end.min(self.runs());
        let range = range.start.min(end)..end;
        let work = || -> Vec<Record> {
            range
                .into_par_iter()
                .filter_map(|i| {
                    if stop.load(Ordering::SeqCst) {
                        return None;
                    }
                    let r = self.run(i);
                    done(&r);
                    Some(r)
                })
                .collect()
        };
        let mut out = if jobs == 0 {
            work()
        } else {
            rayon::ThreadPoolBuilder::new()
                .num_threads(jobs)
                .build()?
                .install(work)
        };
        out.sort_by_key(|r| r.index);
        Ok(out)
    }
}

/// Summary fields left out of [`flatten`]: per-frame lists and histograms, the outcome (a
/// sweep has its own columns for it) and the wall time.
const SKIP: &[&str] = &[
    "delays",
    "hist_edges_s",
    "hist_counts",
    "diverged",
    "diverged_at_s",
    "wall_time_s",
];

fn flatten_into(prefix: &str, v: &Value, out: &mut Vec<(String, f64)>) {
    let key = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        Value::Object(o) => {
            for (k, x) in o {
                if !SKIP.contains(&k.as_str()) {
                    flatten_into(&key(k), x, out);
                }
            }
        }
        Value::Array(a) if a.len() <= 8 && a.iter().all(Value::is_number) => {
            for (i, x) in a.iter().enumerate() {
                flatten_into(&key(&i.to_string()), x, out);
            }
        }
        Value::Number(n) => {
            if let Some(f) = n.as_f64() {
                out.push((prefix.to_string(), f));
            }
        }
        _ => {}
    }
}

/// The numbers of a summary as `(dotted name, value)` in field order (`samples`,
/// `communication.transmissions`, `metrics.iav_error.0`, …; short numeric arrays by index,
/// lists and histograms left out), then [`DEFAULT_METRIC`] when there are metrics.
pub fn flatten(s: &Summary) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    let v = serde_json::to_value(s).unwrap_or(Value::Null);
    flatten_into("", &v, &mut out);
    if let Some(m) = &s.metrics {
        let e = m.max_error_after_window;
        out.push((
            DEFAULT_METRIC.to_string(),
            (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt(),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(axes: Vec<Axis>, seeds: u64) -> Plan {
        let base: toml::Value = toml::from_str("seed = 1").unwrap();
        Plan::new("test", base, axes, seeds).unwrap()
    }

    fn floats(path: &str, xs: &[f64]) -> Axis {
        Axis::new(path, xs.iter().map(|&x| toml::Value::Float(x)).collect())
    }

    #[test]
    fn order_is_row_major_last_axis_fastest_then_seed() {
        let p = plan(
            vec![floats("a", &[1.0, 2.0]), floats("b", &[3.0, 4.0, 5.0])],
            2,
        );
        assert_eq!((p.points(), p.runs()), (6, 12));
        assert_eq!(p.point_seed(0), (0, 1));
        assert_eq!(p.point_seed(1), (0, 2));
        assert_eq!(p.point_seed(7), (3, 2));
        assert_eq!(p.coordinates(3), vec![1, 0]);
        assert_eq!(p.coordinates(5), vec![1, 2]);
        assert_eq!(p.label(4), "a=2.0, b=4.0");
        let t = p.tree(4, Some(2)).unwrap();
        assert_eq!(t["a"].as_float(), Some(2.0));
        assert_eq!(t["b"].as_float(), Some(4.0));
        assert_eq!(t["seed"].as_integer(), Some(2));
    }

    #[test]
    fn sizes_are_checked() {
        let base = toml::Value::Table(Default::default());
        assert!(Plan::new("t", base.clone(), vec![], 0).is_err());
        assert!(Plan::new("t", base.clone(), vec![floats("a", &[])], 1).is_err());
        assert!(Plan::new("t", base.clone(), vec![], 1).unwrap().runs() == 1);
        let big = floats("a", &vec![0.0; 1000]);
        let e = Plan::new("t", base, vec![big.clone(), big], 1).unwrap_err();
        assert!(e.to_string().contains("grid points"), "{e}");
    }
}
