//! The figures of the comparison, each written as PNG and as SVG: per case the path, the errors
//! (full run and a zoom after the transient), internal forces, torques, inter-event times and
//! triggering instants; the packet-loss run; the IAV, transmission and bandwidth bars; the
//! drop sweep (unstable share with Wilson intervals), the delay sweep, the Pareto fronts and the
//! estimates vs truth. One legend per figure; the proposed law is the first series of every
//! panel and is drawn on top.
use super::Comparison;
use crate::figure::{
    applied, both, cols_of, column_panel, err_panels, event_gaps, events, get, inter_event_figure,
    path_panel, run_step, t_end, Bars, Cols, Job,
};
use crate::StudyOutput;
use etcoop_report::{event_raster, figure, Panel, Series, Style};
use std::path::Path;

/// The paper's error components: trace column, axis label.
const ERRORS: [(&str, &str); 3] = [
    ("epx", "e_{p_x} [mm]"),
    ("epz", "e_{p_z} [mm]"),
    ("ephi", "e_φ [mrad]"),
];

/// Number of figure jobs (progress bar length).
pub const COUNT: u64 = 4 * 6 + 2 + 1 + 4;

/// Default figure size, px.
const SIZE: (u32, u32) = (1500, 1000);

/// The traces the figures read, prepared once.
pub struct Data {
    cases: Vec<(u8, Vec<Cols>)>,
    drop: Vec<Cols>,
}

impl Data {
    /// From the comparison's main runs.
    pub fn new(c: &Comparison) -> Self {
        let cases = c
            .cases
            .iter()
            .map(|k| {
                (
                    k.id,
                    k.runs
                        .iter()
                        .filter(|n| n.as_str() != "proposed-drop40")
                        .filter_map(|n| c.run(n))
                        .filter_map(cols_of)
                        .collect(),
                )
            })
            .collect();
        let drop = ["proposed", "proposed-drop40"]
            .iter()
            .filter_map(|n| c.run(n))
            .filter_map(cols_of)
            .collect();
        Data { cases, drop }
    }
}

fn case_jobs<'a>(window: f64, data: &'a Data, out: &'a Path, jobs: &mut Vec<Job<'a>>) {
    for (id, set) in &data.cases {
        let id = *id;
        jobs.push(Box::new(move || {
            both(out, &format!("case{id}_path"), |f| {
                figure(
                    f,
                    &format!("Case {id}: object path vs desired (x–z plane)"),
                    &[path_panel(set, "", ("px", "pz"), ("pxd", "pzd"))],
                    1,
                    1,
                    (1200, 1000),
                )
            })
        }));
        jobs.push(Box::new(move || {
            both(out, &format!("case{id}_errors"), |f| {
                figure(
                    f,
                    &format!("Case {id}: object tracking errors (right: after the transient)"),
                    &err_panels(set, window, &ERRORS),
                    3,
                    2,
                    (1600, 1200),
                )
            })
        }));
        jobs.push(Box::new(move || {
            let mut ps = Vec::new();
            for a in 1..=2 {
                for (s, y) in [
                    ("x", "F_{I,x} [N]"),
                    ("z", "F_{I,z} [N]"),
                    ("m", "F_{I,μ} [N m]"),
                ] {
                    let n = format!("FI{a}_{s}");
                    let first = ps.is_empty();
                    ps.push(column_panel(set, format!("arm {a}: {y}"), y, &n).legend(first));
                }
            }
            both(out, &format!("case{id}_internal_forces"), |f| {
                figure(
                    f,
                    &format!("Case {id}: internal forces of each arm"),
                    &ps,
                    2,
                    3,
                    SIZE,
                )
            })
        }));
        jobs.push(Box::new(move || {
            let mut ps = Vec::new();
            for a in 1..=2 {
                for j in 1..=3 {
                    let n = format!("tau{a}_{j}");
                    let first = ps.is_empty();
                    ps.push(
                        set.iter()
                            .enumerate()
                            .fold(
                                Panel::new(
                                    format!("arm {a}, joint {j}"),
                                    "t [s]",
                                    format!("τ_{{{a},{j}}} [N m]"),
                                ),
                                |p, (i, cl)| p.with(run_step(cl, i, &cl.t, get(cl, &n))),
                            )
                            .legend(first),
                    );
                }
            }
            both(out, &format!("case{id}_torques"), |f| {
                figure(
                    f,
                    &format!("Case {id}: applied joint torques (held)"),
                    &ps,
                    2,
                    3,
                    SIZE,
                )
            })
        }));
        jobs.push(Box::new(move || {
            let rows = event_gaps(set);
            inter_event_figure(
                out,
                &format!("case{id}_inter_event"),
                &format!("Case {id}: inter-event times τ_k of the event-triggered runs"),
                &rows,
            )
        }));
        jobs.push(Box::new(move || {
            let ev: Vec<(String, Vec<f64>)> = set
                .iter()
                .map(|cl| (cl.label.clone(), events(cl)))
                .collect();
            let rows: Vec<(String, &[f64])> = ev
                .iter()
                .map(|(l, v)| (format!("{l} (N = {})", v.len()), v.as_slice()))
                .collect();
            both(out, &format!("case{id}_events"), |f| {
                event_raster(
                    f,
                    &format!("Case {id}: triggering instants"),
                    &rows,
                    t_end(set),
                    (1400, 600),
                )
            })
        }));
    }
}

fn loss_jobs<'a>(window: f64, data: &'a Data, out: &'a Path, jobs: &mut Vec<Job<'a>>) {
    let drop = &data.drop;
    jobs.push(Box::new(move || {
        let mut ps = vec![path_panel(
            drop,
            "object path vs desired",
            ("px", "pz"),
            ("pxd", "pzd"),
        )];
        // The zoomed error panels only, one per component (the path shows the transient).
        ps.extend(
            err_panels(drop, window, &ERRORS)
                .into_iter()
                .enumerate()
                .filter(|(i, _)| i % 2 == 1)
                .map(|(_, p)| p.legend(false)),
        );
        both(out, "packet_loss", |f| {
            figure(
                f,
                "Case 2: proposed law, ideal channel vs Bernoulli packet drop 0.4",
                &ps,
                2,
                2,
                (1500, 1200),
            )
        })
    }));
    jobs.push(Box::new(move || {
        let ev: Vec<(String, Vec<f64>)> = drop
            .iter()
            .flat_map(|cl| {
                [
                    (format!("{}: sent", cl.label), events(cl)),
                    (format!("{}: applied", cl.label), applied(cl)),
                ]
            })
            .collect();
        let rows: Vec<(String, &[f64])> = ev
            .iter()
            .map(|(l, v)| (format!("{l} ({})", v.len()), v.as_slice()))
            .collect();
        both(out, "packet_loss_events", |f| {
            event_raster(
                f,
                "Case 2: transmissions and applied commands, ideal vs drop 0.4",
                &rows,
                t_end(drop),
                (1400, 600),
            )
        })
    }));
}

fn bar_jobs<'a>(c: &'a Comparison, out: &'a Path, jobs: &mut Vec<Job<'a>>) {
    let bars = Bars::new(&c.runs);
    let iav_e: Vec<(String, Vec<f64>)> = vec![
        (
            "e_{p_x} [mm·s]".into(),
            bars.metric(|m| m.iav_error[0] * 1e3),
        ),
        (
            "e_{p_z} [mm·s]".into(),
            bars.metric(|m| m.iav_error[1] * 1e3),
        ),
        ("e_φ [mrad·s]".into(), bars.metric(|m| m.iav_error[2] * 1e3)),
    ];
    let iav_t: Vec<(String, Vec<f64>)> = (0..bars.max_len(|m| m.iav_torque.len()))
        .map(|j| {
            (
                format!("τ_{{{},{}}}", j / 3 + 1, j % 3 + 1),
                bars.metric(|m| m.iav_torque.get(j).copied().unwrap_or(0.0)),
            )
        })
        .collect();
    let n = vec![("N".to_string(), bars.metric(|m| m.transmissions as f64))];
    jobs.push(Box::new(move || {
        let iav = "IAV of the tracking errors (log scale)";
        bars.chart(out, "iav_errors", iav, "IAV [mm·s], [mrad·s]", &iav_e, true)?;
        let torques = "IAV of the joint torques";
        bars.chart(out, "iav_torques", torques, "IAV [N m s]", &iav_t, false)?;
        let title = "Transmissions N (TT: 628)";
        bars.chart(out, "transmissions", title, "N [transmissions]", &n, false)?;
        bars.bandwidth(out)
    }));
}

fn sweep_jobs<'a>(c: &'a Comparison, out: &'a Path, jobs: &mut Vec<Job<'a>>) {
    jobs.push(Box::new(move || {
        let pts = &c.drop.points;
        let x: Vec<f64> = pts.iter().map(|p| p.loss_prob).collect();
        let frac: Vec<f64> = pts.iter().map(|p| p.unstable_fraction).collect();
        let lo: Vec<f64> = pts.iter().map(|p| p.wilson_95[0]).collect();
        let hi: Vec<f64> = pts.iter().map(|p| p.wilson_95[1]).collect();
        let worst = |k: usize| -> Vec<f64> {
            pts.iter()
                .map(|p| p.worst_error.map(|a| a[k] * 1e3).unwrap_or(f64::NAN))
                .collect()
        };
        let (ex, ez, ef) = (worst(0), worst(1), worst(2));
        let xr = (
            x.first().copied().unwrap_or(0.0) - 0.05,
            x.last().copied().unwrap_or(1.0) + 0.05,
        );
        let bound_x = [xr.0, xr.1];
        let bound_y = [c.drop.bound_pos_m * 1e3; 2];
        let seeds = pts.first().map(|p| p.seeds.len()).unwrap_or(0);
        let ps = vec![
            Panel::new(
                format!("unstable share of {seeds} seeds, Wilson 95 % interval"),
                "packet-drop probability p",
                "unstable / seeds",
            )
            .with(Series::error_bars("unstable share", &x, &frac, &lo, &hi))
            .x_range(xr.0, xr.1),
            Panel::new(
                "worst max error after 2 s over the seeds that finished",
                "packet-drop probability p",
                "[mm], [mrad]",
            )
            .with(Series::new("e_{p_x} [mm]", &x, &ex, Style::Points))
            .with(Series::new("e_{p_z} [mm]", &x, &ez, Style::Points))
            .with(Series::new("e_φ [mrad]", &x, &ef, Style::Points))
            .with(Series::new(
                "stability bound",
                &bound_x,
                &bound_y,
                Style::Dashed,
            ))
            .x_range(xr.0, xr.1),
        ];
        both(out, "drop_sweep", |f| {
            figure(
                f,
                "Proposed law under Bernoulli packet drop (stable: ≤ 5 mm / 5 mrad after 2 s)",
                &ps,
                1,
                2,
                (1600, 650),
            )
        })
    }));
    jobs.push(Box::new(move || {
        let pts = &c.delay.points;
        let x: Vec<f64> = pts.iter().map(|p| p.delay_s * 1e3).collect();
        let e = |k: usize| -> Vec<f64> {
            pts.iter()
                .map(|p| p.max_error.map(|a| a[k] * 1e3).unwrap_or(f64::NAN))
                .collect()
        };
        let (ex, ez, ef) = (e(0), e(1), e(2));
        let bx = [
            x.first().copied().unwrap_or(0.0),
            x.last().copied().unwrap_or(1.0),
        ];
        let by = [5.0, 5.0];
        let p = Panel::new(
            "max error after 2 s (a missing point: diverged)",
            "one-way delay on both links [ms]",
            "[mm], [mrad]",
        )
        .with(Series::new("e_{p_x} [mm]", &x, &ex, Style::Points))
        .with(Series::new("e_{p_z} [mm]", &x, &ez, Style::Points))
        .with(Series::new("e_φ [mrad]", &x, &ef, Style::Points))
        .with(Series::new("bound", &bx, &by, Style::Dashed));
        both(out, "delay_sweep", |f| {
            figure(
                f,
                "Proposed law with a constant delay on the sensor and the control link",
                std::slice::from_ref(&p),
                1,
                1,
                (1200, 800),
            )
        })
    }));
    jobs.push(Box::new(move || {
        type Curve = (String, Vec<f64>, Vec<f64>, Vec<f64>);
        let curves: Vec<Curve> = c
            .fronts
            .iter()
            .map(|f| {
                let mut pts: Vec<&super::sweeps::FrontPoint> = f.points.iter().collect();
                pts.sort_by_key(|p| p.transmissions);
                (
                    f.label.clone(),
                    pts.iter().map(|p| p.transmissions as f64).collect(),
                    pts.iter().map(|p| p.iav_sum).collect(),
                    pts.iter().map(|p| p.iav_sum_after_window).collect(),
                )
            })
            .collect();
        let mut a = Panel::new(
            "whole run (the 5 cm start dominates; one marker per threshold setting)",
            "transmissions N [count]",
            "IAV_Σ [mm·s]",
        );
        let mut b = Panel::new("after 2 s", "transmissions N [count]", "IAV_Σ after 2 s [mm·s]")
            .legend(false);
        for (l, n, i, j) in &curves {
            a = a.with(Series::new(l.clone(), n, i, Style::Points));
            b = b.with(Series::new(l.clone(), n, j, Style::Points));
        }
        both(out, "pareto", |f| {
            figure(
                f,
                "Transmissions vs accuracy, IAV_Σ = IAV(e_{p_x}) + IAV(e_{p_z}) + w·IAV(e_φ), w = 1 mm/mrad",
                &[a.clone(), b.clone()],
                1,
                2,
                (1600, 700),
            )
        })
    }));
    jobs.push(Box::new(move || {
        let Some(id) = &c.identifiability else {
            return Ok(());
        };
        let t = &id.t;
        let a = Panel::new(
            "scaled error: identifiable directions vs the rest",
            "t [s]",
            "‖Γ^{-1/2}(Λ̂ − Λ)‖ [–]",
        )
        .with(Series::line(
            format!("identifiable ({} directions)", id.rank),
            t,
            &id.series_identifiable,
        ))
        .with(Series::line(
            format!("the other {}", id.n_params - id.rank),
            t,
            &id.series_rest,
        ));
        // The truth of each estimate as a series on the estimate's time grid (a constant: the
        // plant's parameter); a time-varying truth would be drawn the same way.
        let truth_lines: Vec<(String, Vec<f64>)> = id
            .tracks
            .iter()
            .map(|tr| (tr.name.clone(), vec![tr.truth; t.len()]))
            .collect();
        // Each estimate solid and its truth dashed in the same colour; one legend entry each.
        let panel_of = |title: &str, y: &str, names: &[&str]| {
            let mut p = Panel::new(title, "t [s]", y);
            for (k, n) in names.iter().enumerate() {
                if let Some(tr) = id.tracks.iter().find(|tr| tr.name == *n) {
                    p = p.with(Series::line(param_math(n, true), t, &tr.series).colour(k));
                }
                if let Some((_, v)) = truth_lines.iter().find(|(l, _)| l == n) {
                    p = p.with(Series::new("", t, v, Style::Dashed).colour(k));
                }
            }
            p
        };
        let ps = vec![
            a,
            panel_of("payload", "m_o [kg], I_o [kg m²]", &["m_o", "I_o"]),
            panel_of(
                "arm 1 link masses (trade with the biases)",
                "m_{1,j} [kg]",
                &["m1_1", "m1_2", "m1_3"],
            ),
            panel_of(
                "friction, harmonic, bias (arm 1, joint 1)",
                "[N m]",
                &["fc1_1", "cos1_1_2", "bias1_1"],
            ),
        ];
        both(out, "lambda_hat", |f| {
            figure(
                f,
                "Parameter estimates Λ̂ of the proposed law (solid) and their truth Λ (dashed, same colour)",
                &ps,
                2,
                2,
                (1600, 1100),
            )
        })
    }));
}

/// A parameter name of the regressor (`m_o`, `m1_2`, `fc1_1`, `cos1_1_2`, `bias1_1`) as math:
/// one letter (`f` Coulomb friction, `c` a harmonic's cosine coefficient, `b` a bias), the
/// indices as a subscript, a hat for an estimate: `\hat{m}_{1,2}`, `\hat{f}_{c,1,1}`.
fn param_math(name: &str, estimate: bool) -> String {
    let split = name
        .find(|c: char| c.is_ascii_digit() || c == '_')
        .unwrap_or(name.len());
    let (stem, idx) = name.split_at(split);
    let idx = idx.trim_start_matches('_').replace('_', ",");
    let (letter, idx) = match stem {
        "fc" => ("f".to_string(), format!("c,{idx}")),
        "cos" => ("c".to_string(), idx),
        "bias" => ("b".to_string(), idx),
        other => (other.to_string(), idx),
    };
    let letter = if estimate {
        format!("\\hat{{{letter}}}")
    } else {
        letter
    };
    if idx.is_empty() {
        letter
    } else {
        format!("{letter}_{{{idx}}}")
    }
}

/// Every figure job, writing into `out`.
pub fn jobs<'a>(c: &'a Comparison, data: &'a Data, out: &'a Path) -> Vec<Job<'a>> {
    let mut jobs: Vec<Job<'a>> = Vec::new();
    case_jobs(c.window_s, data, out, &mut jobs);
    loss_jobs(c.window_s, data, out, &mut jobs);
    bar_jobs(c, out, &mut jobs);
    sweep_jobs(c, out, &mut jobs);
    jobs
}
