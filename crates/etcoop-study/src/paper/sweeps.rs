//! The sweeps of the comparison (summaries only): packet drop with many seeds (stability with a
//! binomial confidence interval), constant delay on both links, and the transmission–accuracy
//! trade-off of every event-triggered controller (Pareto fronts, matched-accuracy N).
use super::runs::{
    ac_trigger, delay, iav_sum, iav_sum_after, smc_trigger, RunResult, AC, NET_SENSORS, SMC,
};
use serde::Serialize;

/// "Stable" in the sweeps: finished, and max |e_px|, |e_pz| after the window ≤ this (m) …
pub const STABLE_POS_M: f64 = 5e-3;
/// … and max |e_φ| ≤ this (rad).
pub const STABLE_PHI_RAD: f64 = 5e-3;
/// Drop probabilities of the packet-drop sweep.
pub const DROP_PROBS: [f64; 6] = [0.4, 0.5, 0.6, 0.7, 0.8, 0.9];
/// Seeds per drop probability.
pub const DROP_SEEDS: u64 = 20;
/// One-way delays of the delay sweep (both links), s; 10 ms is the main run `proposed-delay10`.
pub const DELAYS: [f64; 6] = [0.005, 0.01, 0.015, 0.02, 0.025, 0.03];
/// z of the two-sided 95 % Wilson interval.
const WILSON_Z: f64 = 1.959_963_984_540_054;

/// A sweep run to do: its group, its parameter value and overrides.
#[derive(Clone, Debug)]
pub struct Job {
    /// Which sweep and series (`drop`, `delay`, `pareto/<controller>`).
    pub group: String,
    /// Run name (directory under `runs/sweep/`).
    pub name: String,
    /// Parameter value (drop probability, delay, knob).
    pub x: f64,
    /// Knob label (Pareto).
    pub knob: String,
    /// Seed.
    pub seed: u64,
    /// Overrides.
    pub sets: Vec<String>,
}

/// The drop and delay sweeps' jobs.
pub fn network_jobs() -> Vec<Job> {
    let mut jobs = Vec::new();
    for &p in &DROP_PROBS {
        for seed in 1..=DROP_SEEDS {
            jobs.push(Job {
                group: "drop".into(),
                name: format!("p{p:.1}-s{seed}"),
                x: p,
                knob: String::new(),
                seed,
                sets: vec![
                    format!(r#"network={{kind="bernoulli",loss_prob={p}}}"#),
                    format!("seed={seed}"),
                ],
            });
        }
    }
    for &d in DELAYS.iter().filter(|&&d| d != 0.01) {
        jobs.push(Job {
            group: "delay".into(),
            name: format!("delay{:.0}ms", d * 1e3),
            x: d,
            knob: String::new(),
            seed: 1,
            sets: vec![NET_SENSORS.to_string(), delay(d)],
        });
    }
    jobs
}

/// The controllers of the transmission comparison: (front id, label, main run of the default
/// knob, own overrides, knob values (label, x, overrides)).
pub struct FrontDef {
    /// Front id.
    pub id: &'static str,
    /// Display label.
    pub label: &'static str,
    /// The main run at the default knob.
    pub main: &'static str,
    /// What the knob is.
    pub knob: &'static str,
    /// Other knob values: (label, x, overrides beyond the main run's).
    pub points: Vec<(String, f64, Vec<String>)>,
}

/// The fronts: the Lyapunov rule's (ξ, ε) for the proposed law, ET-AB and ET-AUAB; ρ of the
/// state-error rule for ET-SMC; a scale of the switching thresholds for ET-AC.
pub fn front_defs() -> Vec<FrontDef> {
    let lyap = |extra: &[&str], xis: &[f64]| {
        let own: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
        let mut pts: Vec<(String, f64, Vec<String>)> = xis
            .iter()
            .map(|&xi| {
                let mut s = own.clone();
                s.push(format!("trigger.xi={xi}"));
                (format!("ξ={xi}"), xi, s)
            })
            .collect();
        for eps in [1e-3, 1e-2, 3e-2] {
            let mut s = own.clone();
            s.push(format!("trigger.epsilon={eps}"));
            pts.push((format!("ε={eps}"), eps, s));
        }
        pts
    };
    let knob_lyap =
        "Lyapunov rule: ξ ∈ {0.1, 0.5, 0.9} at ε = 3e-3, ε ∈ {1e-3, 3e-3, 1e-2, 3e-2} at ξ = 0.9";
    vec![
        FrontDef {
            id: "proposed",
            label: "proposed",
            main: "proposed",
            knob: "Lyapunov rule: ξ ∈ {0.1, 0.3, 0.5, 0.7, 0.9} at ε = 3e-3, ε ∈ {1e-3, 3e-3, 1e-2, 3e-2} at ξ = 0.9",
            points: lyap(&[], &[0.1, 0.3, 0.5, 0.7]),
        },
        FrontDef {
            id: "et-ab",
            label: "ET-AB",
            main: "et-ab",
            knob: knob_lyap,
            points: lyap(&["controller.kind=ab"], &[0.1, 0.5]),
        },
        FrontDef {
            id: "et-auab",
            label: "ET-AUAB",
            main: "et-auab",
            knob: knob_lyap,
            points: lyap(&["controller.kind=auab"], &[0.1, 0.5]),
        },
        FrontDef {
            id: "et-smc",
            label: "ET-SMC",
            main: "et-smc",
            knob: "state-error rule: ρ ∈ {0.02, 0.05, 0.1, 0.3, 0.6, 0.9} (σ = ρβ/L)",
            points: [0.02, 0.05, 0.3, 0.6, 0.9]
                .iter()
                .map(|&r| {
                    (
                        format!("ρ={r}"),
                        r,
                        vec![SMC.to_string(), smc_trigger(r)],
                    )
                })
                .collect(),
        },
        FrontDef {
            id: "et-ac",
            label: "ET-AC",
            main: "et-ac",
            knob: "switching rule: m1, m2 × {0.25, 0.5, 1, 2, 4, 8}",
            points: [0.25, 0.5, 2.0, 4.0, 8.0]
                .iter()
                .map(|&k| (format!("×{k}"), k, vec![AC.to_string(), ac_trigger(k)]))
                .collect(),
        },
    ]
}

/// The Pareto sweeps' jobs.
pub fn front_jobs(defs: &[FrontDef]) -> Vec<Job> {
    defs.iter()
        .flat_map(|f| {
            f.points
                .iter()
                .enumerate()
                .map(move |(i, (label, x, sets))| Job {
                    group: format!("pareto/{}", f.id),
                    name: format!("pareto-{}-{i}", f.id),
                    x: *x,
                    knob: label.clone(),
                    seed: 1,
                    sets: sets.clone(),
                })
        })
        .collect()
}

/// 95 % Wilson score interval of `k` successes in `n` trials.
pub fn wilson(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let (k, n, z) = (k as f64, n as f64, WILSON_Z);
    let p = k / n;
    let d = 1.0 + z * z / n;
    let c = (p + z * z / (2.0 * n)) / d;
    let h = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / d;
    [(c - h).max(0.0), (c + h).min(1.0)]
}

/// One drop probability.
#[derive(Clone, Debug, Serialize)]
pub struct DropPoint {
    /// Packet-drop probability.
    pub loss_prob: f64,
    /// Seeds run.
    pub seeds: Vec<u64>,
    /// Seeds that diverged.
    pub diverged: usize,
    /// Seeds not stable (diverged, or an error beyond the bound after the window).
    pub unstable: usize,
    /// `unstable / seeds`.
    pub unstable_fraction: f64,
    /// 95 % Wilson interval of the unstable fraction.
    pub wilson_95: [f64; 2],
    /// Largest max |e_px|, |e_pz|, |e_φ| after the window over the seeds that finished.
    pub worst_error: Option<[f64; 3]>,
    /// Mean transmissions over all seeds.
    pub transmissions_mean: f64,
    /// Mean lost frames over all seeds.
    pub lost_mean: f64,
}

/// The packet-drop sweep.
#[derive(Clone, Debug, Serialize)]
pub struct DropSweep {
    /// Stability bound on the position errors after the window, m.
    pub bound_pos_m: f64,
    /// On the orientation error, rad.
    pub bound_phi_rad: f64,
    /// Points in ascending probability.
    pub points: Vec<DropPoint>,
    /// Largest swept p such that every seed at every swept p' ≤ p is stable.
    pub stable_up_to: Option<f64>,
    /// Smallest swept p with an unstable seed.
    pub first_unstable: Option<f64>,
}

/// Aggregate the drop jobs.
pub fn drop_sweep(jobs: &[Job], runs: &[RunResult]) -> DropSweep {
    let mut points = Vec::new();
    for &p in &DROP_PROBS {
        let rs: Vec<(&Job, &RunResult)> = jobs
            .iter()
            .zip(runs)
            .filter(|(j, _)| j.group == "drop" && j.x == p)
            .collect();
        let n = rs.len();
        let unstable = rs
            .iter()
            .filter(|(_, r)| !r.within(STABLE_POS_M, STABLE_PHI_RAD))
            .count();
        let ok: Vec<&RunResult> = rs.iter().map(|(_, r)| *r).filter(|r| r.ok()).collect();
        let worst = (!ok.is_empty()).then(|| {
            let mut a = [0.0f64; 3];
            for r in &ok {
                if let Some(m) = &r.metrics {
                    for (x, v) in a.iter_mut().zip(m.max_error_after_window) {
                        *x = x.max(v);
                    }
                }
            }
            a
        });
        let mean = |f: &dyn Fn(&RunResult) -> f64| {
            rs.iter().map(|(_, r)| f(r)).sum::<f64>() / n.max(1) as f64
        };
        points.push(DropPoint {
            loss_prob: p,
            seeds: rs.iter().map(|(j, _)| j.seed).collect(),
            diverged: rs.iter().filter(|(_, r)| !r.ok()).count(),
            unstable,
            unstable_fraction: unstable as f64 / n.max(1) as f64,
            wilson_95: wilson(unstable, n),
            worst_error: worst,
            transmissions_mean: mean(&|r| {
                r.metrics
                    .as_ref()
                    .map(|m| m.transmissions as f64)
                    .unwrap_or(0.0)
            }),
            lost_mean: mean(&|r| {
                r.communication
                    .as_ref()
                    .map(|c| c.lost as f64)
                    .unwrap_or(0.0)
            }),
        });
    }
    let stable_up_to = points
        .iter()
        .take_while(|p| p.unstable == 0)
        .last()
        .map(|p| p.loss_prob);
    let first_unstable = points.iter().find(|p| p.unstable > 0).map(|p| p.loss_prob);
    DropSweep {
        bound_pos_m: STABLE_POS_M,
        bound_phi_rad: STABLE_PHI_RAD,
        points,
        stable_up_to,
        first_unstable,
    }
}

/// One delay.
#[derive(Clone, Debug, Serialize)]
pub struct DelayPoint {
    /// One-way delay on both links, s.
    pub delay_s: f64,
    /// `ok` or `diverged`.
    pub status: String,
    /// When it diverged, s.
    pub diverged_at_s: Option<f64>,
    /// Max |e_px|, |e_pz|, |e_φ| after the window.
    pub max_error: Option<[f64; 3]>,
    /// Within the stability bound.
    pub stable: bool,
    /// Transmissions.
    pub transmissions: Option<u64>,
}

/// The delay sweep (constant one-way delay on the sensor and the control link).
#[derive(Clone, Debug, Serialize)]
pub struct DelaySweep {
    /// Points in ascending delay.
    pub points: Vec<DelayPoint>,
    /// Largest swept delay such that every swept delay up to it is stable.
    pub stable_up_to_s: Option<f64>,
}

/// Aggregate the delay jobs (the 10 ms point is the main run `delay10`).
pub fn delay_sweep(jobs: &[Job], runs: &[RunResult], delay10: Option<&RunResult>) -> DelaySweep {
    let mut points = Vec::new();
    for &d in &DELAYS {
        let r = if d == 0.01 {
            delay10
        } else {
            jobs.iter()
                .zip(runs)
                .find(|(j, _)| j.group == "delay" && j.x == d)
                .map(|(_, r)| r)
        };
        let Some(r) = r else { continue };
        points.push(DelayPoint {
            delay_s: d,
            status: r.status.clone(),
            diverged_at_s: r.diverged_at_s,
            max_error: r
                .ok()
                .then(|| r.metrics.as_ref().map(|m| m.max_error_after_window))
                .flatten(),
            stable: r.within(STABLE_POS_M, STABLE_PHI_RAD),
            transmissions: r.metrics.as_ref().map(|m| m.transmissions),
        });
    }
    let stable_up_to_s = points
        .iter()
        .take_while(|p| p.stable)
        .last()
        .map(|p| p.delay_s);
    DelaySweep {
        points,
        stable_up_to_s,
    }
}

/// One point of a front.
#[derive(Clone, Debug, Serialize)]
pub struct FrontPoint {
    /// Knob setting.
    pub knob: String,
    /// Whether it is the controller's default (the main run).
    pub default: bool,
    /// Finished without diverging.
    pub ok: bool,
    /// Transmissions.
    pub transmissions: u64,
    /// `IAV_Σ` over the whole run, mm·s + mrad·s.
    pub iav_sum: f64,
    /// `IAV_Σ` after the window.
    pub iav_sum_after_window: f64,
    /// Max |e_px|, |e_pz|, |e_φ| after the window.
    pub max_error: [f64; 3],
}

/// A controller's transmission–accuracy front.
#[derive(Clone, Debug, Serialize)]
pub struct Front {
    /// Controller id.
    pub id: String,
    /// Label.
    pub label: String,
    /// What is swept.
    pub knob: String,
    /// Points (finished runs), in the order swept.
    pub points: Vec<FrontPoint>,
    /// The fewest transmissions with `IAV_Σ` at most the proposed law's default `IAV_Σ`
    /// (linear interpolation along the lower-left hull of the front); `None` if the front
    /// never reaches it.
    pub n_at_proposed_iav: Option<f64>,
    /// The same for `IAV_Σ` after the window.
    pub n_at_proposed_iav_after_window: Option<f64>,
}

fn point(knob: &str, default: bool, r: &RunResult) -> Option<FrontPoint> {
    let m = r.metrics.as_ref()?;
    Some(FrontPoint {
        knob: knob.into(),
        default,
        ok: r.ok(),
        transmissions: m.transmissions,
        iav_sum: iav_sum(m),
        iav_sum_after_window: iav_sum_after(m),
        max_error: m.max_error_after_window,
    })
}

/// Fewest transmissions at which a front reaches an accuracy value (IAV) ≤ `target`: the
/// front's points as (accuracy, N), reduced to the non-dominated ones (accuracy ascending, N
/// descending), interpolated linearly in accuracy between the two that bracket `target`; the
/// least-N point's N when `target` is above every point's value; `None` when no point is that
/// accurate.
pub fn n_at(points: &[(f64, f64)], target: f64) -> Option<f64> {
    let mut pts: Vec<(f64, f64)> = points.iter().copied().filter(|p| p.0.is_finite()).collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Non-dominated (accuracy ascending, N strictly descending).
    let mut hull: Vec<(f64, f64)> = Vec::new();
    for p in pts {
        if hull.last().is_none_or(|h| p.1 < h.1) {
            hull.push(p);
        }
    }
    let first = *hull.first()?;
    if target < first.0 {
        return None;
    }
    for w in hull.windows(2) {
        let (a, b) = (w[0], w[1]);
        if target >= a.0 && target <= b.0 {
            let f = if b.0 > a.0 {
                (target - a.0) / (b.0 - a.0)
            } else {
                0.0
            };
            return Some(a.1 + f * (b.1 - a.1));
        }
    }
    hull.last().map(|h| h.1)
}

/// Build the fronts from the main runs and the Pareto jobs.
pub fn fronts(
    defs: &[FrontDef],
    main: &dyn Fn(&str) -> Option<RunResult>,
    jobs: &[Job],
    runs: &[RunResult],
) -> Vec<Front> {
    let mut out: Vec<Front> = defs
        .iter()
        .map(|f| {
            let mut points = Vec::new();
            if let Some(r) = main(f.main) {
                points.extend(point("default", true, &r));
            }
            for (j, r) in jobs.iter().zip(runs) {
                if j.group == format!("pareto/{}", f.id) {
                    points.extend(point(&j.knob, false, r));
                }
            }
            points.retain(|p| p.ok);
            Front {
                id: f.id.into(),
                label: f.label.into(),
                knob: f.knob.into(),
                points,
                n_at_proposed_iav: None,
                n_at_proposed_iav_after_window: None,
            }
        })
        .collect();
    let prop = out
        .iter()
        .find(|f| f.id == "proposed")
        .and_then(|f| f.points.iter().find(|p| p.default))
        .map(|p| (p.iav_sum, p.iav_sum_after_window));
    if let Some((a, b)) = prop {
        for f in &mut out {
            let pa: Vec<(f64, f64)> = f
                .points
                .iter()
                .map(|p| (p.iav_sum, p.transmissions as f64))
                .collect();
            let pb: Vec<(f64, f64)> = f
                .points
                .iter()
                .map(|p| (p.iav_sum_after_window, p.transmissions as f64))
                .collect();
            f.n_at_proposed_iav = n_at(&pa, a);
            f.n_at_proposed_iav_after_window = n_at(&pb, b);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_known_values() {
        // 0/20: [0, 0.161]; 10/20: [0.299, 0.701] (standard tables).
        let a = wilson(0, 20);
        assert!(a[0] == 0.0 && (a[1] - 0.1611).abs() < 1e-3, "{a:?}");
        let b = wilson(10, 20);
        assert!(
            (b[0] - 0.2993).abs() < 1e-3 && (b[1] - 0.7007).abs() < 1e-3,
            "{b:?}"
        );
    }

    #[test]
    fn n_at_interpolates_the_lower_hull() {
        let pts = [(10.0, 100.0), (12.0, 60.0), (11.0, 200.0), (20.0, 20.0)];
        assert_eq!(n_at(&pts, 9.0), None);
        assert_eq!(n_at(&pts, 10.0), Some(100.0));
        assert!((n_at(&pts, 11.0).unwrap() - 80.0).abs() < 1e-12);
        assert!((n_at(&pts, 16.0).unwrap() - 40.0).abs() < 1e-12);
        assert_eq!(n_at(&pts, 30.0), Some(20.0));
    }
}
