//! Tables as data: a run table is a list of [`Column`]s (header + a function of one run), rendered
//! as Markdown for any list of runs; the claims table renders [`Claim`]s.
use crate::claim::Claim;
use crate::run::RunResult;
use etcoop_report::{fmt_num, markdown_table};

/// One column of a run table.
#[derive(Clone, Copy, Debug)]
pub struct Column {
    /// Header.
    pub header: &'static str,
    /// The cell of one run.
    pub cell: fn(&RunResult) -> String,
}

/// `v × scale` with `digits` significant digits for a run that finished, `–` otherwise (a
/// diverged run's metrics cover only the time before it diverged; an unavailable run has none).
pub fn finished(r: &RunResult, v: Option<f64>, scale: f64, digits: usize) -> String {
    match v {
        Some(v) if r.ok() => fmt_num(v * scale, digits),
        _ => "–".into(),
    }
}

/// The status cell: `ok`, `diverged at t = … s` or `unavailable: …`.
pub fn status(r: &RunResult) -> String {
    match r.status.as_str() {
        "ok" => "ok".into(),
        "diverged" => format!(
            "diverged at t = {} s",
            r.diverged_at_s.map(|t| fmt_num(t, 3)).unwrap_or_default()
        ),
        _ => format!("unavailable: {}", r.message.clone().unwrap_or_default()),
    }
}

/// A Markdown table with one row per run and one column per [`Column`].
pub fn run_table(runs: &[&RunResult], cols: &[Column]) -> String {
    let h: Vec<String> = cols.iter().map(|c| c.header.to_string()).collect();
    let rows: Vec<Vec<String>> = runs
        .iter()
        .map(|r| cols.iter().map(|c| (c.cell)(r)).collect())
        .collect();
    markdown_table(&h, &rows)
}

/// A study report's first lines: `# title (`etcoop compare BASE --set …`)` and its intro
/// paragraph.
pub fn heading(title: &str, base: &str, sets: &[String], intro: &str) -> String {
    let sets: String = sets.iter().map(|s| format!(" --set {s}")).collect();
    format!("# {title} (`etcoop compare {base}{sets}`)\n\n{intro}\n\n")
}

/// The claims section of a study report: its heading, what the source column means, the
/// table ([`claims_table`]).
pub fn claims_section(claims: &[Claim]) -> String {
    format!(
        "\n## Claims\n\nSource `paper`: a claim of the paper; `target`: a target this software sets itself. Measured on the runs above; the bounds are fixed in docs/compare.md, nothing is tuned to make a claim hold.\n\n{}",
        claims_table(claims)
    )
}

/// The claims as a Markdown table: claim (with its id), source, measured, verdict.
pub fn claims_table(claims: &[Claim]) -> String {
    let h: Vec<String> = ["claim", "source", "measured", "verdict"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let rows: Vec<Vec<String>> = claims
        .iter()
        .map(|k| {
            vec![
                format!("{} (`{}`)", k.claim, k.id),
                k.source.clone(),
                k.measured.clone(),
                k.verdict.clone(),
            ]
        })
        .collect();
    markdown_table(&h, &rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::result;

    const COLS: [Column; 3] = [
        Column {
            header: "run",
            cell: |r| r.label.clone(),
        },
        Column {
            header: "saving [%]",
            cell: |r| finished(r, r.metrics.as_ref().map(|m| m.bandwidth_saving), 100.0, 3),
        },
        Column {
            header: "status",
            cell: status,
        },
    ];

    #[test]
    fn run_table_renders_each_run_as_a_row() {
        let (a, b, c) = (
            result("a", "ok", 57, 126),
            result("b", "diverged", 3, 126),
            result("c|d", "unavailable", 0, 0),
        );
        let t = run_table(&[&a, &b, &c], &COLS);
        let cells = |i: usize| -> Vec<String> {
            let l = t.lines().nth(i).unwrap_or_default().replace("\\|", "¦");
            l.split('|').map(|c| c.trim().to_string()).collect()
        };
        assert_eq!(t.lines().count(), 5, "{t}");
        assert_eq!(cells(0), ["", "run", "saving [%]", "status", ""], "{t}");
        assert_eq!(cells(2), ["", "a", "54.8", "ok", ""], "{t}");
        // A diverged run shows no steady-state figure, and says when it diverged.
        assert_eq!(
            cells(3),
            ["", "b", "–", "diverged at t = 1.50 s", ""],
            "{t}"
        );
        // Cell text is escaped (a `|` in a label does not break the table).
        assert_eq!(cells(4)[1], "c¦d", "{t}");
        // Deterministic.
        assert_eq!(t, run_table(&[&a, &b, &c], &COLS));
    }

    #[test]
    fn claims_table_has_one_row_per_claim() {
        let k = Claim::new("x", "paper", "it holds", "N = 3".into(), "holds".into());
        let t = claims_table(&[k.clone(), k]);
        assert_eq!(t.lines().count(), 4, "{t}");
        let row: Vec<&str> = t
            .lines()
            .nth(2)
            .unwrap_or_default()
            .split('|')
            .map(str::trim)
            .collect();
        assert_eq!(
            row,
            ["", "it holds (`x`)", "paper", "N = 3", "holds", ""],
            "{t}"
        );
    }
}
