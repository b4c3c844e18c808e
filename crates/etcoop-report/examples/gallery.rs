//! Renders one example of every kind of figure, and times a 4-panel figure of 4 × 10 000 points.
//!
//! `cargo run --release -p etcoop-report --example gallery [OUT_DIR]`
//! (default OUT_DIR: `$TMPDIR/etcoop-report-gallery`).

use std::path::PathBuf;
use std::time::Instant;

use etcoop_report::{
    band_plot, bar_chart, event_raster, figure, fmt_num, histogram, markdown_table, BandCurve,
    Panel, Series, Style,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("etcoop-report-gallery"));
    std::fs::create_dir_all(&out)?;

    // --- a 4-panel figure, 4 × 10 000 points, timed -------------------------------------------
    let n = 10_000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
    let q1: Vec<f64> = t
        .iter()
        .map(|t| 0.8 * (1.0 - (-2.0 * t).exp()) * (1.3 * t).cos())
        .collect();
    let q1_ref: Vec<f64> = t.iter().map(|t| 0.8 * (1.3 * t).cos()).collect();
    // A chattering sample-and-hold torque: sign switching at 2 ms on top of a slow trend.
    let tau: Vec<f64> = t
        .iter()
        .enumerate()
        .map(|(i, t)| 2.0 * (0.7 * t).sin() + if (i / 2) % 2 == 0 { 0.4 } else { -0.4 })
        .collect();
    let x_ee: Vec<f64> = t.iter().map(|t| 0.5 + 0.15 * (0.9 * t).cos()).collect();
    let z_ee: Vec<f64> = t.iter().map(|t| 0.3 + 0.08 * (1.8 * t).sin()).collect();
    let err: Vec<f64> = t
        .iter()
        .map(|t| 1e-3 * (-0.4 * t).exp() * (25.0 * t).sin())
        .collect();
    let panels = vec![
        Panel::new("joint angle", "t [s]", "q1 [rad]")
            .with(Series::line("q1", &t, &q1))
            .with(Series::new("q1 reference", &t, &q1_ref, Style::Dashed)),
        Panel::new("actuator torque (held)", "t [s]", "tau1 [N m]").with(Series::new(
            "tau1",
            &t,
            &tau,
            Style::Step,
        )),
        Panel::new("end-effector path", "x [m]", "z [m]")
            .with(Series::line("path", &x_ee, &z_ee))
            .equal_aspect(true),
        Panel::new("tracking error", "t [s]", "e_px [m]").with(Series::line("e_px", &t, &err)),
    ];
    let path = out.join("figure_4x10k.png");
    let start = Instant::now();
    figure(
        &path,
        "Cooperative transport, ET-PD, 4 × 10 000 points",
        &panels,
        2,
        2,
        (1200, 800),
    )?;
    let dt = start.elapsed();
    println!(
        "{} rendered in {:.1} ms",
        path.display(),
        dt.as_secs_f64() * 1e3
    );

    // --- 100 000 points per series ---------------------------------------------------------------
    let n = 100_000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-4).collect();
    let a: Vec<f64> = t
        .iter()
        .enumerate()
        .map(|(i, t)| t.sin() + if i % 7 == 0 { 0.3 } else { 0.0 })
        .collect();
    let b: Vec<f64> = t.iter().map(|t| 0.5 * (3.0 * t).cos()).collect();
    let p = Panel::new("", "t [s]", "signal [-]")
        .with(Series::line("with spikes", &t, &a))
        .with(Series::new("held", &t, &b, Style::Step));
    let path = out.join("figure_2x100k.png");
    let start = Instant::now();
    figure(&path, "2 × 100 000 points", &[p], 1, 1, (1200, 800))?;
    println!(
        "{} rendered in {:.1} ms",
        path.display(),
        start.elapsed().as_secs_f64() * 1e3
    );

    // --- awkward data: NaN, one point, constant, nothing ---------------------------------------
    let xs = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
    let with_nan = [1.0, 2.0, f64::NAN, 3.0, f64::INFINITY, 2.5];
    let constant = [4.2; 6];
    let nan_only = [f64::NAN; 6];
    let panels = vec![
        Panel::new("NaN and inf skipped", "t [s]", "y").with(Series::new(
            "y",
            &xs,
            &with_nan,
            Style::Line,
        )),
        Panel::new("single point", "t [s]", "y").with(Series::new(
            "p",
            &xs[..1],
            &constant[..1],
            Style::Points,
        )),
        Panel::new("constant", "t [s]", "y").with(Series::line("c", &xs, &constant)),
        Panel::new("all NaN", "t [s]", "y").with(Series::line("n", &xs, &nan_only)),
        Panel::new("no series", "t [s]", "y"),
    ];
    let path = out.join("figure_edge_cases.png");
    figure(&path, "Edge cases", &panels, 2, 3, (1200, 800))?;
    println!("{}", path.display());

    // --- bar charts -------------------------------------------------------------------------------
    let controllers: Vec<String> = [
        "periodic PD",
        "ET-PD (static)",
        "ET-PD (dynamic)",
        "self-triggered",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let groups = vec![
        ("e_px".to_string(), vec![2.1e-3, 3.4e-3, 2.9e-3, 5.5e-3]),
        ("e_pz".to_string(), vec![1.2e-3, 2.2e-3, 1.8e-3, 4.1e-3]),
        ("e_phi".to_string(), vec![4.0e-2, 6.1e-2, 5.2e-2, 0.11]),
    ];
    let path = out.join("bars_linear.png");
    bar_chart(
        &path,
        "RMS tracking error",
        "RMS error [m, rad]",
        &controllers,
        &groups,
        false,
        (1200, 800),
    )?;
    println!("{}", path.display());
    let path = out.join("bars_log.png");
    bar_chart(
        &path,
        "RMS tracking error (log)",
        "RMS error [m, rad]",
        &controllers,
        &groups,
        true,
        (1200, 800),
    )?;
    println!("{}", path.display());

    // --- histograms -------------------------------------------------------------------------------
    let mut seed = 12345u64;
    let mut rnd = move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let iet_a: Vec<f64> = (0..4000).map(|_| -0.02 * (1.0 - rnd()).ln()).collect();
    let iet_b: Vec<f64> = (0..3000)
        .map(|_| 0.01 + -0.04 * (1.0 - rnd()).ln())
        .collect();
    let path = out.join("hist_single.png");
    histogram(
        &path,
        "Inter-event times, ET-PD",
        "inter-event time [s]",
        &[("ET-PD".into(), &iet_a)],
        40,
        (1200, 800),
    )?;
    println!("{}", path.display());
    let path = out.join("hist_overlay.png");
    histogram(
        &path,
        "Inter-event times",
        "inter-event time [s]",
        &[
            ("static threshold".into(), &iet_a),
            ("dynamic threshold".into(), &iet_b),
        ],
        50,
        (1200, 800),
    )?;
    println!("{}", path.display());

    // --- event raster -----------------------------------------------------------------------------
    let periodic: Vec<f64> = (0..=200).map(|i| i as f64 * 0.05).collect();
    let mut t = 0.0;
    let et: Vec<f64> = std::iter::from_fn(|| {
        t += -0.12 * (1.0 - rnd()).ln();
        (t < 10.0).then_some(t)
    })
    .collect();
    let dense: Vec<f64> = (0..200_000).map(|i| i as f64 * 5e-5).collect();
    let path = out.join("raster.png");
    event_raster(
        &path,
        "Triggering instants",
        &[
            ("periodic (20 Hz)".into(), &periodic),
            ("ET-PD arm 1".into(), &et),
            ("ET-PD arm 2".into(), &iet_a[..100]),
            ("chattering".into(), &dense),
        ],
        10.0,
        (1200, 800),
    )?;
    println!("{}", path.display());

    // --- band plot --------------------------------------------------------------------------------
    let sigma: Vec<f64> = (0..=20).map(|i| i as f64 * 0.05).collect();
    let m1: Vec<f64> = sigma.iter().map(|s| 1e-3 * (1.0 + 4.0 * s * s)).collect();
    let lo1: Vec<f64> = m1
        .iter()
        .zip(&sigma)
        .map(|(m, s)| m - 2e-4 * (1.0 + 3.0 * s))
        .collect();
    let hi1: Vec<f64> = m1
        .iter()
        .zip(&sigma)
        .map(|(m, s)| m + 2e-4 * (1.0 + 3.0 * s))
        .collect();
    let m2: Vec<f64> = sigma.iter().map(|s| 1.5e-3 * (1.0 + 1.5 * s)).collect();
    let lo2: Vec<f64> = m2.iter().map(|m| m * 0.85).collect();
    let hi2: Vec<f64> = m2.iter().map(|m| m * 1.15).collect();
    let path = out.join("band.png");
    band_plot(
        &path,
        "Tracking error vs threshold (mean ± std over 20 seeds)",
        "threshold sigma [-]",
        "RMS e_px [m]",
        &[
            BandCurve {
                label: "static".into(),
                x: &sigma,
                mean: &m1,
                lo: &lo1,
                hi: &hi1,
            },
            BandCurve {
                label: "dynamic".into(),
                x: &sigma,
                mean: &m2,
                lo: &lo2,
                hi: &hi2,
            },
        ],
        (1200, 800),
    )?;
    println!("{}", path.display());

    // --- a table ----------------------------------------------------------------------------------
    let headers: Vec<String> = ["controller", "e_px [m]", "e_pz [m]", "e_phi [rad]"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let rows: Vec<Vec<String>> = controllers
        .iter()
        .enumerate()
        .map(|(i, c)| {
            std::iter::once(c.clone())
                .chain(groups.iter().map(|g| fmt_num(g.1[i], 3)))
                .collect()
        })
        .collect();
    print!("{}", markdown_table(&headers, &rows));
    Ok(())
}
