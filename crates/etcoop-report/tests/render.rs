//! Every figure function: writes a valid PNG of the requested size, renders byte-identically
//! twice, survives awkward data (empty, NaN, inf, one point, constant), and rejects bad input
//! with an error that names the output path.

use std::path::{Path, PathBuf};

use etcoop_report::{
    band_plot, bar_chart, event_raster, figure, histogram, BandCurve, Panel, ReportError, Series,
    Style,
};

/// A fresh folder for one test.
fn scratch(test: &str) -> PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("etcoop-report-tests/{test}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Checks the PNG signature, reads the IHDR size by hand, and decodes the whole image.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{}: not a PNG",
        path.display()
    );
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    let decoder = png::Decoder::new(std::io::Cursor::new(&bytes));
    let mut reader = decoder.read_info().expect("PNG header decodes");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("PNG data decodes");
    assert_eq!((info.width, info.height), (w, h));
    // Not blank: something other than white was drawn.
    assert!(buf[..info.buffer_size()].iter().any(|&b| b < 200));
    (w, h)
}

fn same_bytes(a: &Path, b: &Path) {
    assert!(
        std::fs::read(a).unwrap() == std::fs::read(b).unwrap(),
        "{} and {} differ",
        a.display(),
        b.display()
    );
}

fn expect_invalid(r: Result<(), ReportError>, path: &Path) {
    match r {
        Err(e @ ReportError::InvalidInput { .. }) => {
            assert!(e.to_string().contains(&path.display().to_string()), "{e}");
            assert!(!path.exists(), "nothing is written on invalid input");
        }
        other => panic!("expected InvalidInput, got {other:?}"),
    }
}

struct Data {
    t: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
}

fn data(n: usize) -> Data {
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
    let a = t.iter().map(|t| (3.0 * t).sin()).collect();
    let b = t
        .iter()
        .enumerate()
        .map(|(i, t)| 0.5 * t.cos() + if i % 2 == 0 { 0.1 } else { -0.1 })
        .collect();
    Data { t, a, b }
}

fn all_styles(d: &Data) -> Vec<Panel<'_>> {
    vec![
        Panel::new("line + dashed", "t [s]", "q [rad]")
            .with(Series::line("q", &d.t, &d.a))
            .with(Series::new("q_ref", &d.t, &d.b, Style::Dashed)),
        Panel::new("step", "t [s]", "u [N m]").with(Series::new("u", &d.t, &d.b, Style::Step)),
        Panel::new("points", "t [s]", "y").with(Series::new("y", &d.t, &d.a, Style::Points)),
        Panel::new("path", "x [m]", "z [m]")
            .with(Series::line("p", &d.a, &d.b))
            .equal_aspect(true),
    ]
}

#[test]
fn figure_writes_a_deterministic_png() {
    let dir = scratch("figure");
    let d = data(5_000);
    let panels = all_styles(&d);
    let (p1, p2) = (dir.join("a.png"), dir.join("sub/b.png"));
    figure(&p1, "all styles", &panels, 2, 2, (1200, 800)).unwrap();
    figure(&p2, "all styles", &panels, 2, 2, (1200, 800)).unwrap();
    assert_eq!(png_size(&p1), (1200, 800));
    same_bytes(&p1, &p2);
    // A different size is honoured.
    let p3 = dir.join("small.png");
    figure(&p3, "", &panels[..1], 1, 1, (640, 360)).unwrap();
    assert_eq!(png_size(&p3), (640, 360));
}

#[test]
fn figure_survives_awkward_data() {
    let dir = scratch("figure_awkward");
    let x = [0.0, 1.0, 2.0, 3.0];
    let nan = [f64::NAN; 4];
    let mixed = [1.0, f64::INFINITY, f64::NAN, -2.0];
    let constant = [7.0; 4];
    let huge = [1e300, -1e300, 1e300, -1e300];
    let panels = vec![
        Panel::new("empty series", "t", "y").with(Series::line("e", &[], &[])),
        Panel::new("all NaN", "t", "y").with(Series::line("n", &x, &nan)),
        Panel::new("mixed", "t", "y")
            .with(Series::new("m", &x, &mixed, Style::Step))
            .with(Series::new("c", &x, &constant, Style::Dashed)),
        Panel::new("one point", "t", "y").with(Series::new("p", &x[..1], &x[..1], Style::Line)),
        Panel::new("constant path", "x", "z")
            .with(Series::line("c", &constant, &constant))
            .equal_aspect(true),
        Panel::new("huge", "t", "y").with(Series::line("h", &x, &huge)),
        Panel::new("no series", "", ""),
    ];
    let p = dir.join("awkward.png");
    figure(&p, "awkward", &panels, 3, 3, (1200, 900)).unwrap();
    assert_eq!(png_size(&p), (1200, 900));
}

#[test]
fn figure_renders_100k_points_per_series() {
    let dir = scratch("figure_100k");
    let d = data(100_000);
    let panels = all_styles(&d);
    let p = dir.join("big.png");
    figure(&p, "100 000 points", &panels, 2, 2, (1200, 800)).unwrap();
    png_size(&p);
}

#[test]
fn figure_rejects_bad_input() {
    let dir = scratch("figure_bad");
    let d = data(10);
    let p = dir.join("bad.png");
    let bad = [Panel::new("p", "", "").with(Series::line("s", &d.t, &d.a[..9]))];
    expect_invalid(figure(&p, "", &bad, 1, 1, (800, 600)), &p);
    let ok = all_styles(&d);
    expect_invalid(figure(&p, "", &ok, 1, 3, (800, 600)), &p);
    expect_invalid(figure(&p, "", &ok, 0, 4, (800, 600)), &p);
    expect_invalid(figure(&p, "", &[], 1, 1, (800, 600)), &p);
    expect_invalid(figure(&p, "", &ok, 2, 2, (0, 600)), &p);
}

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

#[test]
fn bar_chart_linear_and_log() {
    let dir = scratch("bars");
    let cats = names(&["periodic", "ET static", "ET dynamic"]);
    let groups = vec![
        ("e_px".to_string(), vec![2e-3, 3e-3, 2.5e-3]),
        ("e_pz".to_string(), vec![1e-3, f64::NAN, 1.5e-3]),
        ("e_phi".to_string(), vec![0.04, 0.06, -1.0]),
    ];
    for log in [false, true] {
        let (p1, p2) = (
            dir.join(format!("{log}-1.png")),
            dir.join(format!("{log}-2.png")),
        );
        bar_chart(&p1, "errors", "RMS", &cats, &groups, log, (1200, 800)).unwrap();
        bar_chart(&p2, "errors", "RMS", &cats, &groups, log, (1200, 800)).unwrap();
        assert_eq!(png_size(&p1), (1200, 800));
        same_bytes(&p1, &p2);
    }
    // Nothing drawable, no categories, one group with long names.
    let p = dir.join("empty.png");
    bar_chart(&p, "none", "", &[], &[], true, (800, 600)).unwrap();
    png_size(&p);
    let p = dir.join("nan.png");
    bar_chart(
        &p,
        "nan",
        "",
        &cats[..1],
        &[("a".into(), vec![f64::NAN])],
        false,
        (800, 600),
    )
    .unwrap();
    png_size(&p);
    let long = names(&[
        "a very long controller name indeed",
        "another one that is long",
    ]);
    let p = dir.join("long.png");
    bar_chart(
        &p,
        "long",
        "y",
        &long,
        &[("a".into(), vec![1.0, 2.0])],
        false,
        (640, 480),
    )
    .unwrap();
    png_size(&p);
    let p = dir.join("bad.png");
    expect_invalid(
        bar_chart(
            &p,
            "",
            "",
            &cats,
            &[("a".into(), vec![1.0])],
            false,
            (800, 600),
        ),
        &p,
    );
}

#[test]
fn histogram_single_overlaid_and_awkward() {
    let dir = scratch("hist");
    let a: Vec<f64> = (0..2000)
        .map(|i| ((i * 7919) % 1000) as f64 * 1e-4)
        .collect();
    let b: Vec<f64> = a.iter().map(|v| v * 1.5 + 0.01).collect();
    let sets = [("a".to_string(), &a[..]), ("b".to_string(), &b[..])];
    let (p1, p2) = (dir.join("1.png"), dir.join("2.png"));
    histogram(&p1, "iet", "t [s]", &sets, 30, (1200, 800)).unwrap();
    histogram(&p2, "iet", "t [s]", &sets, 30, (1200, 800)).unwrap();
    assert_eq!(png_size(&p1), (1200, 800));
    same_bytes(&p1, &p2);
    let p = dir.join("single.png");
    histogram(&p, "iet", "t [s]", &sets[..1], 1, (800, 600)).unwrap();
    png_size(&p);
    let constant = [0.02; 10];
    let nan = [f64::NAN, f64::INFINITY];
    let p = dir.join("awkward.png");
    histogram(
        &p,
        "awkward",
        "t",
        &[
            ("c".into(), &constant[..]),
            ("n".into(), &nan[..]),
            ("e".into(), &[][..]),
        ],
        10,
        (800, 600),
    )
    .unwrap();
    png_size(&p);
    let p = dir.join("empty.png");
    histogram(&p, "empty", "t", &[("n".into(), &nan[..])], 10, (800, 600)).unwrap();
    png_size(&p);
    let p = dir.join("bad.png");
    expect_invalid(histogram(&p, "", "", &sets, 0, (800, 600)), &p);
}

#[test]
fn event_raster_rows_and_awkward() {
    let dir = scratch("raster");
    let periodic: Vec<f64> = (0..=100).map(|i| i as f64 * 0.1).collect();
    let dense: Vec<f64> = (0..200_000).map(|i| i as f64 * 5e-5).collect();
    let odd = [f64::NAN, -1.0, 3.0, 11.0, f64::INFINITY, 5.0];
    let rows = [
        ("periodic".to_string(), &periodic[..]),
        ("dense".to_string(), &dense[..]),
        ("odd".to_string(), &odd[..]),
        ("none".to_string(), &[][..]),
    ];
    let (p1, p2) = (dir.join("1.png"), dir.join("2.png"));
    event_raster(&p1, "events", &rows, 10.0, (1200, 800)).unwrap();
    event_raster(&p2, "events", &rows, 10.0, (1200, 800)).unwrap();
    assert_eq!(png_size(&p1), (1200, 800));
    same_bytes(&p1, &p2);
    let p = dir.join("empty.png");
    event_raster(&p, "none", &[], 1.0, (800, 600)).unwrap();
    png_size(&p);
    let p = dir.join("bad.png");
    expect_invalid(event_raster(&p, "", &rows, f64::NAN, (800, 600)), &p);
    expect_invalid(event_raster(&p, "", &rows, 0.0, (800, 600)), &p);
}

#[test]
fn band_plot_curves_and_awkward() {
    let dir = scratch("band");
    let x: Vec<f64> = (0..=20).map(|i| i as f64 * 0.05).collect();
    let m: Vec<f64> = x.iter().map(|s| 1.0 + s * s).collect();
    let lo: Vec<f64> = m.iter().map(|v| v - 0.2).collect();
    let hi: Vec<f64> = m.iter().map(|v| v + 0.2).collect();
    let mut m2 = m.iter().map(|v| v * 0.8).collect::<Vec<_>>();
    m2[5] = f64::NAN;
    let mut hi2 = hi.clone();
    hi2[10] = f64::INFINITY;
    let curves = [
        BandCurve {
            label: "a".into(),
            x: &x,
            mean: &m,
            lo: &lo,
            hi: &hi,
        },
        BandCurve {
            label: "b".into(),
            x: &x,
            mean: &m2,
            lo: &lo,
            hi: &hi2,
        },
    ];
    let (p1, p2) = (dir.join("1.png"), dir.join("2.png"));
    band_plot(&p1, "sweep", "sigma", "e", &curves, (1200, 800)).unwrap();
    band_plot(&p2, "sweep", "sigma", "e", &curves, (1200, 800)).unwrap();
    assert_eq!(png_size(&p1), (1200, 800));
    same_bytes(&p1, &p2);
    let one = [BandCurve {
        label: "one".into(),
        x: &x[..1],
        mean: &m[..1],
        lo: &lo[..1],
        hi: &hi[..1],
    }];
    let p = dir.join("one.png");
    band_plot(&p, "one point", "sigma", "e", &one, (800, 600)).unwrap();
    png_size(&p);
    let p = dir.join("empty.png");
    band_plot(&p, "nothing", "sigma", "e", &[], (800, 600)).unwrap();
    png_size(&p);
    let p = dir.join("bad.png");
    let bad = [BandCurve {
        label: "bad".into(),
        x: &x,
        mean: &m[..3],
        lo: &lo,
        hi: &hi,
    }];
    expect_invalid(band_plot(&p, "", "", "", &bad, (800, 600)), &p);
}

#[test]
fn unwritable_path_is_an_io_error_naming_it() {
    let dir = scratch("io");
    let blocker = dir.join("file");
    std::fs::write(&blocker, b"x").unwrap();
    let p = blocker.join("fig.png"); // parent is a file
    let d = data(10);
    let err = figure(&p, "", &all_styles(&d), 2, 2, (400, 300)).unwrap_err();
    assert!(matches!(err, ReportError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains(&p.display().to_string()));
}

#[test]
fn schedule_plot_rows_and_awkward() {
    use etcoop_report::{schedule_plot, Level, ScheduleRow};
    let dir = scratch("schedule");
    let busy: Vec<(f64, f64, Level)> = (0..5)
        .flat_map(|k| {
            let t = k as f64 * 0.01;
            [
                (t, t + 0.002, Level::Mid),
                (t + 0.002, t + 0.003, Level::High),
            ]
        })
        .collect();
    let rows = vec![
        ScheduleRow {
            label: "controller/controller".into(),
            intervals: busy,
        },
        ScheduleRow {
            label: "sensor/sensor".into(),
            intervals: vec![
                (0.0, 0.0, Level::High),
                (f64::NAN, 1.0, Level::High),
                (0.02, 0.01, Level::Mid),
            ],
        },
        ScheduleRow {
            label: "idle".into(),
            intervals: vec![],
        },
    ];
    let (p1, p2) = (dir.join("1.png"), dir.join("2.png"));
    schedule_plot(&p1, "schedule", &rows, (0.0, 0.05), (1200, 800)).unwrap();
    schedule_plot(&p2, "schedule", &rows, (0.0, 0.05), (1200, 800)).unwrap();
    assert_eq!(png_size(&p1), (1200, 800));
    same_bytes(&p1, &p2);
    let p = dir.join("empty.png");
    schedule_plot(&p, "none", &[], (0.0, 1.0), (800, 600)).unwrap();
    png_size(&p);
    let p = dir.join("bad.png");
    expect_invalid(schedule_plot(&p, "", &rows, (1.0, 1.0), (800, 600)), &p);
    expect_invalid(
        schedule_plot(&p, "", &rows, (0.0, f64::NAN), (800, 600)),
        &p,
    );
}

/// A `.svg` path gives an SVG document of the requested size (deterministic, with the figure's
/// text and one path per line series), error bars are drawn and ranged, a panel can drop its
/// legend and fix its x range, and mismatched bar lengths are rejected naming the path.
#[test]
fn svg_output_error_bars_and_panel_options() {
    let dir = scratch("svg");
    let x = [0.0, 0.2, 0.4, 0.6];
    let y = [0.0, 0.1, 0.5, 1.0];
    let lo = [0.0, 0.02, 0.3, 0.85];
    let hi = [0.15, 0.3, 0.7, 1.0];
    let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.01).collect();
    let s: Vec<f64> = t.iter().map(|t| (5.0 * t).sin()).collect();
    let c: Vec<f64> = t.iter().map(|t| (5.0 * t).cos()).collect();
    let panels = || {
        vec![
            Panel::new("fraction with Wilson interval", "p", "fraction")
                .with(Series::error_bars("unstable", &x, &y, &lo, &hi)),
            Panel::new("zoom", "t [s]", "y")
                .with(Series::line("sin", &t, &s))
                .with(Series::line("cos", &t, &c))
                .legend(false)
                .x_range(1.0, 2.0),
        ]
    };
    for ext in ["svg", "png"] {
        let a = dir.join(format!("a.{ext}"));
        let b = dir.join(format!("b.{ext}"));
        figure(&a, "SVG test", &panels(), 1, 2, (900, 400)).unwrap();
        figure(&b, "SVG test", &panels(), 1, 2, (900, 400)).unwrap();
        same_bytes(&a, &b);
    }
    let svg = std::fs::read_to_string(dir.join("a.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains(r#"width="900""#) && svg.contains(r#"height="400""#));
    assert!(svg.contains("SVG test") && svg.contains("fraction with Wilson interval"));
    assert!(svg.contains("<circle"), "error-bar markers");
    assert_eq!(png_size(&dir.join("a.png")), (900, 400));
    let bad = dir.join("bad.svg");
    let short = [0.0, 0.1];
    expect_invalid(
        figure(
            &bad,
            "t",
            &[Panel::new("p", "x", "y").with(Series::error_bars("e", &x, &y, &short, &hi))],
            1,
            1,
            (400, 300),
        ),
        &bad,
    );
}

#[test]
fn scene3d_lines_markers_and_awkward() {
    use etcoop_report::{scene3d, Camera, Polyline3};
    let dir = scratch("scene3d");
    let helix: Vec<[f64; 3]> = (0..200)
        .map(|k| {
            let t = k as f64 * 0.05;
            [t.cos(), t.sin(), 0.05 * t]
        })
        .collect();
    let broken = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [f64::NAN; 3],
        [0.0, 1.0, 1.0],
    ];
    let one = vec![[0.5, 0.5, 0.5]];
    let items = vec![
        Polyline3::new("helix", &helix, 0, 2),
        Polyline3::new("broken", &broken, 1, 3).dashed(),
        Polyline3::new("marker", &one, 2, 2).with_markers(),
        Polyline3::new("", &[], 3, 1),
    ];
    let cam = Camera {
        ground: Some(-0.1),
        ..Camera::default()
    };
    let (p1, p2) = (dir.join("1.png"), dir.join("2.png"));
    scene3d(&p1, "scene", &items, cam, (900, 600)).unwrap();
    scene3d(&p2, "scene", &items, cam, (900, 600)).unwrap();
    assert_eq!(png_size(&p1), (900, 600));
    same_bytes(&p1, &p2);
    // A different camera draws a different image.
    let p3 = dir.join("3.png");
    let side = Camera {
        azimuth_deg: 0.0,
        elevation_deg: 0.0,
        ground: None,
    };
    scene3d(&p3, "scene", &items, side, (900, 600)).unwrap();
    assert!(std::fs::read(&p1).unwrap() != std::fs::read(&p3).unwrap());
    let p = dir.join("bad.png");
    let nan = vec![[f64::NAN; 3]];
    expect_invalid(
        scene3d(
            &p,
            "",
            &[Polyline3::new("nan", &nan, 0, 1)],
            cam,
            (800, 600),
        ),
        &p,
    );
    expect_invalid(scene3d(&p, "", &[], cam, (800, 600)), &p);
}

/// Math markup: a label with sub-/superscripts and a hat is drawn as separate runs (SVG: one
/// `<text>` per run at a smaller size, the markup characters gone), the PNG differs from the
/// same label written plainly, and the same input gives the same bytes.
#[test]
fn math_markup_in_labels_on_both_backends() {
    let dir = scratch("markup");
    let d = data(200);
    let marked = |label: &'static str| {
        vec![Panel::new(format!("{label} vs t"), "t [s]", label)
            .with(Series::line("\\hat{λ}_1", &d.t, &d.a))
            .with(Series::new("λ_1", &d.t, &d.b, Style::Dashed).colour(0))]
    };
    for (stem, label) in [("marked", "e_{p_x} [mm]"), ("plain", "epx [mm]")] {
        for ext in ["svg", "png"] {
            let p = dir.join(format!("{stem}.{ext}"));
            figure(&p, "F_{I,x} and 10^{-3}", &marked(label), 1, 1, (800, 500)).unwrap();
        }
    }
    let svg = std::fs::read_to_string(dir.join("marked.svg")).unwrap();
    for gone in ["e_{p_x}", "F_{I,x}", "10^{-3}", "\\hat"] {
        assert!(!svg.contains(gone), "markup `{gone}` left in the SVG");
    }
    let run = |t: &str| svg.lines().any(|l| l.trim() == t);
    assert!(run("I,x") && run("p") && run("x"), "the subscript runs");
    assert!(run("-3"), "the superscript run");
    assert!(
        svg.contains("font-family=\"DejaVu Sans"),
        "a family viewers know"
    );
    let sizes: Vec<f64> = svg
        .split("font-size=\"")
        .skip(1)
        .filter_map(|s| s.split('"').next()?.parse().ok())
        .collect();
    let (lo, hi) = sizes
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), &s| (a.min(s), b.max(s)));
    assert!(lo < 0.75 * hi, "scripts are smaller: {sizes:?}");
    png_size(&dir.join("marked.png"));
    assert!(
        std::fs::read(dir.join("marked.png")).unwrap()
            != std::fs::read(dir.join("plain.png")).unwrap()
    );
    let again = dir.join("again.png");
    figure(
        &again,
        "F_{I,x} and 10^{-3}",
        &marked("e_{p_x} [mm]"),
        1,
        1,
        (800, 500),
    )
    .unwrap();
    same_bytes(&again, &dir.join("marked.png"));
}

/// A long series with spikes (100 000 points, 6 panels, a line and a step each) gives an SVG
/// under 300 kB: polylines go out whole with only the vertices that matter at pixel resolution.
#[test]
fn svg_of_a_long_noisy_series_stays_small() {
    let dir = scratch("svg-size");
    let n = 100_000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-4).collect();
    let y: Vec<f64> = (0..n)
        .map(|i| {
            let x = i as f64 * 1e-4;
            (7.0 * x).sin() + if i % 9973 == 0 { 5.0 } else { 0.0 }
        })
        .collect();
    let panels: Vec<Panel> = (0..6)
        .map(|k| {
            Panel::new(format!("panel {k}"), "t [s]", "y")
                .with(Series::line("a", &t, &y))
                .with(Series::new("b", &t, &y, Style::Step))
        })
        .collect();
    let p = dir.join("long.svg");
    figure(&p, "long", &panels, 3, 2, (1600, 1200)).unwrap();
    let len = std::fs::metadata(&p).unwrap().len();
    assert!(len <= 300 * 1024, "{len} bytes");
    let svg = std::fs::read_to_string(&p).unwrap();
    assert!(svg.matches("<polyline").count() >= 12);
}

/// `scene3d_inset`: the magnified inset changes the image, and an inset index outside the
/// items is invalid input naming the path.
#[test]
fn scene3d_inset_draws_and_rejects_a_bad_index() {
    use etcoop_report::{scene3d, scene3d_inset, Camera, Polyline3};
    let dir = scratch("scene3d-inset");
    let arm: Vec<[f64; 3]> = vec![[0.0, 0.0, 0.0], [0.3, 0.0, 0.5], [0.9, 0.0, 0.5]];
    let path: Vec<[f64; 3]> = (0..200)
        .map(|i| {
            let s = i as f64 * std::f64::consts::TAU / 200.0;
            [0.45 + 0.05 * s.sin(), 0.0, 0.5 + 0.025 * (2.0 * s).sin()]
        })
        .collect();
    let items = vec![
        Polyline3::new("arm", &arm, 0, 3),
        Polyline3::new("path", &path, 1, 1),
    ];
    let cam = Camera::default();
    let (a, b) = (dir.join("plain.png"), dir.join("inset.png"));
    scene3d(&a, "scene", &items, cam, (900, 700)).unwrap();
    scene3d_inset(
        &b,
        "scene",
        &items,
        cam,
        (900, 700),
        &[1],
        "path, magnified",
    )
    .unwrap();
    assert_eq!(png_size(&b), (900, 700));
    assert!(std::fs::read(&a).unwrap() != std::fs::read(&b).unwrap());
    let bad = dir.join("bad.png");
    expect_invalid(
        scene3d_inset(&bad, "scene", &items, cam, (900, 700), &[2], ""),
        &bad,
    );
}
