//! `etcoop compare BASE`: run a study of crate `etcoop-study` (docs/compare.md) and write its
//! files. The study follows the base scenario: a spatial one (`paper-3d`, a 3-D file) runs the
//! 3-D validation ([`etcoop_study::paper3d::Paper3dStudy`]), any other the paper's planar
//! comparison ([`etcoop_study::paper::PaperStudy`]).
//!
//! This file only writes: the runs' `trace.csv` / `summary.json`, `comparison.json`,
//! `comparison.md`, the figures (drawn into a staging directory, then renamed into place),
//! `report.html` (the report and the figures in one self-contained page) and
//! `timing.json` (the wall time, the only output that is not deterministic).
use crate::{note, out};
use anyhow::Result;
use etcoop_study::paper::PaperStudy;
use etcoop_study::paper3d::Paper3dStudy;
use etcoop_study::{Study, StudyOutput};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;
use std::time::Instant;

/// The files of a comparison directory besides the runs' and the figures.
const FILES: &[&str] = &["comparison.json", "comparison.md", "timing.json"];

/// Write comparison.md, comparison.json, the figures and runs/ into `out`. Every file is
/// renamed into place when complete; the `runs/<name>/` files of a run that produced nothing
/// this time are removed (no stale result of an earlier comparison is left beside new ones).
pub fn write_outputs<S: Study>(
    study: &S,
    c: &S::Output,
    out: &Path,
    progress: &ProgressBar,
) -> Result<()> {
    // Every file of the runs first: nothing is written when one of them is refused.
    let written = study.written(c);
    let mut names: Vec<String> = FILES.iter().map(|s| s.to_string()).collect();
    for (_, rel) in &written {
        for f in ["trace.csv", "summary.json"] {
            names.push(rel.join(f).to_string_lossy().into_owned());
        }
    }
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    out::check_outputs(out, &names)?;
    out::create_dir(out)?;
    for (r, rel) in written {
        let dir = out.join(rel);
        let Some(sm) = &r.summary else {
            out::remove_stale(&dir, &["trace.csv", "summary.json"])?;
            continue;
        };
        out::create_dir(&dir)?;
        if let Some(tr) = &r.trace {
            out::write_with(&dir.join("trace.csv"), |w| tr.write_csv(w))?;
        }
        out::write(
            &dir.join("summary.json"),
            serde_json::to_string_pretty(sm)? + "\n",
        )?;
    }
    out::write(
        &out.join("comparison.json"),
        serde_json::to_string_pretty(c)? + "\n",
    )?;
    let markdown = study.markdown(c);
    out::write(&out.join("comparison.md"), &markdown)?;
    // Figures are drawn into a staging directory, then each is renamed into place.
    let stage = out.join(format!(".figures.tmp-{}", std::process::id()));
    out::create_dir(&stage)?;
    let drawn = study
        .figures(c, &stage, &|| progress.inc(1))
        .map_err(anyhow::Error::from);
    let moved = drawn.and_then(|_| {
        let mut names = Vec::new();
        for e in std::fs::read_dir(&stage).map_err(|e| output_error(&stage, e))? {
            let e = e.map_err(|e| output_error(&stage, e))?;
            names.push(e.file_name().to_string_lossy().into_owned());
        }
        // Each figure (and the report) replaces only a regular file (checked for all before
        // the first moves).
        out::check_file(&out.join("report.html"))?;
        for name in &names {
            out::check_file(&out.join(name))?;
        }
        // report.html embeds the figures just drawn (read from the staging directory, so that
        // no figure of an earlier comparison in `out` ends up in it).
        let mut figures = Vec::new();
        for name in etcoop_study::html::figure_names(names.clone()) {
            let p = stage.join(&name);
            let bytes = std::fs::read(&p).map_err(|e| output_error(&p, e))?;
            figures.push(etcoop_study::html::Figure { name, bytes });
        }
        let title = format!("etcoop compare {}", study.name());
        out::write(
            &out.join("report.html"),
            etcoop_study::html::report(&title, &markdown, &figures),
        )?;
        for name in names {
            let (from, to) = (stage.join(&name), out.join(&name));
            std::fs::rename(&from, &to).map_err(|e| output_error(&to, e))?;
        }
        Ok(())
    });
    let _ = std::fs::remove_dir_all(&stage);
    moved
}

fn output_error(p: &Path, e: std::io::Error) -> anyhow::Error {
    out::OutputError {
        what: p.display().to_string(),
        source: e,
    }
    .into()
}

/// `etcoop compare`.
pub fn command(base: &str, out: &Path, sets: &[String]) -> Result<std::process::ExitCode> {
    // A base that does not load goes to the planar study, whose validation reports the error
    // (exit 2).
    let spatial = etcoop_scenario::load(base, sets).is_ok_and(|c| c.spatial.is_some());
    if spatial {
        drive(&Paper3dStudy, base, out, sets)
    } else {
        drive(&PaperStudy, base, out, sets)
    }
}

/// Validate, run and write one study.
fn drive<S: Study>(
    study: &S,
    base: &str,
    out: &Path,
    sets: &[String],
) -> Result<std::process::ExitCode> {
    let t0 = Instant::now();
    etcoop_study::validate(study, base, sets)?;
    let mut names: Vec<String> = FILES.iter().map(|s| s.to_string()).collect();
    for d in study.runs() {
        for f in ["trace.csv", "summary.json"] {
            names.push(format!("runs/{}/{f}", d.name));
        }
    }
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    out::check_outputs(out, &names)?;
    let total = study.runs().len() as u64 + study.figure_count();
    let pb = ProgressBar::new(total);
    pb.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb.set_message("runs");
    let c = etcoop_study::run_study(study, base, sets, &|| pb.inc(1));
    let t_runs = t0.elapsed().as_secs_f64();
    pb.set_message("figures");
    write_outputs(study, &c, out, &pb)?;
    pb.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    out::write(
        &out.join("timing.json"),
        serde_json::to_string_pretty(
            &serde_json::json!({ "wall_time_s": wall, "runs_s": t_runs, "outputs_s": wall - t_runs }),
        )? + "\n",
    )?;
    let main = c.main_runs();
    for r in main {
        if !r.ok() {
            note!(
                "{}: {} {}",
                r.label,
                r.status,
                r.message.clone().unwrap_or_default()
            );
        }
    }
    for k in c.claims() {
        note!("claim {:<24} {}", k.id, k.verdict);
    }
    note!(
        "compare {base}: {} runs + {} sweep runs -> {} in {wall:.2} s",
        main.len(),
        study.written(&c).len() - main.len(),
        out.display()
    );
    Ok(std::process::ExitCode::SUCCESS)
}
