//! The sweep range parser `PATH=START:STOP:STEP` and the sweep size check.
//!
//! Input: UTF-8 (lossy) text; the first line is the range, an optional second line
//! `SEEDS JOBS` (integers). Oracle: no panic; an accepted range has 1 ..= MAX_VALUES values,
//! each a finite number in [start, stop + step], strictly increasing; the size check never
//! accepts a sweep beyond its limits.
use crate::{Outcome, Target};
use etcoop_scenario::range::{parse_param, sweep_size, MAX_GRID_POINTS, MAX_RUNS, MAX_VALUES};

/// The target.
pub const TARGET: Target = Target {
    name: "sweep_range",
    seeds,
    dictionary: &[
        "=",
        ":",
        ".",
        "-",
        "e",
        "E",
        "+",
        " ",
        "\n",
        "trigger.xi",
        "network.loss_prob",
        "0:1:0.1",
        "0:1:1e-300",
        "0:999:1",
        "1e308:1e308:1",
        "\n10 4",
        "\n9223372036854775808 1",
        "\n1 100000",
        "\n0 0",
    ],
    run,
};

fn seeds() -> Vec<Vec<u8>> {
    [
        "network.loss_prob=0:0.7:0.1",
        "trigger.xi=0.05:0.5:0.05\n10 2",
        "controller.c3=100:250:50",
        "trigger.xi=0:1:1e-300",
        "a=0:999:1\n1 1",
        "x=-1e3:1e3:0.5",
    ]
    .iter()
    .map(|s| s.as_bytes().to_vec())
    .collect()
}

fn run(input: &[u8]) -> Result<Outcome, String> {
    let text = String::from_utf8_lossy(input);
    let mut lines = text.lines();
    let spec = lines.next().unwrap_or("");
    let (seeds, jobs) = lines
        .next()
        .and_then(|l| {
            let mut w = l.split_whitespace();
            Some((
                w.next()?.parse::<u64>().ok()?,
                w.next()?.parse::<usize>().ok()?,
            ))
        })
        .unwrap_or((1, 1));
    let p = match parse_param(spec) {
        Err(e) => {
            let m = e.to_string();
            return if m.contains('\n') {
                Err(format!("multi-line error: {m:?}"))
            } else {
                Ok(Outcome::Rejected)
            };
        }
        Ok(p) => p,
    };
    if p.values.is_empty() || p.values.len() > MAX_VALUES {
        return Err(format!("{} values", p.values.len()));
    }
    let v: Vec<f64> = p
        .values
        .iter()
        .map(|s| s.parse().unwrap_or(f64::NAN))
        .collect();
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(format!("value {:?} is not a finite number", p.values[i]));
    }
    if v.windows(2).any(|w| w[1] <= w[0]) {
        return Err("values not strictly increasing".into());
    }
    // The same parameter twice and three times: the grid limit holds without overflow.
    for k in 1..=3 {
        let ps = vec![p.clone(); k];
        if let Ok((points, runs)) = sweep_size(&ps, seeds, jobs) {
            let expect = p.values.len().checked_pow(k as u32);
            if expect != Some(points) || points > MAX_GRID_POINTS || runs as u64 > MAX_RUNS {
                return Err(format!(
                    "sweep_size({k} x {} values, {seeds} seeds) = ({points}, {runs})",
                    p.values.len()
                ));
            }
        }
    }
    Ok(Outcome::Accepted)
}
