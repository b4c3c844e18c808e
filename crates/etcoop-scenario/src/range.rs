//! Sweep ranges `PATH=START:STOP:STEP` and the size of a sweep (the limits are checked before
//! any grid is built, with overflow-free arithmetic).
use thiserror::Error;

/// Most values of one `--param` range.
pub const MAX_VALUES: usize = 100_000;
/// Most grid points of a sweep (product of the ranges' lengths).
pub const MAX_GRID_POINTS: usize = 100_000;
/// Most seeds per grid point.
pub const MAX_SEEDS: u64 = 100_000;
/// Most runs of a sweep (grid points × seeds).
pub const MAX_RUNS: u64 = 1_000_000;
/// Most worker threads.
pub const MAX_JOBS: usize = 256;

/// A bad range or sweep size; the message names the argument and the limit.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{0}")]
pub struct RangeError(pub String);

/// One `--param path=start:stop:step`.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// Dotted scenario path (as for `--set`).
    pub path: String,
    /// Values, ascending, as `--set` text (decimal, rounded to the inputs' precision).
    pub values: Vec<String>,
}

fn decimals(s: &str) -> Option<usize> {
    let s = s.trim();
    if s.contains(['e', 'E']) {
        return None;
    }
    Some(s.split_once('.').map(|(_, f)| f.len()).unwrap_or(0))
}

/// Parse `path=start:stop:step` (inclusive of `stop` within 1e-9 of a step). The values are
/// strictly increasing after formatting; at most [`MAX_VALUES`].
pub fn parse_param(spec: &str) -> Result<Param, RangeError> {
    let shown = crate::decode::clip(spec);
    let err = |m: String| {
        RangeError(format!(
            "--param {shown}: {m} (expected PATH=START:STOP:STEP, e.g. network.loss_prob=0:0.7:0.1)"
        ))
    };
    let (path, range) = spec
        .split_once('=')
        .ok_or_else(|| err("missing `=`".into()))?;
    let path = path.trim();
    if path.is_empty() {
        return Err(err("empty path".into()));
    }
    if path.len() > 256 || path.chars().any(|c| c.is_control() || c == '=') {
        return Err(err(
            "the path must be a dotted field path of at most 256 bytes".into(),
        ));
    }
    let parts: Vec<&str> = range.split(':').collect();
    if parts.len() != 3 {
        return Err(err(format!(
            "need three `:`-separated numbers, got {}",
            parts.len()
        )));
    }
    if parts.iter().any(|p| p.len() > 64) {
        return Err(err("a number longer than 64 characters".into()));
    }
    let num = |name: &str, s: &str| -> Result<f64, RangeError> {
        let v: f64 = s
            .trim()
            .parse()
            .map_err(|_| err(format!("{name} `{s}` is not a number")))?;
        if !v.is_finite() {
            return Err(err(format!("{name} must be finite, got {s}")));
        }
        Ok(v)
    };
    let (start, stop, step) = (
        num("start", parts[0])?,
        num("stop", parts[1])?,
        num("step", parts[2])?,
    );
    if step <= 0.0 {
        return Err(err(format!("step must be > 0, got {step}")));
    }
    if stop < start {
        return Err(err(format!("stop ({stop}) must be >= start ({start})")));
    }
    // Count in f64 first: (stop - start) / step may overflow or exceed usize.
    let nf = ((stop - start) / step + 1e-9).floor() + 1.0;
    if nf.is_nan() || nf > MAX_VALUES as f64 {
        return Err(err(format!(
            "{nf:.3e} values exceed the limit of {MAX_VALUES} per range"
        )));
    }
    let n = nf as usize;
    let prec = match (decimals(parts[0]), decimals(parts[2])) {
        (Some(a), Some(b)) => Some(a.max(b)),
        _ => None,
    };
    let values: Vec<String> = (0..n)
        .map(|i| {
            let v = start + i as f64 * step;
            match prec {
                Some(p) => format!("{v:.p$}"),
                None => format!("{v:e}"),
            }
        })
        .collect();
    let parsed: Vec<f64> = values
        .iter()
        .map(|v| v.parse().unwrap_or(f64::NAN))
        .collect();
    if let Some(w) = parsed
        .windows(2)
        .position(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
    {
        return Err(err(format!(
            "step {step} is below the resolution of the values: {} and {} coincide",
            values[w],
            values[w + 1]
        )));
    }
    Ok(Param {
        path: path.to_string(),
        values,
    })
}

/// Check the sweep size: grid points (product of the ranges) and runs (× seeds) within the
/// limits, seeds and jobs in range. Returns `(grid points, runs)`.
pub fn sweep_size(params: &[Param], seeds: u64, jobs: usize) -> Result<(usize, usize), RangeError> {
    if params.is_empty() {
        return Err(RangeError(
            "at least one --param PATH=START:STOP:STEP is needed".into(),
        ));
    }
    if seeds == 0 || seeds > MAX_SEEDS {
        return Err(RangeError(format!(
            "--seeds {seeds}: must be in 1..={MAX_SEEDS}"
        )));
    }
    if jobs == 0 || jobs > MAX_JOBS {
        return Err(RangeError(format!(
            "--jobs {jobs}: must be in 1..={MAX_JOBS}"
        )));
    }
    let mut points: usize = 1;
    for p in params {
        points = points
            .checked_mul(p.values.len())
            .filter(|&n| n <= MAX_GRID_POINTS)
            .ok_or_else(|| {
                let sizes: Vec<String> =
                    params.iter().map(|p| p.values.len().to_string()).collect();
                RangeError(format!(
                    "the grid of {} points exceeds the limit of {MAX_GRID_POINTS} grid points",
                    sizes.join(" x ")
                ))
            })?;
    }
    let runs = points as u64 * seeds;
    if runs > MAX_RUNS {
        return Err(RangeError(format!(
            "{points} grid points x {seeds} seeds = {runs} runs exceed the limit of {MAX_RUNS} runs"
        )));
    }
    Ok((points, runs as usize))
}
