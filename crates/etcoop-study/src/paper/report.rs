//! comparison.md: the case tables, the network statistics, the sweeps, the fronts, what the
//! default run identifies, and the claims.
use super::runs::iav_sum;
use super::sweeps::{DELAYS, DROP_SEEDS};
use super::Comparison;
use crate::table::{claims_section, heading};
use crate::StudyOutput;
use etcoop_report::{fmt_num, markdown_table};

fn opt(v: Option<f64>, scale: f64) -> String {
    v.map(|v| fmt_num(v * scale, 3)).unwrap_or("–".into())
}

fn header(cells: &[&str]) -> Vec<String> {
    cells.iter().map(|s| s.to_string()).collect()
}

/// The main per-case table.
fn case_table(c: &Comparison, names: &[String]) -> String {
    let h = header(&[
        "controller",
        "trigger",
        "IAV e_px [mm·s]",
        "IAV e_pz [mm·s]",
        "IAV e_φ [mrad·s]",
        "IAV_Σ after 2 s",
        "IAV τ Σ [N·m·s]",
        "N",
        "saving [%]",
        "IET min/mean/max [s]",
        "max e_px [mm]",
        "max e_pz [mm]",
        "max e_φ [mrad]",
        "F_I RMS [N]",
        "sign changes [1/s]",
        "diverged",
    ]);
    let mut rows = Vec::new();
    for n in names {
        let Some(r) = c.run(n) else { continue };
        let trig = r
            .communication
            .as_ref()
            .map(|c| c.trigger.clone())
            .unwrap_or_default();
        let div = match r.status.as_str() {
            "ok" => "no".to_string(),
            "diverged" => format!("yes, t = {} s", opt(r.diverged_at_s, 1.0)),
            _ => "unavailable".to_string(),
        };
        match &r.metrics {
            Some(m) => {
                let ie = &m.inter_event;
                let w = |v: f64, scale: f64| {
                    if r.ok() {
                        fmt_num(v * scale, 3)
                    } else {
                        "–".into()
                    }
                };
                rows.push(vec![
                    r.label.clone(),
                    trig,
                    fmt_num(m.iav_error[0] * 1e3, 3),
                    fmt_num(m.iav_error[1] * 1e3, 3),
                    fmt_num(m.iav_error[2] * 1e3, 3),
                    w(super::runs::iav_sum_after(m), 1.0),
                    fmt_num(m.iav_torque.iter().sum(), 4),
                    m.transmissions.to_string(),
                    w(m.bandwidth_saving, 100.0),
                    format!(
                        "{}/{}/{}",
                        fmt_num(ie.min_s, 2),
                        fmt_num(ie.mean_s, 3),
                        fmt_num(ie.max_s, 2)
                    ),
                    w(m.max_error_after_window[0], 1e3),
                    w(m.max_error_after_window[1], 1e3),
                    w(m.max_error_after_window[2], 1e3),
                    w(m.internal_force_rms_after_window, 1.0),
                    fmt_num(m.torque_sign_change_rate, 3),
                    div,
                ]);
            }
            None => {
                let mut row = vec![r.label.clone(), trig];
                row.extend(std::iter::repeat_n(String::new(), 13));
                row.push(format!("{div}: {}", r.message.clone().unwrap_or_default()));
                rows.push(row);
            }
        }
    }
    markdown_table(&h, &rows)
}

/// Channel statistics of each run (from `summary.network`).
fn network_table(c: &Comparison) -> String {
    let h = header(&[
        "controller",
        "channel",
        "sent",
        "delivered",
        "lost",
        "retries",
        "collisions",
        "delay min/mean/p99/max [ms]",
        "utilisation",
        "bits on medium",
    ]);
    let num = |v: &serde_json::Value, k: &str| v.get(k).and_then(|x| x.as_f64()).unwrap_or(0.0);
    let rows: Vec<Vec<String>> = c
        .runs
        .iter()
        .filter_map(|r| {
            let s = r.summary.as_ref()?;
            let n = s.network.as_ref()?;
            let d = n.get("delay").cloned().unwrap_or_default();
            let chan = s
                .communication
                .as_ref()
                .map(|c| c.channel.clone())
                .unwrap_or_default();
            Some(vec![
                r.label.clone(),
                chan,
                format!("{}", num(n, "frames_sent")),
                format!("{}", num(n, "delivered")),
                format!("{}", num(n, "lost")),
                format!("{}", num(n, "retries")),
                format!("{}", num(n, "collisions")),
                format!(
                    "{}/{}/{}/{}",
                    fmt_num(1e3 * num(&d, "min"), 3),
                    fmt_num(1e3 * num(&d, "mean"), 3),
                    fmt_num(1e3 * num(&d, "p99"), 3),
                    fmt_num(1e3 * num(&d, "max"), 3)
                ),
                fmt_num(num(n, "utilisation"), 3),
                format!("{}", num(n, "bits_sent")),
            ])
        })
        .collect();
    format!(
        "\n## Network statistics (all frames on the channel: control, and sensor frames with networked sensors)\n\n{}",
        markdown_table(&h, &rows)
    )
}

fn torque_table(c: &Comparison) -> String {
    let mut h = vec!["controller".to_string()];
    let nj = c
        .runs
        .iter()
        .filter_map(|r| r.metrics.as_ref())
        .map(|m| m.iav_torque.len())
        .max()
        .unwrap_or(0);
    h.extend((0..nj).map(|j| format!("τ{},{}", j / 3 + 1, j % 3 + 1)));
    let rows: Vec<Vec<String>> = c
        .runs
        .iter()
        .filter_map(|r| r.metrics.as_ref().map(|m| (r, m)))
        .map(|(r, m)| {
            std::iter::once(r.label.clone())
                .chain(m.iav_torque.iter().map(|v| fmt_num(*v, 3)))
                .collect()
        })
        .collect();
    format!(
        "## IAV of the joint torques [N·m·s]\n\n{}",
        markdown_table(&h, &rows)
    )
}

fn drop_table(c: &Comparison) -> String {
    let d = &c.drop;
    let h = header(&[
        "p",
        "unstable seeds",
        "Wilson 95 % of the unstable share",
        "diverged seeds",
        "worst max e_px [mm]",
        "worst max e_pz [mm]",
        "worst max e_φ [mrad]",
        "N (mean)",
        "lost (mean)",
    ]);
    let rows: Vec<Vec<String>> = d
        .points
        .iter()
        .map(|p| {
            let g = |k: usize| opt(p.worst_error.map(|a| a[k]), 1e3);
            vec![
                format!("{:.1}", p.loss_prob),
                format!("{}/{}", p.unstable, p.seeds.len()),
                format!(
                    "[{}, {}]",
                    fmt_num(p.wilson_95[0], 3),
                    fmt_num(p.wilson_95[1], 3)
                ),
                format!("{}/{}", p.diverged, p.seeds.len()),
                g(0),
                g(1),
                g(2),
                fmt_num(p.transmissions_mean, 4),
                fmt_num(p.lost_mean, 4),
            ]
        })
        .collect();
    format!(
        "\n## Packet-drop sweep (proposed law, Bernoulli loss, {DROP_SEEDS} seeds per p)\n\n\
         A seed is *stable* when it finishes and its max |e_px|, |e_pz| after {} s are ≤ {} mm and |e_φ| ≤ {} mrad. \
         Worst errors are over the seeds that finished.\n\n{}\n\
         Stable for every swept p ≤ {}; first unstable seed at p = {}.\n",
        c.window_s,
        fmt_num(d.bound_pos_m * 1e3, 2),
        fmt_num(d.bound_phi_rad * 1e3, 2),
        markdown_table(&h, &rows),
        d.stable_up_to
            .map(|v| format!("{v:.1}"))
            .unwrap_or("– (unstable at the smallest)".into()),
        d.first_unstable
            .map(|v| format!("{v:.1}"))
            .unwrap_or("none swept".into())
    )
}

fn delay_table(c: &Comparison) -> String {
    let h = header(&[
        "one-way delay [ms]",
        "status",
        "max e_px [mm]",
        "max e_pz [mm]",
        "max e_φ [mrad]",
        "N",
    ]);
    let rows: Vec<Vec<String>> = c
        .delay
        .points
        .iter()
        .map(|p| {
            let g = |k: usize| opt(p.max_error.map(|a| a[k]), 1e3);
            vec![
                fmt_num(p.delay_s * 1e3, 3),
                match p.status.as_str() {
                    "diverged" => format!("diverged at {} s", opt(p.diverged_at_s, 1.0)),
                    _ if p.stable => "stable".into(),
                    _ => "beyond 5 mm / 5 mrad".into(),
                },
                g(0),
                g(1),
                g(2),
                p.transmissions.map(|n| n.to_string()).unwrap_or_default(),
            ]
        })
        .collect();
    format!(
        "\n## Constant delay on both links (sensors.link = \"network\", network = {{kind = \"delay\"}}; delays {} ms)\n\n{}\n\
         Stable (within 5 mm / 5 mrad) for every swept delay ≤ {} ms.\n",
        DELAYS.iter().map(|d| fmt_num(d * 1e3, 3)).collect::<Vec<_>>().join(", "),
        markdown_table(&h, &rows),
        c.delay
            .stable_up_to_s
            .map(|v| fmt_num(v * 1e3, 3))
            .unwrap_or("–".into())
    )
}

fn fronts_table(c: &Comparison) -> String {
    let mut md = String::from(
        "\n## Transmissions at matched accuracy (Pareto fronts, `pareto.png`)\n\n\
         Each event-triggered controller with its own knob swept; IAV_Σ = IAV(e_px) + IAV(e_pz) [mm·s] + IAV(e_φ) [mrad·s]. \
         \"N at the proposed IAV_Σ\" interpolates each front's non-dominated points at the proposed law's default IAV_Σ \
         (whole run, and after 2 s); \"–\" means the front never gets that accurate.\n\n",
    );
    let prop = c
        .fronts
        .iter()
        .find(|f| f.id == "proposed")
        .and_then(|f| f.points.iter().find(|p| p.default));
    if let Some(p) = prop {
        md.push_str(&format!(
            "Proposed default: N = {}, IAV_Σ = {} (after 2 s: {}).\n\n",
            p.transmissions,
            fmt_num(p.iav_sum, 4),
            fmt_num(p.iav_sum_after_window, 4)
        ));
    }
    let h = header(&[
        "controller",
        "knob",
        "points (knob: N, IAV_Σ, IAV_Σ after 2 s)",
        "N at the proposed IAV_Σ",
        "N at the proposed IAV_Σ after 2 s",
    ]);
    let rows: Vec<Vec<String>> = c
        .fronts
        .iter()
        .map(|f| {
            vec![
                f.label.clone(),
                f.knob.clone(),
                f.points
                    .iter()
                    .map(|p| {
                        format!(
                            "{}: {}, {}, {}",
                            p.knob,
                            p.transmissions,
                            fmt_num(p.iav_sum, 4),
                            fmt_num(p.iav_sum_after_window, 3)
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("; "),
                f.n_at_proposed_iav
                    .map(|v| fmt_num(v, 3))
                    .unwrap_or("–".into()),
                f.n_at_proposed_iav_after_window
                    .map(|v| fmt_num(v, 3))
                    .unwrap_or("–".into()),
            ]
        })
        .collect();
    md.push_str(&markdown_table(&h, &rows));
    md
}

fn identifiability(c: &Comparison) -> String {
    let Some(id) = &c.identifiability else {
        return format!(
            "\n## Identifiability\n\nNot analysed: {}\n",
            c.identifiability_error.clone().unwrap_or_default()
        );
    };
    let mut md = format!(
        "\n## What the default run identifies (`lambda_hat.png`)\n\n\
         Excitation Gramian of the prediction regressor along the proposed run, in Γ^(-1/2)-scaled parameters: \
         {} of {} directions have an eigenvalue ≥ {} × the largest ({}). The estimate's error in those directions: \
         {} at the start, {} at 2 s, {} at the end; in the other directions {} → {}.\n\n",
        id.rank,
        id.n_params,
        id.rel_tol,
        fmt_num(id.eigenvalues.first().copied().unwrap_or(0.0), 3),
        fmt_num(id.error_identifiable[0], 3),
        fmt_num(id.error_identifiable[1], 3),
        fmt_num(id.error_identifiable[2], 3),
        fmt_num(id.error_rest[0], 3),
        fmt_num(id.error_rest[2], 3)
    );
    let h = header(&["eigenvalue", "largest components", "|error| start → end"]);
    let rows: Vec<Vec<String>> = id
        .directions
        .iter()
        .map(|d| {
            vec![
                fmt_num(d.eigenvalue, 3),
                d.components
                    .iter()
                    .map(|(n, w)| format!("{n} {w:+.2}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                format!("{} → {}", fmt_num(d.error[0], 3), fmt_num(d.error[1], 3)),
            ]
        })
        .collect();
    md.push_str(&markdown_table(&h, &rows));
    let h = header(&["parameter", "truth", "Λ̂(0)", "Λ̂(T)"]);
    let rows: Vec<Vec<String>> = id
        .tracks
        .iter()
        .map(|t| {
            vec![
                t.name.clone(),
                fmt_num(t.truth, 4),
                fmt_num(t.estimate[0], 4),
                fmt_num(t.estimate[1], 4),
            ]
        })
        .collect();
    md.push('\n');
    md.push_str(&markdown_table(&h, &rows));
    md
}

/// The comparison report in Markdown.
pub fn markdown(c: &Comparison) -> String {
    let intro = format!(
        "Metrics as in docs/outputs.md: IAV over the whole 6.28 s run (paper Eq. 38); max errors, IAV_Σ after 2 s and the internal-force RMS over t ≥ {} s; \
         N = transmissions (TT: N = 628); saving = 1 − N/628; IET = inter-event times; sign changes = torque-increment sign changes per joint per second \
         (chattering). A diverged run's metrics cover the time before it diverged. Figures: `*.png` and `*.svg` next to this file; per-run trace.csv and summary.json under `runs/`.",
        fmt_num(c.window_s, 2)
    );
    let mut md = heading("Controller comparison", &c.base, &c.sets, &intro);
    for case in &c.cases {
        md.push_str(&format!("## {}\n\n", case.title));
        md.push_str(&case_table(c, &case.runs));
        md.push('\n');
    }
    md.push_str(&torque_table(c));
    md.push_str(&network_table(c));
    md.push_str(&drop_table(c));
    md.push_str(&delay_table(c));
    md.push_str(&fronts_table(c));
    md.push_str(&identifiability(c));
    md.push_str(&claims_section(&c.claims));
    if let Some(m) = c.run("proposed").and_then(|r| r.metrics.as_ref()) {
        md.push_str(&format!(
            "\nThe proposed default's IAV_Σ is {} mm·s + mrad·s.\n",
            fmt_num(iav_sum(m), 4)
        ));
    }
    md
}
