//! The paper's claims and the targets of this reproduction, as one table of [`Check`]s
//! ([`checks`]) evaluated by [`crate::claim::evaluate_all`] on the measured numbers with the
//! fixed thresholds of docs/compare.md (never tuned to make a claim hold). A claim on one or
//! two runs is a list of conditions; one on the sweeps, the fronts or the identification is
//! measured on the whole [`Comparison`].
use super::runs::{run_defs, RunResult, CASES};
use super::sweeps::{FrontPoint, STABLE_PHI_RAD, STABLE_POS_M};
use super::Comparison;
pub use crate::claim::Claim;
use crate::claim::{
    evaluate_all, iav_error, internal_force_rms, max_error, Check, Cmp, Cond, Measured, Quantity,
    Source, SAVING, SIGN_CHANGES, TRANSMISSIONS,
};
use crate::StudyOutput;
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
/// Targets of the default run: max errors after the window, internal-force RMS, saving.
pub const TARGET_POS_M: f64 = 1e-3;
/// See [`TARGET_POS_M`].
pub const TARGET_PHI_RAD: f64 = 1e-3;
/// See [`TARGET_POS_M`], N.
pub const TARGET_FI_N: f64 = 1.0;
/// See [`TARGET_POS_M`].
pub const TARGET_SAVING: f64 = 0.7;

fn metric(r: &RunResult, f: fn(&Metrics) -> f64) -> Option<f64> {
    r.metrics.as_ref().map(f)
}

const E_PX: Quantity = max_error(0, |r| metric(r, |m| m.max_error_after_window[0]));
const E_PZ: Quantity = max_error(1, |r| metric(r, |m| m.max_error_after_window[1]));
const E_PHI: Quantity = max_error(2, |r| metric(r, |m| m.max_error_after_window[2]));
const FORCE_RMS: Quantity =
    internal_force_rms(|r| metric(r, |m| m.internal_force_rms_after_window));
/// IAV of e_px, e_pz, e_φ over the whole run.
const IAV: [Quantity; 3] = [
    iav_error(0, |r| metric(r, |m| m.iav_error[0])),
    iav_error(1, |r| metric(r, |m| m.iav_error[1])),
    iav_error(2, |r| metric(r, |m| m.iav_error[2])),
];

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

/// The proposed default run's metrics, when it finished.
fn proposed(c: &Comparison) -> Option<&Metrics> {
    c.run("proposed")
        .filter(|r| r.ok())
        .and_then(|r| r.metrics.as_ref())
}

/// Max errors after the window within the stability bound (5 mm / 5 mrad).
fn stable_within(run: &str) -> Vec<Cond> {
    vec![
        Cond::at_most(run, E_PX, STABLE_POS_M),
        Cond::at_most(run, E_PZ, STABLE_POS_M),
        Cond::at_most(run, E_PHI, STABLE_PHI_RAD),
    ]
}

fn label_of(name: &str) -> &'static str {
    run_defs()
        .iter()
        .find(|d| d.name == name)
        .map(|d| d.label)
        .unwrap_or("")
}

/// Every claim, in table order: the paper's, then the targets.
pub fn checks() -> Vec<Check<Comparison>> {
    let mut v: Vec<Check<Comparison>> = Vec::new();
    // The paper's IAV claim is about its three cases; the network case has no competitor.
    for (id, _, names) in CASES.iter().filter(|c| c.0 <= 3) {
        let names: Vec<&'static str> = names.to_vec();
        v.push(Check::measure(
            &format!("iav-case{id}"),
            Source::Paper,
            &format!("Case {id}: the proposed law has the smallest IAV of e_px, e_pz and e_φ"),
            move |c| iav_case(c, &names),
        ));
    }
    for n in ["et-ab", "et-auab", "et-smc", "et-ac"] {
        v.push(Check::all(
            &format!("n-{n}"),
            Source::Paper,
            &format!(
                "the proposed law transmits fewer times than {} (equal gains, default thresholds)",
                label_of(n)
            ),
            vec![Cond::ratio(n, "proposed", TRANSMISSIONS, Cmp::Above, 1.0)],
        ));
    }
    for f in super::sweeps::front_defs()
        .into_iter()
        .filter(|f| f.id != "proposed")
    {
        let id = f.id;
        v.push(Check::measure(
            &format!("n-matched-{id}"),
            Source::Paper,
            &format!(
                "at matched accuracy (IAV_Σ), the proposed law transmits fewer times than {}",
                f.label
            ),
            move |c| matched(c, id),
        ));
    }
    v.push(Check::all(
        "smc-chatter",
        Source::Paper,
        "ET-SMC chatters (torque sign-change rate ≥ 2× the proposed law's and ET-AC's in Case 3)",
        ["proposed", "et-ac"]
            .iter()
            .map(|o| Cond::ratio_at_least("et-smc", o, SIGN_CHANGES, CHATTER_FACTOR))
            .collect(),
    ));
    v.push(Check::any(
        "smc-error",
        Source::Paper,
        "ET-SMC's tracking error does not converge to zero (max |e_px| or |e_pz| after 2 s above 1 mm, or |e_φ| above 1 mrad)",
        vec![
            Cond::value("et-smc", E_PX, Cmp::Above, VANISH_POS_M),
            Cond::value("et-smc", E_PZ, Cmp::Above, VANISH_POS_M),
            Cond::value("et-smc", E_PHI, Cmp::Above, VANISH_PHI_RAD),
        ],
    ));
    v.push(Check::measure(
        "drop40-stable",
        Source::Paper,
        "the proposed law stays stable with packet-drop probability 0.4",
        drop40,
    ));
    v.push(Check::measure(
        "drop-unstable-above-0.4",
        Source::Paper,
        "above packet-drop probability 0.4 the proposed law is unstable",
        drop_above,
    ));
    v.push(Check::measure(
        "remark4",
        Source::Paper,
        "Remark 4: a larger ξ gives fewer transmissions and larger errors (errors: IAV_Σ after the window; the whole-run IAV is set by the start transient)",
        remark4,
    ));
    v.push(Check::all(
        "targets",
        Source::Target,
        "default run: max |e_px|, |e_pz| ≤ 1 mm, |e_φ| ≤ 1 mrad after 2 s, internal-force RMS ≤ 1 N, saving ≥ 70 %",
        vec![
            Cond::at_most("proposed", E_PX, TARGET_POS_M),
            Cond::at_most("proposed", E_PZ, TARGET_POS_M),
            Cond::at_most("proposed", E_PHI, TARGET_PHI_RAD),
            Cond::at_most("proposed", FORCE_RMS, TARGET_FI_N),
            Cond::at_least("proposed", SAVING, TARGET_SAVING),
        ],
    ));
    v.push(Check::all(
        "adaptation-matters",
        Source::Target,
        "with controller.adaptation.gain = 0 every IAV of the errors is at least 2× the adaptive run's",
        IAV.iter()
            .map(|q| Cond::ratio_at_least("proposed-frozen", "proposed", *q, ADAPTATION_FACTOR))
            .collect(),
    ));
    v.push(Check::measure(
        "identified",
        Source::Target,
        "Λ̂'s error in the identifiable directions shrinks over the run (to ≤ half its start)",
        identified,
    ));
    v.push(Check::all(
        "delay10",
        Source::Target,
        "with a constant 10 ms one-way delay on both links the default law keeps max errors after 2 s ≤ 5 mm / 5 mrad",
        stable_within("proposed-delay10"),
    ));
    v.push(Check::all(
        "wlan-sensors",
        Source::Target,
        "over the 802.11b WLAN with networked sensors the default law is stable and within 5 mm / 5 mrad",
        stable_within("proposed-wlan-sensors"),
    ));
    v.push(Check::measure(
        "delay-margin",
        Source::Target,
        "the largest constant one-way delay (both links) the default law survives within 5 mm / 5 mrad (reported)",
        delay_margin,
    ));
    v
}

/// Evaluate every claim.
pub fn claims(c: &Comparison) -> Vec<Claim> {
    evaluate_all(&checks(), c, &c.runs)
}

/// The proposed law's IAV is the smallest of its case (a diverged competitor counts as
/// infinite).
fn iav_case(c: &Comparison, names: &[&str]) -> Measured {
    let pm = proposed(c);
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
    let text = measured.join("; ");
    if undecided {
        Measured::undecided(text)
    } else {
        Measured::decided(text, holds)
    }
}

/// N of front `id` where it reaches the proposed law's default IAV_Σ, against the proposed N.
fn matched(c: &Comparison, id: &str) -> Measured {
    let pn = proposed(c).map(|m| m.transmissions);
    let target = c
        .fronts
        .iter()
        .find(|f| f.id == "proposed")
        .and_then(|f| f.points.iter().find(|p| p.default));
    let (Some(f), Some(t), Some(p)) = (c.fronts.iter().find(|f| f.id == id), target, pn) else {
        return Measured::undecided("the proposed run is not available");
    };
    let best = f
        .points
        .iter()
        .map(|q| q.iav_sum)
        .fold(f64::INFINITY, f64::min);
    match f.n_at_proposed_iav {
        Some(n) => Measured::decided(
            format!(
                "at IAV_Σ = {} mm·s + mrad·s (the proposed law's default): proposed N = {p}, {} N = {} (interpolated on its front, {})",
                fmt_num(t.iav_sum, 3),
                f.label,
                fmt_num(n, 3),
                f.knob
            ),
            (p as f64) < n,
        ),
        None => Measured::decided(
            format!(
                "{} never reaches the proposed law's IAV_Σ = {} (its best over the sweep: {}); proposed N = {p}",
                f.label,
                fmt_num(t.iav_sum, 3),
                fmt_num(best, 3)
            ),
            true,
        ),
    }
}

fn stable_bound(c: &Comparison) -> String {
    format!(
        "stable = finished and max error after {} s ≤ {} mm / {} mrad",
        c.window_s,
        fmt_num(STABLE_POS_M * 1e3, 2),
        fmt_num(STABLE_PHI_RAD * 1e3, 2)
    )
}

/// The seeded drop-0.4 run and the sweep's 20 seeds at p = 0.4 are all stable.
fn drop40(c: &Comparison) -> Measured {
    let d = c.run("proposed-drop40");
    let p4 = c
        .drop
        .points
        .iter()
        .find(|p| (p.loss_prob - 0.4).abs() < 1e-9);
    let bound = stable_bound(c);
    match (d, p4) {
        (Some(r), Some(p)) if r.available() => {
            let stable = r.within(STABLE_POS_M, STABLE_PHI_RAD);
            Measured::decided(
                format!(
                    "seeded run: {}; sweep at p = 0.4: {}/{} seeds unstable (Wilson 95 % interval of the unstable share [{}, {}]), worst errors {} ({bound})",
                    if stable { "stable".to_string() } else { format!("not stable{}", note(r)) },
                    p.unstable,
                    p.seeds.len(),
                    fmt_num(p.wilson_95[0], 3),
                    fmt_num(p.wilson_95[1], 3),
                    p.worst_error.map(err_str).unwrap_or("–".into())
                ),
                stable && p.unstable == 0,
            )
        }
        (Some(r), _) => Measured::undecided(note(r)),
        _ => Measured::undecided("not run"),
    }
}

/// The next swept probability above 0.4 already has unstable seeds (Wilson lower bound > 0).
fn drop_above(c: &Comparison) -> Measured {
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
    Measured::decided(
        format!(
            "{}; stable for every swept p ≤ {}, first unstable seed at p = {} ({}; Wilson 95 % intervals)",
            above.join("; "),
            c.drop.stable_up_to.map(|v| fmt_num(v, 2)).unwrap_or("–".into()),
            c.drop.first_unstable.map(|v| fmt_num(v, 2)).unwrap_or("none".into()),
            stable_bound(c)
        ),
        c.drop
            .points
            .iter()
            .find(|p| p.loss_prob > 0.4 + 1e-9)
            .is_some_and(|p| p.wilson_95[0] > 0.0),
    )
}

/// Along ξ at ε = 3e-3 (the default ξ = 0.9 and the `ξ=…` knobs of the proposed front), N does
/// not grow and IAV_Σ after the window does not shrink.
fn remark4(c: &Comparison) -> Measured {
    let Some(f) = c.fronts.iter().find(|f| f.id == "proposed") else {
        return Measured::undecided("no front of the proposed law");
    };
    let mut pts: Vec<(f64, &FrontPoint)> = f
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
    let text = pts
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
    if pts.len() < 2 {
        Measured::undecided(text)
    } else {
        Measured::decided(text, n_ok && e_ok)
    }
}

/// Λ̂'s error in the identifiable directions at the end is at most half its start.
fn identified(c: &Comparison) -> Measured {
    let Some(id) = &c.identifiability else {
        return Measured::undecided("no identifiability analysis");
    };
    Measured::decided(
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
        id.error_identifiable[2] <= IDENTIFIED_SHARE * id.error_identifiable[0],
    )
}

/// The delay sweep, reported; holds when every delay up to 10 ms is survived.
fn delay_margin(c: &Comparison) -> Measured {
    let d = &c.delay;
    Measured::decided(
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
        d.stable_up_to_s.is_some_and(|v| v >= 0.01),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_claim_names_runs_of_the_study_and_has_a_source() {
        let names: Vec<&str> = run_defs().iter().map(|d| d.name).collect();
        let checks = checks();
        let mut ids: Vec<&str> = checks.iter().map(|c| c.id.as_str()).collect();
        for c in &checks {
            for k in c.conds() {
                for r in k.runs() {
                    assert!(names.contains(&r), "{}: {r}", c.id);
                }
            }
        }
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), checks.len(), "claim ids are unique");
        assert!(checks.iter().any(|c| c.source == Source::Paper));
        assert!(checks.iter().any(|c| c.source == Source::Target));
    }
}
