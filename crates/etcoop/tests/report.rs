//! The figures and `report.html` of `etcoop compare` (docs/compare.md, docs/outputs.md): on a
//! short planar study (`--set duration=2.5`) every SVG is at most 300 kB, the figures are
//! embedded in a self-contained `report.html`; and headless Chromium (Debian's `chromium`, at
//! `/usr/bin/chromium`) renders the planar and the 3-D report with no console error and a
//! screenshot that is not blank. Without `/usr/bin/chromium` the browser half prints why it skips.
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The largest SVG a study may write, bytes.
const SVG_MAX: u64 = 300 * 1024;

fn compare(study: &str, tag: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("etcoop-report-test-{tag}"));
    let _ = std::fs::remove_dir_all(&d);
    let o = Command::new(env!("CARGO_BIN_EXE_etcoop"))
        .args(["compare", study, "--set", "duration=2.5", "--out"])
        .arg(&d)
        .output()
        .expect("run etcoop");
    assert!(
        o.status.success(),
        "compare {study} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    d
}

fn planar() -> &'static PathBuf {
    static D: OnceLock<PathBuf> = OnceLock::new();
    D.get_or_init(|| compare("paper", "paper"))
}

fn spatial() -> &'static PathBuf {
    static D: OnceLock<PathBuf> = OnceLock::new();
    D.get_or_init(|| compare("paper-3d", "paper3d"))
}

/// Files of `dir` with extension `ext`, sorted, with their sizes.
fn files(dir: &Path, ext: &str) -> Vec<(String, u64)> {
    let mut v: Vec<(String, u64)> = std::fs::read_dir(dir)
        .expect("read the output directory")
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == ext))
        .map(|e| {
            let len = e.metadata().map(|m| m.len()).unwrap_or(0);
            (e.file_name().to_string_lossy().into_owned(), len)
        })
        .collect();
    v.sort();
    v
}

#[test]
fn every_svg_is_at_most_300_kb() {
    for dir in [planar(), spatial()] {
        let svgs = files(dir, "svg");
        assert!(
            svgs.len() >= 8,
            "too few SVGs in {}: {svgs:?}",
            dir.display()
        );
        for (name, len) in &svgs {
            eprintln!("{name}: {} kB", len / 1024);
            assert!(*len <= SVG_MAX, "{name}: {len} bytes > {SVG_MAX}");
            let text = std::fs::read_to_string(dir.join(name)).expect("SVG is text");
            assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"));
        }
    }
}

#[test]
fn report_html_is_self_contained_and_embeds_every_figure() {
    for dir in [planar(), spatial()] {
        let html = std::fs::read_to_string(dir.join("report.html")).expect("report.html");
        assert!(html.starts_with("<!DOCTYPE html>"));
        for bad in [
            "<script",
            "<link",
            "src=\"http",
            "src='http",
            "@import",
            "url(http",
        ] {
            assert!(!html.contains(bad), "report.html holds `{bad}`");
        }
        let md = std::fs::read_to_string(dir.join("comparison.md")).expect("comparison.md");
        let first_heading = md
            .lines()
            .find_map(|l| l.strip_prefix("# "))
            .expect("a title in comparison.md");
        // The heading up to its first inline code span, as the page renders it.
        let lead = first_heading.split('`').next().unwrap_or_default();
        assert!(
            html.contains(&format!("<h1>{}", lead.replace('&', "&amp;"))),
            "the report's title `{lead}`"
        );
        assert!(html.contains("<table>"), "the tables");
        for (name, _) in files(dir, "svg") {
            assert!(
                html.contains(&format!("alt=\"{name}\" src=\"data:image/svg+xml;base64,")),
                "{name} not embedded"
            );
        }
    }
    let html = std::fs::read_to_string(spatial().join("report.html")).expect("report.html");
    assert!(
        html.contains("alt=\"scene.png\" src=\"data:image/png;base64,"),
        "a PNG-only figure is embedded as PNG"
    );
}

/// Mean and variance of the luminance of an RGB(A) PNG.
fn luminance_stats(png_path: &Path) -> (f64, f64) {
    let f = std::fs::File::open(png_path).expect("screenshot");
    let mut dec = png::Decoder::new(std::io::BufReader::new(f));
    dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = dec.read_info().expect("a PNG screenshot");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("decode the screenshot");
    let ch = info.color_type.samples();
    assert!(ch >= 3, "colour screenshot expected, got {ch} channels");
    let px = &buf[..info.buffer_size()];
    let lum: Vec<f64> = px
        .chunks(ch)
        .map(|p| 0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2]))
        .collect();
    let n = lum.len() as f64;
    let mean = lum.iter().sum::<f64>() / n;
    let var = lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / n;
    (mean, var)
}

/// Chromium logs each console message of the page to stderr as `…:INFO:CONSOLE:<line>] "…"`
/// (checked: a page calling an undefined function logs `INFO:CONSOLE:1] "Uncaught
/// ReferenceError: …"`).
fn chromium(args: &[&str], profile: &Path) -> std::process::Output {
    Command::new("/usr/bin/chromium")
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .output()
        .expect("run chromium")
}

#[test]
fn headless_chromium_renders_both_reports() {
    if !Path::new("/usr/bin/chromium").exists() {
        eprintln!(
            "SKIPPED: /usr/bin/chromium is absent (Debian's `chromium` package; .ci/run installs it)"
        );
        return;
    }
    for (tag, dir) in [("paper", planar()), ("paper3d", spatial())] {
        let page = dir.join("report.html");
        let url = format!("file://{}", page.display());
        let tmp = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("etcoop-chromium-{tag}"));
        let _ = std::fs::remove_dir_all(&tmp);
        std::fs::create_dir_all(&tmp).expect("scratch directory");

        let dom = chromium(&["--dump-dom", &url], &tmp.join("profile-dom"));
        assert!(dom.status.success(), "chromium --dump-dom failed: {dom:?}");
        let dom_text = String::from_utf8_lossy(&dom.stdout);
        assert!(
            dom_text.contains("<table>"),
            "{tag}: the rendered DOM has the tables"
        );
        assert!(
            dom_text.contains("data:image/svg+xml;base64,"),
            "{tag}: and the figures"
        );
        let log = String::from_utf8_lossy(&dom.stderr);
        let console: Vec<&str> = log.lines().filter(|l| l.contains(":CONSOLE")).collect();
        assert!(
            console.is_empty(),
            "{tag}: console messages while loading report.html: {console:#?}"
        );

        let shot = tmp.join("screenshot.png");
        let o = chromium(
            &[
                &format!("--screenshot={}", shot.display()),
                "--window-size=1280,2400",
                "--hide-scrollbars",
                &url,
            ],
            &tmp.join("profile-shot"),
        );
        assert!(
            o.status.success() && shot.exists(),
            "chromium --screenshot failed: {o:?}"
        );
        let log = String::from_utf8_lossy(&o.stderr);
        let console: Vec<&str> = log.lines().filter(|l| l.contains(":CONSOLE")).collect();
        assert!(console.is_empty(), "{tag}: console messages: {console:#?}");
        let (mean, var) = luminance_stats(&shot);
        eprintln!("{tag}: screenshot luminance mean {mean:.1}, variance {var:.1}");
        assert!(
            var > 100.0 && mean > 20.0,
            "{tag}: the screenshot looks blank (mean {mean:.1}, variance {var:.1})"
        );
    }
}
