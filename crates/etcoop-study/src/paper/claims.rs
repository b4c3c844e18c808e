//! The paper's claims and issue 7's checks, evaluated on the measured numbers with the fixed
//! thresholds of docs/compare.md (never tuned to make a claim hold).
use super::runs::{iav_sum, RunResult, CASES};
use super::sweeps::{STABLE_PHI_RAD, STABLE_POS_M};
use super::Comparison;
use crate::claim::verdict;
pub use crate::claim::Claim;
use etcoop_report::fmt_num;
use etcoop_sim::metrics::Metrics;

/// "Chatters": ET-SMC's torque sign-change rate is at least this multiple of every other
/// controller's in Case 3.
pub const CHATTER_FACTOR: f64 = 2.0;
/// "Error does not vanish": max |e_px|, |e_pz| after the window above 1 mm or |e_φ| above
/// 1 mrad (the tolerance the proposed law is held to).
pub const VANISH_POS_M: f64 = 1e-3;
/// See [`VANISH_POS_M`].
pub const VANISH_PHI_RAD: f64 = 1e-3;
/// "Adaptation matters": with the estimates frozen, every IAV of the errors at least this
/// multiple of the adaptive run's.
pub const ADAPTATION_FACTOR: f64 = 2.0;
/// "The estimate converges where the run excites it": the error in the identifiable
/// directions at the end at most this share of its initial value.
pub const IDENTIFIED_SHARE: f64 = 0.5;
/// Targets of the default run (issue 7): max errors after the window, internal-force RMS, saving.
pub const TARGET_POS_M: f64 = 1e-3;
/// See [`TARGET_POS_M`].
pub const TARGET_PHI_RAD: f64 = 1e-3;
/// See [`TARGET_POS_M`], N.
pub const TARGET_FI_N: f64 = 1.0;
/// See [`TARGET_POS_M`].
pub const TARGET_SAVING: f64 = 0.7;

fn iav_str(m: &Metrics) -> String {
    format!(
        "({}, {}, {})",
        fmt_num(m.iav_error[0] * 1e3, 3),
        fmt_num(m.iav_error[1] * 1e3, 3),
        fmt_num(m.iav_error[2] * 1e3, 3)
    )
}

fn err_str(e: [f64; 3]) -> String {
    format!(
        "{} mm, {} mm, {} mrad",
        fmt_num(e[0] * 1e3, 3),
        fmt_num(e[1] * 1e3, 3),
        fmt_num(e[2] * 1e3, 3)
    )
}

fn note(r: &RunResult) -> String {
    match r.status.as_str() {
        "ok" => String::new(),
        "diverged" => format!(
            " ({} diverged at t = {} s)",
            r.label,
            r.diverged_at_s.map(|t| fmt_num(t, 3)).unwrap_or_default()
        ),
        _ => format!(
            " ({} unavailable: {})",
            r.label,
            r.message.clone().unwrap_or_default()
        ),
    }
}

struct Out(Vec<Claim>);

impl Out {
    fn push(&mut self, id: &str, source: &str, claim: &str, measured: String, v: String) {
        self.0.push(Claim::new(id, source, claim, measured, v));
    }
}

/// Evaluate every claim.
pub fn claims(c: &Comparison) -> Vec<Claim> {
    let mut out = Out(Vec::new());
    let prop = c.run("proposed");
    let pm = prop.filter(|r| r.ok()).and_then(|r| r.metrics.as_ref());
    iav_claims(c, pm, &mut out);
    transmission_claims(c, pm, &mut out);
    smc_claims(c, &mut out);
    network_claims(c, &mut out);
    remark4(c, &mut out);
    issue_checks(c, pm, &mut out);
    out.0
}

fn iav_claims(c: &Comparison, pm: Option<&Metrics>, out: &mut Out) {
    // The paper's IAV claim is about its three cases; the network case has no competitor.
    for (id, _, names) in CASES.iter().filter(|c| c.0 <= 3) {
        let mut measured = vec![format!(
            "proposed IAV (e_px, e_pz, e_φ) = {} mm·s, mm·s, mrad·s",
            pm.map(iav_str).unwrap_or("n/a".into())
        )];
        let mut holds = pm.is_some();
        let mut undecided = pm.is_none();
        for n in names.iter().filter(|n| !n.starts_with("proposed")) {
            let Some(r) = c.run(n) else { continue };
            match (r.status.as_str(), r.metrics.as_ref(), pm) {
                ("ok", Some(m), Some(p)) => {
                    let le = (0..3).all(|k| p.iav_error[k] <= m.iav_error[k]);
                    holds &= le;
                    measured.push(format!(
                        "{} {}{}",
                        r.label,
                        iav_str(m),
                        if le { "" } else { " (smaller somewhere)" }
                    ));
                }
                ("diverged", _, _) => measured.push(format!(
                    "{} diverged at t = {} s (IAV counted as infinite)",
                    r.label,
                    r.diverged_at_s.map(|t| fmt_num(t, 3)).unwrap_or_default()
                )),
                _ => {
                    undecided = true;
                    measured.push(note(r));
                }
            }
        }
        out.push(
            &format!("iav-case{id}"),
            "paper",
            &format!("Case {id}: the proposed law has the smallest IAV of e_px, e_pz and e_φ"),
            measured.join("; "),
            if undecided {
                "undecided".into()
            } else {
                verdict(holds)
            },
        );
    }
}

fn transmission_claims(c: &Comparison, pm: Option<&Metrics>, out: &mut Out) {
    let pn = pm.map(|m| m.transmissions);
    for n in ["et-ab", "et-auab", "et-smc", "et-ac"] {
        let Some(r) = c.run(n) else { continue };
        let (measured, v) = match (r.status.as_str(), r.metrics.as_ref(), pn) {
            ("ok", Some(m), Some(p)) => (
                format!(
                    "N = {p} (proposed, IAV_Σ {}) vs {} ({}, IAV_Σ {}), at their default settings",
                    pm.map(|m| fmt_num(iav_sum(m), 3)).unwrap_or_default(),
                    m.transmissions,
                    r.label,
                    fmt_num(iav_sum(m), 3)
                ),
                verdict(p < m.transmissions),
            ),
            (_, m, p) => (
                format!(
                    "N = {} (proposed) vs {} ({}){}",
                    p.map(|v| v.to_string()).unwrap_or("n/a".into()),
                    m.map(|m| m.transmissions.to_string())
                        .unwrap_or("n/a".into()),
                    r.label,
                    note(r)
                ),
                "undecided".into(),
            ),
        };
        out.push(
            &format!("n-{n}"),
            "paper",
            &format!(
                "the proposed law transmits fewer times than {} (equal gains, default thresholds)",
                r.label
            ),
            measured,
            v,
        );
    }
    // At matched accuracy: N of each front where it reaches the proposed law's IAV_Σ.
    let prop = c.fronts.iter().find(|f| f.id == "proposed");
    let target = prop.and_then(|f| f.points.iter().find(|p| p.default));
    for f in c.fronts.iter().filter(|f| f.id != "proposed") {
        let (measured, v) = match (target, pn) {
            (Some(t), Some(p)) => {
                let best = f
                    .points
                    .iter()
                    .map(|q| q.iav_sum)
                    .fold(f64::INFINITY, f64::min);
                match f.n_at_proposed_iav {
                    Some(n) => (
                        format!(
                            "at IAV_Σ = {} mm·s + mrad·s (the proposed law's default): proposed N = {p}, {} N = {} (interpolated on its front, {})",
                            fmt_num(t.iav_sum, 3),
                            f.label,
                            fmt_num(n, 3),
                            f.knob
                        ),
                        verdict((p as f64) < n),
                    ),
                    None => (
                        format!(
                            "{} never reaches the proposed law's IAV_Σ = {} (its best over the sweep: {}); proposed N = {p}",
                            f.label,
                            fmt_num(t.iav_sum, 3),
                            fmt_num(best, 3)
                        ),
                        verdict(true),
                    ),
                }
            }
            _ => (
                "the proposed run is not available".into(),
                "undecided".into(),
            ),
        };
        out.push(
            &format!("n-matched-{}", f.id),
            "paper",
            &format!(
                "at matched accuracy (IAV_Σ), the proposed law transmits fewer times than {}",
                f.label
            ),
            measured,
            v,
        );
    }
}

fn smc_claims(c: &Comparison, out: &mut Out) {
    let smc = c.run("et-smc");
    let others: Vec<&RunResult> = ["proposed", "et-ac"]
        .iter()
        .filter_map(|n| c.run(n))
        .collect();
    let (measured, v) = match smc {
        Some(r) if r.ok() && others.iter().all(|o| o.ok()) => {
            let rs = r
                .metrics
                .as_ref()
                .map(|m| m.torque_sign_change_rate)
                .unwrap_or(0.0);
            let mo = others
                .iter()
                .filter_map(|o| o.metrics.as_ref())
                .map(|m| m.torque_sign_change_rate)
                .fold(0.0, f64::max);
            (
                format!("torque sign changes ET-SMC {} /s vs at most {} /s for the proposed and ET-AC (claim: ≥ {CHATTER_FACTOR}×)", fmt_num(rs, 3), fmt_num(mo, 3)),
                verdict(rs >= CHATTER_FACTOR * mo),
            )
        }
        Some(r) => (format!("not comparable:{}", note(r)), "undecided".into()),
        None => ("ET-SMC not run".into(), "undecided".into()),
    };
    out.push(
        "smc-chatter",
        "paper",
        "ET-SMC chatters (torque sign-change rate far above the others in Case 3)",
        measured,
        v,
    );
    let (measured, v) = match smc {
        Some(r) if r.ok() => {
            let m = r
                .metrics
                .as_ref()
                .map(|m| m.max_error_after_window)
                .unwrap_or_default();
            let nv = m[0].max(m[1]) > VANISH_POS_M || m[2] > VANISH_PHI_RAD;
            (
                format!(
                    "ET-SMC max |e_px|, |e_pz|, |e_φ| after {} s = {} (vanishing: ≤ 1 mm, ≤ 1 mrad)",
                    c.window_s,
                    err_str(m)
                ),
                verdict(nv),
            )
        }
        Some(r) => (format!("not measurable:{}", note(r)), "undecided".into()),
        None => ("ET-SMC not run".into(), "undecided".into()),
    };
    out.push(
        "smc-error",
        "paper",
        "ET-SMC's tracking error does not converge to zero",
        measured,
        v,
    );
}

fn network_claims(c: &Comparison, out: &mut Out) {
    let d = c.run("proposed-drop40");
    let p4 = c
        .drop
        .points
        .iter()
        .find(|p| (p.loss_prob - 0.4).abs() < 1e-9);
    let bound = format!(
        "stable = finished and max error after {} s ≤ {} mm / {} mrad",
        c.window_s,
        fmt_num(STABLE_POS_M * 1e3, 2),
        fmt_num(STABLE_PHI_RAD * 1e3, 2)
    );
    let (measured, v) = match (d, p4) {
        (Some(r), Some(p)) if r.available() => (
            format!(
                "seeded run: {}; sweep at p = 0.4: {}/{} seeds unstable (Wilson 95 % interval of the unstable share [{}, {}]), worst errors {} ({bound})",
                if r.within(STABLE_POS_M, STABLE_PHI_RAD) { "stable".to_string() } else { format!("not stable{}", note(r)) },
                p.unstable,
                p.seeds.len(),
                fmt_num(p.wilson_95[0], 3),
                fmt_num(p.wilson_95[1], 3),
                p.worst_error.map(err_str).unwrap_or("–".into())
            ),
            verdict(r.within(STABLE_POS_M, STABLE_PHI_RAD) && p.unstable == 0),
        ),
        (Some(r), _) => (note(r), "undecided".into()),
        _ => ("not run".into(), "undecided".into()),
    };
    out.push(
        "drop40-stable",
        "paper",
        "the proposed law stays stable with packet-drop probability 0.4",
        measured,
        v,
    );
    let above: Vec<String> = c
        .drop
        .points
        .iter()
        .map(|p| {
            format!(
                "p = {}: {}/{} unstable [{}, {}]",
                fmt_num(p.loss_prob, 2),
                p.unstable,
                p.seeds.len(),
                fmt_num(p.wilson_95[0], 2),
                fmt_num(p.wilson_95[1], 2)
            )
        })
        .collect();
    let first = c.drop.first_unstable;
    out.push(
        "drop-unstable-above-0.4",
        "paper",
        "above packet-drop probability 0.4 the proposed law is unstable",
        format!(
            "{}; stable for every swept p ≤ {}, first unstable seed at p = {} ({bound}; Wilson 95 % intervals)",
            above.join("; "),
            c.drop.stable_up_to.map(|v| fmt_num(v, 2)).unwrap_or("–".into()),
            first.map(|v| fmt_num(v, 2)).unwrap_or("none".into())
        ),
        // "Unstable above 0.4": the next swept probability already has unstable seeds, with a
        // Wilson lower bound above 0.
        verdict(
            c.drop
                .points
                .iter()
                .find(|p| p.loss_prob > 0.4 + 1e-9)
                .is_some_and(|p| p.wilson_95[0] > 0.0),
        ),
    );
}

fn remark4(c: &Comparison, out: &mut Out) {
    let Some(f) = c.fronts.iter().find(|f| f.id == "proposed") else {
        return;
    };
    // ξ points at ε = 3e-3: the default (ξ = 0.9) and the ξ = … knobs.
    let mut pts: Vec<(f64, &super::sweeps::FrontPoint)> = f
        .points
        .iter()
        .filter_map(|p| {
            if p.default {
                Some((0.9, p))
            } else {
                p.knob
                    .strip_prefix("ξ=")
                    .and_then(|v| v.parse().ok())
                    .map(|x| (x, p))
            }
        })
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut n_ok = true;
    let mut e_ok = true;
    for w in pts.windows(2) {
        let (a, b) = (w[0].1, w[1].1);
        n_ok &= b.transmissions <= a.transmissions;
        e_ok &= b.iav_sum_after_window >= a.iav_sum_after_window;
    }
    let measured = pts
        .iter()
        .map(|(x, p)| {
            format!(
                "ξ = {x}: N = {}, IAV_Σ after {} s {} (whole run {}), max |e_p| {} mm, |e_φ| {} mrad",
                p.transmissions,
                c.window_s,
                fmt_num(p.iav_sum_after_window, 4),
                fmt_num(p.iav_sum, 4),
                fmt_num(p.max_error[0].max(p.max_error[1]) * 1e3, 3),
                fmt_num(p.max_error[2] * 1e3, 3)
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    out.push(
        "remark4",
        "paper",
        "Remark 4: a larger ξ gives fewer transmissions and larger errors (errors: IAV_Σ after the window; the whole-run IAV is set by the start transient)",
        measured,
        if pts.len() < 2 {
            "undecided".into()
        } else {
            verdict(n_ok && e_ok)
        },
    );
}

fn issue_checks(c: &Comparison, pm: Option<&Metrics>, out: &mut Out) {
    let (measured, v) = match pm {
        Some(m) => {
            let e = m.max_error_after_window;
            (
                format!(
                    "max errors after {} s {}, internal-force RMS {} N, N = {} (saving {} %)",
                    c.window_s,
                    err_str(e),
                    fmt_num(m.internal_force_rms_after_window, 3),
                    m.transmissions,
                    fmt_num(m.bandwidth_saving * 100.0, 3)
                ),
                verdict(
                    e[0] <= TARGET_POS_M
                        && e[1] <= TARGET_POS_M
                        && e[2] <= TARGET_PHI_RAD
                        && m.internal_force_rms_after_window <= TARGET_FI_N
                        && m.bandwidth_saving >= TARGET_SAVING,
                ),
            )
        }
        None => (
            "the proposed run is not available".into(),
            "undecided".into(),
        ),
    };
    out.push(
        "targets",
        "issue 7",
        "default run: max |e_px|, |e_pz| ≤ 1 mm, |e_φ| ≤ 1 mrad after 2 s, internal-force RMS ≤ 1 N, saving ≥ 70 %",
        measured,
        v,
    );
    let fr = c
        .run("proposed-frozen")
        .filter(|r| r.ok())
        .and_then(|r| r.metrics.as_ref());
    let (measured, v) = match (pm, fr) {
        (Some(p), Some(f)) => {
            let ratio: Vec<f64> = (0..3).map(|k| f.iav_error[k] / p.iav_error[k]).collect();
            (
                format!(
                    "IAV with the estimates frozen {} vs {} (ratios {}, {}, {})",
                    iav_str(f),
                    iav_str(p),
                    fmt_num(ratio[0], 3),
                    fmt_num(ratio[1], 3),
                    fmt_num(ratio[2], 3)
                ),
                verdict(ratio.iter().all(|r| *r >= ADAPTATION_FACTOR)),
            )
        }
        _ => ("a run is not available".into(), "undecided".into()),
    };
    out.push(
        "adaptation-matters",
        "issue 7",
        "with controller.adaptation.gain = 0 every IAV of the errors is at least 2× the adaptive run's",
        measured,
        v,
    );
    let (measured, v) = match &c.identifiability {
        Some(id) => (
            format!(
                "{} of {} directions identifiable (eigenvalue ≥ {} × the largest); error in them {} → {} (2 s) → {} (end), in the rest {} → {}",
                id.rank,
                id.n_params,
                id.rel_tol,
                fmt_num(id.error_identifiable[0], 3),
                fmt_num(id.error_identifiable[1], 3),
                fmt_num(id.error_identifiable[2], 3),
                fmt_num(id.error_rest[0], 3),
                fmt_num(id.error_rest[2], 3)
            ),
            verdict(id.error_identifiable[2] <= IDENTIFIED_SHARE * id.error_identifiable[0]),
        ),
        None => ("no identifiability analysis".into(), "undecided".into()),
    };
    out.push(
        "identified",
        "issue 7",
        "Λ̂'s error in the identifiable directions shrinks over the run (to ≤ half its start)",
        measured,
        v,
    );
    for (id, name, claim) in [
        (
            "delay10",
            "proposed-delay10",
            "with a constant 10 ms one-way delay on both links the default law keeps max errors after 2 s ≤ 5 mm / 5 mrad",
        ),
        (
            "wlan-sensors",
            "proposed-wlan-sensors",
            "over the 802.11b WLAN with networked sensors the default law is stable and within 5 mm / 5 mrad",
        ),
    ] {
        let (measured, v) = match c.run(name) {
            Some(r) if r.available() => (
                match (&r.metrics, r.ok()) {
                    (Some(m), true) => format!(
                        "max errors after {} s {}, N = {}",
                        c.window_s,
                        err_str(m.max_error_after_window),
                        m.transmissions
                    ),
                    _ => note(r),
                },
                verdict(r.within(STABLE_POS_M, STABLE_PHI_RAD)),
            ),
            Some(r) => (note(r), "undecided".into()),
            None => ("not run".into(), "undecided".into()),
        };
        out.push(id, "issue 7", claim, measured, v);
    }
    let d = &c.delay;
    out.push(
        "delay-margin",
        "issue 7",
        "the largest constant one-way delay (both links) the default law survives within 5 mm / 5 mrad (reported)",
        format!(
            "{}; stable for every swept delay ≤ {} ms",
            d.points
                .iter()
                .map(|p| format!(
                    "{} ms: {}",
                    fmt_num(p.delay_s * 1e3, 3),
                    match (p.stable, p.max_error) {
                        (true, Some(e)) => err_str(e),
                        _ if p.status == "diverged" => format!(
                            "diverged at {} s",
                            p.diverged_at_s.map(|t| fmt_num(t, 3)).unwrap_or_default()
                        ),
                        (_, Some(e)) => format!("beyond the bound ({})", err_str(e)),
                        _ => "–".into(),
                    }
                ))
                .collect::<Vec<_>>()
                .join("; "),
            d.stable_up_to_s
                .map(|v| fmt_num(v * 1e3, 3))
                .unwrap_or("–".into())
        ),
        verdict(d.stable_up_to_s.is_some_and(|v| v >= 0.01)),
    );
}
